// libFuzzer target: the configuration loader (config::Node and the gateway's
// section readers GatewayConfig::fromConfig, BplBackendOptions::fromConfig)
// on YAML documents built from the fuzzer's bytes (structured: the real keys,
// nested maps and lists, hostile scalars such as .nan, -5, 1e30, "one"; or
// the raw bytes as the document). Invariants:
//   - a document is either accepted or refused with config::ConfigError
//     naming the file ("fuzz.yaml"); any other exception or a crash is a bug;
//   - accepted values are finite and inside the documented ranges (hold
//     time >= 0, positive timeouts and limits, heartbeat 1..255 Hz, 1..8
//     distinct device ids, gains >= 0, u_min < u_max, q_min < q_max).
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstdint>
#include <set>
#include <string>

#include "undertow/bpl/bpl_backend.hpp"
#include "undertow/config/node.hpp"
#include "undertow/gateway/gateway_config.hpp"

namespace {

const char* const kKeys[] = {
    "gateway", "backend", "clock", "hold_time_s", "realtime_priority", "lock_memory", "trial_defaults", "period_s",
    "kp_A_per_rad", "kd_A_s_per_rad", "u_min_A", "u_max_A", "q_min_rad", "q_max_rad", "qd_max_rad_s",
    "saturation_policy", "bpl", "transport", "udp", "host", "port", "serial", "device", "baud", "device_ids", "state",
    "heartbeat_hz", "sync", "state_timeout_s", "activate_timeout_s", "demand_timeout_s", "max_current_mA", "start",
    "position_tolerance_rad", "velocity_tolerance_rad_s", "settle_time_s", "settle_timeout_s", "metricz", "extends"};
const char* const kScalars[] = {"0", "1", "-1", "-5", "0.001", "2.5", "255", "256", "4000", "1e30", "-1e30", ".nan",
                                ".inf", "-.inf", "one", "true", "false", "~", "''", "bpl", "mujoco", "fast",
                                "realtime", "udp", "serial", "heartbeat", "request", "latest", "lockstep", "clamp",
                                "abort", "127.0.0.1", "/dev/null", "0x10", "1.5e-320", "[5, 4, 3]", "[5, 5, 3]",
                                "[1, 2, 3, 4, 5, 6, 7, 8, 9]", "[]", "{}", "[.nan, 1, 2]", "[1, 2]", "[0.1, 0.2, 0.3]",
                                "[-1, -1, -1]", "[2, 2, 2]"};

template <std::size_t N>
const char* pick(FuzzedDataProvider& f, const char* const (&list)[N]) {
  return list[f.ConsumeIntegralInRange<std::size_t>(0, N - 1)];
}

void value(FuzzedDataProvider& f, std::string& out, int depth, const std::string& indent);

void map(FuzzedDataProvider& f, std::string& out, int depth, const std::string& indent) {
  const int keys = f.ConsumeIntegralInRange<int>(0, 6);
  for (int i = 0; i < keys && f.remaining_bytes() > 0; ++i) {
    out += indent + (f.ConsumeIntegralInRange<int>(0, 9) == 0 ? f.ConsumeRandomLengthString(12) : pick(f, kKeys)) + ":";
    value(f, out, depth + 1, indent + "  ");
  }
}

void value(FuzzedDataProvider& f, std::string& out, int depth, const std::string& indent) {
  switch (depth > 4 ? 0 : f.ConsumeIntegralInRange<int>(0, 5)) {
    case 0: case 1: case 2:
      out += std::string(" ") + pick(f, kScalars) + "\n";
      break;
    case 3:
      out += " " + std::to_string(f.ConsumeFloatingPoint<double>()) + "\n";
      break;
    case 4: {
      out += "\n";
      map(f, out, depth, indent);
      break;
    }
    default: {
      out += " [";
      const int n = f.ConsumeIntegralInRange<int>(0, 9);
      for (int i = 0; i < n; ++i) out += (i ? ", " : "") + std::string(f.ConsumeBool() ? pick(f, kScalars) : "0.5");
      out += "]\n";
    }
  }
}

void require(bool ok) {
  if (!ok) __builtin_trap();
}

void checkAccepted(const undertow::gateway::GatewayConfig& g) {
  require(std::isfinite(g.hold_time_s) && g.hold_time_s >= 0.0);
  if (!g.has_trial_defaults) return;
  const auto& d = g.trial_defaults;
  require(std::isfinite(d.period_s) && d.period_s > 0.0);
  const auto n = d.kp.size();
  require(d.kd.size() == n && d.u_min.size() == n && d.u_max.size() == n && d.q_min.size() == n &&
          d.q_max.size() == n && d.qd_max.size() == n);
  for (Eigen::Index j = 0; j < n; ++j) {
    require(std::isfinite(d.kp[j]) && d.kp[j] >= 0.0 && std::isfinite(d.kd[j]) && d.kd[j] >= 0.0);
    require(std::isfinite(d.u_min[j]) && std::isfinite(d.u_max[j]) && d.u_min[j] < d.u_max[j]);
    require(std::isfinite(d.q_min[j]) && std::isfinite(d.q_max[j]) && d.q_min[j] < d.q_max[j]);
    require(std::isfinite(d.qd_max[j]) && d.qd_max[j] > 0.0);
  }
}

void checkAccepted(const undertow::bpl::BplBackendOptions& o) {
  for (double v : {o.state_timeout_s, o.activate_timeout_s, o.demand_timeout_s, o.max_current_mA,
                   o.position_tolerance_rad, o.velocity_tolerance_rad_s, o.settle_timeout_s}) {
    require(std::isfinite(v) && v > 0.0);
  }
  require(std::isfinite(o.settle_time_s) && o.settle_time_s >= 0.0);
  require(o.heartbeat_hz >= 1 && o.heartbeat_hz <= 255);
  require(!o.device_ids.empty() && o.device_ids.size() <= 8);
  const std::set<std::uint8_t> distinct(o.device_ids.begin(), o.device_ids.end());
  require(distinct.size() == o.device_ids.size() && distinct.count(0xFF) == 0);
  require(o.transport == "udp" || o.transport == "serial");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider f(data, size);
  std::string doc;
  if (f.ConsumeIntegralInRange<int>(0, 7) == 0) {
    doc = f.ConsumeRemainingBytesAsString();
  } else {
    doc = "gateway:\n";
    map(f, doc, 1, "  ");
  }
  using undertow::config::ConfigError;
  try {
    const undertow::config::Node root = undertow::config::Node::loadString(doc, "fuzz.yaml");
    const undertow::config::Node gw = root.child("gateway");
    checkAccepted(undertow::gateway::GatewayConfig::fromConfig(gw));
    if (gw.has("bpl")) checkAccepted(undertow::bpl::BplBackendOptions::fromConfig(gw.child("bpl")));
  } catch (const ConfigError& e) {
    require(std::string(e.what()).find("fuzz.yaml") != std::string::npos);
  }
  return 0;
}
