// Operations figures against a real-time gateway process (not a test: prints
// figures, asserts nothing; docs/operations.md 1b and the README's benchmark
// table quote them).
//
//   bench_ops estop  [--runs N] [--security-dir PKI] [--domain D] [--cli PATH] [--cli-wrapper "chrt -f 80"]
//                    [--dds-priority P] [--chrt P] [--agent 1] [--busy N]
//     N times: a 10 s hold trial, 0.7 s later a fresh `undertow estop`; per
//     run the phases on one clock (CLOCK_REALTIME, both processes on this
//     host; the discovery, authentication and match events from both sides'
//     UNDERTOW_DDS_TRACE lines, runtime.hpp): spawn -> the CLI's main() -> its
//     participant ready -> each side discovered the other -> each side
//     authenticated the other (DDS-Security) -> the gateway's command reader
//     matched the CLI's writer, and the CLI's writer it -> first write -> the
//     gateway took the e-stop (its abort signal) -> its first hold command
//     (hold_start_unix_ns) -> the CLI saw it confirmed; which side sent the
//     authentication request (PKI-DH: the smaller GUID prefix); then the
//     medians and the worst. A START clears the e-stop before the next run.
//     --cli PATH: another CLI executable (the body
//     services/operator/undertow_operator alone: no e-stop priority).
//     --dds-priority P: the gateway's DDS threads at SCHED_FIFO P
//     (dds.thread_priority, as deploy/vehicle.yaml sets it); --chrt P as below.
//     --agent 1: through an e-stop agent (`undertow agent`, operator_core.hpp)
//     started before the runs (the CLI's PKI by environment, so that the entry
//     uses the agent). --busy N: N spinning processes of this bench's own
//     while it measures (load in the same session as the gateway and the CLI).
//   bench_ops jitter [--trials N] [--rates 0,0,50] [--hold-s S] [--priority P] [--chrt P] [--lock-memory 1]
//                    [--domain D] [--busy N]
//     For each entry of --rates (joint state during trials [Hz],
//     gateway_service.joint_state_rate_hz) a gateway process (domains D, D + 1,
//     ...), N rounds of one S-second hold on every gateway, one trial at a
//     time, round k starting with gateway k mod G. Per trial (the gateway's
//     "trial done" line): the 1 ms loop's wake-up lateness median / p99 / max,
//     the control thread's work per period (median / p99: wake-up to the end
//     of the hand-off) and the hand-off itself (the progress store the
//     joint-state thread reads; TrialResult::median_handoff_s). Then per
//     gateway the medians, and for every gateway against gateway 0 the
//     geometric mean of the paired per-round ratios with a 95 % bootstrap
//     interval and the verdict for "within 5 %" (met: the interval inside
//     0.95..1.05; missed: wholly above 1.05; lower: wholly below 0.95; else
//     not resolved). A repeated
//     rate (0,0,50) is the null comparison: the interval the method gives
//     between two identical gateways is its resolution on this host.
//     --priority P: the gateway core's realtime_priority (SCHED_FIFO of the
//     loop thread only); --chrt P: the whole gateway process under `chrt -f P`
//     (every thread).
//
// With --security-dir both the gateway (identity gateway) and this client
// (identity supervisor: trial requests, the START) run DDS-Security; the CLI
// uses its default identity `operator`. Domain 201 by default (jitter: 201, 202, ...).

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <memory>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "child_process.hpp"
#include "dds_test_support.hpp"
#include "launch_run.hpp"
#include "trial_samples.hpp"
#include "undertow/dds_runtime/heartbeat.hpp"
#include "undertow/dds_runtime/runtime.hpp"
#include "undertow/dds_runtime/topics.hpp"

namespace {

namespace ud = undertow::dds;
namespace idl = undertow::idl;
namespace topics = ud::topics;
using namespace std::chrono_literals;

long long unixNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
}

double field(const std::string& text, const std::string& key) {
  std::smatch m;
  if (!std::regex_search(text, m, std::regex("[ (]" + key + "=(-?[0-9.e+]+)"))) return -1;
  return std::stod(m[1]);
}

