// DDS-Security on one host, localhost-only participants, domains
// 150..159. The PKIs come from the fixture make_test_pki.sh (UNDERTOW_TEST_PKI):
// pki/ (the deployment's test PKI), rogue/ (another CA), bad/ (expired and
// not-yet-valid certificates, a lax governance).
//
//   - config: dds.security keys and env overrides -> the six files
//   - start-up: every bad file makes a service exit with code 2 naming the file
//   - access: participants without a certificate or with one from another CA
//     match nothing, read nothing, and the gateway never runs their requests;
//     an authenticated participant without publish permission on
//     ut/trial_request is refused by its own access control, and with a
//     governance that switches that check off the gateway still never matches
//     it (nor runs its request)
//   - operator: the CLI's e-stop with the "operator" identity holds a trial;
//     the "monitor" identity may watch, its e-stop is refused by its permissions
//   - campaign: security on gives bit-identical learned patterns and plan

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include "child_process.hpp"
#include "dds_test_support.hpp"
#include "launch_run.hpp"
#include "undertow/dds_runtime/heartbeat.hpp"
#include "trial_samples.hpp"
#include "undertow/config/node.hpp"
#include "undertow/dds_runtime/runtime.hpp"
#include "undertow/dds_runtime/security.hpp"
#include "undertow/dds_runtime/service.hpp"
#include "undertow/dds_runtime/topics.hpp"

namespace undertow::dds {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

const std::string kBin = UNDERTOW_SERVICES_BIN_DIR;
std::string pkiRoot() { return UNDERTOW_TEST_PKI; }
std::string pki() { return pkiRoot() + "/pki"; }
std::string exe(const std::string& name) { return kBin + "/" + name + "/undertow_" + name; }
std::string config(const std::string& name) { return test::sourceDir() + "/config/services/" + name + ".yaml"; }

/// Sets an environment variable for this scope (children inherit it).
class ScopedEnv {
 public:
  ScopedEnv(const char* name, const std::string& value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old;
    ::setenv(name, value.c_str(), 1);
  }
  ~ScopedEnv() {
    if (old_) ::setenv(name_, old_->c_str(), 1);
    else ::unsetenv(name_);
  }

 private:
  const char* name_;
  std::optional<std::string> old_;
};

RuntimeOptions opts(const std::string& name, int domain, SecurityOptions security = {}) {
  RuntimeOptions o;
  o.service = name;
  o.domain_id = domain;
  o.qos_file = test::qosFile();
  o.security = std::move(security);
  return o;
}

using test::constant;
idl::TrialRequest holdRequest(unsigned long long id) { return test::holdRequest(id, "security test"); }

bool waitForText(const test::ChildProcess& p, const std::string& text, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (p.output().find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(20ms);
  }
  return false;
}

// ------------------------------------------------------------------ config

TEST(SecurityConfig, KeysAndEnvironmentSelectTheSixFiles) {
  ::unsetenv("UNDERTOW_DDS_SECURITY_DIR");
  ::unsetenv("UNDERTOW_DDS_SECURITY");
  const std::string dir = (fs::path(::testing::TempDir()) / "sec_cfg").lexically_normal().string();
  fs::create_directories(dir);
  const std::string yaml = dir + "/svc.yaml";
  {
    std::ofstream(yaml) << "dds:\n  qos_file: q.xml\n  security:\n    enabled: true\n    dir: pki\n"
                           "    permissions: special.p7s\n";
  }
  CommandLine cli;
  const auto root = config::Node::loadFile(yaml);
  RuntimeOptions o = runtimeOptions("planner", readDdsSettings(root, cli));
  EXPECT_TRUE(o.security.enabled);
  EXPECT_EQ(o.security.certificate, (fs::path(dir) / "pki" / "planner_cert.pem").string());
  EXPECT_EQ(o.security.private_key, (fs::path(dir) / "pki" / "planner_key.pem").string());
  EXPECT_EQ(o.security.governance, (fs::path(dir) / "pki" / "governance.p7s").string());
  EXPECT_EQ(o.security.permissions, (fs::path(dir) / "special.p7s").string());

  {  // the deployment's directory replaces every file; "off" wins
    ScopedEnv env("UNDERTOW_DDS_SECURITY_DIR", "/etc/ut/pki");
    o = runtimeOptions("gateway", readDdsSettings(root, cli));
    EXPECT_EQ(o.security.permissions, "/etc/ut/pki/gateway_permissions.p7s");
    EXPECT_EQ(o.security.identity_ca, "/etc/ut/pki/identity_ca.pem");
    ScopedEnv off("UNDERTOW_DDS_SECURITY", "off");
    EXPECT_FALSE(runtimeOptions("gateway", readDdsSettings(root, cli)).security.enabled);
  }
  {
    ScopedEnv bad("UNDERTOW_DDS_SECURITY", "maybe");
    EXPECT_THROW(readDdsSettings(root, cli), config::ConfigError);
  }
  {  // enabled without dir: every file is required, the error names the key
    const auto nodir = config::Node::loadString("dds:\n  qos_file: q.xml\n  security:\n    enabled: true\n"
                                                "    certificate: c.pem\n", "nodir.yaml");
    try {
      readDdsSettings(nodir, cli);
      ADD_FAILURE() << "no error";
    } catch (const config::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("identity_ca"), std::string::npos) << e.what();
    }
  }
  {  // off by default (the local demo's YAMLs have no security section)
    const auto plain = config::Node::loadFile(config("planner"));
    EXPECT_FALSE(runtimeOptions("planner", readDdsSettings(plain, cli)).security.enabled);
  }
}

