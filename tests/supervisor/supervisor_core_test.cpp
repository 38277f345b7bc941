// The supervisor's state machine (supervisor_core.hpp) in process against
// fakes of the other services: no DDS, no plant. The fake world answers like
// the services do (patterns after a START, a signature, the real planner's
// plan on it, a gateway that tracks perfectly) and lets a test break one
// thing: a service error, a service of another interface version, a stop in
// the middle of the executions followed by a resume from the journal, an
// operator's stop/e-stop and resume, another supervisor's campaign on the arm.

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <thread>
#include <limits>

#include "../support/test_support.hpp"
#include "undertow/campaign/campaign.hpp"
#include "undertow/config/node.hpp"
#include "undertow/supervisor/supervisor_core.hpp"

namespace undertow::supervisor {
namespace {

using campaign::CampaignStage;
using campaign::HealthState;
using campaign::ServiceActivity;
using campaign::ServiceError;
using campaign::ServiceStatus;

constexpr std::uint32_t kVersion = 2;

campaign::CampaignSettings settings() {
  campaign::CampaignSettings s = campaign::CampaignSettings::loadFile(test::sourcePath("config/campaign/paper.yaml"));
  s.refinement.slowdowns.clear();  // no refinement rounds here
  return s;
}

/// A smooth signature on the campaign's base grid (a small arm in water:
/// static term, inertia along the path, damping), feasible under +/-1 A.
DynamicsSignature fakeSignature(const BaseGrid& grid, int joints) {
  DynamicsSignature s;
  s.grid = grid;
  for (Eigen::MatrixXd* m : {&s.f1, &s.f2, &s.f3, &s.f4}) m->resize(joints, grid.samples);
  for (int k = 0; k < grid.samples; ++k) {
    const double t = grid.time(k);
    for (int j = 0; j < joints; ++j) {
      s.f1(j, k) = 0.05 * (j + 1);
      s.f2(j, k) = 0.02 * std::sin(t + j);
      s.f3(j, k) = 0.05 * std::sin(2.0 * t + j);
      s.f4(j, k) = 0.03 * std::cos(t - j);
    }
  }
  s.condition_number = 12.0;
  return s;
}

/// A gateway that tracks every reference exactly.
class PerfectGateway final : public campaign::TrialExecutor {
 public:
  gateway::TrialResult execute(const gateway::TrialRequest& r) override {
    ++trials;
    labels.push_back(label);
    gateway::TrialResult out;
    if (no_answer) {  // the DDS executor after its result timeout
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      out.status = gateway::TrialStatus::Failed;
      out.reason = "no result for trial within 20 ms";
      out.period_s = r.period_s;
      return out;
    }
    out.status = gateway::TrialStatus::Completed;
    out.period_s = r.period_s;
    out.q = r.q_ref;
    out.qd = r.qd_ref;
    out.u = r.u_ff;
    out.samples_completed = r.samples();
    out.saturation_count = Eigen::VectorXi::Zero(r.joints());
    if (stop_after > 0 && trials >= stop_after && stop != nullptr) *stop = true;  // a SIGTERM during the trial
    return out;
  }
  int trials = 0, stop_after = 0;
  bool no_answer = false;  ///< a gateway that never answers
  bool* stop = nullptr;
  std::string label;
  std::vector<std::string> labels;
};

/// Learning, synthesis and planner as the core sees them.
class FakeWorld final : public SupervisorPorts {
 public:
  explicit FakeWorld(const campaign::CampaignSettings& s) : settings_(s), base_(campaign::makeBasePath(s)) {
    gateway.stop = &stop;
    for (const char* name : {"gateway", "learning", "synthesis", "planner"}) {
      ServiceStatus st;
      st.service = name;
      st.interface_version = kVersion;
      st.state = HealthState::Ok;
      st.activity = std::string(name) == "learning" ? ServiceActivity::Idle : ServiceActivity::Waiting;
      st.alive = true;
      statuses.push_back(st);
    }
  }
  ServiceStatus& status(const std::string& service) {
    for (auto& s : statuses) {
      if (s.service == service) return s;
    }
    throw std::logic_error("no service " + service);
  }

