#include "undertow/gateway/link_watchdog.hpp"

#include <algorithm>
#include <set>
#include <stdexcept>

namespace undertow::gateway {

LinkWatchdog::LinkWatchdog(std::vector<std::string> peers, std::int64_t timeout_ms)
    : peers_(std::move(peers)), timeout_ms_(timeout_ms) {
  if (peers_.empty()) throw std::invalid_argument("link watchdog: no peers to watch");
  if (std::set<std::string>(peers_.begin(), peers_.end()).size() != peers_.size()) {
    throw std::invalid_argument("link watchdog: peers listed twice");
  }
  if (timeout_ms_ <= 0) throw std::invalid_argument("link watchdog: timeout_ms must be > 0");
  last_ns_ = std::make_unique<std::atomic<std::int64_t>[]>(peers_.size());
  for (std::size_t i = 0; i < peers_.size(); ++i) last_ns_[i].store(0);
}

bool LinkWatchdog::beat(const std::string& peer, std::int64_t now_ns) noexcept {
  for (std::size_t i = 0; i < peers_.size(); ++i) {
    if (peers_[i] == peer) {
      last_ns_[i].store(now_ns, std::memory_order_release);
      return true;
    }
  }
  return false;
}

void LinkWatchdog::arm(std::int64_t now_ns) noexcept { armed_ns_.store(now_ns, std::memory_order_release); }

LinkWatchdog::Status LinkWatchdog::check(std::int64_t now_ns) const noexcept {
  std::int64_t latest = armed_ns_.load(std::memory_order_acquire);
  for (std::size_t i = 0; i < peers_.size(); ++i) latest = std::max(latest, last_ns_[i].load(std::memory_order_acquire));
  Status s;
  s.silent_ms = (now_ns - latest) / 1000000;
  s.lost = now_ns - latest > timeout_ms_ * 1000000;
  return s;
}

}  // namespace undertow::gateway
