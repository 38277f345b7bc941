#pragma once
// Per-topic sample counters of one process, readable without knowing DDS
// (services/metrics reads them through CounterSource).

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

namespace undertow::dds {

/// Live counters of one endpoint (one writer or one reader of a topic).
struct TopicCounters {
  std::atomic<std::uint64_t> sent{0};         ///< samples written successfully
  std::atomic<std::uint64_t> send_failed{0};  ///< write() returned an error
  std::atomic<std::uint64_t> received{0};     ///< samples accepted by the validator
  std::atomic<std::uint64_t> rejected{0};     ///< samples refused by the validator (dropped)
  std::atomic<std::uint64_t> other_arm{0};    ///< reader: samples of another arm, dropped unseen (runtime.hpp)
  std::atomic<std::uint64_t> deadline_missed{0};    ///< reader: requested deadline missed
  std::atomic<std::uint64_t> liveliness_lost{0};    ///< reader: a writer lost liveliness
  std::atomic<std::int32_t> matched{0};       ///< currently matched remote endpoints
  std::atomic<std::uint64_t> matches_total{0}; ///< remote endpoints ever matched (a restarted peer counts again)
};

/// A copy of one endpoint's counters.
struct TopicCounterSnapshot {
  std::string topic;
  std::string direction;  ///< "writer" or "reader"
  std::uint64_t sent = 0;
  std::uint64_t send_failed = 0;
  std::uint64_t received = 0;
  std::uint64_t rejected = 0;
  std::uint64_t other_arm = 0;
  std::uint64_t deadline_missed = 0;
  std::uint64_t liveliness_lost = 0;
  std::int32_t matched = 0;
};

/// Anything that can list its endpoints' counters (the Runtime does).
class CounterSource {
 public:
  virtual ~CounterSource() = default;
  virtual std::vector<TopicCounterSnapshot> counterSnapshot() const = 0;
};

}  // namespace undertow::dds