  std::vector<ServiceStatus> services() override { return statuses; }
  bool waitFor(std::chrono::milliseconds) override { return stop; }
  bool stopRequested() override { return stop; }
  bool learnerListening(std::chrono::milliseconds) override { return true; }
  void sendCommand(Command command, std::uint64_t id, const std::string& note) override {
    commands.push_back({command, id, note});
    if (command != Command::Start) return;
    ++starts;
    if (starts <= ignore_starts) return;  // a START lost: learning stays idle
    campaign_id = id;
    status("learning").activity = ServiceActivity::Working;
    for (const auto& m : settings_.motions) {
      PatternSample p;
      p.campaign_id = id;
      p.outcome.motion_id = m.id;
      p.outcome.pattern.scale = m.scale;
      p.outcome.pattern.period = settings_.trial.period_s;
      p.outcome.pattern.u = Eigen::MatrixXd::Zero(3, 11);
      p.outcome.rms_mm = {12.0, 1.0, 0.1};
      p.outcome.trials = 3;
      p.outcome.converged = true;
      if (m.id == fail_motion) p.outcome.failure = "trial 3 aborted: position limit";
      patterns.push_back(p);
    }
  }
  void requestRefinement(const std::vector<campaign::RefinementCopy>&, int, std::uint64_t, const BaseGrid&,
                         const campaign::RefinementSettings&) override {}
  void requestSignature(const std::vector<campaign::RefinementCopy>&, int, std::uint64_t, const DynamicsSignature&,
                        const Eigen::VectorXd&) override {}
  void requestBasicSignature(const std::vector<std::string>& ids, std::uint64_t) override { basic_requests += ids.size(); }
  std::optional<PatternSample> takePattern(std::chrono::milliseconds) override {
    if (patterns.empty()) return std::nullopt;
    PatternSample p = patterns.front();
    patterns.pop_front();
    if (patterns.empty()) status("learning").activity = ServiceActivity::Idle;
    return p;
  }
  std::optional<SignatureSample> takeSignature(std::chrono::milliseconds) override {
    if (campaign_id == 0 || !patterns.empty() || silent_synthesis) return std::nullopt;
    if (stale_signature_first && !stale_sent) {  // another campaign's latched sample first
      stale_sent = true;
      return SignatureSample{campaign_id + 99, 0, "", fakeSignature(base_.grid, 3)};
    }
    return SignatureSample{campaign_id, 0, "", fakeSignature(base_.grid, 3)};
  }
  std::optional<PlanSample> takePlan(std::chrono::milliseconds) override {
    if (campaign_id == 0 || !patterns.empty() || silent_planner) return std::nullopt;
    if (!plan) plan = campaign::planWith(settings_, fakeSignature(base_.grid, 3), base_);
    return PlanSample{campaign_id, 0, *plan};
  }
  std::optional<OperatorCommand> takeOperatorCommand(std::chrono::milliseconds) override {
    if (operator_commands.empty()) return std::nullopt;
    OperatorCommand c = operator_commands.front();
    operator_commands.pop_front();
    return c;
  }
  std::optional<Progress> takeCampaignProgress(std::chrono::milliseconds) override {
    if (other_campaigns.empty()) return std::nullopt;
    Progress p = other_campaigns.front();
    other_campaigns.pop_front();
    return p;
  }
  void onOperatorEstop() override { ++operator_estops; }
  campaign::TrialExecutor& executor(const std::string& motion_id, const std::string& purpose) override {
    gateway.label = motion_id + "/" + purpose;
    return gateway;
  }
  void publishProgress(const Progress& p) override {
    progress.push_back(p);
    if (p.stage == CampaignStage::Stopped) {  // the operator answers the pause
      if (signal_when_paused) stop = true;
      for (std::uint64_t id : resume_ids) operator_commands.push_back({Command::Start, id == 0 ? p.campaign_id : id, "operator", ""});
    }
    if (p.stage == CampaignStage::Learning && error_in_learning) {
      ServiceStatus& s = status("synthesis");
      s.state = HealthState::Degraded;
      s.error = ServiceError::Signature;
      s.detail = "signature: condition number above max_condition";
    }
  }
  void setOwnStatus(HealthState state, ServiceActivity, const std::string&, ServiceError error) override {
    own_state = state;
    own_error = error;
  }

