#pragma once
// Learning one basic motion by PD-type ILC (the paper's section IV, first
// step), independent of where trials run.
//
// Basic motion i follows the base path on its time scale r_i: the reference of
// every trial is q(s) = q1(r_i^-1(s)) sampled at the control period
// (referenceInMotionTime). Iteration k runs the trial with feedforward u_k and
// the local PD feedback of the gateway, then updates (ilc.hpp)
//
//     u_{k+1} = Q[ u_k + Phi e_k(s + shift) + Gamma de_k(s + shift) ]
//
// with e = q_ref - q, de = qd_ref - qd from the measured (encoder) state. The
// learned pattern is u_{K+1}, the feedforward the K-th trial taught: it is
// what the synthesis consumes (or the mean of the last few, see
// LearningSettings::average_last). The learning curve is the end-effector RMS
// error (18) [mm] of each trial. u_0 = 0. With LearningSettings::dwell_s > 0
// each trial rests at the start and end poses around the motion.
//
// A feedforward that the update pushes beyond the current limits is never
// clamped silently: the learner clamps it to the limits, counts the clamped
// samples in the outcome, and says so in its log line.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "undertow/campaign/trial_executor.hpp"
#include "undertow/gateway/gateway_config.hpp"
#include "undertow/kinematics/arm.hpp"
#include "undertow/math/cartesian_path.hpp"
#include "undertow/math/ilc.hpp"
#include "undertow/math/resampling.hpp"
#include "undertow/math/signature.hpp"
#include "undertow/math/time_scale.hpp"
#include "undertow/persistence/digest.hpp"
#include "undertow/persistence/records.hpp"

namespace undertow::campaign {

/// One basic motion: an identifier ("r1".."r4") and its time scale.
/// A motion to learn. `id` is its one identity everywhere: the campaign
/// file's motion id, the IDL's motion_id, the journal's keys, the report.
struct BasicMotion {
  std::string id;
  TimeScale scale;
};

/// Empty if `id` can be a basic motion's id: 1..64 characters of
/// [A-Za-z0-9_-] (it names state files), not of the refinement copies' form
/// "q<round>_<index>"; otherwise what is expected.
std::string motionIdProblem(const std::string& id);

/// The paper's design: r1 = t, r2 = 3t, r3 = 1.5t, r4 = t + t^2/5.
std::vector<BasicMotion> paperBasicMotions();

/// Limits and gains the gateway applies during a trial (period, PD gains,
/// current/joint/speed limits, saturation policy): the gateway's own type.
using TrialSettings = gateway::TrialDefaults;

struct LearningSettings {
  int iterations = 15;        ///< trials per basic motion
  double tolerance_mm = 0.0;  ///< stop early once a trial's RMS (18) is below; 0 = never
  IlcGains gains;             ///< Phi, Gamma, shift, Q filter
  int max_retries = 2;        ///< re-runs of a trial that was aborted/rejected before giving up
  /// Rest at the start pose before the motion and at the end pose after it,
  /// inside every learning trial [s]. The ILC's edge effects (command delay,
  /// forward shift, Q-filter ends) then fall on the rests, not on the motion;
  /// the learned pattern and (18) are the motion's samples only.
  double dwell_s = 0.0;
  /// The learned pattern is the mean of the feedforwards taught by the last
  /// `average_last` trials (1 = u_{K+1} alone). Once the ILC has converged
  /// these differ only by what the noise taught, so the mean lowers the noise
  /// that the signature recovery amplifies (its condition number).
  int average_last = 1;
  /// `ilc.q_segments: rest`: the Q filter is cut at the motion's start and
  /// end inside the trial (IlcGains::q_segments = {dwell, dwell + motion}),
  /// so the kinks of the current where the arm leaves and reaches rest are
  /// learned, not smeared (needs dwell_s > 0).
  bool q_segments_at_rest = false;
  /// With an initial feedforward u_0 (refinement copies), the Q filter acts
  /// on the correction only: u_{k+1} = u_0 + Q[u_k - u_0 + Phi e_k + Gamma de_k].
  /// The steps of a bang-bang u_0 (a plan switching between its limits) are
  /// kept; only what the trials teach about u_0's error is filtered. Without
  /// u_0 it is the classic law.
  bool q_filter_correction_only = false;
};

/// The result of learning one basic motion.
struct LearningOutcome {
  std::string motion_id;
  LearnedPattern pattern;          ///< u_{K+1} in the motion's own time [A]
  std::vector<double> rms_mm;      ///< (18) of each trial, in order
  std::vector<double> trial_wall_s;///< wall time of each trial [s]
  int trials = 0;                  ///< trials executed (including retried ones)
  int clamped_feedforward_samples = 0;
  /// Samples of the last completed trial whose PD + FF current the drive
  /// clamped (all joints; not checkpointed: a restored learner counts from
  /// its next trial).
  int last_trial_saturation_samples = 0;
  bool converged = false;          ///< tolerance reached (or all iterations done when tolerance = 0)
  std::string failure;             ///< non-empty when learning stopped on a failed trial
};

/// A single ILC run, step by step, so that a service can drive it
/// asynchronously: nextRequest() -> (execute elsewhere) -> absorb(result).
class MotionLearner {
 public:
  /// `initial_feedforward` (joints x reference samples, motion time) is u_0,
  /// e.g. the current a signature synthesises for the motion (refinement
  /// rounds, refinement.hpp); empty = u_0 = 0 (the paper). Inside the dwell
  /// u_0 holds `initial_rest_feedforward`'s column 0 before the motion and
  /// column 1 after it (joints x 2: the static holding currents); empty = the
  /// motion's first / last column of u_0.
  MotionLearner(const JointPath& base, const kinematics::Arm& arm, BasicMotion motion, TrialSettings trial,
                LearningSettings learning, const Eigen::MatrixXd& initial_feedforward = Eigen::MatrixXd(),
                const Eigen::MatrixXd& initial_rest_feedforward = Eigen::MatrixXd());

