#pragma once
// A request to stop the running trial, raised from another thread (the
// gateway's link watchdog, an e-stop) and polled by TrialRunner once per
// control period (one atomic load: no lock, no allocation in the loop).
//
// trigger() is lock-free and allocation-free: the first reason wins and is
// copied into a fixed buffer (truncated to kMaxReason - 1 characters); later
// triggers are ignored until reset(). The monotonic time of the first trigger
// (CLOCK_MONOTONIC [ns], the clock TrialRunner paces with) is kept for
// latency figures.

#include <atomic>
#include <cstdint>

namespace undertow::gateway {

class AbortSignal {
 public:
  static constexpr int kMaxReason = 256;

  /// Raises the signal with `reason` (first one wins: true for that call,
  /// false when it was already raised). Thread-safe.
  bool trigger(const char* reason) noexcept;
  /// True once triggered (until reset()).
  bool triggered() const noexcept { return state_.load(std::memory_order_acquire) == kSet; }
  /// The first reason ("" if not triggered).
  const char* reason() const noexcept { return triggered() ? reason_ : ""; }
  /// CLOCK_MONOTONIC of the first trigger [ns], 0 if not triggered.
  std::int64_t triggeredAtNs() const noexcept { return triggered() ? at_ns_ : 0; }
  /// Clears the signal (call between trials, never while one runs).
  void reset() noexcept { state_.store(kIdle, std::memory_order_release); }

 private:
  static constexpr int kIdle = 0, kWriting = 1, kSet = 2;
  std::atomic<int> state_{kIdle};
  char reason_[kMaxReason] = {};
  std::int64_t at_ns_ = 0;
};

/// CLOCK_MONOTONIC now [ns].
std::int64_t monotonicNowNs() noexcept;

}  // namespace undertow::gateway