  /// The distinct stages in the order they were entered.
  std::vector<CampaignStage> stages() const {
    std::vector<CampaignStage> out;
    for (const auto& p : progress) {
      if (out.empty() || out.back() != p.stage) out.push_back(p.stage);
    }
    return out;
  }

  struct Sent {
    Command command;
    std::uint64_t id;
    std::string note;
  };
  std::vector<ServiceStatus> statuses;
  std::vector<Sent> commands;
  std::deque<PatternSample> patterns;
  std::deque<OperatorCommand> operator_commands;  ///< from other issuers
  std::vector<std::uint64_t> resume_ids;          ///< STARTs sent once paused (0 = the paused campaign's id)
  bool signal_when_paused = false;                ///< SIGTERM once paused instead
  int operator_estops = 0;
  std::deque<Progress> other_campaigns;           ///< other supervisors' progress
  std::vector<Progress> progress;
  PerfectGateway gateway;
  std::optional<Plan> plan;
  std::uint64_t campaign_id = 0;
  int starts = 0, ignore_starts = 0;
  std::size_t basic_requests = 0;
  bool stop = false, error_in_learning = false, stale_signature_first = false, stale_sent = false;
  bool silent_synthesis = false, silent_planner = false;  ///< alive, never answer
  std::string fail_motion;
  HealthState own_state = HealthState::Starting;
  ServiceError own_error = ServiceError::None;