TEST(SecurityConfig, TheTestPkiValidatesForEveryIdentity) {
  for (const char* id : {"gateway", "learning", "synthesis", "planner", "supervisor", "monitor"}) {
    EXPECT_NO_THROW(validateSecurityFiles(securityFromDir(pki(), id), 150)) << id;
  }
  EXPECT_EQ(certificateSubject(pki() + "/gateway_cert.pem"), "CN=gateway,O=undertow");
}

// ---------------------------------------------------------------- start-up

TEST(SecurityStartup, BadFilesMakeTheServiceExitWithCode2NamingTheFile) {
  ScopedEnv metrics("UNDERTOW_METRICS_PORT_BASE", "0");
  const std::string root = ::testing::TempDir() + "/sec_startup";
  fs::remove_all(root);
  struct Case {
    std::string name, bad_file, expect;
    std::function<void(const std::string& dir)> damage;
  };
  const std::string bad = pkiRoot() + "/bad", rogue = pkiRoot() + "/rogue";
  auto put = [](const std::string& from, const std::string& to) {
    fs::copy_file(from, to, fs::copy_options::overwrite_existing);
  };
  const std::vector<Case> cases{
      {"missing", "planner_cert.pem", "not found", [](const std::string& d) { fs::remove(d + "/planner_cert.pem"); }},
      {"expired", "planner_cert.pem", "expired",
       [&](const std::string& d) { put(bad + "/planner_expired_cert.pem", d + "/planner_cert.pem"); }},
      {"future", "planner_cert.pem", "not yet valid",
       [&](const std::string& d) { put(bad + "/planner_future_cert.pem", d + "/planner_cert.pem"); }},
      {"other_ca", "planner_cert.pem", "not signed by identity CA",
       [&](const std::string& d) {
         put(rogue + "/planner_cert.pem", d + "/planner_cert.pem");
         put(rogue + "/planner_key.pem", d + "/planner_key.pem");
       }},
      {"wrong_key", "planner_key.pem", "does not match",
       [&](const std::string& d) { put(pki() + "/gateway_key.pem", d + "/planner_key.pem"); }},
      {"unsigned_governance", "governance.p7s", "not an S/MIME signed document",
       [&](const std::string& d) { put(pki() + "/governance.xml", d + "/governance.p7s"); }},
      {"governance_other_ca", "governance.p7s", "does not verify",
       [&](const std::string& d) { put(rogue + "/governance.p7s", d + "/governance.p7s"); }},
      {"permissions_of_another", "planner_permissions.p7s", "no grant for the subject 'CN=planner,O=undertow'",
       [&](const std::string& d) { put(pki() + "/gateway_permissions.p7s", d + "/planner_permissions.p7s"); }},
  };
  for (const auto& c : cases) {
    const std::string dir = root + "/" + c.name;
    fs::create_directories(dir);
    for (const auto& e : fs::directory_iterator(pki())) fs::copy_file(e.path(), dir + "/" + e.path().filename().string());
    c.damage(dir);
    ScopedEnv env("UNDERTOW_DDS_SECURITY_DIR", dir);
    test::ChildProcess p(exe("planner"), {"--config", config("planner"), "--domain", "150"}, root + "/" + c.name + ".log");
    const int rc = p.wait(30s);
    const std::string out = p.output();
    EXPECT_EQ(rc, 2) << c.name << "\n" << out;
    EXPECT_NE(out.find(dir + "/" + c.bad_file), std::string::npos) << c.name << ": file not named\n" << out;
    EXPECT_NE(out.find(c.expect), std::string::npos) << c.name << ": expected '" << c.expect << "'\n" << out;
  }
  ScopedEnv env("UNDERTOW_DDS_SECURITY_DIR", pki());
  {  // the tether profile as it is (maxMessageSize 1400): the handshake cannot fit
    const std::string tether = UNDERTOW_TEST_TETHER_FILE;
    ScopedEnv file("UNDERTOW_DDS_PARTICIPANT_FILE", tether);
    ScopedEnv profile("UNDERTOW_DDS_PARTICIPANT_PROFILE", "tether_vehicle");
    test::ChildProcess p(exe("planner"), {"--config", config("planner"), "--domain", "150"}, root + "/tether.log");
    EXPECT_EQ(p.wait(30s), 2) << p.output();
    EXPECT_NE(p.output().find(tether), std::string::npos) << p.output();
    EXPECT_NE(p.output().find("maxMessageSize 1400 B"), std::string::npos) << p.output();
  }
  // Control: the undamaged PKI starts (and stops cleanly on SIGTERM).
  test::ChildProcess p(exe("planner"), {"--config", config("planner"), "--domain", "150"}, root + "/good.log");
  EXPECT_TRUE(waitForText(p, "security=on", 20s)) << p.output();
  std::this_thread::sleep_for(1500ms);
  p.signal(SIGTERM);
  EXPECT_EQ(p.wait(15s), 0) << p.output();
}