double median(std::vector<double> v) {
  if (v.empty()) return -1;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::vector<std::string> words(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> out;
  for (std::string w; in >> w;) out.push_back(w);
  return out;
}

struct Options {
  std::string mode;
  int runs = 20;
  int domain = 201;
  std::string security_dir, cli_wrapper;
  std::string cli = UNDERTOW_OPERATOR_EXE;  ///< --cli PATH: e.g. the body undertow_operator alone (no e-stop priority)
  std::vector<double> rates{0, 0, 50};
  double hold_s = 1;
  int priority = 0, chrt = 0;
  int dds_priority = 0;
  bool agent = false;  ///< --agent 1: e-stops through an `undertow agent` started before the runs
  int busy = 0;  ///< --busy N: N spinning child processes while it measures (own load)
  bool lock_memory = false;  ///< --lock-memory 1: the gateway core's lock_memory (mlockall before the loop)  ///< --dds-priority P: the gateway's dds.thread_priority (env UNDERTOW_DDS_THREAD_PRIORITY)
};

/// A real-time gateway process (core config: realtime clock, `priority`;
/// joint state during trials at `rate_hz`) and this process's client.
struct Gateway {
  std::unique_ptr<ud::test::ChildProcess> process;
  std::unique_ptr<ud::Runtime> client;
  ud::Writer<idl::TrialRequest>* requests = nullptr;
  ud::Writer<idl::CampaignCommand>* commands = nullptr;
  ud::Reader<idl::TrialResult>* results = nullptr;
  std::unique_ptr<ud::HeartbeatPublisher> beats;

  Gateway(const Options& o, int domain, const std::string& dir, double rate_hz, const std::string& tag) {
    std::vector<std::pair<std::string, std::string>> core{{"clock: fast", "clock: realtime"}};
    if (o.priority > 0) core.emplace_back("realtime_priority: 0", "realtime_priority: " + std::to_string(o.priority));
    if (o.lock_memory) core.emplace_back("lock_memory: false", "lock_memory: true");
    std::ostringstream rate;
    rate << rate_hz;
    const std::string config = ud::test::gatewayVariant(dir, "gateway_" + tag, core, rate.str());
    std::vector<std::string> argv{"--config", config, "--domain", std::to_string(domain)};
    std::string exe = ud::test::launch_detail::kServicesBin + "/gateway/undertow_gateway";
    if (o.chrt > 0) {
      argv.insert(argv.begin(), {"-f", std::to_string(o.chrt), exe});
      exe = "/usr/bin/chrt";
    }
    if (!o.security_dir.empty()) ::setenv("UNDERTOW_DDS_SECURITY_DIR", o.security_dir.c_str(), 1);
    if (o.dds_priority > 0) ::setenv("UNDERTOW_DDS_THREAD_PRIORITY", std::to_string(o.dds_priority).c_str(), 1);
    if (o.mode == "estop") ::setenv("UNDERTOW_DDS_TRACE", "1", 1);  // the gateway's discovery trace (runtime.hpp)
    process = std::make_unique<ud::test::ChildProcess>(exe, argv, dir + "/gateway_" + tag + ".log");
    ::unsetenv("UNDERTOW_DDS_SECURITY_DIR");
    ::unsetenv("UNDERTOW_DDS_THREAD_PRIORITY");
    ::unsetenv("UNDERTOW_DDS_TRACE");
    ud::RuntimeOptions c = ud::test::clientOptions(domain, "bench_client");
    if (!o.security_dir.empty()) c.security = ud::securityFromDir(o.security_dir, "supervisor");
    client = std::make_unique<ud::Runtime>(c);
    requests = &client->makeWriter<idl::TrialRequest>(topics::kTrialRequest, topics::kProfileTrial);
    commands = &client->makeWriter<idl::CampaignCommand>(topics::kCampaignCommand, topics::kProfileCommand);
    results = &client->makeReader<idl::TrialResult>(topics::kTrialResult, topics::kProfileTrial);
    beats = std::make_unique<ud::HeartbeatPublisher>(*client, "supervisor", 50ms);
    beats->setState(idl::HEALTH_OK, idl::ACTIVITY_IDLE, "bench");
  }
  ~Gateway() {
    beats.reset();
    if (client) client->shutdown();
    if (process) {
      process->signal(SIGTERM);
      process->wait(15s);
    }
  }
  bool ready() { return requests->waitForReaders(1, 30s) && commands->waitForReaders(1, 30s); }
  bool hold(unsigned long long id, double seconds) {
    const auto samples = static_cast<uint32_t>(seconds * 1000);
    idl::TrialRequest r = ud::test::holdRequest(id, "bench");
    r.reference_q_rad(ud::test::constant(3, samples, {0.0, 0.3, -0.5}));
    r.reference_qd_rad_s(ud::test::constant(3, samples, {0, 0, 0}));
    r.feedforward_A(ud::test::constant(3, samples, {0, 0, 0}));
    return requests->write(r);
  }
  std::optional<idl::TrialResult> result(unsigned long long id, std::chrono::milliseconds timeout) {
    return results->takeIf([id](const idl::TrialResult& x) { return x.trial_id() == id; }, timeout);
  }
  void start() {
    idl::CampaignCommand c;
    c.kind(idl::CAMPAIGN_START);
    c.issuer("bench_ops");
    commands->write(c);
  }
};

/// CLOCK_REALTIME ns of the first trace line `event` with self `self` (""
/// = any) and remote `remote` (and `topic` when not empty), -1 if none.
long long traceNs(const std::string& text, const std::string& event, const std::string& self, const std::string& remote,
                  const std::string& topic = "") {
  std::istringstream in(text);
  const std::string head = "dds-trace: " + event + " self=";
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(head, 0) != 0) continue;
    const std::string rest = line.substr(head.size());
    if (!self.empty() && rest.rfind(self + " ", 0) != 0) continue;
    if (rest.find(" remote=" + remote) == std::string::npos) continue;
    if (!topic.empty() && rest.find(" topic=" + topic + " ") == std::string::npos) continue;
    const auto at = rest.find("unix_ns=");
    if (at != std::string::npos) return std::stoll(rest.substr(at + 8));
  }
  return -1;
}