 private:
  campaign::CampaignSettings settings_;
  JointPath base_;
};

struct Harness {
  test::TempDir dir{"undertow-supervisor-core"};
  campaign::CampaignSettings s = settings();
  FakeWorld world{s};
  dds::Logger log{"supervisor", dds::LogLevel::error};
  Options options(const std::string& state_dir = "") const {
    Options o;
    o.watch = {"gateway", "learning", "synthesis", "planner"};
    o.startup_timeout_s = 2;
    o.campaign_timeout_s = 60;
    o.out_dir = dir.path() + "/out";
    o.truth = false;
    o.state_dir = state_dir;
    o.start_resend_s = 0.001;
    o.interface_version = kVersion;
    o.poll = std::chrono::milliseconds(1);
    o.ownership_listen_s = 0.01;
    return o;
  }
};

TEST(SupervisorCore, BasicMotionsThenSignaturePlanExecutionsAndReport) {
  Harness h;
  h.world.ignore_starts = 1;          // the first START is lost: learning stays idle, the core re-sends it
  h.world.stale_signature_first = true;  // another campaign's latched signature is ignored
  SupervisorCore core(h.options(), h.s, h.world, h.log);
  ASSERT_EQ(core.run(), 0) << core.failure();
  EXPECT_EQ(h.world.stages(), (std::vector<CampaignStage>{CampaignStage::WaitServices, CampaignStage::Learning,
                                                          CampaignStage::Signature, CampaignStage::Plan,
                                                          CampaignStage::Execute, CampaignStage::Done}));
  ASSERT_GE(h.world.commands.size(), 2u);
  EXPECT_EQ(h.world.commands[0].command, Command::Start);
  EXPECT_EQ(h.world.commands[1].command, Command::Start);  // re-sent to the idle learner, same id
  EXPECT_EQ(h.world.commands[1].id, h.world.commands[0].id);
  // No STOP on success; the last command releases the gateway's claim.
  for (std::size_t i = 0; i + 1 < h.world.commands.size(); ++i) EXPECT_EQ(h.world.commands[i].command, Command::Start);
  EXPECT_EQ(h.world.commands.back().command, Command::Release);
  EXPECT_EQ(h.world.commands.back().id, core.campaignId());
  EXPECT_EQ(h.world.gateway.labels, (std::vector<std::string>{"/ff_fb", "/fb_only"}));
  const Progress& last = h.world.progress.back();
  EXPECT_TRUE(last.finished);
  EXPECT_EQ(last.campaign_id, core.campaignId());
  EXPECT_NE(last.json.find("\"ok\": true"), std::string::npos) << last.json.substr(0, 400);
  EXPECT_NE(last.json.find("\"failure_kind\": \"none\",\n  \"failed_stage\": null"), std::string::npos) << last.json.substr(0, 400);
  EXPECT_TRUE(std::filesystem::exists(h.dir.path() + "/out/report.json"));
  EXPECT_EQ(h.world.own_state, HealthState::Ok);
}

TEST(SupervisorCore, AServiceErrorThatEndsTheCampaignFailsItAndSendsStop) {
  Harness h;
  h.world.ignore_starts = 1000;  // learning never answers: the error must end the wait
  h.world.error_in_learning = true;
  SupervisorCore core(h.options(), h.s, h.world, h.log);
  EXPECT_EQ(core.run(), 1);
  EXPECT_EQ(core.failure(), "synthesis reports error signature: signature: condition number above max_condition");
  EXPECT_EQ(core.stage(), CampaignStage::Failed);
  ASSERT_GE(h.world.commands.size(), 2u);
  EXPECT_EQ(h.world.commands[h.world.commands.size() - 2].command, Command::Stop);
  EXPECT_EQ(h.world.commands.back().command, Command::Release);  // failed: the claim is released
  EXPECT_EQ(core.failureKind(), Failure::Service);
  EXPECT_EQ(h.world.progress.back().failure, Failure::Service);
  EXPECT_EQ(h.world.progress.back().stage, CampaignStage::Failed);
  EXPECT_TRUE(h.world.progress.back().finished);
  EXPECT_EQ(h.world.gateway.trials, 0);
}

/// A stage whose service never answers ends the campaign at its bound: failed
/// (1), typed StageTimeout with the stage, the key named, STOP (the gateway's
/// safe hold) then RELEASE sent.
void expectStageTimeout(Harness& h, SupervisorCore& core, CampaignStage stage, const std::string& key) {
  EXPECT_EQ(core.run(), 1);
  EXPECT_EQ(core.failureKind(), Failure::StageTimeout) << core.failure();
  EXPECT_EQ(core.failedStage(), stage);
  EXPECT_NE(core.failure().find("stage_timeouts." + key), std::string::npos) << core.failure();
  const Progress& last = h.world.progress.back();
  EXPECT_EQ(last.stage, CampaignStage::Failed);
  EXPECT_TRUE(last.finished);
  EXPECT_EQ(last.failure, Failure::StageTimeout);
  EXPECT_EQ(last.failed_stage, stage);
  // The report file carries the typed reason too (and the sample its text).
  std::ifstream in(h.dir.path() + "/out/report.json");
  std::stringstream json;
  json << in.rdbuf();
  EXPECT_NE(json.str().find("\"ok\": false"), std::string::npos) << json.str();
  EXPECT_NE(json.str().find("\"failure_kind\": \"stage_timeout\""), std::string::npos) << json.str();
  EXPECT_NE(json.str().find(std::string("\"failed_stage\": \"") + toString(stage) + "\""), std::string::npos) << json.str();
  EXPECT_NE(json.str().find("\"campaign_id\": " + std::to_string(core.campaignId())), std::string::npos) << json.str();
  EXPECT_NE(json.str().find("stage_timeouts." + key), std::string::npos) << json.str();
  EXPECT_EQ(last.json, json.str());
  ASSERT_GE(h.world.commands.size(), 2u);
  EXPECT_EQ(h.world.commands[h.world.commands.size() - 2].command, Command::Stop);
  EXPECT_EQ(h.world.commands.back().command, Command::Release);
}

TEST(SupervisorCore, EveryStageWhoseServiceNeverAnswersEndsTheCampaignAtItsTimeout) {
  struct Case {
    CampaignStage stage;
    const char* key;
    double StageTimeouts::*bound;
    std::function<void(FakeWorld&)> silence;
  };
  const std::vector<Case> cases = {
      {CampaignStage::Learning, "learning_motion_s", &StageTimeouts::learning_motion_s,
       [](FakeWorld& w) { w.ignore_starts = 1000; }},  // learning alive, never learns
      {CampaignStage::Signature, "signature_s", &StageTimeouts::signature_s, [](FakeWorld& w) { w.silent_synthesis = true; }},
      {CampaignStage::Plan, "plan_s", &StageTimeouts::plan_s, [](FakeWorld& w) { w.silent_planner = true; }},
      {CampaignStage::Execute, "execution_s", &StageTimeouts::execution_s, [](FakeWorld& w) { w.gateway.no_answer = true; }},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.key);
    Harness h;
    c.silence(h.world);
    Options o = h.options();
    o.stage_timeouts.*c.bound = c.stage == CampaignStage::Execute ? 0.01 : 0.05;
    SupervisorCore core(o, h.s, h.world, h.log);
    expectStageTimeout(h, core, c.stage, c.key);
    // No trial before the executions; one execution attempt, not repeated past the bound.
    EXPECT_EQ(h.world.gateway.trials, c.stage == CampaignStage::Execute ? 1 : 0);
  }
}

TEST(SupervisorCore, StageTimeoutsAreReadAndBadValuesRefusedNamingFileAndKey) {
  test::TempDir dir("undertow-stage-timeouts");
  auto load = [&](const std::string& extra) {
    const std::string file = dir.path() + "/supervisor.yaml";
    std::ofstream(file) << "supervisor_service:\n  watch: [gateway]\n  startup_timeout_s: 5\n  campaign_timeout_s: 60\n"
                        << extra;
    return readOptions(config::Node::loadFile(file).child("supervisor_service"), kVersion);
  };
  const Options o = load("  stage_timeouts: {learning_motion_s: 12, plan_s: 3.5}\n");
  EXPECT_EQ(o.stage_timeouts.learning_motion_s, 12.0);
  EXPECT_EQ(o.stage_timeouts.plan_s, 3.5);
  EXPECT_EQ(o.stage_timeouts.signature_s, StageTimeouts{}.signature_s);
  for (const std::string bad : {"  stage_timeouts: {plan_s: 0}\n", "  stage_timeouts: {execution_s: -1}\n",
                                "  stage_timeouts: {plan_s: soon}\n", "  stage_timeouts: {planning_s: 3}\n"}) {
    try {
      load(bad);
      ADD_FAILURE() << "accepted: " << bad;
    } catch (const config::ConfigError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("supervisor.yaml"), std::string::npos) << what;
      EXPECT_NE(what.find("stage_timeouts"), std::string::npos) << what;
    }
  }
}

