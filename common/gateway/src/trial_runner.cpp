#include "undertow/gateway/trial_runner.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <cstdint>
#include <limits>
#include <sstream>
#include <vector>

#include "undertow/config/realtime_priority.hpp"

namespace undertow::gateway {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

void sizeMatrix(Eigen::MatrixXd& m, Eigen::Index rows, Eigen::Index cols) {
  if (m.rows() != rows || m.cols() != cols) m.resize(rows, cols);
}

std::int64_t nowNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

void sleepUntilNs(std::int64_t deadline) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline / 1000000000LL);
  ts.tv_nsec = static_cast<long>(deadline % 1000000000LL);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) != 0) {
  }
}

// Median and p99 of the first `count` values of `v`, by in-place selection
// (no allocation); 0 when count <= 0.
void medianAndP99(std::vector<double>& v, int count, double& median, double& p99) {
  median = p99 = 0.0;
  if (count <= 0) return;
  const auto first = v.begin(), last = v.begin() + count;
  const auto mid = first + count / 2;
  std::nth_element(first, mid, last);
  median = *mid;
  const auto at = first + std::min(count - 1, static_cast<int>(std::ceil(0.99 * count)) - 1);
  std::nth_element(first, at, last);
  p99 = *at;
}

std::string describeLimit(const char* what, int joint, int sample, double value, double lo, double hi) {
  std::ostringstream s;
  s << what << " of joint " << joint << " = " << value << " at sample " << sample << " outside [" << lo << ", " << hi
    << "]";
  return s.str();
}

}  // namespace

TrialRunner::TrialRunner(HardwareBackend& backend, GatewayConfig config)
    : backend_(backend), config_(std::move(config)) {}

TrialResult TrialRunner::run(const TrialRequest& request) {
  TrialResult result;
  run(request, result);
  return result;
}