/// The `self` prefix of the first trace line `event` whose remote is `remote`.
std::string traceSelf(const std::string& text, const std::string& event, const std::string& remote) {
  std::smatch m;
  return std::regex_search(text, m, std::regex("dds-trace: " + event + " self=([0-9a-f]+) remote=" + remote)) ? m[1].str() : "";
}

/// --busy N: N spinning child processes (own load) for the bench's lifetime.
struct BusyLoops {
  std::vector<pid_t> pids;
  explicit BusyLoops(int n) {
    for (int i = 0; i < n; ++i) {
      const pid_t pid = ::fork();
      if (pid == 0) {
        for (volatile unsigned long x = 0;; x = x + 1) {
        }
      }
      if (pid > 0) pids.push_back(pid);
    }
  }
  ~BusyLoops() {
    for (pid_t pid : pids) ::kill(pid, SIGKILL);
    for (pid_t pid : pids) ::waitpid(pid, nullptr, 0);
  }
};

double loadAverage() {
  double l[1] = {-1};
  return ::getloadavg(l, 1) == 1 ? l[0] : -1;
}

int estop(const Options& o) {
  undertow::test::TempDir dir("undertow-bench-estop");
  Gateway gw(o, o.domain, dir.path(), 0, "estop");
  if (!gw.ready()) {
    std::fprintf(stderr, "gateway not matched:\n%s\n", gw.process->output().c_str());
    return 1;
  }
  // --agent: the e-stop agent (operator_core.hpp), the CLI's body beside the entry.
  const std::string socket = dir.path() + "/estop.sock";
  std::unique_ptr<ud::test::ChildProcess> agent;
  if (o.agent) {
    std::vector<std::string> argv{"--domain", std::to_string(o.domain)};
    if (!o.security_dir.empty()) argv.insert(argv.end(), {"--security-dir", o.security_dir});
    argv.insert(argv.end(), {"agent", "--socket", socket});
    agent = std::make_unique<ud::test::ChildProcess>(o.cli.substr(0, o.cli.rfind('/')) + "/undertow_operator", argv,
                                                     dir.path() + "/agent.log");
    for (int i = 0; i < 100 && ::access(socket.c_str(), F_OK) != 0; ++i) std::this_thread::sleep_for(50ms);
    std::this_thread::sleep_for(2s);  // discovery, authentication, the writer matched
    if (::access(socket.c_str(), F_OK) != 0) {
      std::fprintf(stderr, "the agent did not listen:\n%s\n", agent->output().c_str());
      return 1;
    }
  }
  BusyLoops busy(o.busy);
  std::this_thread::sleep_for(500ms);
  const double load_before = loadAverage();
  // Phases [ms from spawn], CLOCK_REALTIME of both processes (one host):
  //   main    the CLI's main()          part    its participant enabled
  //   c:disc  the CLI discovered the gateway      g:disc  the gateway discovered the CLI
  //   g:auth / c:auth  each side's authentication of the other (DDS-Security)
  //   g:rmat  the gateway's command reader matched the CLI's writer   c:wmat  the CLI's writer matched it
  //   written the CLI's first write     recvd  the gateway took the e-stop (abort signal)
  //   hold    the first hold command    confirmed  the CLI saw the gateway's e-stop heartbeat
  // req: who sends the authentication request (PKI-DH: the smaller GUID prefix).
  std::printf("run    main    part  c:disc  g:disc  g:auth  c:auth  g:rmat  c:wmat written   recvd    hold confirmed  req  [ms from spawn]\n");
  std::map<std::string, std::vector<double>> all;
  int requester_gateway = 0, requester_cli = 0;
  for (int run = 1; run <= o.runs; ++run) {
    const unsigned long long id = 9000 + static_cast<unsigned long long>(run);
    if (!gw.hold(id, 10.0)) return 1;
    std::this_thread::sleep_for(700ms);
    std::vector<std::string> argv = words(o.cli_wrapper);
    std::string exe = o.cli;
    if (!argv.empty()) {
      exe = argv.front().find('/') == std::string::npos ? "/usr/bin/" + argv.front() : argv.front();
      argv.erase(argv.begin());
      argv.push_back(o.cli);
    }
    for (const std::string& a : {std::string("--domain"), std::to_string(o.domain)}) argv.push_back(a);
    // Through the agent, the PKI by environment: --security-dir would make the
    // entry bypass the agent (front.cpp); the direct fallback still uses it.
    if (!o.security_dir.empty() && !o.agent) argv.insert(argv.end(), {"--security-dir", o.security_dir});
    if (!o.security_dir.empty() && o.agent) ::setenv("UNDERTOW_DDS_SECURITY_DIR", o.security_dir.c_str(), 1);
    argv.insert(argv.end(), {"estop", "bench"});
    ::setenv("UNDERTOW_DDS_TRACE", "1", 1);
    ::setenv("UNDERTOW_ESTOP_AGENT", o.agent ? socket.c_str() : "off", 1);
    const long long spawned = unixNowNs();
    ud::test::ChildProcess cli(exe, argv, dir.path() + "/cli_" + std::to_string(run) + ".log");
    ::unsetenv("UNDERTOW_DDS_TRACE");
    ::unsetenv("UNDERTOW_ESTOP_AGENT");
    ::unsetenv("UNDERTOW_DDS_SECURITY_DIR");
    const int rc = cli.wait(30s);
    const std::string out = cli.output();
    auto stopped = gw.result(id, 20s);
    const std::string log = gw.process->output();
    std::smatch m;
    const std::regex hold_re("trial_id=" + std::to_string(id) + " [^\n]*signal_unix_ns=([0-9]+)[^\n]*hold_start_unix_ns=([0-9]+)");
    const bool held = std::regex_search(log, m, hold_re);
    const long long signal = held ? std::stoll(m[1]) : -1, hold = held ? std::stoll(m[2]) : -1;
    const std::string cli_guid = std::regex_search(out, m, std::regex(" guid=([0-9a-f]+)")) ? m[1].str() : "?";
    const std::string gw_guid = traceSelf(log, "discovered", cli_guid);
    const auto rel = [spawned](long long ns) { return ns > 0 ? static_cast<double>(ns - spawned) * 1e-6 : -1.0; };
    const double main_ms = (field(out, "main_unix_ns") - static_cast<double>(spawned)) * 1e-6;
    const auto phase = [&](const char* key) { const double v = field(out, key); return v < 0 ? -1 : main_ms + v; };
    const char* requester = gw_guid.empty() || cli_guid == "?" ? "?" : gw_guid < cli_guid ? "gw" : "cli";
    if (requester[0] == 'g') ++requester_gateway;
    else if (requester[0] == 'c') ++requester_cli;
    const std::vector<std::pair<std::string, double>> row{
        {"main", main_ms},
        {"participant", phase("participant_ms")},
        {"cli discovered", rel(traceNs(out, "discovered", cli_guid, gw_guid))},
        {"gateway discovered", rel(traceNs(log, "discovered", gw_guid, cli_guid))},
        {"gateway authenticated", rel(traceNs(log, "authenticated", gw_guid, cli_guid))},
        {"cli authenticated", rel(traceNs(out, "authenticated", cli_guid, gw_guid))},
        {"gateway reader matched", rel(traceNs(log, "reader matched", "-", cli_guid, "ut/campaign_command"))},
        {"cli writer matched", rel(traceNs(out, "writer matched", "-", gw_guid, "ut/campaign_command"))},
        {"written", rel(static_cast<long long>(field(out, "first_write_unix_ns")))},
        {"received", rel(signal)},
        {"hold", rel(hold)},
        {"confirmed", field(out, "confirmed_unix_ns") > 0 ? rel(static_cast<long long>(field(out, "confirmed_unix_ns"))) : phase("confirmed_ms")}};
    std::printf("%3d", run);
    for (const auto& [k, v] : row) {
      std::printf(" %7.1f", v);
      if (v >= 0) all[k].push_back(v);
    }
    std::printf("   %s", requester);
    const bool ok = rc == 0 && stopped && stopped->status() == idl::TRIAL_ABORTED && hold > 0;
    std::printf("%s\n", ok ? "" : ("  FAILED rc=" + std::to_string(rc) + ": " + out).c_str());
    std::fflush(stdout);
    gw.start();
    std::this_thread::sleep_for(1500ms);
  }
  std::printf("[ figure ] estop%s%s, %s%s, gateway DDS threads %s, own busy loops %d, load %.1f -> %.1f, n=%d, medians [ms from spawn]:",
              o.security_dir.empty() ? "" : " secure", o.agent ? " via the agent" : "", o.cli.substr(o.cli.rfind('/') + 1).c_str(),
              o.cli_wrapper.empty() ? "" : (" via '" + o.cli_wrapper + "'").c_str(),
              o.dds_priority > 0 ? ("fifo:" + std::to_string(o.dds_priority)).c_str()
              : o.chrt > 0       ? ("fifo:" + std::to_string(o.chrt) + " (chrt)").c_str()
                                 : "normal",
              o.busy, load_before, loadAverage(), o.runs);
  for (const char* k : {"main", "participant", "cli discovered", "gateway authenticated", "cli writer matched", "written",
                        "received", "hold", "confirmed"})
    if (!all[k].empty()) std::printf(" %s %.1f", k, median(all[k]));
  const auto& holds = all["hold"];
  if (!holds.empty()) {
    const auto worst = *std::max_element(holds.begin(), holds.end());
    const auto over = std::count_if(holds.begin(), holds.end(), [](double h) { return h > 250; });
    std::printf("; hold range %.1f-%.1f, %ld of %zu over 250 ms", *std::min_element(holds.begin(), holds.end()), worst,
                static_cast<long>(over), holds.size());
  }
  if (!o.security_dir.empty()) std::printf("; authentication requested by the gateway %d, by the CLI %d", requester_gateway, requester_cli);
  std::printf("\n");
  return 0;
}

