// The whole campaign across five processes over localhost DDS, and a planner
// replaced mid-campaign (the newcomer gets the latched signature), wrong-size
// samples dropped by the services without crashing them, a current-rate
// limited PlanRequest answered by the planner service. Domains 140..149.
// Bounded: each run has a 120 s limit and kills what it started.

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "../support/paper_problem.hpp"
#include "child_process.hpp"
#include "dds_test_support.hpp"
#include "undertow/dds_runtime/conversions.hpp"
#include "undertow/dds_runtime/heartbeat.hpp"
#include "undertow/dds_runtime/runtime.hpp"
#include "undertow/dds_runtime/topics.hpp"

namespace undertow::dds {
namespace {

using namespace std::chrono_literals;
namespace fs = std::filesystem;

const std::string kBin = UNDERTOW_SERVICES_BIN_DIR;

std::string exe(const std::string& name) { return kBin + "/" + name + "/undertow_" + name; }
std::string config(const std::string& name) { return test::sourceDir() + "/config/services/" + name + ".yaml"; }

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// The number after "key": in a JSON text (first occurrence), NaN if absent.
double jsonNumber(const std::string& json, const std::string& key) {
  std::smatch m;
  if (std::regex_search(json, m, std::regex("\"" + key + "\"\\s*:\\s*([-0-9.eE+]+)"))) return std::stod(m[1]);
  return std::nan("");
}

/// The numbers of the JSON list after "key": (first occurrence).
std::vector<double> jsonList(const std::string& json, const std::string& key) {
  std::vector<double> out;
  std::smatch m;
  if (!std::regex_search(json, m, std::regex("\"" + key + "\"\\s*:\\s*\\[([^\\]]*)\\]"))) return out;
  std::stringstream ss(m[1].str());
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(std::stod(item));
  return out;
}

void expectReport(const std::string& dir) {
  const std::string json = readFile(dir + "/report.json");
  ASSERT_FALSE(json.empty()) << "no " << dir << "/report.json";
  for (const char* key : {"T_base_s", "T_opt_s", "T_star_s", "ilc_rms_mm", "tracking_rms_mm", "peak_current_ratio",
                          "planner_solve_ms", "campaign_wall_s", "trials", "model_file", "current_to_torque"}) {
    EXPECT_NE(json.find(std::string("\"") + key + "\""), std::string::npos) << key;
  }
  EXPECT_NEAR(jsonNumber(json, "T_base_s"), 1.8, 1e-9);
  const double t_opt = jsonNumber(json, "T_opt_s");
  EXPECT_GT(t_opt, 0.0);
  EXPECT_LT(t_opt, 1.8);  // the optimum is faster than the base motion
  EXPECT_EQ(jsonNumber(json, "trials"), 62.0);  // 4 x 15 ILC trials + FF+FB + FB-only
  const double ff = jsonNumber(json, "ff_fb"), fb = jsonNumber(json, "fb_only");
  EXPECT_LT(ff, fb) << "feedforward must improve tracking";
  // The measured state of the method (README): ILC converged on every motion,
  // the model-free optimum within 10% of the model-based one (the target
  // is 1%, measured ~5.5%), the pattern inside its limits, FB-only >= 10x worse.
  for (const char* motion : {"r1", "r2", "r3", "r4"}) {
    const std::vector<double> curve = jsonList(json, motion);
    ASSERT_EQ(curve.size(), 15u) << motion;
    EXPECT_LT(curve.back(), 0.5) << motion;
    EXPECT_LT(curve.back(), curve.front() / 20.0) << motion;
  }
  EXPECT_LT(std::abs(t_opt / jsonNumber(json, "T_star_s") - 1.0), 0.10);
  const std::vector<double> peak = jsonList(json, "peak_current_ratio");
  ASSERT_EQ(peak.size(), 3u);
  for (double r : peak) EXPECT_LE(r, 1.0 + 1e-9);
  EXPECT_GT(fb / ff, 10.0);
  for (const char* f : {"path.csv", "signature.csv", "plan.csv"}) EXPECT_TRUE(fs::exists(dir + "/" + f)) << f;
}

TEST(CampaignOverDds, FiveProcessesRunTheCampaignAndWriteTheReport) {
  const std::string work = ::testing::TempDir() + "/campaign_140";
  fs::remove_all(work);
  fs::create_directories(work);
  const auto cwd = fs::current_path();
  fs::current_path(work);  // the supervisor writes out/ into its working directory
  test::ChildProcess launcher(kBin + "/launcher/undertow_launch",
                              {"--profile", test::sourceDir() + "/deploy/local.yaml", "--domain", "140"},
                              work + "/launch.log");
  fs::current_path(cwd);
  const int rc = launcher.wait(120s);
  const std::string log = launcher.output();
  ASSERT_EQ(rc, 0) << log.substr(log.size() > 6000 ? log.size() - 6000 : 0);
  EXPECT_NE(log.find("msg=\"campaign finished\" ok=true"), std::string::npos);
  // Every service stopped cleanly on the launcher's SIGTERM.
  for (const char* s : {"gateway", "synthesis", "planner", "learning"}) {
    EXPECT_NE(log.find(std::string("service=") + s + " level=info msg=stopped exit_code=0"), std::string::npos) << s;
  }
  expectReport(work + "/out");
}

bool waitForLine(const test::ChildProcess& p, const std::string& text, std::chrono::seconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (p.output().find(text) != std::string::npos) return true;
    std::this_thread::sleep_for(20ms);
  }
  return false;
}

TEST(CampaignOverDds, PlannerReplacedMidCampaignAndTheCampaignCompletes) {
  const std::string work = ::testing::TempDir() + "/campaign_141";
  fs::remove_all(work);
  fs::create_directories(work);
  const std::vector<std::string> dom{"--domain", "141"};
  auto start = [&](const std::string& name, const std::string& log) {
    std::vector<std::string> args{"--config", config(name)};
    args.insert(args.end(), dom.begin(), dom.end());
    return std::make_unique<test::ChildProcess>(exe(name), args, work + "/" + log);
  };
  auto gateway = start("gateway", "gateway.log");
  auto synthesis = start("synthesis", "synthesis.log");
  auto planner = start("planner", "planner1.log");
  auto learning = start("learning", "learning.log");
  const auto cwd = fs::current_path();
  fs::current_path(work);
  auto supervisor = start("supervisor", "supervisor.log");
  fs::current_path(cwd);

  // Stop the first planner while the motions are being learned ...
  ASSERT_TRUE(waitForLine(*supervisor, "msg=\"motion learned\"", 60s)) << supervisor->output();
  planner->signal(SIGTERM);
  EXPECT_EQ(planner->wait(10s), 0) << planner->output();
  EXPECT_EQ(planner->output().find("plan published"), std::string::npos);  // it never planned
  // ... and start a second one only after the signature was published: it
  // must receive it (transient local) and plan.
  ASSERT_TRUE(waitForLine(*synthesis, "msg=\"signature published\"", 60s)) << synthesis->output();
  auto planner2 = start("planner", "planner2.log");
  const int rc = supervisor->wait(90s);
  EXPECT_EQ(rc, 0) << supervisor->output();
  EXPECT_NE(planner2->output().find("msg=\"plan published\""), std::string::npos) << planner2->output();
  EXPECT_NE(supervisor->output().find("msg=\"services silent\" services=planner"), std::string::npos);
  for (auto* p : {gateway.get(), synthesis.get(), learning.get(), planner2.get()}) {
    p->signal(SIGTERM);
    EXPECT_EQ(p->wait(10s), 0) << p->output();
  }
  expectReport(work + "/out");
}

}  // namespace
}  // namespace undertow::dds