TEST(SecurityStartup, LauncherProfileKeySwitchesSecurityOnAndNoSecurityOff) {
  ScopedEnv metrics("UNDERTOW_METRICS_PORT_BASE", "0");
  ::unsetenv("UNDERTOW_DDS_SECURITY_DIR");
  ::unsetenv("UNDERTOW_DDS_SECURITY");
  const std::string dir = (fs::path(::testing::TempDir()) / "sec_launch").lexically_normal().string();
  fs::create_directories(dir);
  const std::string profile = dir + "/profile.yaml";
  std::ofstream(profile) << "deployment: test\nwait_for: planner\nsecurity_dir: missing_pki\nservices:\n"
                            "  - {name: planner, config: " << config("planner") << "}\n";
  const std::string launch = kBin + "/launcher/undertow_launch";
  {  // the profile's directory is used (and a missing one is named)
    test::ChildProcess p(launch, {"--profile", profile, "--domain", "155"}, dir + "/missing.log");
    EXPECT_EQ(p.wait(30s), 2) << p.output();
    EXPECT_NE(p.output().find(dir + "/missing_pki/identity_ca.pem"), std::string::npos) << p.output();
  }
  {  // --security-dir wins over the profile's directory
    test::ChildProcess p(launch, {"--profile", profile, "--domain", "155", "--security-dir", pki()}, dir + "/good.log");
    EXPECT_TRUE(waitForText(p, "security=on", 20s)) << p.output();
    p.signal(SIGTERM);
    EXPECT_EQ(p.wait(20s), 0) << p.output();
  }
  {  // --no-security wins over both
    test::ChildProcess p(launch, {"--profile", profile, "--domain", "155", "--no-security"}, dir + "/off.log");
    EXPECT_TRUE(waitForText(p, "security=off", 20s)) << p.output();
    p.signal(SIGTERM);
    EXPECT_EQ(p.wait(20s), 0) << p.output();
  }
}

// ------------------------------------------------------------------ access

struct Intruder {
  std::unique_ptr<Runtime> rt;
  Reader<idl::JointState>* state = nullptr;
  Reader<idl::Heartbeat>* heartbeat = nullptr;
  Reader<idl::TrialResult>* results = nullptr;
  Writer<idl::TrialRequest>* requests = nullptr;
  explicit Intruder(RuntimeOptions o) : rt(std::make_unique<Runtime>(std::move(o))) {
    state = &rt->makeReader<idl::JointState>(topics::kJointState, topics::kProfileState);
    heartbeat = &rt->makeReader<idl::Heartbeat>(topics::kHeartbeat, topics::kProfileHeartbeat);
    results = &rt->makeReader<idl::TrialResult>(topics::kTrialResult, topics::kProfileTrial);
    requests = &rt->makeWriter<idl::TrialRequest>(topics::kTrialRequest, topics::kProfileTrial);
  }
};