TEST(SupervisorCore, AFailedBasicMotionFailsTheCampaignWithItsReason) {
  Harness h;
  h.world.fail_motion = "r3";
  SupervisorCore core(h.options(), h.s, h.world, h.log);
  EXPECT_EQ(core.run(), 1);
  EXPECT_EQ(core.failure(), "learning r3: trial 3 aborted: position limit");
  EXPECT_EQ(core.failureKind(), Failure::Result);
  EXPECT_EQ(core.failedStage(), CampaignStage::Learning);
  std::ifstream in(h.dir.path() + "/out/report.json");
  std::stringstream json;
  json << in.rdbuf();
  EXPECT_NE(json.str().find("\"failure_kind\": \"result\",\n  \"failed_stage\": \"learning\""), std::string::npos) << json.str();
}

TEST(SupervisorCore, AServiceOfAnotherInterfaceVersionIsRefusedBeforeTheStart) {
  Harness h;
  h.world.status("planner").interface_version = kVersion - 1;
  SupervisorCore core(h.options(), h.s, h.world, h.log);
  EXPECT_EQ(core.run(), 1);
  EXPECT_EQ(core.failure(), "interface version mismatch: planner speaks interface 1, this supervisor 2");
  EXPECT_EQ(h.world.stages(), (std::vector<CampaignStage>{CampaignStage::WaitServices, CampaignStage::Failed}));
  for (const auto& c : h.world.commands) EXPECT_NE(c.command, Command::Start);
}

