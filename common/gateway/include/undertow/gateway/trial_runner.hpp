#pragma once
// The gateway's real-time core: runs TrialRequests on a HardwareBackend.
//
// run():
//   1. validates the request (validateTrialRequest) -> Rejected with the
//      reason otherwise, and the backend state (Active) -> Failed with the
//      reason otherwise (so are a failed startTrial, mlockall or real-time
//      priority, and an invalid hold_time_s). A backend in Error after
//      an I/O fault of an earlier trial (a demand-watchdog hold, a lost state)
//      is first recovered (HardwareBackend::recover: safe stop, activate anew),
//      at most maxRecoveries() times in a row without a completed trial, so a
//      transient fault costs one trial (which the campaign repeats), not the
//      campaign;
//   2. backend.startTrial(q_ref(:,0), period): the arm at rest at the start
//      (MuJoCo: reset; a real arm: settle there first, see HardwareBackend);
//   3. the loop, once per period k: read -> limits check -> PD + FF -> current
//      limits -> write -> record. In RealTime mode each period starts at the
//      absolute deadline t0 + k period (clock_nanosleep, CLOCK_MONOTONIC) and its
//      lateness is recorded; in Fast mode there is no waiting (deterministic
//      for a seed, bit for bit);
//   4. on a joint position/velocity limit violation (negated comparisons: a
//      NaN position or velocity violates every limit), a non-finite command
//      (never written) or saturation with policy Abort the trial stops:
//      Aborted with a reason, then the safe hold for
//      GatewayConfig::hold_time_s: feedforward off, PD (the request's kp, kd)
//      to the position measured at the abort (the last finite one if that is
//      not finite) with zero velocity, current clamped to [u_min, u_max]; a
//      non-finite measurement during the hold ends it without a command.
//      A backend read or write failure stops it too: Failed with a reason,
//      no hold (the backend does not work; its own watchdog holds the arm).
//   5. an AbortSignal (setAbortSignal; raised from another thread, e.g. the
//      gateway's link watchdog when the tether is lost) is polled at the start
//      of every period: once raised the trial stops there exactly like a limit
//      violation (Aborted, reason "abort requested: <signal's reason>", then
//      the same safe hold). TrialResult::abort_ns / hold_start_ns give the
//      latency from the signal to the first hold command.
//
// Before startTrial the backend gets trialContentKey(request)
// (HardwareBackend::setTrialKey): a simulator derives the trial's noise from
// it, so a trial executed again (retry, re-send, resume after a crash) is
// bit-identical to its first execution.
//
// No allocation in the loop: every buffer is sized before it. Passing the same
// TrialResult to run() again for a request of the same size reuses its storage,
// and then a Completed run() performs no heap allocation at all
// (tests/gateway checks this with a counting operator new).
//
// Not thread-safe; one runner per backend.

#include <atomic>
#include <vector>

#include "undertow/gateway/abort_signal.hpp"
#include "undertow/gateway/gateway_config.hpp"
#include "undertow/gateway/hardware_backend.hpp"
#include "undertow/gateway/trial.hpp"

namespace undertow::gateway {

class TrialRunner {
 public:
  TrialRunner(HardwareBackend& backend, GatewayConfig config);

  /// Runs one trial into `result` (storage reused where sizes match).
  void run(const TrialRequest& request, TrialResult& result);
  /// Convenience: a fresh result.
  TrialResult run(const TrialRequest& request);

  /// Polled once per period during run() (nullptr = none). Not owned; must
  /// outlive the runs. The caller resets it between trials.
  void setAbortSignal(const AbortSignal* signal) { abort_ = signal; }

  /// Live progress for a monitor on another thread (nullptr = none; not
  /// owned): after period k's measurement and command are recorded in the
  /// result (q, qd, u column k) the runner stores k + 1 (release; one atomic
  /// store per period, no lock). A reader that loads p > 0 (acquire) may read
  /// column p - 1 of the result being filled while that run lasts. The caller
  /// sets it to 0 before each run() and must not read while run() sizes the
  /// result (before the first store).
  void setProgress(std::atomic<int>* samples_done) { progress_ = samples_done; }

  /// Consecutive backend recoveries allowed without a completed trial (default 3; 0 = never recover).
  void setMaxRecoveries(int count) { max_recoveries_ = count; }
  int maxRecoveries() const { return max_recoveries_; }
  /// Backend recoveries performed so far (all runs).
  int recoveries() const { return recoveries_; }

  const GatewayConfig& config() const { return config_; }
  HardwareBackend& backend() { return backend_; }

 private:
  HardwareBackend& backend_;
  GatewayConfig config_;
  const AbortSignal* abort_ = nullptr;
  std::atomic<int>* progress_ = nullptr;
  int max_recoveries_ = 3, recoveries_ = 0, recoveries_in_a_row_ = 0;
  JointMeasurement measurement_;
  Eigen::VectorXd command_, error_, derror_, hold_target_, start_;
  std::vector<double> lateness_;
  std::vector<double> work_, handoff_;  ///< per period [s]: TrialResult::median_tick_work_s, median_handoff_s
};

}  // namespace undertow::gateway