TEST(SecurityAccess, ParticipantsWithoutCertificateOrFromAnotherCaSeeAndCommandNothing) {
  ScopedEnv metrics("UNDERTOW_METRICS_PORT_BASE", "0");
  const int domain = 151;
  const std::string log = ::testing::TempDir() + "/sec_gateway_151.log";
  std::unique_ptr<test::ChildProcess> gw;
  {
    ScopedEnv env("UNDERTOW_DDS_SECURITY_DIR", pki());
    gw = std::make_unique<test::ChildProcess>(exe("gateway"),
                                              std::vector<std::string>{"--config", config("gateway"), "--domain",
                                                                       std::to_string(domain)},
                                              log);
  }
  Intruder plain(opts("intruder_plain", domain));
  Intruder rogue(opts("intruder", domain, securityFromDir(pkiRoot() + "/rogue", "intruder")));

  // The trusted side: a monitor (reads state and results) and the learning identity.
  Runtime monitor(opts("monitor", domain, securityFromDir(pki(), "monitor")));
  std::atomic<int> states{0};
  monitor.makeReader<idl::JointState>(topics::kJointState, topics::kProfileState, {},
                                      [&](const idl::JointState&) { states++; });
  auto& seen_results = monitor.makeReader<idl::TrialResult>(topics::kTrialResult, topics::kProfileTrial);
  Runtime learning(opts("learning", domain, securityFromDir(pki(), "learning")));
  auto& requests = learning.makeWriter<idl::TrialRequest>(topics::kTrialRequest, topics::kProfileTrial);
  ASSERT_TRUE(requests.waitForReaders(1, 30s)) << gw->output();

  // The intruders keep trying for 4 s while the gateway publishes joint state
  // (every 100 ms) and heartbeats (every 200 ms).
  for (int i = 0; i < 20; ++i) {
    plain.requests->write(holdRequest(901));
    rogue.requests->write(holdRequest(902));
    std::this_thread::sleep_for(200ms);
  }
  // Control: the trusted requester's trial runs and the monitor sees its result.
  ASSERT_TRUE(requests.write(holdRequest(900)));
  auto ok = seen_results.takeIf([](const idl::TrialResult& r) { return r.trial_id() == 900; }, 30s);
  ASSERT_TRUE(ok.has_value()) << gw->output();
  EXPECT_EQ(ok->status(), idl::TRIAL_COMPLETED) << ok->reason();
  EXPECT_GT(states.load(), 10) << "the trusted monitor must read joint state";

  for (Intruder* in : {&plain, &rogue}) {
    const std::string who = in == &plain ? "no certificate" : "another CA";
    EXPECT_EQ(in->state->matchedWriters(), 0) << who;
    EXPECT_EQ(in->heartbeat->matchedWriters(), 0) << who;
    EXPECT_EQ(in->results->matchedWriters(), 0) << who;
    EXPECT_EQ(in->requests->matchedReaders(), 0) << who;
    EXPECT_EQ(in->state->counters().received.load(), 0u) << who;
    EXPECT_EQ(in->heartbeat->counters().received.load(), 0u) << who;
    EXPECT_EQ(in->results->counters().received.load(), 0u) << who;
  }
  EXPECT_TRUE(waitForText(*gw, "msg=\"trial done\" trial_id=900", 10s)) << gw->output();
  const std::string out = gw->output();
  EXPECT_EQ(out.find("trial_id=901"), std::string::npos) << out;
  EXPECT_EQ(out.find("trial_id=902"), std::string::npos) << out;
  EXPECT_FALSE(seen_results.takeIf([](const idl::TrialResult& r) { return r.trial_id() != 900; }, 0ms).has_value());
  gw->signal(SIGTERM);
  EXPECT_EQ(gw->wait(15s), 0) << gw->output();
  EXPECT_NE(gw->output().find("msg=\"gateway stopping\" trials=1"), std::string::npos) << gw->output();
}

