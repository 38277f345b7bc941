// The prometheus-cpp exposition of the whole catalog: served over loopback by
// PrometheusExporter, fetched with a plain socket, checked by `promtool check
// metrics` (the Prometheus project's own linter); plus the exporter's config.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <cctype>
#include <set>

#include "catalog_samples.hpp"
#include "http_get.hpp"
#include "undertow/config/node.hpp"
#include "undertow/metrics_prometheus/exporter.hpp"

namespace m = undertow::metrics;
namespace mp = undertow::metrics_prometheus;
namespace mt = undertow::metrics::testing;

namespace {

struct CommandResult {
  int exit_code = -1;
  std::string output;
};

CommandResult run(const std::string& command) {
  CommandResult r;
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return r;
  char buffer[4096];
  while (std::fgets(buffer, sizeof buffer, pipe) != nullptr) r.output += buffer;
  const int status = ::pclose(pipe);
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

std::string tempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / (name + "." + std::to_string(::getpid()))).string();
}

}  // namespace

TEST(MetricsExposition, WholeCatalogPassesPromtool) {
  ASSERT_TRUE(std::filesystem::exists("/usr/bin/promtool")) << "promtool missing: run scripts/deps (package prometheus)";
  for (const std::string& service : m::catalog::kServices) {
    SCOPED_TRACE(service);
    auto registry = std::make_shared<m::AtomicRegistry>(m::Labels{{"service", service}});
    mt::CatalogSamples samples(*registry, service);
    for (std::size_t i = 0; i < 3; ++i) samples.step(i);
    mp::PrometheusExporter exporter(mp::ExporterConfig{}, registry);
    ASSERT_TRUE(exporter.listening());
    ASSERT_GT(exporter.port(), 0);
    EXPECT_EQ(exporter.url(), "http://127.0.0.1:" + std::to_string(exporter.port()) + "/metrics");

    const mt::HttpResponse response = mt::httpGet(exporter.port(), "/metrics");
    ASSERT_EQ(response.status, 200);

    // Every catalog metric of this service is there, with its type.
    for (const m::MetricSpec* spec : m::catalog::forService(service)) {
      const std::string type_line = "# TYPE " + spec->name + " " + m::toString(spec->kind) + "\n";
      EXPECT_NE(response.body.find(type_line), std::string::npos) << type_line;
    }
    EXPECT_NE(response.body.find("undertow_process_up{service=\"" + service + "\"} 1"), std::string::npos);

    const std::string file = tempPath("undertow_metrics_" + service + ".prom");
    std::ofstream(file) << response.body;
    const CommandResult lint = run("/usr/bin/promtool check metrics < " + file);
    std::filesystem::remove(file);
    EXPECT_EQ(lint.exit_code, 0) << lint.output;
    EXPECT_EQ(lint.output, "") << "promtool found problems:\n" << lint.output;
  }
}

TEST(MetricsExposition, HistogramTextMatchesTheObservations) {
  auto registry = std::make_shared<m::AtomicRegistry>(m::Labels{{"service", "planner"}});
  const m::Histogram h = registry->histogram(m::catalog::plannerSolveDuration());
  // bounds 100 us .. 10 s in 1-2-5 steps: 0.00015 -> le=0.0002 bucket; 0.5 -> le=0.5; 100 -> +Inf only.
  for (double v : {0.00015, 0.5, 100.0}) h.observe(v);
  const std::string text = mp::renderText(*registry);
  auto bucket = [&](const std::string& le) {
    const std::string line = "undertow_planner_solve_duration_seconds_bucket{service=\"planner\",le=\"" + le + "\"} ";
    const auto at = text.find(line);
    if (at == std::string::npos) return -1;
    return std::stoi(text.substr(at + line.size()));
  };
  EXPECT_EQ(bucket("0.0001"), 0) << text;
  EXPECT_EQ(bucket("0.0002"), 1);
  EXPECT_EQ(bucket("0.2"), 1);
  EXPECT_EQ(bucket("0.5"), 2);
  EXPECT_EQ(bucket("10"), 2);
  EXPECT_EQ(bucket("+Inf"), 3);
  EXPECT_NE(text.find("undertow_planner_solve_duration_seconds_count{service=\"planner\"} 3"), std::string::npos);
}