  /// The request of the current iteration (valid until absorb()).
  const gateway::TrialRequest& nextRequest() const { return request_; }
  /// Consumes the result of nextRequest(): records (18), updates the pattern.
  /// Returns false when the trial failed (aborted/rejected): the same
  /// request is offered again until max_retries, then done() with failure.
  bool absorb(const gateway::TrialResult& result);
  bool done() const;
  int iteration() const { return static_cast<int>(outcome_.rms_mm.size()); }
  const LearningOutcome& outcome() const { return outcome_; }
  /// The motion's reference (without the dwell).
  const MotionReference& reference() const { return reference_; }
  /// Samples of rest before the motion inside each trial.
  int dwellSamples() const { return dwell_; }
  const BasicMotion& motion() const { return motion_; }

  /// FNV-1a-64 (persistence/digest.hpp) of what determines this learner's
  /// sequence of requests given the trial results: the motion id, the first
  /// request (references, limits, gains, period, u_0) and the learning settings.
  /// Two learners with one fingerprint, fed the same results, issue the same
  /// requests.
  std::uint64_t fingerprint() const { return fingerprint_; }

  /// The complete learner state (feedforward of the next trial, outcome so
  /// far, running pattern average, retry count). A learner constructed with
  /// the same arguments and restore()d from it continues bit for bit as this
  /// one would: the same requests, the same outcome.
  persistence::LearnerCheckpoint checkpoint() const;
  /// Replaces this learner's state by `checkpoint`. Throws
  /// std::invalid_argument (naming the motion and what differs) and leaves
  /// the learner unchanged if it was taken from another motion or
  /// configuration (fingerprint), or its sizes do not fit this learner.
  void restore(const persistence::LearnerCheckpoint& checkpoint);

 private:
  kinematics::Arm arm_;  // a copy: no lifetime tie to the caller
  BasicMotion motion_;
  LearningSettings learning_;
  MotionReference reference_;  // the motion
  MotionReference trial_reference_;  // dwell + motion + dwell
  int dwell_ = 0;
  Eigen::MatrixXd u0_;  // u_0 over the trial, kept when the Q filter acts on its correction only
  gateway::TrialRequest request_;
  LearningOutcome outcome_;
  Eigen::MatrixXd pattern_sum_;  // sum of the last feedforwards (motion samples)
  int pattern_terms_ = 0;
  int retries_ = 0;
  std::uint64_t fingerprint_ = 0;
};

/// Progress of a campaign step, for logs and progress displays.
struct Progress {
  std::string stage;      ///< "learn", "plan", "execute", ...
  std::string motion_id;  ///< basic motion or "opt_ff_fb" / "opt_fb_only"
  int iteration = 0;      ///< 1-based trial number within the motion
  double rms_mm = 0.0;
  std::string message;
};
using ProgressFn = std::function<void(const Progress&)>;

/// Feeds the arm's kinematics into a digest: the paper arm (closed form) its
/// base and l1..l3 (what the digests held before model files), any other chain
/// its name, placements, axes, limits, tip and IK start.
void hashArm(persistence::Fnv1a64& h, const kinematics::Arm& arm);

/// Runs MotionLearner to the end on `executor`.
LearningOutcome learnBasicMotion(TrialExecutor& executor, const JointPath& base, const kinematics::Arm& arm,
                                 const BasicMotion& motion, const TrialSettings& trial,
                                 const LearningSettings& learning, const ProgressFn& progress = {});

/// A trial request for `reference` with feedforward `u_ff` (joints x samples of
/// the reference; an empty matrix means zero feedforward, i.e. feedback only).
gateway::TrialRequest makeTrialRequest(const MotionReference& reference, const Eigen::MatrixXd& u_ff,
                                       const TrialSettings& trial);

}  // namespace undertow::campaign
