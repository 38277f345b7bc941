// The operator CLI `undertow` against real services: `estop` stops a
// real-time trial into the safe hold, confirmed by the gateway (the gateway's
// own timestamps against the CLI's start and its first write: a "[ figure ]"
// line; target 250 ms from the CLI's start; asserted only below 2 s, a
// regression guard: before the participants announced themselves to a newcomer,
// discovery alone took up to 3 s); `status`, `list`, `echo`
// show a running campaign; `stop` pauses it with the arm in hold and
// `resume` continues it; `--arm` selects the arm; an e-stop goes through the
// e-stop agent when one listens and directly when the agent refuses it.
// Domains 224..225, 103, 105 and 106 (DDS domain ids end at 232).

#include <gtest/gtest.h>

#include <signal.h>

#include <chrono>
#include <cstdio>
#include <regex>
#include <string>

#include "child_process.hpp"
#include "dds_test_support.hpp"
#include "launch_run.hpp"
#include "trial_samples.hpp"
#include "undertow/dds_runtime/heartbeat.hpp"
#include "undertow/dds_runtime/runtime.hpp"
#include "undertow/dds_runtime/topics.hpp"

namespace undertow::dds {
namespace {

using namespace std::chrono_literals;
const std::string kCli = UNDERTOW_OPERATOR_EXE;

long long unixNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

long long field(const std::string& text, const std::string& key) {
  std::smatch m;
  if (!std::regex_search(text, m, std::regex(key + "=([0-9]+)"))) return -1;
  return std::stoll(m[1]);
}

/// Runs `undertow --domain D args...`; its output and exit code.
struct CliRun {
  int rc = -1;
  std::string out;
};
CliRun cli(int domain, const std::vector<std::string>& args, const std::string& dir, std::chrono::seconds timeout = 20s) {
  static int n = 0;
  std::vector<std::string> all{"--domain", std::to_string(domain)};
  all.insert(all.end(), args.begin(), args.end());
  test::ChildProcess p(kCli, all, dir + "/cli_" + std::to_string(++n) + ".log");
  CliRun r;
  r.rc = p.wait(timeout);
  r.out = p.output();
  return r;
}

TEST(OperatorCli, EstopStopsARealTimeTrialIntoTheSafeHold) {
  const int domain = 224;
  test::RealtimeGatewayBench bench(domain);
  test::ChildProcess& gw = bench.gw;
  auto& requests = bench.requests;
  auto& results = bench.results;
  const std::string dir = bench.dir.path();
  ASSERT_TRUE(bench.ready()) << gw.output();
  ASSERT_TRUE(bench.sendHold(401, 10000));  // 10 s: the e-stop comes long before its end
  std::this_thread::sleep_for(700ms);
  const long long started = unixNowNs();
  const CliRun estop = cli(domain, {"estop", "test e-stop"}, dir);
  EXPECT_EQ(estop.rc, 0) << estop.out;
  EXPECT_NE(estop.out.find("e-stop active on the gateway"), std::string::npos) << estop.out;
  auto stopped = results.takeIf([](const idl::TrialResult& x) { return x.trial_id() == 401; }, 20s);
  ASSERT_TRUE(stopped.has_value()) << gw.output();
  EXPECT_EQ(stopped->status(), idl::TRIAL_ABORTED);
  EXPECT_NE(stopped->reason().find("abort requested: e-stop"), std::string::npos) << stopped->reason();
  EXPECT_EQ(stopped->operator_hold(), idl::OPERATOR_HOLD_ESTOP);
  EXPECT_LT(stopped->samples_completed(), 9000u);
  const std::string log = gw.output();
  const long long hold = field(log, "hold_start_unix_ns");
  const long long written = field(estop.out, "first_write_unix_ns");
  ASSERT_GT(hold, 0) << log;
  ASSERT_GT(written, 0) << estop.out;
  const double from_start_ms = static_cast<double>(hold - started) * 1e-6;
  const double from_write_ms = static_cast<double>(hold - written) * 1e-6;
  std::printf("[ figure ] undertow estop: CLI start -> first hold command %.1f ms, first write -> hold %.1f ms (%s)\n",
              from_start_ms, from_write_ms,
              estop.out.substr(estop.out.find("participant_ms"), estop.out.find(')', estop.out.find("participant_ms")) -
                                                                     estop.out.find("participant_ms")).c_str());
  EXPECT_GT(from_write_ms, 0.0);
  EXPECT_LT(from_start_ms, 2000.0) << "a fresh CLI's discovery regressed (target 250 ms)";
  // Latched: the next trial is refused until a START (`undertow resume` sends it).
  ASSERT_TRUE(requests.write(test::holdRequest(402)));
  auto refused = results.takeIf([](const idl::TrialResult& x) { return x.trial_id() == 402; }, 20s);
  ASSERT_TRUE(refused.has_value());
  EXPECT_EQ(refused->status(), idl::TRIAL_REJECTED);
  EXPECT_NE(refused->reason().find("e-stop active"), std::string::npos) << refused->reason();
  EXPECT_EQ(refused->operator_hold(), idl::OPERATOR_HOLD_ESTOP);
}

/// `cli` with the entry pointed at the e-stop agent on `socket`.
CliRun cliWithAgent(const std::string& socket, int domain, const std::vector<std::string>& args, const std::string& dir) {
  ::setenv("UNDERTOW_ESTOP_AGENT", socket.c_str(), 1);
  CliRun r = cli(domain, args, dir);
  ::unsetenv("UNDERTOW_ESTOP_AGENT");
  return r;
}

// The e-stop agent (`undertow agent`): with its writer matched, `undertow
// estop` hands the e-stop to it (the line says "via agent", the gateway logs
// the agent's issuer) and the trial stops into the safe hold; an agent of
// another domain refuses, and the entry runs the direct path itself.
TEST(OperatorCli, EstopThroughTheAgentAndDirectWhenTheAgentRefuses) {
  const int domain = 105;
  test::RealtimeGatewayBench bench(domain);
  const std::string dir = bench.dir.path();
  ASSERT_TRUE(bench.ready()) << bench.gw.output();
  const std::string body = kCli.substr(0, kCli.rfind('/')) + "/undertow_operator";
  const std::string socket = dir + "/estop.sock", other = dir + "/other.sock";
  test::ChildProcess agent(body, {"--domain", std::to_string(domain), "agent", "--socket", socket}, dir + "/agent.log");
  test::ChildProcess wrong(body, {"--domain", "106", "agent", "--socket", other}, dir + "/other_agent.log");
  ASSERT_TRUE(agent.waitForOutput("readers matched: 1", 20s)) << agent.output();
  ASSERT_TRUE(wrong.waitForOutput("e-stops on", 20s)) << wrong.output();

  ASSERT_TRUE(bench.sendHold(601, 10000));
  std::this_thread::sleep_for(500ms);
  const CliRun via = cliWithAgent(socket, domain, {"estop", "through the agent"}, dir);
  EXPECT_EQ(via.rc, 0) << via.out;
  EXPECT_NE(via.out.find("e-stop active on the gateway (gateway@arm) via agent (first_write"), std::string::npos) << via.out;
  auto stopped = bench.results.takeIf([](const idl::TrialResult& x) { return x.trial_id() == 601; }, 20s);
  ASSERT_TRUE(stopped.has_value()) << bench.gw.output();
  EXPECT_EQ(stopped->status(), idl::TRIAL_ABORTED);
  EXPECT_EQ(stopped->operator_hold(), idl::OPERATOR_HOLD_ESTOP);
  EXPECT_NE(bench.gw.output().find("via agent"), std::string::npos) << bench.gw.output();
  const long long hold = field(bench.gw.output(), "hold_start_unix_ns"), written = field(via.out, "first_write_unix_ns");
  ASSERT_GT(hold, 0);
  ASSERT_GT(written, 0) << via.out;
  std::printf("[ figure ] undertow estop via the agent: first write -> hold %.1f ms\n", static_cast<double>(hold - written) * 1e-6);

  auto& commands = bench.client.makeWriter<idl::CampaignCommand>(topics::kCampaignCommand, topics::kProfileCommand);
  ASSERT_TRUE(commands.waitForReaders(1, 20s));
  idl::CampaignCommand start;
  start.kind(idl::CAMPAIGN_START);
  start.issuer("test");
  ASSERT_TRUE(commands.write(start));
  ASSERT_TRUE(bench.gw.waitForOutput("e-stop cleared", 10s)) << bench.gw.output();
  ASSERT_TRUE(bench.sendHold(602, 10000));
  std::this_thread::sleep_for(500ms);
  const CliRun direct = cliWithAgent(other, domain, {"estop", "agent refuses"}, dir);
  EXPECT_EQ(direct.rc, 0) << direct.out;
  EXPECT_NE(direct.out.find("this agent serves domain 106, not 105: the direct path"), std::string::npos) << direct.out;
  EXPECT_NE(direct.out.find("e-stop active on the gateway (gateway@arm) (first_write"), std::string::npos) << direct.out;
  auto again = bench.results.takeIf([](const idl::TrialResult& x) { return x.trial_id() == 602; }, 20s);
  ASSERT_TRUE(again.has_value()) << bench.gw.output();
  EXPECT_EQ(again->status(), idl::TRIAL_ABORTED);
  EXPECT_EQ(again->operator_hold(), idl::OPERATOR_HOLD_ESTOP);
  agent.signal(SIGTERM);
  EXPECT_EQ(agent.wait(10s), 0) << agent.output();
}

// --arm NAME: a command for another arm never reaches this arm's gateway (its
// runtime drops it: the trial runs on, the CLI sees no gateway of that arm and
// is not confirmed), status of another arm shows no gateway; the arm's own
// e-stop holds it and is confirmed by that gateway.
TEST(OperatorCli, ArmSelectsWhichGatewayAnEstopReaches) {
  const int domain = 103;
  test::RealtimeGatewayBench bench(domain, "left");
  const std::string dir = bench.dir.path();
  ASSERT_TRUE(bench.ready()) << bench.gw.output();
  const CliRun other_status = cli(domain, {"--arm", "right", "status"}, dir);
  EXPECT_EQ(other_status.rc, 0) << other_status.out;
  EXPECT_EQ(other_status.out.find("\ngateway "), std::string::npos) << other_status.out;
  const CliRun own_status = cli(domain, {"--arm", "left", "status"}, dir);
  EXPECT_NE(own_status.out.find("\ngateway       left "), std::string::npos) << own_status.out;
  EXPECT_EQ(cli(domain, {"--arm", "Left!", "status"}, dir).rc, 2);

  ASSERT_TRUE(bench.sendHold(501, 6000));
  std::this_thread::sleep_for(500ms);
  const CliRun wrong = cli(domain, {"--arm", "right", "--timeout", "1.5", "estop", "wrong arm"}, dir);
  EXPECT_EQ(wrong.rc, 1) << wrong.out;
  EXPECT_NE(wrong.out.find("not confirmed by a gateway (none seen)"), std::string::npos) << wrong.out;
  EXPECT_EQ(bench.gw.output().find("abort requested: e-stop"), std::string::npos) << bench.gw.output();
  const CliRun right = cli(domain, {"--arm", "left", "estop", "left arm"}, dir);
  EXPECT_EQ(right.rc, 0) << right.out;
  EXPECT_NE(right.out.find("e-stop active on the gateway (gateway@left)"), std::string::npos) << right.out;
  auto stopped = bench.results.takeIf([](const idl::TrialResult& x) { return x.trial_id() == 501; }, 20s);
  ASSERT_TRUE(stopped.has_value()) << bench.gw.output();
  EXPECT_EQ(stopped->status(), idl::TRIAL_ABORTED);
  EXPECT_EQ(stopped->operator_hold(), idl::OPERATOR_HOLD_ESTOP);
  EXPECT_LT(stopped->samples_completed(), 6000u);
}

TEST(OperatorCli, StatusEchoStopAndResumeOfARunningCampaign) {
  test::LaunchRun run("operator_cli", 225, 2, true, "", "realtime");
  const std::string dir = run.work;
  ASSERT_TRUE(run.waitFor([](const std::string& l) { return l.find("msg=\"trial started\"") != std::string::npos; }, 60s))
      << test::tail(run.log());
  const CliRun status = cli(run.domain, {"status"}, dir);
  EXPECT_EQ(status.rc, 0) << status.out;
  // Every service's line: its interface version (this build's) and activity.
  const std::string version = " v" + std::to_string(idl::UNDERTOW_INTERFACE_VERSION) + " ";
  for (const char* s : {"gateway", "learning", "synthesis", "planner", "supervisor"}) {
    const std::size_t at = status.out.find(std::string("\n") + s + " ");
    ASSERT_NE(at, std::string::npos) << s << "\n" << status.out;
    const std::string line = status.out.substr(at + 1, status.out.find('\n', at + 1) - at - 1);
    EXPECT_NE(line.find(version), std::string::npos) << line;
    const std::string activity = std::string(s) == "learning" || std::string(s) == "supervisor" ? " working " : "";
    if (!activity.empty()) {
      EXPECT_NE(line.find(activity), std::string::npos) << line;  // learning a motion, running the campaign
    }
  }
  EXPECT_NE(status.out.find("interface version(s) seen: " + std::to_string(idl::UNDERTOW_INTERFACE_VERSION) + " (this CLI"),
            std::string::npos) << status.out;
  EXPECT_NE(status.out.find(": stage learning"), std::string::npos) << status.out;
  EXPECT_NE(status.out.find("trial (gateway): "), std::string::npos) << status.out;
  const CliRun list = cli(run.domain, {"list"}, dir);
  EXPECT_NE(list.out.find("ut/campaign_command"), std::string::npos) << list.out;
  const CliRun states = cli(run.domain, {"echo", "joint_state", "--count", "2"}, dir);
  EXPECT_EQ(states.rc, 0) << states.out;
  EXPECT_EQ(test::count(states.out, "gateway seq="), 2u) << states.out;
  const CliRun report = cli(run.domain, {"echo", "report", "--count", "1"}, dir);
  EXPECT_NE(report.out.find("state=learning"), std::string::npos) << report.out;

  // stop: the arm holds, the campaign pauses; resume: it continues.
  const std::size_t started_before = test::count(run.log(), "msg=\"trial started\"");
  const CliRun stop = cli(run.domain, {"stop", "test stop"}, dir);
  EXPECT_EQ(stop.rc, 0) << stop.out;
  ASSERT_TRUE(run.waitFor([](const std::string& l) { return l.find("campaign paused by an operator") != std::string::npos; }, 10s))
      << test::tail(run.log());
  // The gateway takes the stop: it aborts the running trial into the safe hold,
  // or, when the stop falls between two trials, refuses the next one.
  auto gatewayStopLine = [](const std::string& l) {
    const std::size_t at = l.find("service=gateway level=warn msg=\"campaign stop\"");
    return at == std::string::npos ? std::string() : l.substr(at, l.find('\n', at) - at);
  };
  ASSERT_TRUE(run.waitFor([&](const std::string& l) { return !gatewayStopLine(l).empty(); }, 10s)) << test::tail(run.log());
  if (gatewayStopLine(run.log()).find("trial_running=true") != std::string::npos) {
    ASSERT_TRUE(run.waitFor([](const std::string& l) { return l.find("abort requested: campaign stop") != std::string::npos; }, 10s))
        << test::tail(run.log());
  }
  std::this_thread::sleep_for(1500ms);
  const std::size_t started_paused = test::count(run.log(), "msg=\"trial started\"");
  EXPECT_LE(started_paused, started_before + 1) << "no trial starts while stopped";
  const CliRun paused = cli(run.domain, {"status"}, dir);
  EXPECT_NE(paused.out.find(": stage stopped"), std::string::npos) << paused.out;
  const CliRun resume = cli(run.domain, {"resume"}, dir);
  EXPECT_EQ(resume.rc, 0) << resume.out;
  ASSERT_TRUE(run.waitFor([](const std::string& l) { return l.find("campaign resumed by an operator") != std::string::npos; }, 10s))
      << test::tail(run.log());
  ASSERT_TRUE(run.waitFor([&](const std::string& l) { return test::count(l, "msg=\"trial started\"") > started_paused; }, 20s))
      << test::tail(run.log());
  run.launcher->signal(SIGTERM);
  EXPECT_EQ(run.wait(30s), 3) << test::tail(run.log());
}

}  // namespace
}  // namespace undertow::dds