void TrialRunner::run(const TrialRequest& req, TrialResult& r) {
  r.reason.clear();
  r.status = TrialStatus::Rejected;
  r.samples_completed = 0;
  r.period_s = req.period_s;
  r.rms_joint_error_rad = r.max_abs_joint_error_rad = 0.0;
  r.max_period_jitter_s = r.median_period_jitter_s = r.p99_period_jitter_s = 0.0;
  r.median_tick_work_s = r.p99_tick_work_s = r.median_handoff_s = r.p99_handoff_s = 0.0;
  r.overruns = 0;
  r.wall_time_s = 0.0;
  r.abort_ns = r.hold_start_ns = r.abort_signal_ns = 0;

  const int n = backend_.joints();
  if (backend_.state() == BackendState::Error && backend_.canRecover() && recoveries_in_a_row_ < max_recoveries_) {
    ++recoveries_in_a_row_;
    ++recoveries_;
    const std::string fault = backend_.lastError();
    if (!backend_.recover()) {
      r.status = TrialStatus::Failed;
      r.reason = "backend '" + backend_.kind() + "' did not recover from \"" + fault + "\": " + backend_.lastError();
      return;
    }
  }
  if (backend_.state() != BackendState::Active) {
    r.status = TrialStatus::Failed;
    r.reason = "backend '" + backend_.kind() + "' is not active (state " + toString(backend_.state()) + ")" +
               (backend_.lastError().empty() ? std::string() : ": " + backend_.lastError());
    return;
  }
  if (std::string why = validateTrialRequest(req, n); !why.empty()) {
    r.reason = "invalid trial request: " + why;
    return;
  }
  if (!(config_.hold_time_s >= 0.0) || !std::isfinite(config_.hold_time_s)) {
    r.status = TrialStatus::Failed;
    r.reason = "gateway hold_time_s must be finite and >= 0";
    return;
  }
  const int N = req.samples();
  const int H = static_cast<int>(std::lround(config_.hold_time_s / req.period_s));

  // ---- everything sized before the loop
  sizeMatrix(r.q, n, N);
  sizeMatrix(r.qd, n, N);
  sizeMatrix(r.u, n, N);
  r.q.fill(kNaN);
  r.qd.fill(kNaN);
  r.u.fill(kNaN);
  if (r.saturation_count.size() != n) r.saturation_count.resize(n);
  r.saturation_count.setZero();
  if (measurement_.q.size() != n) measurement_.resize(n);
  if (command_.size() != n) {
    command_.resize(n);
    error_.resize(n);
    derror_.resize(n);
    hold_target_.resize(n);
    start_.resize(n);
  }
  if (lateness_.size() != static_cast<std::size_t>(N + H)) lateness_.resize(static_cast<std::size_t>(N + H));
  std::fill(lateness_.begin(), lateness_.end(), 0.0);
  if (work_.size() != static_cast<std::size_t>(N)) {
    work_.resize(static_cast<std::size_t>(N));
    handoff_.resize(static_cast<std::size_t>(N));
  }

  start_ = req.q_ref.col(0);
  backend_.setTrialKey(trialContentKey(req));
  if (!backend_.startTrial(start_, req.period_s)) {
    r.status = TrialStatus::Failed;
    r.reason = "backend could not start the trial: " + backend_.lastError();
    return;
  }
  const bool realtime = config_.clock == ClockMode::RealTime;
  // The default 50 us timer slack of normal threads would show up as jitter.
  if (realtime) prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
  if (realtime && config_.lock_memory && mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    r.status = TrialStatus::Failed;
    r.reason = std::string("cannot lock memory (mlockall): ") + std::strerror(errno);
    return;
  }
  const config::ScopedRealtimePriority priority(realtime ? config_.realtime_priority : 0, "the control loop");
  if (!priority.error().empty()) {
    r.status = TrialStatus::Failed;
    r.reason = priority.error();
    return;
  }
  const std::int64_t period_ns = static_cast<std::int64_t>(std::llround(req.period_s * 1e9));
  const auto wall_start = std::chrono::steady_clock::now();
  const std::int64_t t0 = nowNs() + (realtime ? period_ns : 0);
  int timed = 0, worked = 0;
  std::int64_t woke = 0;

  auto pace = [&](int tick) {
    if (!realtime) return;
    const std::int64_t deadline = t0 + tick * period_ns;
    sleepUntilNs(deadline);
    woke = nowNs();
    const double late = static_cast<double>(woke - deadline) * 1e-9;
    lateness_[static_cast<std::size_t>(timed++)] = late;
    if (late > req.period_s) ++r.overruns;
  };

  bool aborted = false;
  bool backend_failed = false;
  bool truth_sized = false;
  int k = 0;
  for (; k < N; ++k) {
    pace(k);
    if (abort_ != nullptr && abort_->triggered()) {
      r.reason = std::string("abort requested: ") + abort_->reason();
      r.abort_signal_ns = abort_->triggeredAtNs();
      aborted = true;
      break;
    }
    if (!backend_.read(measurement_)) {
      r.reason = "backend read failed at sample " + std::to_string(k) + ": " + backend_.lastError();
      aborted = backend_failed = true;
      break;
    }
    if (!truth_sized) {
      if (measurement_.has_truth) {
        sizeMatrix(r.q_true, n, N);
        r.q_true.fill(kNaN);
      } else if (r.q_true.size() != 0) {
        r.q_true.resize(0, 0);
      }
      truth_sized = true;
    }
    r.q.col(k) = measurement_.q;
    r.qd.col(k) = measurement_.qd;
    if (measurement_.has_truth) r.q_true.col(k) = measurement_.q_true;
    for (int j = 0; j < n && !aborted; ++j) {
      const double q = measurement_.q[j], qd = measurement_.qd[j];
      // Negated comparisons: NaN fails every limit.
      if (!(q >= req.q_min[j]) || !(q <= req.q_max[j])) {
        r.reason = describeLimit("position [rad]", j, k, q, req.q_min[j], req.q_max[j]);
        aborted = true;
      } else if (!(std::abs(qd) <= req.qd_max[j])) {
        r.reason = describeLimit("velocity [rad/s]", j, k, qd, -req.qd_max[j], req.qd_max[j]);
        aborted = true;
      }
    }
    if (aborted) break;
    error_.noalias() = req.q_ref.col(k) - measurement_.q;
    derror_.noalias() = req.qd_ref.col(k) - measurement_.qd;
    command_ = req.u_ff.col(k) + req.kp.cwiseProduct(error_) + req.kd.cwiseProduct(derror_);
    for (int j = 0; j < n && !aborted; ++j) {
      const double lo = req.u_min[j], hi = req.u_max[j];
      if (!std::isfinite(command_[j])) {
        r.reason = describeLimit("non-finite current command [A]", j, k, command_[j], lo, hi);
        aborted = true;
      } else if (command_[j] < lo || command_[j] > hi) {
        ++r.saturation_count[j];
        if (req.policy == SaturationPolicy::Abort) {
          r.reason = "current saturation (policy abort): " +
                     describeLimit("command [A]", j, k, command_[j], lo, hi);
          aborted = true;
        } else {
          command_[j] = std::clamp(command_[j], lo, hi);
        }
      }
    }
    if (aborted) break;
    r.u.col(k) = command_;
    if (!backend_.write(command_)) {
      r.reason = "backend write failed at sample " + std::to_string(k) + ": " + backend_.lastError();
      aborted = backend_failed = true;
      break;
    }
    if (realtime) {
      const std::int64_t before = nowNs();
      if (progress_ != nullptr) progress_->store(k + 1, std::memory_order_release);
      const std::int64_t after = nowNs();
      handoff_[static_cast<std::size_t>(worked)] = static_cast<double>(after - before) * 1e-9;
      work_[static_cast<std::size_t>(worked++)] = static_cast<double>(after - woke) * 1e-9;
    } else if (progress_ != nullptr) {
      progress_->store(k + 1, std::memory_order_release);
    }
  }
  r.samples_completed = k;
  if (aborted) r.abort_ns = nowNs();

  // ---- safe hold after an abort
  if (aborted && !backend_failed && H > 0) {
    sizeMatrix(r.hold_q, n, H);
    sizeMatrix(r.hold_qd, n, H);
    sizeMatrix(r.hold_u, n, H);
    r.hold_q.fill(kNaN);
    r.hold_qd.fill(kNaN);
    r.hold_u.fill(kNaN);
    // An abort before the first read of the trial (signal already raised)
    // holds the trial's start, where startTrial put the arm.
    // A non-finite measurement (the reason of the abort) holds the last finite one.
    if ((k == 0 && r.abort_signal_ns != 0) || !measurement_.q.allFinite()) hold_target_ = start_;
    else hold_target_ = measurement_.q;
    for (int s = k - 1; s >= 0 && !measurement_.q.allFinite(); --s) {
      if (r.q.col(s).allFinite()) {
        hold_target_ = r.q.col(s);
        break;
      }
    }
    for (int h = 0; h < H; ++h) {
      pace(k + h + 1);
      if (!backend_.read(measurement_)) {
        r.reason += "; backend read failed during hold: " + backend_.lastError();
        break;
      }
      r.hold_q.col(h) = measurement_.q;
      r.hold_qd.col(h) = measurement_.qd;
      if (!measurement_.q.allFinite() || !measurement_.qd.allFinite()) {
        r.reason += "; hold ended: non-finite measurement (no command sent)";
        break;
      }
      error_.noalias() = hold_target_ - measurement_.q;
      command_ = req.kp.cwiseProduct(error_) - req.kd.cwiseProduct(measurement_.qd);
      command_ = command_.cwiseMax(req.u_min).cwiseMin(req.u_max);
      r.hold_u.col(h) = command_;
      if (!backend_.write(command_)) {
        r.reason += "; backend write failed during hold: " + backend_.lastError();
        break;
      }
      if (h == 0) r.hold_start_ns = nowNs();
    }
  } else {
    if (r.hold_q.size() != 0) {
      r.hold_q.resize(0, 0);
      r.hold_qd.resize(0, 0);
      r.hold_u.resize(0, 0);
    }
  }
  r.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  r.status = backend_failed ? TrialStatus::Failed : aborted ? TrialStatus::Aborted : TrialStatus::Completed;
  if (!aborted) recoveries_in_a_row_ = 0;

  // ---- statistics (no allocation: in-place selection on the preallocated buffer)
  double sum = 0.0, worst = 0.0;
  for (int s = 0; s < r.samples_completed; ++s) {
    for (int j = 0; j < n; ++j) {
      const double e = req.q_ref(j, s) - r.q(j, s);
      sum += e * e;
      worst = std::max(worst, std::abs(e));
    }
  }
  if (r.samples_completed > 0) r.rms_joint_error_rad = std::sqrt(sum / (static_cast<double>(n) * r.samples_completed));
  r.max_abs_joint_error_rad = worst;
  if (timed > 0) r.max_period_jitter_s = *std::max_element(lateness_.begin(), lateness_.begin() + timed);
  medianAndP99(lateness_, timed, r.median_period_jitter_s, r.p99_period_jitter_s);
  medianAndP99(work_, worked, r.median_tick_work_s, r.p99_tick_work_s);
  medianAndP99(handoff_, worked, r.median_handoff_s, r.p99_handoff_s);
}

}  // namespace undertow::gateway