/// Geometric mean of paired ratios b/a and its 95 % percentile-bootstrap
/// interval (2000 resamples of the pairs, fixed seed: the same figures for
/// the same data). Pairs with a non-positive side are left out.
struct RatioCi {
  double mean = -1, lo = -1, hi = -1;
  std::size_t n = 0;
};
RatioCi pairedRatio(const std::vector<double>& a, const std::vector<double>& b) {
  std::vector<double> logs;
  for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i)
    if (a[i] > 0 && b[i] > 0) logs.push_back(std::log(b[i] / a[i]));
  RatioCi r;
  r.n = logs.size();
  if (logs.size() < 2) return r;
  const auto mean = [](const std::vector<double>& v) {
    double sum = 0;
    for (double x : v) sum += x;
    return sum / static_cast<double>(v.size());
  };
  r.mean = std::exp(mean(logs));
  std::mt19937 rng(12345);
  std::uniform_int_distribution<std::size_t> pick(0, logs.size() - 1);
  std::vector<double> means, resample(logs.size());
  for (int round = 0; round < 2000; ++round) {
    for (double& x : resample) x = logs[pick(rng)];
    means.push_back(mean(resample));
  }
  std::sort(means.begin(), means.end());
  r.lo = std::exp(means[50]);
  r.hi = std::exp(means[1949]);
  return r;
}

