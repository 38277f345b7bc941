#pragma once
// A SCHED_FIFO priority for the calling thread for a scope, the previous
// policy restored at its end: the gateway core's real-time loop
// (GatewayConfig::realtime_priority, trial_runner.cpp) and the DDS
// participant's threads (RuntimeOptions::thread_priority, which inherit the
// policy of the thread that starts them). Header-only, POSIX threads only.

#include <pthread.h>
#include <sched.h>

#include <cstring>
#include <string>

namespace undertow::config {

class ScopedRealtimePriority {
 public:
  /// `priority` <= 0: nothing changes (and nothing is allocated: the real-time
  /// loop counts heap allocations). Otherwise SCHED_FIFO `priority`, or,
  /// when that is refused (no CAP_SYS_NICE, RLIMIT_RTPRIO too low), nothing
  /// and error() names `what`, the priority and the reason.
  ScopedRealtimePriority(int priority, const char* what) {
    if (priority <= 0) return;
    pthread_getschedparam(pthread_self(), &old_policy_, &old_param_);
    sched_param p{};
    p.sched_priority = priority;
    const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p);
    if (rc != 0) {
      error_ = std::string("cannot switch ") + what + " to SCHED_FIFO priority " + std::to_string(priority) + ": " + std::strerror(rc);
      return;
    }
    active_ = true;
  }
  ~ScopedRealtimePriority() {
    if (active_) pthread_setschedparam(pthread_self(), old_policy_, &old_param_);
  }
  ScopedRealtimePriority(const ScopedRealtimePriority&) = delete;
  ScopedRealtimePriority& operator=(const ScopedRealtimePriority&) = delete;
  /// "" when switched (or priority <= 0), else why not.
  const std::string& error() const { return error_; }

 private:
  bool active_ = false;
  int old_policy_ = SCHED_OTHER;
  sched_param old_param_{};
  std::string error_;
};

}  // namespace undertow::config