TEST(MetricsExposition, UpdatesShowInTheNextScrape) {
  auto registry = std::make_shared<m::AtomicRegistry>(m::Labels{{"service", "gateway"}});
  const m::Counter started = registry->counter(m::catalog::gatewayTrialsStarted());
  mp::PrometheusExporter exporter(mp::ExporterConfig{}, registry);
  started.inc(41);
  started.inc();
  const mt::HttpResponse response = mt::httpGet(exporter.port(), "/metrics");
  ASSERT_EQ(response.status, 200);
  EXPECT_NE(response.body.find("undertow_gateway_trials_started_total{service=\"gateway\"} 42"), std::string::npos)
      << response.body;
}

TEST(MetricsExposition, ExporterRefusesWhatItCannotServe) {
  // No service label.
  EXPECT_THROW(mp::PrometheusExporter(mp::ExporterConfig{}, std::make_shared<m::AtomicRegistry>()), m::MetricsError);
  // A port in use: the error names the address.
  auto registry = std::make_shared<m::AtomicRegistry>(m::Labels{{"service", "gateway"}});
  mp::PrometheusExporter first(mp::ExporterConfig{}, registry);
  mp::ExporterConfig same;
  same.port = first.port();
  auto other = std::make_shared<m::AtomicRegistry>(m::Labels{{"service", "learning"}});
  try {
    mp::PrometheusExporter second(same, other);
    FAIL() << "bound a port in use";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("127.0.0.1:" + std::to_string(first.port())), std::string::npos) << e.what();
  }
  // Disabled: counts, does not listen.
  mp::ExporterConfig off;
  off.enabled = false;
  mp::PrometheusExporter quiet(off, other);
  EXPECT_FALSE(quiet.listening());
  EXPECT_EQ(quiet.url(), "");
}

TEST(MetricsExposition, ConfigFromYaml) {
  using undertow::config::ConfigError;
  using undertow::config::Node;
  const auto defaults = mp::exporterConfigFromNode(Node::loadString("{}", "svc.yaml"));
  EXPECT_TRUE(defaults.enabled);
  EXPECT_EQ(defaults.bind_address, "127.0.0.1");
  EXPECT_EQ(defaults.port, 0);
  const auto set = mp::exporterConfigFromNode(
      Node::loadString("bind_address: 0.0.0.0\nport: 9464\nenabled: false\n", "svc.yaml"));
  EXPECT_FALSE(set.enabled);
  EXPECT_EQ(set.bind_address, "0.0.0.0");
  EXPECT_EQ(set.port, 9464);
  auto expectError = [](const std::string& yaml, const std::string& key) {
    try {
      mp::exporterConfigFromNode(Node::loadString(yaml, "svc.yaml"));
      FAIL() << "accepted " << yaml;
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("svc.yaml"), std::string::npos) << e.what();
    }
  };
  expectError("port: 70000\n", "port");
  expectError("port: -1\n", "port");
  expectError("bind_address: localhost\n", "bind_address");
  expectError("prot: 9464\n", "prot");
}

// --- deploy/ files (no server needed) ---------------------------------------

#include "dashboard_queries.hpp"
#include "../support/test_support.hpp"

using undertow::test::sourceDir;

TEST(MetricsDeployFiles, PrometheusConfigIsValid) {
  for (const char* file : {"local.yml", "split.yml"}) {
    const CommandResult check = run("/usr/bin/promtool check config " + sourceDir() + "/deploy/prometheus/" + file);
    EXPECT_EQ(check.exit_code, 0) << file << ": " << check.output;
  }
}

