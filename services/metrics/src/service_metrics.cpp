#include "undertow/service_metrics/service_metrics.hpp"

#include "undertow/config/environment.hpp"
#include "undertow/config/node.hpp"

#include <arpa/inet.h>

#include <algorithm>
#include <cstdlib>
#include <stdexcept>

#include "undertow/metrics_dds/dds_counters.hpp"

namespace undertow::service_metrics {

metrics_prometheus::ExporterConfig exporterConfigFor(const config::Node& root, const std::string& service) {
  metrics_prometheus::ExporterConfig cfg;
  if (root.has("metrics")) cfg = metrics_prometheus::exporterConfigFromNode(root.child("metrics"));
  const auto& services = metrics::catalog::kServices;
  const auto it = std::find(services.begin(), services.end(), service);
  if (it == services.end()) throw std::invalid_argument("service metrics: unknown service '" + service + "'");
  const long index = static_cast<long>(it - services.begin());
  const long base = config::envInteger("UNDERTOW_METRICS_PORT_BASE", 0, 65535 - static_cast<long>(services.size())).value_or(-1);
  if (base == 0) cfg.port = 0;
  if (base > 0) cfg.port = static_cast<std::uint16_t>(base + index);
  if (const char* bind = config::envValue("UNDERTOW_METRICS_BIND_ADDRESS"); bind != nullptr && *bind != '\0') {
    in_addr parsed{};
    if (inet_pton(AF_INET, bind, &parsed) != 1) {
      throw config::ConfigError("environment", "UNDERTOW_METRICS_BIND_ADDRESS",
                                std::string("an IPv4 address such as 127.0.0.1, got '") + bind + "'");
    }
    cfg.bind_address = bind;
  }
  const long enabled = config::envInteger("UNDERTOW_METRICS_ENABLED", 0, 1).value_or(-1);
  if (enabled >= 0) cfg.enabled = enabled == 1;
  return cfg;
}

ServiceMetrics::ServiceMetrics(const dds::ServiceContext& ctx, const dds::Runtime& runtime)
    : registry_(std::make_shared<metrics::AtomicRegistry>(
          metrics::Labels{{metrics::catalog::kLabelService, ctx.info.name}})) {
  metrics_dds::exportDdsCounters(*registry_, runtime);
  const metrics_prometheus::ExporterConfig cfg = exporterConfigFor(ctx.config, ctx.info.name);
  try {
    exporter_ = std::make_unique<metrics_prometheus::PrometheusExporter>(cfg, registry_);
  } catch (const std::runtime_error& e) {
    ctx.log.error("metrics not served", {{"bind_address", cfg.bind_address}, {"port", static_cast<int>(cfg.port)},
                                         {"error", e.what()}});
    metrics_prometheus::ExporterConfig off = cfg;
    off.enabled = false;
    exporter_ = std::make_unique<metrics_prometheus::PrometheusExporter>(off, registry_);
    return;
  }
  if (exporter_->listening()) {
    ctx.log.info("metrics served", {{"url", exporter_->url()}});
  } else {
    ctx.log.info("metrics not served (metrics.enabled: false)");
  }
}

ServiceMetrics::~ServiceMetrics() = default;

bool ServiceMetrics::listening() const { return exporter_ && exporter_->listening(); }
std::uint16_t ServiceMetrics::port() const { return exporter_ ? exporter_->port() : 0; }

StateGauge::StateGauge(metrics::MetricsRegistry& registry, const metrics::MetricSpec& spec,
                       std::vector<std::string> states, const std::string& initial)
    : states_(std::move(states)) {
  for (const auto& s : states_) gauges_.push_back(registry.gauge(spec, {{metrics::catalog::kLabelState, s}}));
  set(initial);
}

namespace {

void addSeconds(std::vector<std::pair<std::string, double>>& acc, const std::string& state, double seconds) {
  for (auto& [name, total] : acc) {
    if (name == state) {
      total += seconds;
      return;
    }
  }
  acc.emplace_back(state, seconds);
}

}  // namespace

void StateGauge::set(const std::string& state) {
  const auto it = std::find(states_.begin(), states_.end(), state);
  if (it == states_.end()) throw std::invalid_argument("state gauge: unknown state '" + state + "'");
  for (std::size_t i = 0; i < states_.size(); ++i) gauges_[i].set(states_[i] == state ? 1.0 : 0.0);
  const auto now = Clock::now();
  if (!current_.empty()) addSeconds(seconds_, current_, std::chrono::duration<double>(now - entered_).count());
  entered_ = now;
  current_ = state;
}

std::vector<std::pair<std::string, double>> StateGauge::secondsPerState() const {
  auto out = seconds_;
  addSeconds(out, current_, std::chrono::duration<double>(Clock::now() - entered_).count());
  return out;
}

}  // namespace undertow::service_metrics
