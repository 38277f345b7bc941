#pragma once
// The DDS runtime's per-topic counters (undertow::dds::CounterSource, which
// undertow::dds::Runtime implements) as the catalog's DDS metrics.
//
//   dds::Runtime runtime(...);                                   // declared first
//   auto registry = std::make_shared<metrics::AtomicRegistry>(metrics::Labels{{"service", "planner"}});
//   metrics_dds::exportDdsCounters(*registry, runtime);
//   metrics_prometheus::PrometheusExporter exporter(cfg, registry);   // declared after: destroyed first
//
// At every scrape (a collect hook of the registry) the counters are copied:
//   writers' sent                  -> undertow_dds_samples_sent_total{topic}
//   writers' send_failed           -> undertow_dds_samples_rejected_total{topic, reason="send_failed"}
//   readers' received              -> undertow_dds_samples_received_total{topic}
//   readers' rejected (validator)  -> undertow_dds_samples_rejected_total{topic, reason="invalid"}
//   readers' other_arm (arm filter) -> undertow_dds_samples_other_arm_total{topic}
//   matched (writers and readers)  -> undertow_dds_matched_peers{topic}
// summed over the endpoints of a topic. Series exist from the first scrape
// on, with both reasons, for every topic the source lists. A counter that
// goes back (endpoint re-created) keeps its exported value until it passes it.
//
// `source` must outlive every scrape: destroy the exporter before it.

#include "undertow/dds_runtime/counters.hpp"
#include "undertow/metrics/registry.hpp"

namespace undertow::metrics_dds {

void exportDdsCounters(metrics::AtomicRegistry& registry, const dds::CounterSource& source);

}  // namespace undertow::metrics_dds
