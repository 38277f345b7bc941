// Every counted rejection on the gateway's path shows on its /metrics page:
// the gateway service runs as a process on the BPL backend against a
// scripted arm on loopback; the test puts broken datagrams on the wire
// (a fragment without delimiter, a bad CRC, an oversized datagram, a packet
// from an unknown device, an infinite velocity), sends malformed and invalid
// trial requests and an unknown campaign command over DDS, a trial whose demand the
// backend must refuse (beyond max_current_mA), one during which the arm
// starts reporting NaN and one more after, then reads the counters from the exporter over HTTP. The arm never
// received a non-finite or out-of-range demand, and a valid trial after all
// of it completes. Domain 231.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <regex>
#include <sstream>

#include "../bpl/scripted_arm.hpp"
#include "../metrics/http_get.hpp"
#include "child_process.hpp"
#include "dds_test_support.hpp"
#include "trial_samples.hpp"
#include "undertow/dds_runtime/runtime.hpp"
#include "undertow/dds_runtime/topics.hpp"

namespace undertow::dds {
namespace {

using namespace std::chrono_literals;
using bpl::test::ScriptedArm;
using bpl::test::encodeAll;
namespace wire = undertow::bpl;

const std::string kGateway = UNDERTOW_GATEWAY_EXE;

/// The gateway service on BPL (state: request, lock-step: each sample waits for the answer to its REQUEST) at 127.0.0.1:`port`, metrics on a free port.
std::string bplGatewayConfig(int port) {
  const std::string src = test::sourceDir();
  const std::string core = ::testing::TempDir() + "/rejection_core.yaml";
  std::ofstream(core) << "gateway:\n  backend: bpl\n  clock: fast\n  hold_time_s: 0.05\n  bpl:\n"
                      << "    transport: udp\n    udp: {host: 127.0.0.1, port: " << port << "}\n"
                      << "    device_ids: [5, 4, 3]\n    state: request\n    sync: lockstep\n"
                      << "    state_timeout_s: 0.5\n    activate_timeout_s: 5.0\n    demand_timeout_s: 0.5\n"
                      << "    max_current_mA: 4000\n"
                      << "    start: {position_tolerance_rad: 0.01, velocity_tolerance_rad_s: 0.05, settle_time_s: 0.0,"
                      << " settle_timeout_s: 2.0}\n";
  const std::string path = ::testing::TempDir() + "/rejection_gateway.yaml";
  std::ofstream(path) << "dds:\n  qos_file: " << src << "/config/dds/undertow_qos.xml\n  heartbeat_period_ms: 100\n"
                      << "gateway_service:\n  core_config: " << core << "\n  watchdog: {enabled: false}\n"
                      << "metrics: {enabled: true, bind_address: 127.0.0.1, port: 0}\n";
  return path;
}

/// Value of the series `name{...labels...}` on a Prometheus text page
/// (containing the label texts `label` and `label2`, e.g. `reason="x"`), -1 if absent.
double seriesValue(const std::string& page, const std::string& name, const std::string& label,
                   const std::string& label2 = "") {
  std::istringstream in(page);
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(name + "{", 0) != 0 || line.find(label) == std::string::npos) continue;
    if (line.find(label2) == std::string::npos) continue;
    return std::stod(line.substr(line.rfind(' ') + 1));
  }
  return -1.0;
}

std::uint16_t metricsPort(const test::ChildProcess& gw) {
  const std::regex url("metrics served\" url=http://127\\.0\\.0\\.1:([0-9]+)");
  for (int i = 0; i < 200; ++i) {
    std::smatch m;
    const std::string out = gw.output();
    if (std::regex_search(out, m, url)) return static_cast<std::uint16_t>(std::stoi(m[1]));
    std::this_thread::sleep_for(50ms);
  }
  return 0;
}

