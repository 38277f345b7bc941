#include "undertow/gateway/abort_signal.hpp"

#include <time.h>

namespace undertow::gateway {

std::int64_t monotonicNowNs() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

bool AbortSignal::trigger(const char* reason) noexcept {
  int expected = kIdle;
  if (!state_.compare_exchange_strong(expected, kWriting, std::memory_order_acq_rel)) return false;
  at_ns_ = monotonicNowNs();
  int i = 0;
  for (; reason != nullptr && reason[i] != '\0' && i < kMaxReason - 1; ++i) reason_[i] = reason[i];
  reason_[i] = '\0';
  state_.store(kSet, std::memory_order_release);
  return true;
}

}  // namespace undertow::gateway