TEST(SupervisorCore, ASilentServiceTimesOutTheStartWithItsName) {
  Harness h;
  h.world.status("gateway").alive = false;
  Options o = h.options();
  o.startup_timeout_s = 0.05;
  SupervisorCore core(o, h.s, h.world, h.log);
  EXPECT_EQ(core.run(), 1);
  EXPECT_EQ(core.failure(), "services not alive within startup_timeout_s: gateway");
}

TEST(SupervisorCore, StoppedDuringTheExecutionsResumesFromTheJournalWithoutRepeatingWhatRan) {
  Harness h;
  const std::string state = h.dir.path() + "/state";
  std::uint64_t id = 0;
  {
    h.world.gateway.stop_after = 1;  // a stop request once FF+FB has run
    SupervisorCore core(h.options(state), h.s, h.world, h.log);
    EXPECT_EQ(core.run(), 3);  // stopped: the state is kept
    EXPECT_EQ(core.failure(), "stopped by signal");
    EXPECT_EQ(h.world.gateway.trials, 1);
    EXPECT_EQ(h.world.commands.back().command, Command::Stop);
    id = core.campaignId();
  }
  FakeWorld again(h.s);  // every service restarted too; the journal is on disk
  SupervisorCore resumed(h.options(state), h.s, again, h.log);
  ASSERT_EQ(resumed.run(), 0) << resumed.failure();
  EXPECT_EQ(resumed.campaignId(), id);              // the same campaign
  ASSERT_FALSE(again.commands.empty());
  EXPECT_EQ(again.commands.front().id, id);         // its START again
  EXPECT_EQ(again.gateway.labels, (std::vector<std::string>{"/fb_only"}));  // FF+FB replayed from the journal
  EXPECT_NE(again.progress.back().json.find("\"ok\": true"), std::string::npos);

  // Finished: a launcher restart has nothing to do, a new launch a new campaign.
  FakeWorld third(h.s);
  Options restarted = h.options(state);
  restarted.restarted = true;
  SupervisorCore after(restarted, h.s, third, h.log);
  EXPECT_EQ(after.run(), 0);
  EXPECT_TRUE(third.commands.empty());
}

/// The stages of `w` with an operator's pause: learning, stopped, learning again.
bool pausedInLearning(const FakeWorld& w) {
  const std::vector<CampaignStage> st = w.stages();
  for (std::size_t i = 1; i + 1 < st.size(); ++i) {
    if (st[i] == CampaignStage::Stopped && st[i - 1] == CampaignStage::Learning && st[i + 1] == CampaignStage::Learning) return true;
  }
  return false;
}

TEST(SupervisorCore, AnOperatorsStopPausesTheCampaignUntilTheResumeOfItsIdThenItFinishes) {
  Harness h;
  h.world.operator_commands.push_back({Command::Stop, 0, "operator", "lunch"});
  h.world.resume_ids = {12345, 0};  // another campaign's START is not a resume of this one
  SupervisorCore core(h.options(), h.s, h.world, h.log);
  ASSERT_EQ(core.run(), 0) << core.failure();
  EXPECT_TRUE(pausedInLearning(h.world));
  const auto stopped = std::find_if(h.world.progress.begin(), h.world.progress.end(),
                                    [](const Progress& p) { return p.stage == CampaignStage::Stopped; });
  ASSERT_NE(stopped, h.world.progress.end());
  EXPECT_EQ(stopped->detail, "stop by operator in learning; `undertow resume` continues");
  EXPECT_FALSE(stopped->finished);
  EXPECT_EQ(std::next(stopped)->detail, "resumed by operator");
  for (const auto& c : h.world.commands) EXPECT_NE(c.command, Command::Stop);  // the core sent no STOP (only STARTs, the final RELEASE)
  EXPECT_EQ(h.world.gateway.labels, (std::vector<std::string>{"/ff_fb", "/fb_only"}));
  EXPECT_EQ(h.world.operator_estops, 0);
  EXPECT_TRUE(h.world.progress.back().finished);
  EXPECT_EQ(h.world.progress.back().stage, CampaignStage::Done);
}

