// undertow::service_metrics: the exporter settings a service derives from its
// YAML `metrics:` map and the environment overrides, and the state gauge.
#include <gtest/gtest.h>

#include <cstdlib>

#include "undertow/config/node.hpp"
#include "undertow/service_metrics/service_metrics.hpp"

namespace sm = undertow::service_metrics;
namespace cat = undertow::metrics::catalog;
using undertow::config::Node;

namespace {

/// Sets (or unsets, for nullptr) an environment variable for one scope.
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    if (value) ::setenv(name, value, 1);
    else ::unsetenv(name);
  }
  ~ScopedEnv() {
    if (old_.empty()) ::unsetenv(name_);
    else ::setenv(name_, old_.c_str(), 1);
  }

 private:
  const char* name_;
  std::string old_;
};

const char* kYaml = "metrics:\n  enabled: true\n  bind_address: 127.0.0.1\n  port: 9467\n";

}  // namespace

TEST(ServiceMetricsConfig, YamlPortWithoutOverride) {
  ScopedEnv base("UNDERTOW_METRICS_PORT_BASE", nullptr);
  ScopedEnv on("UNDERTOW_METRICS_ENABLED", nullptr);
  const auto cfg = sm::exporterConfigFor(Node::loadString(kYaml), "planner");
  EXPECT_TRUE(cfg.enabled);
  EXPECT_EQ(cfg.bind_address, "127.0.0.1");
  EXPECT_EQ(cfg.port, 9467);
}

TEST(ServiceMetricsConfig, NoMetricsMapMeansDefaults) {
  ScopedEnv base("UNDERTOW_METRICS_PORT_BASE", nullptr);
  const auto cfg = sm::exporterConfigFor(Node::loadString("log_level: info\n"), "gateway");
  EXPECT_TRUE(cfg.enabled);
  EXPECT_EQ(cfg.port, 0);
}

TEST(ServiceMetricsConfig, PortBaseGivesEachServiceItsPlanOffset) {
  ScopedEnv base("UNDERTOW_METRICS_PORT_BASE", "21000");
  const Node root = Node::loadString(kYaml);
  // Offsets follow catalog::kServices (the port plan's order).
  for (std::size_t i = 0; i < cat::kServices.size(); ++i) {
    EXPECT_EQ(static_cast<std::size_t>(sm::exporterConfigFor(root, cat::kServices[i]).port), 21000 + i) << cat::kServices[i];
  }
  EXPECT_EQ(sm::exporterConfigFor(root, "gateway").port, 21000);
  EXPECT_EQ(sm::exporterConfigFor(root, "supervisor").port, 21004);
}

TEST(ServiceMetricsConfig, PortBaseZeroMeansEphemeralAndEnabledCanBeSwitchedOff) {
  ScopedEnv base("UNDERTOW_METRICS_PORT_BASE", "0");
  ScopedEnv on("UNDERTOW_METRICS_ENABLED", "0");
  const auto cfg = sm::exporterConfigFor(Node::loadString(kYaml), "planner");
  EXPECT_EQ(cfg.port, 0);
  EXPECT_FALSE(cfg.enabled);
}

TEST(ServiceMetricsConfig, BadOverridesAndUnknownServiceAreErrors) {
  {
    ScopedEnv base("UNDERTOW_METRICS_PORT_BASE", "94x");
    try {
      sm::exporterConfigFor(Node::loadString(kYaml), "planner");
      FAIL() << "no error for a non-numeric port base";
    } catch (const undertow::config::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("UNDERTOW_METRICS_PORT_BASE"), std::string::npos) << e.what();
    }
    ScopedEnv high("UNDERTOW_METRICS_PORT_BASE", "65534");  // 65534 + 4 > 65535
    EXPECT_THROW(sm::exporterConfigFor(Node::loadString(kYaml), "planner"), undertow::config::ConfigError);
  }
  ScopedEnv base("UNDERTOW_METRICS_PORT_BASE", nullptr);
  EXPECT_THROW(sm::exporterConfigFor(Node::loadString(kYaml), "plannr"), std::invalid_argument);
  EXPECT_THROW(sm::exporterConfigFor(Node::loadString("metrics:\n  prot: 1\n"), "planner"), undertow::config::ConfigError);
}

TEST(StateGauge, ExactlyTheCurrentStateIsOne) {
  undertow::metrics::AtomicRegistry registry(undertow::metrics::Labels{{cat::kLabelService, "supervisor"}});
  sm::StateGauge state(registry, cat::supervisorCampaignState(), {"init", "learning", "done"}, "init");
  auto values = [&] {
    std::map<std::string, double> v;
    for (const auto& family : registry.snapshot()) {
      if (family.spec.name != cat::supervisorCampaignState().name) continue;
      for (const auto& series : family.series) v[series.labels.at(cat::kLabelState)] = series.value;
    }
    return v;
  };
  EXPECT_EQ(values(), (std::map<std::string, double>{{"init", 1}, {"learning", 0}, {"done", 0}}));
  state.set("done");
  EXPECT_EQ(values(), (std::map<std::string, double>{{"init", 0}, {"learning", 0}, {"done", 1}}));
  EXPECT_EQ(state.current(), "done");
  EXPECT_THROW(state.set("learnig"), std::invalid_argument);
  EXPECT_EQ(state.current(), "done");
}

TEST(StateGauge, TimesEachStateEnteredInEntryOrderAndAddsUpRevisits) {
  undertow::metrics::AtomicRegistry registry(undertow::metrics::Labels{{cat::kLabelService, "supervisor"}});
  sm::StateGauge state(registry, cat::supervisorCampaignState(), {"init", "learning", "plan", "done"}, "init");
  state.set("learning");
  state.set("plan");
  state.set("learning");  // a revisit adds to the first entry, no second row
  const auto seconds = state.secondsPerState();
  ASSERT_EQ(seconds.size(), 3u);
  EXPECT_EQ(seconds[0].first, "init");
  EXPECT_EQ(seconds[1].first, "learning");
  EXPECT_EQ(seconds[2].first, "plan");
  for (const auto& [name, s] : seconds) EXPECT_GE(s, 0.0) << name;
  // Never-entered states have no row.
  for (const auto& [name, s] : seconds) EXPECT_NE(name, "done");
}

TEST(ServiceMetricsConfig, BindAddressOverrideFromTheEnvironment) {
  ScopedEnv base("UNDERTOW_METRICS_PORT_BASE", nullptr);
  {
    ScopedEnv bind("UNDERTOW_METRICS_BIND_ADDRESS", "10.213.0.1");
    const auto cfg = sm::exporterConfigFor(Node::loadString(kYaml), "gateway");
    EXPECT_EQ(cfg.bind_address, "10.213.0.1");
    EXPECT_EQ(cfg.port, 9467);
  }
  {
    ScopedEnv bind("UNDERTOW_METRICS_BIND_ADDRESS", "vehicle.local");
    try {
      sm::exporterConfigFor(Node::loadString(kYaml), "gateway");
      ADD_FAILURE() << "a host name was accepted as bind address";
    } catch (const undertow::config::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("UNDERTOW_METRICS_BIND_ADDRESS"), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(sm::exporterConfigFor(Node::loadString(kYaml), "gateway").bind_address, "127.0.0.1");
}