TEST(MetricsDeployFiles, DashboardIsImportableAndCoversTheCatalog) {
  const mt::Json dashboard = mt::loadJsonFile(sourceDir() + "/deploy/grafana/undertow.json");
  EXPECT_GE(dashboard["schemaVersion"].number, 36.0);  // Grafana 9+
  EXPECT_FALSE(dashboard["title"].string.empty());
  EXPECT_FALSE(dashboard["uid"].string.empty());
  ASSERT_TRUE(dashboard.has("__inputs"));
  EXPECT_EQ(dashboard["__inputs"].array.at(0)["name"].string, "DS_PROMETHEUS");

  // Templating by deployment and campaign (the consoles' parameters).
  std::set<std::string> variables;
  for (const mt::Json& v : dashboard["templating"]["list"].array) variables.insert(v["name"].string);
  EXPECT_EQ(variables, (std::set<std::string>{"deployment", "campaign"}));

  std::set<double> ids;
  for (const mt::Json& panel : dashboard["panels"].array) {
    EXPECT_TRUE(ids.insert(panel["id"].number).second) << "duplicate panel id " << panel["id"].number;
    ASSERT_TRUE(panel.has("gridPos")) << panel["title"].string;
    if (panel["type"].string == "row") continue;
    EXPECT_FALSE(panel["targets"].array.empty()) << "panel without a query: " << panel["title"].string;
    EXPECT_EQ(panel["datasource"]["uid"].string, "${DS_PROMETHEUS}") << panel["title"].string;
  }

  const auto queries = mt::dashboardQueries(dashboard);
  ASSERT_GE(queries.size(), 20u);
  for (const auto& q : queries) {
    EXPECT_FALSE(q.expr.empty()) << q.panel_title;
    // Only the dashboard's own variables; every selector scoped by deployment.
    EXPECT_EQ(q.expr.find('$'), std::string::npos) << "unknown template variable in " << q.panel_title << ": " << q.raw_expr;
    const std::string scope = "{job=~\"undertow-.*\",deployment=~\"$deployment\"";
    for (std::size_t at = q.raw_expr.find("undertow_"); at != std::string::npos; at = q.raw_expr.find("undertow_", at + 1)) {
      const std::size_t brace = q.raw_expr.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789_", at);
      EXPECT_TRUE(brace != std::string::npos && q.raw_expr.compare(brace, scope.size(), scope) == 0)
          << "metric not scoped by " << scope << "...} in " << q.panel_title << ": " << q.raw_expr;
      at = brace == std::string::npos ? q.raw_expr.size() : brace;
    }
    for (const char* window : {"[1m]", "[5m]"}) {
      EXPECT_EQ(q.raw_expr.find(window), std::string::npos) << "fixed window instead of $__rate_interval in " << q.panel_title;
    }
  }
  // Every catalog metric is on some panel, and every undertow_ name a panel
  // uses is in the catalog (no typo can pass).
  for (const m::MetricSpec* spec : m::catalog::all()) {
    bool used = false;
    for (const auto& q : queries) used = used || q.expr.find(spec->name) != std::string::npos;
    EXPECT_TRUE(used) << spec->name << " is on no panel";
  }
  for (const auto& q : queries) {
    for (std::size_t at = q.expr.find("undertow_"); at != std::string::npos; at = q.expr.find("undertow_", at + 1)) {
      std::size_t stop = at;
      while (stop < q.expr.size() && (std::islower(static_cast<unsigned char>(q.expr[stop])) ||
                                      std::isdigit(static_cast<unsigned char>(q.expr[stop])) || q.expr[stop] == '_')) {
        ++stop;
      }
      const std::string used = q.expr.substr(at, stop - at);
      std::string name = used;
      for (const char* suffix : {"_bucket", "_sum", "_count"}) {
        const std::string s(suffix);
        if (name.size() > s.size() && name.compare(name.size() - s.size(), s.size(), s) == 0) {
          name.resize(name.size() - s.size());
        }
      }
      bool known = false;
      for (const m::MetricSpec* spec : m::catalog::all()) known = known || spec->name == name;
      EXPECT_TRUE(known) << "panel '" << q.panel_title << "' uses unknown metric " << used;
      at = stop - 1;
    }
  }
}