TEST(SupervisorCore, ASignalWhilePausedByAnEstopEndsTheCampaignStoppedWithItsStateKept) {
  Harness h;
  const std::string state = h.dir.path() + "/state";
  h.world.operator_commands.push_back({Command::Estop, 0, "operator", ""});
  h.world.signal_when_paused = true;
  SupervisorCore core(h.options(state), h.s, h.world, h.log);
  EXPECT_EQ(core.run(), 3);
  EXPECT_EQ(core.failure(), "stopped by signal (paused: e-stop by operator)");
  EXPECT_EQ(h.world.operator_estops, 1);
  EXPECT_EQ(h.world.gateway.trials, 0);
  EXPECT_EQ(h.world.commands.back().command, Command::Stop);
  FakeWorld again(h.s);  // a stopped campaign is resumed by the next start
  SupervisorCore resumed(h.options(state), h.s, again, h.log);
  ASSERT_EQ(resumed.run(), 0) << resumed.failure();
  EXPECT_EQ(resumed.campaignId(), core.campaignId());
}

Progress otherCampaign(std::uint64_t id, CampaignStage stage, bool finished = false) {
  Progress p;
  p.campaign_id = id;
  p.stage = stage;
  p.detail = "other";
  p.finished = finished;
  return p;
}

TEST(SupervisorCore, AnotherUnfinishedCampaignPastItsWaitOwnsTheArmAndThisOneIsRefusedSendingNothing) {
  Harness h;
  h.world.other_campaigns.push_back(otherCampaign(1, CampaignStage::Done, true));  // finished: no owner
  h.world.other_campaigns.push_back(otherCampaign(std::numeric_limits<std::uint64_t>::max(), CampaignStage::Learning));
  SupervisorCore core(h.options(), h.s, h.world, h.log);
  EXPECT_EQ(core.run(), 4);
  EXPECT_EQ(core.stage(), CampaignStage::Refused);
  EXPECT_TRUE(h.world.commands.empty());
  const Progress& last = h.world.progress.back();
  EXPECT_EQ(last.stage, CampaignStage::Refused);
  EXPECT_TRUE(last.finished);
  EXPECT_EQ(last.detail, "the arm is owned by campaign " + std::to_string(std::numeric_limits<std::uint64_t>::max()) +
                             " (state learning)");
}

TEST(SupervisorCore, OfTwoCampaignsWaitingTheLaterYieldsAndTheEarlierRuns) {
  {
    Harness h;  // the other one started earlier (smaller id) and waits too: it owns the arm
    h.world.other_campaigns.push_back(otherCampaign(1, CampaignStage::WaitServices));
    SupervisorCore core(h.options(), h.s, h.world, h.log);
    EXPECT_EQ(core.run(), 4);
    EXPECT_TRUE(h.world.commands.empty());
  }
  Harness h;  // the other one started later and waits: this one runs
  h.world.other_campaigns.push_back(otherCampaign(std::numeric_limits<std::uint64_t>::max(), CampaignStage::WaitServices));
  SupervisorCore core(h.options(), h.s, h.world, h.log);
  ASSERT_EQ(core.run(), 0) << core.failure();
  EXPECT_EQ(h.world.progress.back().stage, CampaignStage::Done);
}

}  // namespace
}  // namespace undertow::supervisor