/// "met" when the interval lies within [1 - tol, 1 + tol], "missed" when it
/// lies wholly above 1 + tol, "lower" when wholly below 1 - tol (a difference
/// between the processes, not a cost), else "not resolved".
const char* verdict(const RatioCi& r, double tol) {
  if (r.n < 2) return "no data";
  if (r.lo >= 1 - tol && r.hi <= 1 + tol) return "met";
  if (r.lo > 1 + tol) return "missed";
  if (r.hi < 1 - tol) return "lower";
  return "not resolved";
}

int jitter(const Options& o) {
  undertow::test::TempDir dir("undertow-bench-jitter");
  // One gateway per entry of --rates, each on its own domain (domain, domain
  // + 1, ...), all alive; one trial at a time; trial k starts with gateway
  // k mod G (rotated: drift of the host's load falls on every gateway alike).
  std::vector<std::unique_ptr<Gateway>> gateways;
  for (std::size_t k = 0; k < o.rates.size(); ++k) {
    gateways.push_back(std::make_unique<Gateway>(o, o.domain + static_cast<int>(k), dir.path(), o.rates[k],
                                                 "rate" + std::to_string(k)));
    if (!gateways.back()->ready()) {
      std::fprintf(stderr, "gateway not matched:\n%s\n", gateways.back()->process->output().c_str());
      return 1;
    }
  }
  BusyLoops busy(o.busy);
  std::this_thread::sleep_for(500ms);
  const double load_before = loadAverage();
  static const char* const kKeys[] = {"late_median_us", "late_p99_us", "late_max_us", "work_median_us", "work_p99_us",
                                      "handoff_median_ns", "handoff_p99_ns"};
  // figures[gateway][key][trial]
  std::vector<std::map<std::string, std::vector<double>>> figures(gateways.size());
  const std::size_t G = gateways.size();
  for (int trial = 1; trial <= o.runs; ++trial) {
    for (std::size_t i = 0; i < G; ++i) {
      const std::size_t g = (static_cast<std::size_t>(trial) + i) % G;
      Gateway& gw = *gateways[g];
      const unsigned long long id = 7000 + static_cast<unsigned long long>(trial);
      if (!gw.hold(id, o.hold_s)) return 1;
      auto r = gw.result(id, std::chrono::milliseconds(static_cast<long long>(o.hold_s * 1000) + 20000));
      if (!r || r->status() != idl::TRIAL_COMPLETED) {
        std::fprintf(stderr, "trial %llu on gateway %zu: %s\n", id, g, r ? r->reason().c_str() : "no result");
        return 1;
      }
      std::string line;
      for (int wait = 0; wait < 100 && line.empty(); ++wait) {
        const std::string log = gw.process->output();
        std::smatch m;
        if (std::regex_search(log, m, std::regex("trial done[^\n]*trial_id=" + std::to_string(id) + " [^\n]*"))) line = m.str();
        else std::this_thread::sleep_for(10ms);
      }
      std::printf("trial %2d  gateway %zu (%g Hz):", trial, g, o.rates[g]);
      for (const char* key : kKeys) {
        const double v = field(line, key);
        figures[g][key].push_back(v);
        std::printf(" %s %.1f", key, v);
      }
      std::printf("\n");
      std::fflush(stdout);
      std::this_thread::sleep_for(100ms);
    }
  }
  const std::string setting = (o.chrt > 0       ? "gateway under chrt -f " + std::to_string(o.chrt)
                               : o.priority > 0 ? "loop SCHED_FIFO " + std::to_string(o.priority)
                                                : std::string("normal scheduler"))
                                  .append(o.lock_memory ? ", mlockall" : "");
  for (std::size_t g = 0; g < G; ++g) {
    std::printf("[ figure ] jitter, gateway %zu, joint state %g Hz, %d x %.1f s holds, %s, own busy loops %d: medians", g, o.rates[g],
                o.runs, o.hold_s, setting.c_str(), o.busy);
    for (const char* key : kKeys) std::printf(" %s %.2f", key, median(figures[g][key]));
    std::printf("\n");
  }
  for (std::size_t g = 1; g < G; ++g) {
    std::printf("[ figure ] jitter, gateway %zu (%g Hz) / gateway 0 (%g Hz), %d pairs, %s, load %.1f -> %.1f: geometric mean of the paired ratios [95 %% bootstrap interval]:",
                g, o.rates[g], o.rates[0], o.runs, setting.c_str(), load_before, loadAverage());
    for (const char* key : {"late_median_us", "late_p99_us", "work_median_us", "handoff_median_ns"}) {
      const RatioCi r = pairedRatio(figures[0][key], figures[g][key]);
      std::printf(" %s %.3f [%.3f, %.3f] (within 5 %%: %s);", key, r.mean, r.lo, r.hi, verdict(r, 0.05));
    }
    std::printf("\n");
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  Options o;
  if (argc < 2) {
    std::fprintf(stderr, "usage: bench_ops estop|jitter [options] (see the file header)\n");
    return 2;
  }
  o.mode = argv[1];
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    const char* v = i + 1 < argc ? argv[i + 1] : nullptr;
    if (v == nullptr) return 2;
    ++i;
    if (a == "--runs" || a == "--trials") o.runs = std::atoi(v);
    else if (a == "--domain") o.domain = std::atoi(v);
    else if (a == "--security-dir") o.security_dir = v;
    else if (a == "--cli-wrapper") o.cli_wrapper = v;
    else if (a == "--cli") o.cli = v;
    else if (a == "--hold-s") o.hold_s = std::atof(v);
    else if (a == "--priority") o.priority = std::atoi(v);
    else if (a == "--chrt") o.chrt = std::atoi(v);
    else if (a == "--dds-priority") o.dds_priority = std::atoi(v);
    else if (a == "--lock-memory") o.lock_memory = std::atoi(v) != 0;
    else if (a == "--busy") o.busy = std::atoi(v);
    else if (a == "--agent") o.agent = std::atoi(v) != 0;
    else if (a == "--rates") {
      o.rates.clear();
      for (std::string s = v; !s.empty();) {
        const auto comma = s.find(',');
        o.rates.push_back(std::atof(s.substr(0, comma).c_str()));
        s = comma == std::string::npos ? "" : s.substr(comma + 1);
      }
    } else {
      std::fprintf(stderr, "bench_ops: unknown option %s\n", a.c_str());
      return 2;
    }
  }
  if (o.mode == "estop") return estop(o);
  if (o.mode == "jitter") return jitter(o);
  std::fprintf(stderr, "bench_ops: unknown mode %s\n", o.mode.c_str());
  return 2;
}
