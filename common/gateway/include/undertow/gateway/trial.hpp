#pragma once
// One trial: a reference and feedforward at the control period, executed by
// TrialRunner with local PD feedback (the paper's FF + FB control, and the
// plant side of every ILC iteration).
//
// Sample k is at trial time s_k = k * period_s, k = 0 .. samples - 1; matrices
// are joints x samples (column k = sample k). The applied current at sample k is
//
//     u_k = sat( u_ff_k + kp .* (q_ref_k - q_k) + kd .* (qd_ref_k - qd_k) )
//
// with q_k, qd_k the backend's measurement at s_k and sat() the per-joint
// current limits [u_min, u_max] (policy Clamp: clamp and count; Abort: abort).

#include <cstdint>
#include <string>

#include <Eigen/Core>

namespace undertow::gateway {

enum class SaturationPolicy { Clamp, Abort };
/// Completed: ran to the end. Aborted: stopped early into the safe hold (a
/// limit, an abort signal). Rejected: the request was refused, nothing ran.
/// Failed: the backend (or the transport to it) failed: not active, could not
/// start, a read or write failed (no safe hold through a failed backend).
/// The values are persisted (persistence records) and equal idl::TrialStatus's.
enum class TrialStatus { Completed = 0, Aborted = 1, Rejected = 2, Failed = 3 };
/// Whether an operator's command stopped the trial (idl::OperatorHold, same
/// order): Stop / Estop when the gateway refused it (Rejected) or aborted it
/// (Aborted) because of a CAMPAIGN_STOP / CAMPAIGN_ESTOP; None otherwise
/// (also when another abort, e.g. the watchdog's, came first). Set by the
/// gateway service, not by TrialRunner; not persisted (only completed
/// results are, whose hold is None).
enum class OperatorHold { None = 0, Stop = 1, Estop = 2 };
/// Why the gateway's claim (arm_claim.hpp) refused a request (idl::ClaimRefusal,
/// same order): None = not refused by the claim. Set by the gateway service.
enum class ClaimRefusal { None = 0, OtherCampaign = 1, NoCampaign = 2 };

const char* toString(SaturationPolicy policy);
const char* toString(TrialStatus status);
const char* toString(OperatorHold hold);
const char* toString(ClaimRefusal refusal);

struct TrialRequest {
  double period_s = 0.001;   ///< control period [s] (> 0; for MuJoCo a multiple of its step)
  Eigen::MatrixXd q_ref;     ///< joints x samples [rad] (samples >= 2)
  Eigen::MatrixXd qd_ref;    ///< joints x samples [rad/s]
  Eigen::MatrixXd u_ff;      ///< joints x samples [A] feedforward current
  Eigen::VectorXd kp;        ///< [A/rad] >= 0
  Eigen::VectorXd kd;        ///< [A/(rad/s)] >= 0
  Eigen::VectorXd u_min;     ///< [A] per-joint current limits, u_min < u_max
  Eigen::VectorXd u_max;     ///< [A]
  Eigen::VectorXd q_min;     ///< [rad] joint limits; leaving them aborts into hold
  Eigen::VectorXd q_max;     ///< [rad]
  Eigen::VectorXd qd_max;    ///< [rad/s] > 0; |qd| above it aborts into hold
  SaturationPolicy policy = SaturationPolicy::Clamp;

