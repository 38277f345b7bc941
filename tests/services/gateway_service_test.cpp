// The gateway service as a separate process over DDS: malformed requests are
// answered with a reason and never executed; a valid one runs; bad configs
// are refused with exit code 2 and a message naming file and key; SIGTERM
// shuts down cleanly; the link watchdog and an e-stop stop a running trial
// into the safe hold; a duplicate request is answered from the cache, not run
// again; one campaign at a time by claim, other arms' requests ignored; an
// answer waits for the requester's reader to match. Domains 130..139.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <optional>
#include <sstream>
#include <thread>

#include "child_process.hpp"
#include "dds_test_support.hpp"
#include "trial_samples.hpp"
#include "undertow/dds_runtime/heartbeat.hpp"
#include "undertow/dds_runtime/runtime.hpp"
#include "undertow/dds_runtime/topics.hpp"

namespace undertow::dds {
namespace {

using namespace std::chrono_literals;

const std::string kGateway = UNDERTOW_GATEWAY_EXE;
std::string gatewayConfig() { return test::sourceDir() + "/config/services/gateway.yaml"; }

using test::constant;
using test::holdRequest;

TEST(GatewayService, MalformedRequestsAreRejectedWithReasonAndNeverExecuted) {
  const int domain = 130;
  test::ChildProcess gw(kGateway, {"--config", gatewayConfig(), "--domain", std::to_string(domain)},
                        ::testing::TempDir() + "/gateway_130.log");
  ASSERT_GT(gw.pid(), 0);
  Runtime client(test::clientOptions(domain));
  auto& requests = client.makeWriter<idl::TrialRequest>(topics::kTrialRequest, topics::kProfileTrial);
  auto& results = client.makeReader<idl::TrialResult>(topics::kTrialResult, topics::kProfileTrial);
  std::vector<idl::JointState> states;
  std::mutex states_mutex;
  client.makeReader<idl::JointState>(topics::kJointState, topics::kProfileState, {},
                                     [&](const idl::JointState& s) {
                                       std::lock_guard<std::mutex> lock(states_mutex);
                                       states.push_back(s);
                                     });
  ASSERT_TRUE(requests.waitForReaders(1, 20s)) << gw.output();
  ASSERT_TRUE(results.waitForWriters(1, 20s)) << gw.output();

  struct Case {
    idl::TrialRequest request;
    std::string expect_in_reason;
  };
  std::vector<Case> cases;
  {
    auto r = holdRequest(101);  // feedforward one sample short
    r.feedforward_A(constant(3, 199, {0, 0, 0}));
    cases.push_back({r, "feedforward_A"});
  }
  {
    auto r = holdRequest(102);  // NaN in the reference
    r.reference_q_rad().data()[31] = std::nan("");
    cases.push_back({r, "non-finite"});
  }
  {
    auto r = holdRequest(103);  // feedforward beyond the current limit
    r.feedforward_A(constant(3, 200, {0.0, 1.5, 0.0}));
    cases.push_back({r, "u_ff"});
  }
  {
    auto r = holdRequest(104);  // non-positive control period
    r.control_period_s(0.0);
    cases.push_back({r, "control_period_s"});
  }
  for (const auto& c : cases) {
    ASSERT_TRUE(requests.write(c.request));
    auto res = results.takeIf([&](const idl::TrialResult& x) { return x.trial_id() == c.request.trial_id(); }, 20s);
    ASSERT_TRUE(res.has_value()) << "no answer for trial " << c.request.trial_id() << "\n" << gw.output();
    EXPECT_EQ(res->status(), idl::TRIAL_REJECTED) << res->reason();
    EXPECT_NE(res->reason().find(c.expect_in_reason), std::string::npos)
        << "trial " << c.request.trial_id() << " reason: " << res->reason();
    EXPECT_EQ(res->samples_completed(), 0u);
    EXPECT_EQ(res->q_rad().data().size(), 0u);
  }

  ASSERT_TRUE(requests.write(holdRequest(105)));
  auto ok = results.takeIf([](const idl::TrialResult& x) { return x.trial_id() == 105; }, 30s);
  ASSERT_TRUE(ok.has_value()) << gw.output();
  EXPECT_EQ(ok->status(), idl::TRIAL_COMPLETED) << ok->reason();
  EXPECT_EQ(ok->samples_completed(), 200u);
  EXPECT_EQ(ok->q_rad().cols(), 200u);
  EXPECT_LT(ok->rms_joint_error_rad(), 0.1);

  // E-stop: the next valid request is refused; a START clears it.
  auto& commands = client.makeWriter<idl::CampaignCommand>(topics::kCampaignCommand, topics::kProfileCommand);
  ASSERT_TRUE(commands.waitForReaders(1, 20s));
  idl::CampaignCommand estop;
  estop.command_id(1);
  estop.kind(idl::CAMPAIGN_ESTOP);
  estop.issuer("test");
  ASSERT_TRUE(commands.write(estop));
  std::this_thread::sleep_for(100ms);
  ASSERT_TRUE(requests.write(holdRequest(106)));
  auto stopped = results.takeIf([](const idl::TrialResult& x) { return x.trial_id() == 106; }, 20s);
  ASSERT_TRUE(stopped.has_value());
  EXPECT_EQ(stopped->status(), idl::TRIAL_REJECTED);
  EXPECT_NE(stopped->reason().find("e-stop"), std::string::npos) << stopped->reason();
  idl::CampaignCommand start = estop;
  start.command_id(2);
  start.kind(idl::CAMPAIGN_START);
  ASSERT_TRUE(commands.write(start));
  std::this_thread::sleep_for(100ms);
  ASSERT_TRUE(requests.write(holdRequest(107)));
  auto resumed = results.takeIf([](const idl::TrialResult& x) { return x.trial_id() == 107; }, 20s);
  ASSERT_TRUE(resumed.has_value());
  EXPECT_EQ(resumed->status(), idl::TRIAL_COMPLETED) << resumed->reason();

  std::this_thread::sleep_for(200ms);
  {
    // The gateway only ever reported running for the valid trial.
    std::lock_guard<std::mutex> lock(states_mutex);
    bool saw_105 = false;
    for (const auto& s : states) {
      if (s.running()) {
        EXPECT_TRUE(s.trial_id() == 105u || s.trial_id() == 107u) << s.trial_id();
        saw_105 = true;
      }
    }
    EXPECT_TRUE(saw_105);
  }
  gw.signal(SIGTERM);
  EXPECT_EQ(gw.wait(20s), 0) << gw.output();
  const std::string log = gw.output();
  EXPECT_NE(log.find("level=warn msg=\"trial rejected\" trial_id=101"), std::string::npos) << log;
  EXPECT_NE(log.find("msg=stopped exit_code=0 signal=15"), std::string::npos) << log;
}

std::string writeConfig(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

// A requester's result reader that matches the gateway's result writer only
// after its request arrived still gets the answer: the topic is volatile, so
// a result written before the match would never reach it (discovery is not
// symmetric in time; session 16's CI run lost rejection_metrics_test's first
// answer so). Here the reader is created 300 ms after the request, which the
// gateway refuses at once; it waits up to 2 s for a matched reader (without
// that wait this test failed 4 of 4 runs, with it it passed 5 of 5).
TEST(GatewayService, AnAnswerWaitsForTheRequestersReaderToMatch) {
  const int domain = 137;
  test::ChildProcess gw(kGateway, {"--config", gatewayConfig(), "--domain", std::to_string(domain)},
                        ::testing::TempDir() + "/gateway_137.log");
  ASSERT_GT(gw.pid(), 0);
  Runtime client(test::clientOptions(domain));
  auto& requests = client.makeWriter<idl::TrialRequest>(topics::kTrialRequest, topics::kProfileTrial);
  ASSERT_TRUE(requests.waitForReaders(1, 20s)) << gw.output();
  auto malformed = holdRequest(171);
  malformed.feedforward_A(constant(3, 199, {0, 0, 0}));
  ASSERT_TRUE(requests.write(malformed));
  std::this_thread::sleep_for(300ms);
  auto& results = client.makeReader<idl::TrialResult>(topics::kTrialResult, topics::kProfileTrial);
  auto res = results.takeIf([](const idl::TrialResult& x) { return x.trial_id() == 171; }, 5s);
  ASSERT_TRUE(res.has_value()) << gw.output();
  EXPECT_EQ(res->status(), idl::TRIAL_REJECTED) << res->reason();
  gw.signal(SIGTERM);
  EXPECT_EQ(gw.wait(20s), 0) << gw.output();
  EXPECT_EQ(gw.output().find("trial result published with no reader matched"), std::string::npos) << gw.output();
}

TEST(GatewayService, BadYamlKeyIsRefusedWithExitCode2NamingFileAndKey) {
  const std::string src = test::sourceDir();
  const std::string path = writeConfig("gw_bad_key.yaml",
                                       "dds:\n  domain_id: 131\n  qos_file: " + src +
                                           "/config/dds/undertow_qos.xml\n  heartbeat_period: 200\n"
                                           "gateway_service:\n  core_config: " + src + "/config/gateway/gateway.yaml\n");
  test::ChildProcess gw(kGateway, {"--config", path}, ::testing::TempDir() + "/gateway_131.log");
  EXPECT_EQ(gw.wait(20s), 2);
  const std::string out = gw.output();
  EXPECT_NE(out.find(path), std::string::npos) << out;
  EXPECT_NE(out.find("dds.heartbeat_period"), std::string::npos) << out;
  EXPECT_NE(out.find("msg=\"invalid configuration\""), std::string::npos) << out;
}

TEST(GatewayService, MissingQosFileIsRefusedWithExitCode2NamingTheFile) {
  const std::string src = test::sourceDir();
  const std::string path = writeConfig("gw_no_qos.yaml",
                                       "dds:\n  domain_id: 132\n  qos_file: /nonexistent/qos.xml\n"
                                       "gateway_service:\n  core_config: " + src + "/config/gateway/gateway.yaml\n");
  test::ChildProcess gw(kGateway, {"--config", path}, ::testing::TempDir() + "/gateway_132.log");
  EXPECT_EQ(gw.wait(20s), 2);
  const std::string out = gw.output();
  EXPECT_NE(out.find("/nonexistent/qos.xml"), std::string::npos) << out;
  EXPECT_NE(out.find("msg=\"invalid DDS QoS profile\""), std::string::npos) << out;
}

TEST(GatewayService, AnArmModelWithAnotherJointCountIsRefusedWithExitCode2) {
  const std::string src = test::sourceDir();
  const std::string path = writeConfig("gw_arm4.yaml",
                                       "dds:\n  domain_id: 135\n  qos_file: " + src + "/config/dds/undertow_qos.xml\n"
                                       "gateway_service:\n  core_config: " + src + "/config/gateway/gateway.yaml\n"
                                       "  arm_model: " + src + "/config/arm/compact4.xml\n"
                                       "metrics: {enabled: false}\n");
  test::ChildProcess gw(kGateway, {"--config", path}, ::testing::TempDir() + "/gateway_135.log");
  EXPECT_EQ(gw.wait(20s), 2);
  const std::string out = gw.output();
  EXPECT_NE(out.find("gateway_service.arm_model"), std::string::npos) << out;
  EXPECT_NE(out.find("the backend's 3 joints, it has 4"), std::string::npos) << out;
}

TEST(GatewayService, InvalidQosXmlIsRefusedWithExitCode2) {
  const std::string src = test::sourceDir();
  const std::string xml = writeConfig("broken.xml", "<dds><profiles><data_writer profile_name=\"x\"></dds>");
  const std::string path = writeConfig("gw_bad_qos.yaml",
                                       "dds:\n  domain_id: 133\n  qos_file: " + xml + "\n"
                                       "gateway_service:\n  core_config: " + src + "/config/gateway/gateway.yaml\n");
  test::ChildProcess gw(kGateway, {"--config", path}, ::testing::TempDir() + "/gateway_133.log");
  EXPECT_EQ(gw.wait(20s), 2);
  const std::string out = gw.output();
  EXPECT_NE(out.find(xml), std::string::npos) << out;
  EXPECT_NE(out.find("XML parse error"), std::string::npos) << out;
}


/// A gateway service config whose core runs the real-time clock (trials take
/// their duration, so they can be interrupted).
std::string realtimeGatewayConfig() {
  const std::string src = test::sourceDir();
  std::ifstream in(src + "/config/gateway/gateway.yaml");
  std::stringstream text;
  text << in.rdbuf();
  std::string core = std::regex_replace(text.str(), std::regex("clock: fast"), "clock: realtime");
  core = std::regex_replace(core, std::regex("\\.\\./arm/"), src + "/config/arm/");
  const std::string core_path = ::testing::TempDir() + "/gateway_rt_core.yaml";
  std::ofstream(core_path) << core;
  const std::string path = ::testing::TempDir() + "/gateway_rt.yaml";
  std::ofstream(path) << "dds:\n  qos_file: " << src << "/config/dds/undertow_qos.xml\n  heartbeat_period_ms: 50\n"
                      << "gateway_service:\n  core_config: " << core_path << "\n"
                      << "  watchdog: {enabled: true, peers: [learning, supervisor], timeout_ms: 1000}\n"
                      << "metrics: {enabled: false}\n";
  return path;
}

TEST(GatewayService, WatchdogAndEstopStopARunningTrialIntoTheHoldAndDuplicatesAreNotRunTwice) {
  const int domain = 135;
  ::setenv("UNDERTOW_GATEWAY_WATCHDOG_TIMEOUT_MS", "200", 1);  // the vehicle profile's override
  test::ChildProcess gw(kGateway, {"--config", realtimeGatewayConfig(), "--domain", std::to_string(domain)},
                        ::testing::TempDir() + "/gateway_135.log");
  ::unsetenv("UNDERTOW_GATEWAY_WATCHDOG_TIMEOUT_MS");
  ASSERT_GT(gw.pid(), 0);
  Runtime client(test::clientOptions(domain));
  auto& requests = client.makeWriter<idl::TrialRequest>(topics::kTrialRequest, topics::kProfileTrial);
  auto& results = client.makeReader<idl::TrialResult>(topics::kTrialResult, topics::kProfileTrial);
  auto& commands = client.makeWriter<idl::CampaignCommand>(topics::kCampaignCommand, topics::kProfileCommand);
  ASSERT_TRUE(requests.waitForReaders(1, 20s)) << gw.output();
  ASSERT_TRUE(commands.waitForReaders(1, 20s)) << gw.output();
  auto threeSeconds = [](unsigned long long id) {
    idl::TrialRequest r = holdRequest(id);
    r.reference_q_rad(constant(3, 3000, {0.0, 0.3, -0.5}));
    r.reference_qd_rad_s(constant(3, 3000, {0, 0, 0}));
    r.feedforward_A(constant(3, 3000, {0, 0, 0}));
    return r;
  };

  // 1. The topside ("learning") beats, then falls silent 0.5 s into a 3 s trial.
  {
    auto beats = std::make_unique<HeartbeatPublisher>(client, "learning", 50ms);
    beats->setState(idl::HEALTH_OK, idl::ACTIVITY_IDLE, "test");
    std::this_thread::sleep_for(300ms);
    ASSERT_TRUE(requests.write(threeSeconds(201)));
    std::this_thread::sleep_for(500ms);
    beats.reset();  // silent from here (its final STOPPING beat does not count)
  }
  auto lost = results.takeIf([](const idl::TrialResult& x) { return x.trial_id() == 201; }, 20s);
  ASSERT_TRUE(lost.has_value()) << gw.output();
  EXPECT_EQ(lost->status(), idl::TRIAL_ABORTED);
  EXPECT_NE(lost->reason().find("abort requested: watchdog: no heartbeat from the topside"), std::string::npos)
      << lost->reason();
  EXPECT_GT(lost->samples_completed(), 300u);   // ran while the topside beat
  EXPECT_LT(lost->samples_completed(), 2500u);  // and stopped long before the end

  // 2. The same trial_id again (a requester re-sending): the cached result, not a new run.
  ASSERT_TRUE(requests.write(threeSeconds(201)));
  auto again = results.takeIf([](const idl::TrialResult& x) { return x.trial_id() == 201; }, 20s);
  ASSERT_TRUE(again.has_value()) << gw.output();
  EXPECT_EQ(again->status(), lost->status());
  EXPECT_EQ(again->samples_completed(), lost->samples_completed());
  EXPECT_EQ(again->q_rad().data(), lost->q_rad().data());

  // 3. An e-stop 0.4 s into a trial stops it at once (the topside beating).
  HeartbeatPublisher beats(client, "supervisor", 50ms);
  beats.setState(idl::HEALTH_OK, idl::ACTIVITY_IDLE, "test");
  std::this_thread::sleep_for(200ms);
  ASSERT_TRUE(requests.write(threeSeconds(202)));
  std::this_thread::sleep_for(600ms);
  idl::CampaignCommand estop;
  estop.command_id(9);
  estop.kind(idl::CAMPAIGN_ESTOP);
  estop.issuer("test");
  ASSERT_TRUE(commands.write(estop));
  auto stopped = results.takeIf([](const idl::TrialResult& x) { return x.trial_id() == 202; }, 20s);
  ASSERT_TRUE(stopped.has_value()) << gw.output();
  EXPECT_EQ(stopped->status(), idl::TRIAL_ABORTED);
  EXPECT_NE(stopped->reason().find("abort requested: e-stop"), std::string::npos) << stopped->reason();
  EXPECT_LT(stopped->samples_completed(), 2500u);
  // Currents stayed inside the limits throughout.
  double peak = 0.0;
  for (double u : stopped->u_A().data()) {
    if (std::isfinite(u)) peak = std::max(peak, std::abs(u));
  }
  EXPECT_LE(peak, 1.2);

  gw.signal(SIGTERM);
  EXPECT_EQ(gw.wait(20s), 0) << gw.output();
  const std::string log = gw.output();
  EXPECT_NE(log.find("msg=\"duplicate trial request: result sent again, not executed\" trial_id=201"), std::string::npos) << log;
  EXPECT_NE(log.find("msg=\"trial aborted on request: safe hold\" trial_id=201"), std::string::npos) << log;
  EXPECT_NE(log.find("msg=\"gateway stopping\" trials=2"), std::string::npos) << log;  // 201 ran once
}

// One campaign at a time (gateway/arm_claim.hpp) over DDS: the gateway of arm
// "left" runs campaign 11's trial and claims the arm; campaign 22's request
// and a request without a campaign are refused with the typed reason and the
// holder; a request for arm "right" is not answered at all; once campaign 11
// has been silent for the lease, 22 claims the arm; 22's CAMPAIGN_RELEASE
// frees it for a request without a campaign. Domain 136.
TEST(GatewayService, OneCampaignAtATimeByClaimWithALeaseAndRequestsOfAnotherArmIgnored) {
  const int domain = 136;
  std::ifstream in(gatewayConfig());
  std::stringstream text;
  text << in.rdbuf();
  std::string cfg = text.str();
  cfg = std::regex_replace(cfg, std::regex("\\.\\./"), test::sourceDir() + "/config/");
  cfg = std::regex_replace(cfg, std::regex("gateway_service:\\n"), "gateway_service:\n  arm_name: left\n  claim_lease_ms: 1500\n");
  const std::string file = ::testing::TempDir() + "/gateway_136.yaml";
  std::ofstream(file) << cfg;
  test::ChildProcess gw(kGateway, {"--config", file, "--domain", std::to_string(domain)}, ::testing::TempDir() + "/gateway_136.log");
  Runtime client(test::clientOptions(domain));  // no arm: sees every arm, its samples are for any arm
  auto& requests = client.makeWriter<idl::TrialRequest>(topics::kTrialRequest, topics::kProfileTrial);
  auto& results = client.makeReader<idl::TrialResult>(topics::kTrialResult, topics::kProfileTrial);
  auto& commands = client.makeWriter<idl::CampaignCommand>(topics::kCampaignCommand, topics::kProfileCommand);
  ASSERT_TRUE(requests.waitForReaders(1, 20s)) << gw.output();
  ASSERT_TRUE(results.waitForWriters(1, 20s)) << gw.output();
  ASSERT_TRUE(commands.waitForReaders(1, 20s)) << gw.output();
  auto send = [&](unsigned long long id, unsigned long long campaign, const std::string& arm,
                  std::chrono::milliseconds wait) -> std::optional<idl::TrialResult> {
    idl::TrialRequest r = holdRequest(id);
    r.campaign_id(campaign);
    r.arm(arm);
    EXPECT_TRUE(requests.write(r));
    return results.takeIf([id](const idl::TrialResult& x) { return x.trial_id() == id; }, wait);
  };
  auto first = send(301, 11, "left", 20s);
  ASSERT_TRUE(first) << gw.output();
  EXPECT_EQ(first->status(), idl::TRIAL_COMPLETED) << first->reason();
  EXPECT_EQ(first->arm(), "left");
  EXPECT_EQ(first->campaign_id(), 11u);
  EXPECT_EQ(first->claim_refusal(), idl::CLAIM_REFUSAL_NONE);
  auto other = send(302, 22, "", 20s);
  ASSERT_TRUE(other) << gw.output();
  EXPECT_EQ(other->status(), idl::TRIAL_REJECTED);
  EXPECT_EQ(other->claim_refusal(), idl::CLAIM_REFUSAL_OTHER_CAMPAIGN);
  EXPECT_EQ(other->claimed_by(), 11u);
  auto none = send(303, 0, "left", 20s);
  ASSERT_TRUE(none) << gw.output();
  EXPECT_EQ(none->claim_refusal(), idl::CLAIM_REFUSAL_NO_CAMPAIGN);
  EXPECT_EQ(none->claimed_by(), 11u);
  // Another arm's request: no answer (this wait also lets campaign 11's lease run out).
  EXPECT_FALSE(send(304, 33, "right", 2500ms)) << gw.output();
  auto after = send(305, 22, "left", 20s);
  ASSERT_TRUE(after) << gw.output();
  EXPECT_EQ(after->status(), idl::TRIAL_COMPLETED) << after->reason();
  idl::CampaignCommand release;
  release.command_id(22);
  release.kind(idl::CAMPAIGN_RELEASE);
  release.issuer("test");
  ASSERT_TRUE(commands.write(release));
  std::optional<idl::TrialResult> free_again;
  for (unsigned long long id = 306; id < 320 && !(free_again && free_again->status() == idl::TRIAL_COMPLETED); ++id) {
    free_again = send(id, 0, "", 20s);  // the release may arrive after the first of these
    std::this_thread::sleep_for(50ms);
  }
  ASSERT_TRUE(free_again) << gw.output();
  EXPECT_EQ(free_again->status(), idl::TRIAL_COMPLETED) << free_again->reason();
  gw.signal(SIGTERM);
  EXPECT_EQ(gw.wait(20s), 0) << gw.output();
  const std::string log = gw.output();
  EXPECT_NE(log.find("msg=\"arm claimed\" campaign=11"), std::string::npos) << log;
  EXPECT_NE(log.find("msg=\"arm claimed\" campaign=22"), std::string::npos) << log;
  EXPECT_NE(log.find("msg=\"claim released\" campaign=22"), std::string::npos) << log;
  EXPECT_EQ(log.find("trial_id=304"), std::string::npos) << log;
}

TEST(GatewayService, SigintShutsDownCleanlyWithoutSharedMemoryLeft) {
  test::ChildProcess gw(kGateway, {"--config", gatewayConfig(), "--domain", "134"},
                        ::testing::TempDir() + "/gateway_134.log");
  std::set<std::string> theirs;
  {
    Runtime client(test::clientOptions(134));
    auto& results = client.makeReader<idl::TrialResult>(topics::kTrialResult, topics::kProfileTrial);
    ASSERT_TRUE(results.waitForWriters(1, 20s)) << gw.output();
    theirs = test::mappedShm(std::to_string(gw.pid()));  // the gateway's segments and ports
    EXPECT_FALSE(theirs.empty());
  }
  gw.signal(SIGINT);
  EXPECT_EQ(gw.wait(20s), 0) << gw.output();
  const auto leaked = test::stillThere(theirs);
  EXPECT_TRUE(leaked.empty()) << "left in /dev/shm: " << (leaked.empty() ? "" : leaked.front());
}

}  // namespace
}  // namespace undertow::dds
