#pragma once
// The vehicle side's view of the tether: is anyone on the topside still there?
//
// The gateway feeds beat(peer) from the heartbeats (ut/heartbeat) of the
// services that send it trials (learning, supervisor); lost() is true when
// EVERY watched peer has been silent for longer than `timeout` (a peer never
// heard from counts from arm()). One crashed topside process is therefore not
// a lost tether (the others still beat); a cut tether or a dead topside
// computer is. The gateway arms the watchdog at the start of each trial and
// checks it every few milliseconds from its own thread; on loss it raises the
// trial's AbortSignal (safe hold, trial_runner.hpp).
//
// Thread-safe: beat() from DDS listener threads, check() from the watchdog
// thread; lock-free (one atomic per peer). Times are CLOCK_MONOTONIC [ns].

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace undertow::gateway {

class LinkWatchdog {
 public:
  /// `peers`: service names to watch (non-empty, unique); timeout_ms > 0.
  /// Throws std::invalid_argument otherwise.
  LinkWatchdog(std::vector<std::string> peers, std::int64_t timeout_ms);

  /// A heartbeat of `peer` arrived at `now_ns`; unknown peers are ignored
  /// (returns false).
  bool beat(const std::string& peer, std::int64_t now_ns) noexcept;
  /// Peers never heard from count as heard at `now_ns` (start of a trial).
  void arm(std::int64_t now_ns) noexcept;

  struct Status {
    bool lost = false;
    std::int64_t silent_ms = 0;  ///< since the most recent beat of any peer [ms]
  };
  Status check(std::int64_t now_ns) const noexcept;

  const std::vector<std::string>& peers() const { return peers_; }
  std::int64_t timeoutMs() const { return timeout_ms_; }

 private:
  std::vector<std::string> peers_;
  std::int64_t timeout_ms_;
  std::unique_ptr<std::atomic<std::int64_t>[]> last_ns_;
  std::atomic<std::int64_t> armed_ns_{0};
};

}  // namespace undertow::gateway