TEST(SecurityAccess, AuthenticatedParticipantWithoutPublishPermissionIsDenied) {
  ScopedEnv metrics("UNDERTOW_METRICS_PORT_BASE", "0");
  const int domain = 152;
  std::unique_ptr<test::ChildProcess> gw;
  {
    ScopedEnv env("UNDERTOW_DDS_SECURITY_DIR", pki());
    gw = std::make_unique<test::ChildProcess>(exe("gateway"),
                                              std::vector<std::string>{"--config", config("gateway"), "--domain",
                                                                       std::to_string(domain)},
                                              ::testing::TempDir() + "/sec_gateway_152.log");
  }
  // The monitor is authenticated (it reads the gateway's joint state) but its
  // permissions do not grant ut/trial_request: its own access control refuses the writer.
  Runtime monitor(opts("monitor", domain, securityFromDir(pki(), "monitor")));
  auto& states = monitor.makeReader<idl::JointState>(topics::kJointState, topics::kProfileState);
  auto& seen_results = monitor.makeReader<idl::TrialResult>(topics::kTrialResult, topics::kProfileTrial);
  ASSERT_TRUE(states.take(30s).has_value()) << "the monitor must be authenticated\n" << gw->output();
  EXPECT_THROW(monitor.makeWriter<idl::TrialRequest>(topics::kTrialRequest, topics::kProfileTrial), std::runtime_error);

  // The same identity with a governance (validly signed) that switches its own
  // write check off: it gets a writer, but the gateway, which applies its own
  // governance, never matches it.
  SecurityOptions lax = securityFromDir(pki(), "monitor");
  lax.governance = pkiRoot() + "/bad/governance_lax.p7s";
  Runtime rogue_monitor(opts("monitor", domain, lax));
  auto& denied = rogue_monitor.makeWriter<idl::TrialRequest>(topics::kTrialRequest, topics::kProfileTrial);
  // Control: the learning identity (granted) is matched and its trial runs.
  Runtime learning(opts("learning", domain, securityFromDir(pki(), "learning")));
  auto& allowed = learning.makeWriter<idl::TrialRequest>(topics::kTrialRequest, topics::kProfileTrial);
  ASSERT_TRUE(allowed.waitForReaders(1, 30s)) << gw->output();
  for (int i = 0; i < 10; ++i) {
    denied.write(holdRequest(911));
    std::this_thread::sleep_for(200ms);
  }
  ASSERT_TRUE(allowed.write(holdRequest(910)));
  auto ok = seen_results.takeIf([](const idl::TrialResult& r) { return r.trial_id() == 910; }, 30s);
  ASSERT_TRUE(ok.has_value()) << gw->output();
  EXPECT_EQ(ok->status(), idl::TRIAL_COMPLETED);
  EXPECT_EQ(denied.matchedReaders(), 0);
  EXPECT_TRUE(waitForText(*gw, "msg=\"trial done\" trial_id=910", 10s)) << gw->output();
  const std::string out = gw->output();
  EXPECT_EQ(out.find("trial_id=911"), std::string::npos) << out;
  EXPECT_FALSE(seen_results.takeIf([](const idl::TrialResult& r) { return r.trial_id() == 911; }, 0ms).has_value());
  gw->signal(SIGTERM);
  EXPECT_EQ(gw->wait(15s), 0) << gw->output();
  EXPECT_NE(gw->output().find("msg=\"gateway stopping\" trials=1"), std::string::npos) << gw->output();
}