  int joints() const { return static_cast<int>(q_ref.rows()); }
  int samples() const { return static_cast<int>(q_ref.cols()); }
};

/// Empty if `request` is valid for an arm of `joints` joints; otherwise the
/// first problem found, naming the field (and joint/sample): wrong sizes,
/// NaN/inf anywhere, non-positive period, fewer than 2 samples, negative gains,
/// u_min >= u_max, q_min >= q_max, qd_max <= 0, feedforward outside
/// [u_min, u_max], reference outside [q_min, q_max] or |qd_ref| > qd_max.
std::string validateTrialRequest(const TrialRequest& request, int joints);

/// The content digest of a trial, the only one in the project: it seeds a
/// simulator's per-trial noise (HardwareBackend::setTrialKey) and keys the
/// campaign journal's persisted results (persistence::digest). FNV-1a-64
/// (offset basis 0xcbf29ce484222325, prime 0x100000001b3) over, in this order:
/// period_s (8 bytes), then q_ref, qd_ref, u_ff, kp, kd, u_min, u_max, q_min,
/// q_max, qd_max each as int64 rows, int64 cols and the doubles in
/// column-major order (vectors are n x 1), then the policy as a 4-byte int
/// (Clamp 0, Abort 1); all in the host's (little-endian) byte order. Equal
/// requests have equal keys; the layout is fixed: changing it changes every
/// simulated result and every journal key.
std::uint64_t trialContentKey(const TrialRequest& request);

struct TrialResult {
  TrialStatus status = TrialStatus::Rejected;
  std::string reason;        ///< empty when Completed; why it was Aborted/Rejected
  OperatorHold operator_hold = OperatorHold::None;  ///< an operator's STOP/E-STOP caused it (see OperatorHold)
  ClaimRefusal claim_refusal = ClaimRefusal::None;  ///< Rejected by the claim: why (see ClaimRefusal)
  std::uint64_t claimed_by = 0;  ///< the campaign holding the claim when refused by it, else 0
  double period_s = 0.0;
  /// Reference samples executed (== samples when Completed; the abort sample
  /// index when Aborted, 0 when Rejected).
  int samples_completed = 0;

  /// joints x samples of the request: measured q, qd at s_k and current u_k
  /// applied (after the limits). After an abort at sample k = samples_completed,
  /// column k of q, qd holds the measurement that caused it (u is NaN there),
  /// and later columns are NaN.
  Eigen::MatrixXd q, qd, u;
  /// joints x samples, exact simulator state (empty when the backend has no truth).
  Eigen::MatrixXd q_true;

  /// After an abort: the safe hold (feedforward off, PD to the position
  /// measured at the abort, current limited), joints x hold samples
  /// (GatewayConfig::hold_time_s / period); empty when not aborted.
  Eigen::MatrixXd hold_q, hold_qd, hold_u;

  Eigen::VectorXi saturation_count;  ///< per joint: samples whose PD + FF current exceeded its limits
  /// sqrt(sum_k sum_j (q_ref - q)^2 / (joints * samples_completed)) over the
  /// executed samples, measured q [rad].
  double rms_joint_error_rad = 0.0;
  double max_abs_joint_error_rad = 0.0;

  // Timing (real-time clock mode; zeros in fast mode). Lateness of each
  // period's wake-up against its absolute deadline start + k * period.
  double max_period_jitter_s = 0.0;
  double median_period_jitter_s = 0.0;
  double p99_period_jitter_s = 0.0;
  /// The control thread's own time per executed period (real-time mode):
  /// from its wake-up to the end of the period's work (read, limits, PD + FF,
  /// write, the hand-off), and the hand-off alone (the one atomic store of
  /// the progress that the joint-state thread reads, TrialRunner::setProgress;
  /// both include one clock read, ~20-30 ns). Median and p99 over the periods.
  double median_tick_work_s = 0.0;
  double p99_tick_work_s = 0.0;
  double median_handoff_s = 0.0;
  double p99_handoff_s = 0.0;
  int overruns = 0;                   ///< periods that woke more than one period late
  double wall_time_s = 0.0;           ///< wall-clock duration of the loop

  /// CLOCK_MONOTONIC [ns] at which the loop stopped on an abort (0 if it did
  /// not), at which the first safe-hold command was written (0 if no hold),
  /// and at which the AbortSignal that caused it was raised (0 if none).
  std::int64_t abort_ns = 0;
  std::int64_t hold_start_ns = 0;
  std::int64_t abort_signal_ns = 0;
};

}  // namespace undertow::gateway
