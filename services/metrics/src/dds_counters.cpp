#include "undertow/metrics_dds/dds_counters.hpp"

#include <map>

#include "undertow/metrics/catalog.hpp"

namespace undertow::metrics_dds {

namespace {

struct TopicTotals {
  double sent = 0, send_failed = 0, received = 0, rejected = 0, other_arm = 0, matched = 0;
};

}  // namespace

void exportDdsCounters(metrics::AtomicRegistry& registry, const dds::CounterSource& source) {
  namespace cat = metrics::catalog;
  metrics::AtomicRegistry* reg = &registry;
  const dds::CounterSource* src = &source;
  registry.addCollectHook([reg, src] {
    std::map<std::string, TopicTotals> totals;
    for (const dds::TopicCounterSnapshot& e : src->counterSnapshot()) {
      TopicTotals& t = totals[e.topic];
      t.sent += static_cast<double>(e.sent);
      t.send_failed += static_cast<double>(e.send_failed);
      t.received += static_cast<double>(e.received);
      t.rejected += static_cast<double>(e.rejected);
      t.other_arm += static_cast<double>(e.other_arm);
      t.matched += static_cast<double>(e.matched);
    }
    // Registration runs without the registry's lock (see AtomicRegistry::addCollectHook)
    // and returns the existing cell after the first scrape.
    for (const auto& [topic, t] : totals) {
      const metrics::Labels topic_label{{cat::kLabelTopic, topic}};
      reg->counter(cat::ddsSamplesSent(), topic_label).raiseTo(t.sent);
      reg->counter(cat::ddsSamplesReceived(), topic_label).raiseTo(t.received);
      reg->counter(cat::ddsSamplesRejected(), {{cat::kLabelTopic, topic}, {cat::kLabelReason, "invalid"}}).raiseTo(t.rejected);
      reg->counter(cat::ddsSamplesRejected(), {{cat::kLabelTopic, topic}, {cat::kLabelReason, "send_failed"}}).raiseTo(t.send_failed);
      reg->counter(cat::ddsSamplesOtherArm(), topic_label).raiseTo(t.other_arm);
      reg->gauge(cat::ddsMatchedPeers(), topic_label).set(t.matched);
    }
  });
}

}  // namespace undertow::metrics_dds
