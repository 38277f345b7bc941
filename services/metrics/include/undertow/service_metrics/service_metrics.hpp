#pragma once
// What every undertow service does for its metrics, in one place:
//
//   dds::Runtime rt(ctx.runtimeOptions());                 // declared first
//   service_metrics::ServiceMetrics metrics(ctx, rt);      // declared after: destroyed first
//   metrics::Counter c = metrics.registry().counter(catalog::plannerInfeasible());
//
// ServiceMetrics makes an AtomicRegistry with the constant label
// service=<ctx.info.name>, exports the runtime's DDS counters
// (metrics_dds::exportDdsCounters) and serves the registry with a
// metrics_prometheus::PrometheusExporter configured by the service YAML's
// optional top-level `metrics:` map (exporterConfigFromNode: enabled,
// bind_address, port), where the port may be overridden for tests and
// parallel runs by the environment:
//
//   UNDERTOW_METRICS_PORT_BASE=B   port = B + index of the service in
//                                  catalog::kServices (gateway 0, learning 1,
//                                  synthesis 2, planner 3, supervisor 4: the
//                                  port plan of deploy/prometheus/README.md
//                                  is B = 9464); B = 0: every service on an
//                                  ephemeral port (logged).
//   UNDERTOW_METRICS_ENABLED=0     no HTTP server (metrics still count).
//   UNDERTOW_METRICS_BIND_ADDRESS=A  listen on IPv4 address A instead of the
//                                  YAML's bind_address (deploy/vehicle.yaml:
//                                  the gateway on the vehicle's tether address,
//                                  for the topside Prometheus).
//
// A port that cannot be bound (another run of the same profile, a parallel
// test) does not stop the service: metrics are not part of the control path.
// The error is logged (level error, naming address and port) and the
// registry keeps counting without an HTTP server; listening() says which.
//
// StateGauge implements the catalog's enum pattern for `*_state` gauges.

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "undertow/dds_runtime/runtime.hpp"
#include "undertow/dds_runtime/service.hpp"
#include "undertow/metrics/catalog.hpp"
#include "undertow/metrics/registry.hpp"
#include "undertow/metrics_prometheus/exporter.hpp"

namespace undertow::service_metrics {

/// The exporter settings of `service` from the YAML root (its optional
/// `metrics:` map) with the environment overrides above applied. Throws
/// config::ConfigError for a bad `metrics:` map or a bad environment value.
metrics_prometheus::ExporterConfig exporterConfigFor(const config::Node& root, const std::string& service);

class ServiceMetrics {
 public:
  /// `runtime` must outlive this object (declare it first).
  ServiceMetrics(const dds::ServiceContext& ctx, const dds::Runtime& runtime);
  ~ServiceMetrics();
  ServiceMetrics(const ServiceMetrics&) = delete;
  ServiceMetrics& operator=(const ServiceMetrics&) = delete;

  metrics::AtomicRegistry& registry() { return *registry_; }
  bool listening() const;
  /// Bound port, 0 when not listening.
  std::uint16_t port() const;

 private:
  std::shared_ptr<metrics::AtomicRegistry> registry_;
  std::unique_ptr<metrics_prometheus::PrometheusExporter> exporter_;
};

/// A `*_state` gauge family: one series per state (label `state`), created at
/// construction, the current one 1 and all others 0. set() of a state not in
/// the list throws std::invalid_argument naming it.
/// It also times the states (steady clock, this process only: a restarted
/// process starts counting again): secondsPerState() is the wall time spent in
/// each state entered so far, in the order first entered, the current one up
/// to now (what campaign_metrics.hpp publishes as stage durations).
class StateGauge {
 public:
  StateGauge(metrics::MetricsRegistry& registry, const metrics::MetricSpec& spec, std::vector<std::string> states,
             const std::string& initial);
  void set(const std::string& state);
  const std::string& current() const { return current_; }
  /// [s] per state entered (the initial state included), in entry order.
  std::vector<std::pair<std::string, double>> secondsPerState() const;

 private:
  using Clock = std::chrono::steady_clock;
  std::vector<std::string> states_;
  std::vector<metrics::Gauge> gauges_;
  std::string current_;
  std::vector<std::pair<std::string, double>> seconds_;  ///< closed intervals, entry order
  Clock::time_point entered_ = Clock::now();
};

}  // namespace undertow::service_metrics