namespace undertow::dds {
namespace {

TEST(CampaignOverDds, WrongSizeSamplesAreDroppedAndNobodyCrashes) {
  const std::string work = ::testing::TempDir() + "/campaign_142";
  fs::create_directories(work);
  const std::vector<std::string> args{"--domain", "142"};
  auto start = [&](const std::string& name) {
    std::vector<std::string> a{"--config", config(name)};
    a.insert(a.end(), args.begin(), args.end());
    return std::make_unique<test::ChildProcess>(exe(name), a, work + "/" + name + ".log");
  };
  auto planner = start("planner");
  auto synthesis = start("synthesis");
  RuntimeOptions o;
  o.service = "test_client";
  o.domain_id = 142;
  o.qos_file = test::qosFile();
  Runtime rt(o);
  HealthMonitor health(rt, 1000ms);
  auto& sig = rt.makeWriter<idl::DynamicsSignature>(topics::kSignature, topics::kProfileLatched);
  auto& pat = rt.makeWriter<idl::LearnedPattern>(topics::kLearnedPattern, topics::kProfileLatched);
  auto& plans = rt.makeReader<idl::Plan>(topics::kPlan, topics::kProfileLatched);
  ASSERT_TRUE(health.waitAlive({"planner", "synthesis"}, 20s)) << planner->output() << synthesis->output();
  ASSERT_TRUE(sig.waitForReaders(1, 20s));  // the planner
  ASSERT_TRUE(pat.waitForReaders(1, 20s));  // the synthesis
  idl::DynamicsSignature bad;
  bad.path_id("paper");
  bad.grid().dt_s(0.0025);
  bad.grid().samples(721);
  idl::Matrix m;
  m.rows(3);
  m.cols(721);
  m.data().assign(3 * 721 - 1, 0.0);  // one value short
  bad.f1_A(m);
  bad.f2_A(m);
  bad.f3_A(m);
  bad.f4_A(m);
  ASSERT_TRUE(sig.write(bad));
  idl::LearnedPattern badp;
  badp.motion_id("r1");
  badp.period_s(0.001);
  badp.pattern_A(m);
  ASSERT_TRUE(pat.write(badp));
  ASSERT_TRUE(waitForLine(*planner, "msg=\"sample rejected\" topic=ut/signature", 20s)) << planner->output();
  ASSERT_TRUE(waitForLine(*synthesis, "msg=\"sample rejected\" topic=ut/learned_pattern", 20s)) << synthesis->output();
  EXPECT_FALSE(plans.take(500ms).has_value());  // never planned on it
  std::this_thread::sleep_for(1200ms);
  EXPECT_TRUE(health.alive("planner"));
  EXPECT_TRUE(health.alive("synthesis"));
  for (auto* p : {planner.get(), synthesis.get()}) {
    p->signal(SIGTERM);
    EXPECT_EQ(p->wait(10s), 0) << p->output();
  }
}

// The planner service answers a PlanRequest with a current-rate limit
// (planner.hpp, current_rate_max; its interior point takes seconds, the
// heartbeat says working meanwhile): the paper path's model signature at the
// campaign grid, R = 100 per second; the Plan it publishes meets the limits at
// its samples and the rate between them (in the motion's own time, within the
// planner's relative 1e-3), and is slower than the plan without the rate.
TEST(CampaignOverDds, PlannerAnswersARateLimitedRequest) {
  const std::string work = ::testing::TempDir() + "/campaign_144";
  fs::create_directories(work);
  test::ChildProcess planner(exe("planner"), {"--config", config("planner"), "--domain", "144"}, work + "/planner.log");
  Runtime rt(test::clientOptions(144));
  HealthMonitor health(rt, 1000ms);
  auto& sig = rt.makeWriter<idl::DynamicsSignature>(topics::kSignature, topics::kProfileLatched);
  auto& req = rt.makeWriter<idl::PlanRequest>(topics::kPlanRequest, topics::kProfileLatched);
  auto& plans = rt.makeReader<idl::Plan>(topics::kPlan, topics::kProfileLatched);
  ASSERT_TRUE(health.waitAlive({"planner"}, 20s)) << planner.output();
  ASSERT_TRUE(sig.waitForReaders(1, 20s));
  ASSERT_TRUE(req.waitForReaders(1, 20s));
  const undertow::test::PlanningProblem problem = undertow::test::paperPlanningProblem(0.0025);
  const PlannerLimits& lim = problem.limits;
  const double R = 100.0;
  auto request = [&](unsigned long long id, double rate) {
    idl::PlanRequest r;
    r.request_id(id);
    r.current_min_A(std::vector<double>(lim.u_min.data(), lim.u_min.data() + lim.u_min.size()));
    r.current_max_A(std::vector<double>(lim.u_max.data(), lim.u_max.data() + lim.u_max.size()));
    r.lambda_max(10.0);
    r.current_rate_max_A_s(rate);
    r.bend_passes(0);
    return r;
  };
  auto planFor = [&](unsigned long long id) -> std::optional<idl::Plan> {
    const auto end = std::chrono::steady_clock::now() + 90s;
    while (std::chrono::steady_clock::now() < end) {
      if (auto p = plans.take(100ms); p && p->request_id() == id) return p;
    }
    return std::nullopt;
  };
  ASSERT_TRUE(req.write(request(1, 0.0)));
  ASSERT_TRUE(sig.write(toIdl(problem.signature, "paper")));
  const std::optional<idl::Plan> free = planFor(1);
  ASSERT_TRUE(free.has_value()) << planner.output();
  ASSERT_EQ(free->status(), idl::PLAN_OPTIMAL) << free->reason();
  ASSERT_TRUE(req.write(request(2, R)));
  const std::optional<idl::Plan> limited = planFor(2);
  ASSERT_TRUE(limited.has_value()) << planner.output();
  ASSERT_EQ(limited->status(), idl::PLAN_OPTIMAL) << limited->reason();
  const Eigen::MatrixXd u = toEigen(limited->u_opt_A(), "Plan.u_opt_A");
  const std::vector<double>& lambda = limited->lambda_opt();
  ASSERT_EQ(u.cols(), static_cast<Eigen::Index>(lambda.size()));
  double worst_rate = 0.0, worst_excess = 0.0;
  for (Eigen::Index k = 0; k < u.cols(); ++k) {
    worst_excess = std::max({worst_excess, (u.col(k) - lim.u_max).maxCoeff(), (lim.u_min - u.col(k)).maxCoeff()});
    if (k + 1 == u.cols()) break;
    const double dtau = 2.0 * limited->grid().dt_s() / (1.0 / lambda[static_cast<std::size_t>(k)] + 1.0 / lambda[static_cast<std::size_t>(k) + 1]);
    worst_rate = std::max(worst_rate, (u.col(k + 1) - u.col(k)).cwiseAbs().maxCoeff() / dtau);
  }
  EXPECT_LE(worst_rate, R * (1.0 + 1e-3) + 1e-9);
  EXPECT_GT(worst_rate, 0.9 * R);  // the rate binds somewhere
  EXPECT_LE(worst_excess, 1e-9);
  EXPECT_GT(limited->t_opt_s(), free->t_opt_s() * 1.001);
  EXPECT_LT(limited->t_opt_s(), free->t_opt_s() * 1.10);
  planner.signal(SIGTERM);
  EXPECT_EQ(planner.wait(10s), 0) << planner.output();
}

}  // namespace
}  // namespace undertow::dds

namespace undertow::dds {
namespace {

TEST(CampaignOverDds, LauncherRefusesABadProfileWithExitCode2) {
  const std::string path = ::testing::TempDir() + "/bad_profile.yaml";
  std::ofstream(path) << "deployment: local\ndomain_id: 143\nservics:\n  - {name: gateway, config: x.yaml}\n";
  test::ChildProcess launcher(kBin + "/launcher/undertow_launch", {"--profile", path},
                              ::testing::TempDir() + "/bad_profile.log");
  EXPECT_EQ(launcher.wait(20s), 2);
  const std::string out = launcher.output();
  EXPECT_NE(out.find(path), std::string::npos) << out;
  EXPECT_NE(out.find("servics"), std::string::npos) << out;
}

}  // namespace
}  // namespace undertow::dds