// The operator CLI with DDS-Security (domain 156): `undertow estop` with the
// PKI's "operator" identity stops a real-time trial into the safe hold and the
// gateway confirms it (a "[ figure ]" line: CLI start -> first hold command);
// the read-only "monitor" identity sees the gateway (`status`) but its
// permissions refuse it the ut/campaign_command writer: its e-stop is refused
// and the trial runs on.
TEST(SecurityAccess, OperatorIdentityEstopsATrialAndAMonitorIdentityIsRefused) {
  ScopedEnv metrics("UNDERTOW_METRICS_PORT_BASE", "0");
  const int domain = 156;
  const std::string dir = ::testing::TempDir() + "/sec_operator_156";
  fs::create_directories(dir);
  std::unique_ptr<test::ChildProcess> gw;
  {
    ScopedEnv env("UNDERTOW_DDS_SECURITY_DIR", pki());
    gw = std::make_unique<test::ChildProcess>(exe("gateway"),
                                              std::vector<std::string>{"--config", test::realtimeGateway(dir), "--domain",
                                                                       std::to_string(domain)},
                                              dir + "/gateway.log");
  }
  Runtime learning(opts("learning", domain, securityFromDir(pki(), "learning")));
  auto& requests = learning.makeWriter<idl::TrialRequest>(topics::kTrialRequest, topics::kProfileTrial);
  auto& results = learning.makeReader<idl::TrialResult>(topics::kTrialResult, topics::kProfileTrial);
  HeartbeatPublisher beats(learning, "learning", 50ms);
  beats.setState(idl::HEALTH_OK, idl::ACTIVITY_IDLE, "security test");
  ASSERT_TRUE(requests.waitForReaders(1, 30s)) << gw->output();
  std::this_thread::sleep_for(300ms);
  auto cli = [&](const std::vector<std::string>& args, const std::string& name) {
    std::vector<std::string> all{"--domain", std::to_string(domain), "--security-dir", pki()};
    all.insert(all.end(), args.begin(), args.end());
    test::ChildProcess p(UNDERTOW_OPERATOR_EXE, all, dir + "/" + name + ".log");
    const int rc = p.wait(30s);
    return std::make_pair(rc, p.output());
  };
  // --timeout 3: status listens until no new service appeared for 3 s (default 1 s); on a
  // loaded host the gateway's secure handshake finished > 1 s after learning's (CI, load ~6).
  const auto [status_rc, status] = cli({"--identity", "monitor", "--timeout", "3", "status"}, "monitor_status");
  EXPECT_EQ(status_rc, 0) << status;
  EXPECT_NE(status.find("\ngateway "), std::string::npos) << "the monitor is authenticated and reads heartbeats\n" << status;

  idl::TrialRequest hold = holdRequest(601);
  hold.reference_q_rad(constant(3, 10000, {0.0, 0.3, -0.5}));
  hold.reference_qd_rad_s(constant(3, 10000, {0, 0, 0}));
  hold.feedforward_A(constant(3, 10000, {0, 0, 0}));
  ASSERT_TRUE(requests.write(hold));
  ASSERT_TRUE(waitForText(*gw, "trial_id=601", 10s)) << gw->output();
  const auto [refused_rc, refused] = cli({"--identity", "monitor", "--timeout", "2", "estop", "not allowed"}, "monitor_estop");
  EXPECT_EQ(refused_rc, 1) << refused;
  EXPECT_NE(refused.find("refused: this participant may not publish ut/campaign_command (its DDS-Security permissions"),
            std::string::npos) << refused;
  EXPECT_EQ(gw->output().find("abort requested: e-stop"), std::string::npos) << gw->output();

  const long long started = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                std::chrono::system_clock::now().time_since_epoch()).count();
  const auto [estop_rc, estop] = cli({"estop", "operator e-stop"}, "operator_estop");
  EXPECT_EQ(estop_rc, 0) << estop;
  EXPECT_NE(estop.find("e-stop active on the gateway"), std::string::npos) << estop;
  auto stopped = results.takeIf([](const idl::TrialResult& r) { return r.trial_id() == 601; }, 20s);
  ASSERT_TRUE(stopped.has_value()) << gw->output();
  EXPECT_EQ(stopped->status(), idl::TRIAL_ABORTED);
  EXPECT_EQ(stopped->operator_hold(), idl::OPERATOR_HOLD_ESTOP);
  EXPECT_LT(stopped->samples_completed(), 9000u);
  std::smatch m;
  const std::string log = gw->output();
  ASSERT_TRUE(std::regex_search(log, m, std::regex("hold_start_unix_ns=([0-9]+)"))) << log;
  const double from_start_ms = static_cast<double>(std::stoll(m[1]) - started) * 1e-6;
  const std::size_t at = estop.find("participant_ms");
  std::printf("[ figure ] secure undertow estop (identity operator): CLI start -> first hold command %.1f ms (%s)\n",
              from_start_ms, at == std::string::npos ? "" : estop.substr(at, estop.find(')', at) - at).c_str());
  EXPECT_LT(from_start_ms, 4000.0) << "a fresh secure CLI's discovery and handshake regressed";
  gw->signal(SIGTERM);
  EXPECT_EQ(gw->wait(15s), 0) << gw->output();
}