TEST(RejectionMetrics, EveryCountedRejectionOnTheGatewayPathIsOnItsMetricsPage) {
  const int domain = 231;
  ScriptedArm arm(/*follow_position=*/true);
  test::ChildProcess gw(kGateway, {"--config", bplGatewayConfig(arm.port()), "--domain", std::to_string(domain)},
                        ::testing::TempDir() + "/gateway_231.log");
  ASSERT_GT(gw.pid(), 0);
  const std::uint16_t port = metricsPort(gw);
  ASSERT_GT(port, 0) << gw.output();

  // Broken input on the wire, the gateway idle.
  std::vector<std::uint8_t> fragment = encodeAll({wire::makeFloatPacket(wire::packet_id::kPosition, 5, 0.1f)});
  fragment.pop_back();  // no 0x00 delimiter
  arm.inject(fragment);
  std::vector<std::uint8_t> bad_crc = encodeAll({wire::makeFloatPacket(wire::packet_id::kPosition, 4, 0.6f)});
  bad_crc[1] ^= 0x5a;
  arm.inject(bad_crc);
  arm.inject(std::vector<std::uint8_t>(5000, 0x11));  // longer than the backend's 4096-byte buffer
  arm.inject(encodeAll({wire::makeFloatPacket(wire::packet_id::kPosition, 9, 0.0f)}));  // no such device
  // A whole state whose last velocity is infinite (a whole one: a lone packet would
  // stay in the state the next reply completes, and refuse that too).
  std::vector<wire::Packet> state;
  for (std::uint8_t d : ScriptedArm::kDevices) {
    state.push_back(wire::makeFloatPacket(wire::packet_id::kPosition, d, 0.0f));
    state.push_back(wire::makeFloatPacket(wire::packet_id::kVelocity, d, d == 3 ? HUGE_VALF : 0.0f));
  }
  arm.inject(encodeAll(state));
  for (int i = 0; i < 100 && arm.pendingInjections() > 0; ++i) std::this_thread::sleep_for(20ms);
  ASSERT_EQ(arm.pendingInjections(), 0u);

  Runtime client(test::clientOptions(domain));
  auto& requests = client.makeWriter<idl::TrialRequest>(topics::kTrialRequest, topics::kProfileTrial);
  auto& results = client.makeReader<idl::TrialResult>(topics::kTrialResult, topics::kProfileTrial);
  auto& commands = client.makeWriter<idl::CampaignCommand>(topics::kCampaignCommand, topics::kProfileCommand);
  ASSERT_TRUE(requests.waitForReaders(1, 20s)) << gw.output();
  ASSERT_TRUE(results.waitForWriters(1, 20s)) << gw.output();
  ASSERT_TRUE(commands.waitForReaders(1, 20s)) << gw.output();
  auto run = [&](const idl::TrialRequest& r) {
    EXPECT_TRUE(requests.write(r));
    auto res = results.takeIf([&](const idl::TrialResult& x) { return x.trial_id() == r.trial_id(); }, 30s);
    EXPECT_TRUE(res.has_value()) << "no answer for trial " << r.trial_id() << "\n" << gw.output();
    return res.value_or(idl::TrialResult{});
  };

  // IDL refusals: a structurally malformed request, an invalid one, an unknown command.
  auto malformed = test::holdRequest(1);
  malformed.feedforward_A(test::constant(3, 199, {0, 0, 0}));
  EXPECT_EQ(run(malformed).status(), idl::TRIAL_REJECTED);
  auto non_finite = test::holdRequest(2);
  non_finite.reference_q_rad().data()[31] = std::nan("");
  EXPECT_EQ(run(non_finite).status(), idl::TRIAL_REJECTED);
  auto invalid = test::holdRequest(6);  // feedforward beyond the request's own current limit
  invalid.feedforward_A(test::constant(3, 200, {0.0, 1.5, 0.0}));
  EXPECT_EQ(run(invalid).status(), idl::TRIAL_REJECTED);
  idl::CampaignCommand command;
  command.command_id(1);
  command.kind(static_cast<idl::CampaignCommandKind>(7));  // no such command
  command.issuer("test");
  ASSERT_TRUE(commands.write(command));

  // A demand beyond max_current_mA (4.5 A against 4000 mA): refused by the backend, never sent.
  auto strong = test::holdRequest(3);
  strong.current_min_A({-5, -5, -5});
  strong.current_max_A({5, 5, 5});
  strong.feedforward_A(test::constant(3, 200, {4.5, 0, 0}));
  const idl::TrialResult refused = run(strong);
  EXPECT_EQ(refused.status(), idl::TRIAL_FAILED) << refused.reason();  // a backend write failed
  EXPECT_NE(refused.reason().find("max_current_mA"), std::string::npos) << refused.reason();

  // A valid trial completes after all of the above (the backend recovered).
  const idl::TrialResult ok = run(test::holdRequest(4));
  EXPECT_EQ(ok.status(), idl::TRIAL_COMPLETED) << ok.reason();

  // The arm reports NaN in the middle of a trial: failed (a backend read) with the reason
  // (every sample asks for the state: the 60th answer is well inside the 200).
  arm.nanAfterRequests(1, 60);
  const idl::TrialResult nan_trial = run(test::holdRequest(5));
  EXPECT_EQ(nan_trial.status(), idl::TRIAL_FAILED) << nan_trial.reason();
  EXPECT_NE(nan_trial.reason().find("non-finite"), std::string::npos) << nan_trial.reason();
  // It goes on reporting NaN: the next trial does not start (failed, the arm not switched to current).
  const idl::TrialResult nan_start = run(test::holdRequest(7));
  EXPECT_EQ(nan_start.status(), idl::TRIAL_FAILED) << nan_start.reason();
  EXPECT_NE(nan_start.reason().find("non-finite"), std::string::npos) << nan_start.reason();

  std::string page;
  for (int i = 0; i < 50; ++i) {  // the command's rejection may land after the trials
    page = metrics::testing::httpGet(port, "/metrics").body;
    if (seriesValue(page, "undertow_dds_samples_rejected_total", "topic=\"" + std::string(topics::kCampaignCommand) + "\"",
                    "reason=\"invalid\"") >= 1.0) break;
    std::this_thread::sleep_for(100ms);
  }
  const std::string backend = "undertow_gateway_backend_rejected_total";
  for (const char* reason : {"frame_unterminated", "frame_crc", "datagram_truncated", "unknown_device",
                             "non_finite_state", "demand_over_limit"}) {
    EXPECT_GE(seriesValue(page, backend, std::string("reason=\"") + reason + "\""), 1.0) << reason << "\n" << page;
  }
  for (const char* reason : {"frame_cobs", "frame_length", "frame_overflow", "unrequested_state", "stale_state",
                             "missing_state", "non_finite_demand"}) {
    EXPECT_EQ(seriesValue(page, backend, std::string("reason=\"") + reason + "\""), 0.0) << reason << "\n" << page;
  }
  EXPECT_GE(seriesValue(page, "undertow_gateway_requests_rejected_total", "reason=\"malformed\""), 1.0) << page;
  EXPECT_GE(seriesValue(page, "undertow_gateway_requests_rejected_total", "reason=\"invalid\""), 1.0) << page;
  EXPECT_GE(seriesValue(page, "undertow_gateway_requests_rejected_total", "reason=\"backend_not_ready\""), 1.0) << page;
  EXPECT_GE(seriesValue(page, "undertow_gateway_trials_aborted_total", "reason=\"non_finite\""), 1.0) << page;
  EXPECT_GE(seriesValue(page, "undertow_gateway_trials_aborted_total", "reason=\"backend_fault\""), 1.0) << page;
  EXPECT_GE(seriesValue(page, "undertow_dds_samples_rejected_total", "topic=\"" + std::string(topics::kCampaignCommand) + "\"",
                    "reason=\"invalid\""), 1.0) << page;
  EXPECT_GE(seriesValue(page, "undertow_dds_samples_rejected_total", "topic=\"ut/trial_request\"", "reason=\"invalid\""), 3.0) << page;

  // Nothing non-finite or beyond max_current_mA ever reached the arm.
  int demands = 0;
  for (const wire::Packet& p : arm.received()) {
    if (p.packet_id != wire::packet_id::kPosition && p.packet_id != wire::packet_id::kCurrent) continue;
    ++demands;
    const double v = static_cast<double>(p.floatAt(0));
    EXPECT_TRUE(std::isfinite(v)) << "packet " << int(p.packet_id) << " to device " << int(p.device_id);
    if (p.packet_id == wire::packet_id::kCurrent) {
      EXPECT_LE(std::abs(v), 4000.0);
    }
  }
  EXPECT_GT(demands, 200);
  gw.signal(SIGTERM);
  EXPECT_EQ(gw.wait(20s), 0) << gw.output();
}

}  // namespace
}  // namespace undertow::dds
