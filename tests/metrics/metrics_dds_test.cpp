// The DDS runtime's per-topic counters exported as catalog metrics (a fake
// CounterSource stands in for dds::Runtime: no DDS traffic needed).
#include <gtest/gtest.h>

#include <mutex>
#include <thread>

#include "undertow/metrics/catalog.hpp"
#include "undertow/metrics_dds/dds_counters.hpp"

namespace m = undertow::metrics;

namespace {

class FakeSource final : public undertow::dds::CounterSource {
 public:
  std::vector<undertow::dds::TopicCounterSnapshot> counterSnapshot() const override {
    std::lock_guard<std::mutex> lock(mutex);
    return endpoints;
  }
  mutable std::mutex mutex;
  std::vector<undertow::dds::TopicCounterSnapshot> endpoints;
};

undertow::dds::TopicCounterSnapshot endpoint(const std::string& topic, const std::string& direction,
                                             std::uint64_t sent, std::uint64_t send_failed, std::uint64_t received,
                                             std::uint64_t rejected, std::int32_t matched) {
  undertow::dds::TopicCounterSnapshot e;
  e.topic = topic;
  e.direction = direction;
  e.sent = sent;
  e.send_failed = send_failed;
  e.received = received;
  e.rejected = rejected;
  e.matched = matched;
  return e;
}

/// Value of the series of `name` with exactly `labels` in a fresh snapshot (NaN if absent).
double valueOf(const m::AtomicRegistry& registry, const std::string& name, const m::Labels& labels) {
  for (const auto& family : registry.snapshot()) {
    if (family.spec.name != name) continue;
    for (const auto& series : family.series) {
      if (series.labels == labels) return series.value;
    }
  }
  return std::nan("");
}

}  // namespace

TEST(MetricsDds, CountersBecomeCatalogMetricsPerTopic) {
  FakeSource source;
  source.endpoints = {endpoint("ut/plan", "writer", 5, 1, 0, 0, 1), endpoint("ut/plan", "reader", 0, 0, 7, 2, 2),
                      endpoint("ut/heartbeat", "writer", 30, 0, 0, 0, 4)};
  m::AtomicRegistry registry(m::Labels{{"service", "planner"}});
  undertow::metrics_dds::exportDdsCounters(registry, source);
  const m::Labels plan{{"service", "planner"}, {"topic", "ut/plan"}};
  auto with = [](m::Labels l, const std::string& reason) {
    l["reason"] = reason;
    return l;
  };
  EXPECT_DOUBLE_EQ(valueOf(registry, "undertow_dds_samples_sent_total", plan), 5.0);
  EXPECT_DOUBLE_EQ(valueOf(registry, "undertow_dds_samples_received_total", plan), 7.0);
  EXPECT_DOUBLE_EQ(valueOf(registry, "undertow_dds_samples_rejected_total", with(plan, "invalid")), 2.0);
  EXPECT_DOUBLE_EQ(valueOf(registry, "undertow_dds_samples_rejected_total", with(plan, "send_failed")), 1.0);
  EXPECT_DOUBLE_EQ(valueOf(registry, "undertow_dds_matched_peers", plan), 3.0);
  EXPECT_DOUBLE_EQ(valueOf(registry, "undertow_dds_samples_other_arm_total", plan), 0.0);
  EXPECT_DOUBLE_EQ(valueOf(registry, "undertow_dds_samples_sent_total",
                           {{"service", "planner"}, {"topic", "ut/heartbeat"}}),
                   30.0);

  {
    std::lock_guard<std::mutex> lock(source.mutex);
    source.endpoints[0].sent = 9;
    source.endpoints[1].matched = 0;
    source.endpoints[1].other_arm = 4;  // another arm's plans, dropped by the arm filter
  }
  EXPECT_DOUBLE_EQ(valueOf(registry, "undertow_dds_samples_sent_total", plan), 9.0);
  EXPECT_DOUBLE_EQ(valueOf(registry, "undertow_dds_samples_other_arm_total", plan), 4.0);
  EXPECT_DOUBLE_EQ(valueOf(registry, "undertow_dds_samples_received_total", plan), 7.0);  // not counted as received
  EXPECT_DOUBLE_EQ(valueOf(registry, "undertow_dds_matched_peers", plan), 1.0);

  // A counter going back (endpoint re-created) never makes the export go back.
  {
    std::lock_guard<std::mutex> lock(source.mutex);
    source.endpoints[0].sent = 2;
  }
  EXPECT_DOUBLE_EQ(valueOf(registry, "undertow_dds_samples_sent_total", plan), 9.0);
}

TEST(MetricsDds, ConcurrentScrapesDoNotDoubleCount) {
  FakeSource source;
  source.endpoints = {endpoint("ut/trial_result", "reader", 0, 0, 1000, 0, 1)};
  m::AtomicRegistry registry(m::Labels{{"service", "learning"}});
  undertow::metrics_dds::exportDdsCounters(registry, source);
  auto scrape = [&] {
    for (int i = 0; i < 200; ++i) registry.snapshot();
  };
  std::thread a(scrape);
  std::thread b(scrape);
  a.join();
  b.join();
  EXPECT_DOUBLE_EQ(valueOf(registry, "undertow_dds_samples_received_total",
                           {{"service", "learning"}, {"topic", "ut/trial_result"}}),
                   1000.0);
}