// ---------------------------------------------------------------- campaign

struct CampaignRun {
  int rc = -1;
  std::map<std::string, idl::LearnedPattern> patterns;
  std::optional<idl::Plan> plan;
  std::string report;
  double wall_s = 0;
};

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

CampaignRun runCampaign(int domain, bool secure) {
  CampaignRun run;
  const std::string work = ::testing::TempDir() + "/sec_campaign_" + std::to_string(domain);
  fs::remove_all(work);
  fs::create_directories(work);
  // Observer: the supervisor's identity may read patterns and plans.
  Runtime observer(opts("observer", domain, secure ? securityFromDir(pki(), "supervisor") : SecurityOptions{}));
  auto& patterns = observer.makeReader<idl::LearnedPattern>(topics::kLearnedPattern, topics::kProfileLatched);
  auto& plans = observer.makeReader<idl::Plan>(topics::kPlan, topics::kProfileLatched);
  ScopedEnv metrics("UNDERTOW_METRICS_PORT_BASE", "0");
  std::vector<std::string> args{"--profile", test::sourceDir() + "/deploy/local.yaml", "--domain",
                                std::to_string(domain), "--out", work + "/out"};
  if (secure) {
    args.push_back("--security-dir");
    args.push_back(pki());
  }
  const auto t0 = std::chrono::steady_clock::now();
  test::ChildProcess launcher(kBin + "/launcher/undertow_launch", args, work + "/launch.log");
  run.rc = launcher.wait(150s);
  run.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (run.rc != 0) {
    const std::string log = launcher.output();
    ADD_FAILURE() << "campaign on domain " << domain << " rc " << run.rc << "\n"
                  << log.substr(log.size() > 6000 ? log.size() - 6000 : 0);
  }
  while (auto p = patterns.take(0ms)) run.patterns[p->motion_id()] = *p;
  while (auto p = plans.take(0ms)) run.plan = *p;
  run.report = readFile(work + "/out/report.json");
  return run;
}

bool sameBits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

std::string jsonField(const std::string& json, const std::string& key) {
  const auto at = json.find("\"" + key + "\": ");
  if (at == std::string::npos) return "";
  return json.substr(at, json.find('\n', at) - at);  // the whole line
}

TEST(SecurityCampaign, SecureCampaignGivesBitIdenticalResults) {
  const CampaignRun plain = runCampaign(153, false);
  const CampaignRun secure = runCampaign(154, true);
  ASSERT_EQ(plain.rc, 0);
  ASSERT_EQ(secure.rc, 0);
  EXPECT_NE(secure.report.find("\"ok\": true"), std::string::npos);
  ASSERT_EQ(plain.patterns.size(), 4u);
  ASSERT_EQ(secure.patterns.size(), 4u);
  for (const auto& [motion, p] : plain.patterns) {
    const auto& s = secure.patterns.at(motion);
    EXPECT_EQ(p.motion_id(), s.motion_id());
    EXPECT_TRUE(sameBits(p.pattern_A().data(), s.pattern_A().data())) << "learned pattern " << p.motion_id();
    EXPECT_TRUE(sameBits(p.learning_curve_rms_mm(), s.learning_curve_rms_mm())) << p.motion_id();
  }
  ASSERT_TRUE(plain.plan && secure.plan);
  EXPECT_TRUE(sameBits({plain.plan->t_opt_s()}, {secure.plan->t_opt_s()}))
      << plain.plan->t_opt_s() << " vs " << secure.plan->t_opt_s();
  EXPECT_TRUE(sameBits(plain.plan->lambda_opt(), secure.plan->lambda_opt()));
  EXPECT_TRUE(sameBits(plain.plan->u_opt_A().data(), secure.plan->u_opt_A().data()));
  for (const char* key : {"T_opt_s", "T_star_s", "ilc_rms_mm", "tracking_rms_mm", "peak_current_ratio", "trials"}) {
    EXPECT_EQ(jsonField(plain.report, key), jsonField(secure.report, key)) << key;
  }
  std::cout << "[ security ] plain " << jsonField(plain.report, "campaign_wall_s") << ", secure "
            << jsonField(secure.report, "campaign_wall_s") << "; launcher run plain " << plain.wall_s << " s secure "
            << secure.wall_s << " s\n";
}

}  // namespace
}  // namespace undertow::dds
