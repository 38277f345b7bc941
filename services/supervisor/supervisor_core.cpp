#include "undertow/supervisor/supervisor_core.hpp"

#include <cstdlib>
#include <fstream>
#include <sstream>

#include "undertow/campaign/model_truth.hpp"
#include "undertow/campaign/report.hpp"
#include "undertow/campaign/supervisor.hpp"
#include "undertow/config/environment.hpp"
#include "undertow/dds_runtime/exit_codes.hpp"
#include "undertow/persistence/state_dir.hpp"

namespace undertow::supervisor {

namespace {
using Clock = std::chrono::steady_clock;
using Stage = campaign::CampaignStage;

std::chrono::milliseconds ms(double s) { return std::chrono::milliseconds(static_cast<long long>(s * 1000)); }

long long unixNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
      .count();
}
}  // namespace

Options readOptions(const config::Node& svc, std::uint32_t interface_version) {
  svc.rejectUnknownKeys({"campaign_config", "watch", "startup_timeout_s", "campaign_timeout_s", "stage_timeouts",
                         "out_dir", "truth", "state_dir", "start_resend_s", "ownership_listen_s"});
  Options o;
  const auto w = svc.child("watch");
  for (std::size_t i = 0; i < w.size(); ++i) o.watch.push_back(w.at(i).as<std::string>());
  o.startup_timeout_s = svc.getPositive("startup_timeout_s");
  o.campaign_timeout_s = svc.getPositive("campaign_timeout_s");
  if (svc.has("stage_timeouts")) {
    const config::Node st = svc.child("stage_timeouts");
    st.rejectUnknownKeys({"learning_motion_s", "signature_s", "plan_s", "execution_s"});
    StageTimeouts& t = o.stage_timeouts;
    for (auto [key, value] : {std::pair<const char*, double*>{"learning_motion_s", &t.learning_motion_s},
                              {"signature_s", &t.signature_s}, {"plan_s", &t.plan_s}, {"execution_s", &t.execution_s}}) {
      if (st.has(key)) *value = st.getPositive(key);
    }
  }
  o.out_dir = svc.get<std::string>("out_dir", "out");
  if (const char* env = config::envValue("UNDERTOW_OUT_DIR"); env != nullptr && *env != '\0') o.out_dir = env;
  o.truth = svc.get<bool>("truth", true);
  o.state_dir = persistence::serviceStateDirectory(svc.get<std::string>("state_dir", ""),
                                                   config::envValue("UNDERTOW_STATE_DIR"), "supervisor");
  if (svc.has("start_resend_s")) o.start_resend_s = svc.getPositive("start_resend_s");
  if (svc.has("ownership_listen_s")) o.ownership_listen_s = svc.getPositive("ownership_listen_s");
  const char* restarts = config::envValue("UNDERTOW_RESTART_COUNT");
  o.restarted = restarts != nullptr && std::atoi(restarts) > 0;
  o.interface_version = interface_version;
  return o;
}

SupervisorCore::SupervisorCore(Options options, campaign::CampaignSettings settings, SupervisorPorts& ports,
                               dds::Logger& log)
    : options_(std::move(options)), settings_(std::move(settings)), ports_(ports), log_(log),
      deadline_(Clock::now() + std::chrono::hours(24)), stage_deadline_(deadline_) {}

void SupervisorCore::bound(const char* key, double seconds, const std::string& what) {
  stage_key_ = key;
  stage_seconds_ = seconds;
  stage_what_ = what;
  stage_deadline_ = Clock::now() + ms(seconds);
}

void SupervisorCore::reportDamage(const std::string& key, persistence::ReadStatus status, const std::string& message) {
  log_.error("damaged state file not loaded", {{"key", key}, {"status", persistence::toString(status)}, {"error", message}});
}

bool SupervisorCore::beginOrResume() {
  const std::uint64_t fingerprint = campaign::campaignFingerprint(settings_);
  if (!options_.state_dir.empty()) {
    journal_ = std::make_unique<campaign::CampaignJournal>(
        options_.state_dir,
        [this](const std::string& key, persistence::ReadStatus status, const std::string& message) {
          reportDamage(key, status, message);
        });
    log_.info("state directory", {{"dir", options_.state_dir}, {"temp_files_removed", journal_->removedTempFiles()},
                                  {"damaged_files", journal_->damagedAtStartup().size()}});
    std::string why;
    auto record = journal_->campaign(fingerprint, &why);
    if (record && record->stage == "done") {
      if (options_.restarted) {
        log_.info("campaign already finished, nothing to resume", {{"campaign", record->campaign_id}});
        return false;
      }
      record.reset();  // a new launch: a new campaign
    }
    if (record) {
      record_ = *record;
      campaign_id_ = record_.campaign_id;
      if (record_.stage.rfind("refine:", 0) == 0) {
        resume_round_ = std::atoi(record_.stage.c_str() + 7);
      } else if (record_.stage == "execute" || record_.stage == "report") {
        resume_round_ = settings_.refinement.rounds() + 1;
      }
      replaying_ = resume_round_ > 0;
      resumed_ = true;
      log_.info("campaign resumed", {{"campaign", campaignId()}, {"stage", record_.stage},
                                     {"elapsed_s", static_cast<double>(unixNs() - record_.start_unix_ns) * 1e-9}});
      return true;
    }
    if (!why.empty() && journal_->store().read("campaign").status != persistence::ReadStatus::Missing &&
        !journal_->campaign(fingerprint)) {
      log_.error("campaign state not resumed, starting a new campaign", {{"reason", why}});
    }
  }
  record_.campaign_id = static_cast<unsigned long long>(std::chrono::system_clock::now().time_since_epoch().count());
  record_.fingerprint = fingerprint;
  record_.start_unix_ns = unixNs();
  record_.stage = "wait_services";
  campaign_id_ = record_.campaign_id;
  if (journal_) journal_->begin(record_);
  return true;
}

double SupervisorCore::elapsedS() const { return static_cast<double>(unixNs() - record_.start_unix_ns) * 1e-9; }

int SupervisorCore::run() {
  if (!beginOrResume()) return dds::exit_code::kDone;
  enter(Stage::WaitServices, "");
  const auto startup_deadline = Clock::now() + ms(options_.startup_timeout_s);
  const auto listen_until = Clock::now() + ms(options_.ownership_listen_s);
  for (;;) {
    if (auto owner = owningCampaign()) return refuse(*owner);
    const std::vector<campaign::ServiceStatus> statuses = ports_.services();
    ports_.onPeers(statuses);
    if (auto why = campaign::peerProblem(statuses, options_.watch, options_.interface_version)) return fail(*why, Failure::Service);
    if (missing(statuses).empty() && Clock::now() >= listen_until) break;
    if (ports_.stopRequested()) return fail("stopped by signal", Failure::Stopped);
    if (Clock::now() > startup_deadline)
      return fail("services not alive within startup_timeout_s: " + missing(statuses), Failure::Startup);
    ports_.waitFor(std::chrono::milliseconds(20));
  }
  if (auto owner = owningCampaign()) return refuse(*owner);
  if (!ports_.learnerListening(std::chrono::seconds(10)))
    return fail("no learning service reads campaign commands", Failure::Startup);
  ports_.sendCommand(Command::Start, campaignId(), "");
  started_ = true;
  auto last_start = Clock::now();
  deadline_ = Clock::now() + ms(std::max(0.0, options_.campaign_timeout_s - elapsedS()));

  // 1. learning: one pattern per basic motion, of this campaign.
  enter(Stage::Learning, "");
  const StageTimeouts& limits = options_.stage_timeouts;
  bound("learning_motion_s", limits.learning_motion_s, "a basic motion learned");
  std::map<std::string, campaign::LearningOutcome> learned;  // basic motions by id
  auto isBasic = [this](const std::string& id) {
    for (const auto& m : settings_.motions) {
      if (m.id == id) return true;
    }
    return false;
  };
  while (learned.size() < settings_.motions.size()) {
    if (auto why = interrupted()) return fail(*why);
    if (Clock::now() - last_start > ms(options_.start_resend_s) && campaign::learnerIdle(ports_.services())) {
      ports_.sendCommand(Command::Start, campaignId(), "");
      last_start = Clock::now();
      log_.info("campaign start re-sent", {{"campaign", campaignId()}, {"reason", "learning idle"}});
    }
    auto p = takePattern();
    if (!p || !isBasic(p->outcome.motion_id)) continue;
    const campaign::LearningOutcome& o = p->outcome;
    log_.info("motion learned", {{"motion", o.motion_id}, {"trials", o.trials},
                                 {"final_rms_mm", o.rms_mm.empty() ? -1.0 : o.rms_mm.back()}, {"failure", o.failure}});
    if (!o.failure.empty()) return fail("learning " + o.motion_id + ": " + o.failure);
    learned[o.motion_id] = o;
    bound("learning_motion_s", limits.learning_motion_s, "a basic motion learned");
    enter(Stage::Learning, std::to_string(learned.size()) + "/" + std::to_string(settings_.motions.size()) + " motions");
  }
  // 2-3. signature and plan from the other services.
  enter(Stage::Signature, "");
  // After a restart past round 0 the latched signature is a later round's: ask again.
  if (resume_round_ > 0 && settings_.refinement.rounds() > 0) {
    std::vector<std::string> basics;
    for (const auto& m : settings_.motions) basics.push_back(m.id);
    ports_.requestBasicSignature(basics, campaignId());
  }
  std::optional<SignatureSample> signature;
  bound("signature_s", limits.signature_s, "the signature of round 0");
  if (auto why = awaitRound(&SupervisorPorts::takeSignature, 0, signature)) return fail(*why);
  if (!signature->failure.empty()) return fail("signature: " + signature->failure);
  bound("plan_s", limits.plan_s, "the plan of round 0");
  enter(Stage::Plan, "condition number " + std::to_string(signature->signature.condition_number));
  std::optional<PlanSample> plan;
  if (auto why = awaitRound(&SupervisorPorts::takePlan, 0, plan)) return fail(*why);
  if (plan->plan.status != PlanStatus::Optimal) return fail("plan: " + plan->plan.message);
  log_.info("plan received", {{"t_opt_s", plan->plan.duration_s}, {"solve_ms", plan->plan.solve_time_ms}});

  // 4. the optimum, FF+FB and FB-only, on the gateway.
  campaign::CampaignReport report;
  report.base = campaign::makeBasePath(settings_);
  report.T_base_s = report.base.grid.duration();
  for (const auto& motion : settings_.motions) {
    report.learning.push_back(learned.at(motion.id));
    report.trials += report.learning.back().trials;
  }
  report.signature = std::move(signature->signature);
  report.plan = std::move(plan->plan);
  report.first_plan = report.plan;
  ports_.onRoundPlanned(0, report.plan.duration_s);
  // Model-based truth for comparison only, from the simulated plant, in the
  // helper process (model_truth.hpp): this process does not link MuJoCo. It
  // gives the plant's signature (T*) and its exact current along a plan.
  campaign::TruthModel truth;
  std::optional<campaign::ModelTruth> model_truth;
  std::string plant_yaml;
  if (options_.truth && !settings_.gateway_config.empty()) {
    try {
      plant_yaml = campaign::plantConfigOfGateway(settings_.gateway_config);
    } catch (const std::exception& e) {
      log_.warn("no model-based truth", {{"error", e.what()}});
    }
  }
  if (!plant_yaml.empty()) {
    truth.signature = [&plant_yaml, &model_truth](const JointPath& base) {
      model_truth = campaign::computeModelTruth(campaign::modelTruthHelperPath(), plant_yaml, base);
      return campaign::TruthSignature{model_truth->signature, model_truth->coulomb};
    };
    truth.current = [&plant_yaml, &report](const MotionReference& ref) {
      return campaign::computeModelTruth(campaign::modelTruthHelperPath(), plant_yaml, report.base, {ref}).currents.at(0);
    };
  }
  if (auto why = refine(report, truth)) return fail(*why);
  replaying_ = false;
  const kinematics::Arm& arm = settings_.arm;
  const TimeScale opt = campaign::planTimeScale(report.plan);
  report.u_opt_motion = campaign::optimumFeedforward(report.plan, settings_);
  for (const char* id : {"ff_fb", "fb_only"}) {
    if (auto why = interrupted()) return fail(*why);
    enter(Stage::Execute, id);
    bound("execution_s", limits.execution_s, std::string("the execution ") + id);
    campaign::TrialExecutor& executor = ports_.executor("", id);
    const bool ff = std::string(id) == "ff_fb";
    campaign::JournalingExecutor jexec(
        executor, journal_ ? &journal_->store() : nullptr, "exec-trial",
        [this](const std::string& key, persistence::ReadStatus status, const std::string& message) {
          reportDamage(key, status, message);
        });
    // A trial that did not complete (aborted by the gateway's watchdog on a
    // tether cut, or no answer in time) is repeated, up to max_retries times
    // as in learning: in simulation the repeat is bit-identical.
    campaign::ExecutionOutcome e;
    for (int attempt = 0;; ++attempt) {
      e = campaign::executeMotion(jexec, report.base, arm, opt, ff ? report.u_opt_motion : Eigen::MatrixXd(),
                                  settings_.trial, id);
      ++report.trials;
      log_.info("optimum executed", {{"id", id}, {"rms_mm", e.rms_mm}, {"status", gateway::toString(e.result.status)},
                                     {"replayed", jexec.lastReplayed()}, {"attempt", attempt + 1}});
      if (e.result.status == gateway::TrialStatus::Completed || attempt >= settings_.learning.max_retries) break;
      if (auto why = interrupted()) return fail(*why);
      log_.warn("execution did not complete, repeating it", {{"id", id}, {"reason", e.result.reason}});
    }
    if (e.result.status != gateway::TrialStatus::Completed && report.failure.empty()) {
      report.failure = std::string("execution ") + id + ": " + e.result.reason;
      report.failure_kind = campaign::CampaignFailure::Result;
      report.failed_stage = Stage::Execute;
    }
    report.executions.push_back(std::move(e));
  }
  report.ok = report.failure.empty();

  // 5. report (model-based truth for comparison only).
  campaign::ReportContext context;
  if (truth.signature) {
    try {
      campaign::applyTruth(report, settings_, truth);
      context.model_file = model_truth->model_file;
      context.current_to_torque = model_truth->current_to_torque;
    } catch (const std::exception& e) {
      log_.warn("no model-based truth", {{"error", e.what()}});
    }
  }
  stage_ = Stage::Report;
  ports_.onStage(Stage::Report);
  report.campaign_wall_s = elapsedS();
  campaign::writeReport(report, settings_, context, options_.out_dir);
  ports_.onFinished(report, campaignId());
  std::ostringstream summary;
  campaign::printSummary(report, settings_, summary);
  std::fputs(summary.str().c_str(), stdout);
  std::fflush(stdout);

  Progress out;
  out.campaign_id = campaignId();
  out.stage = report.ok ? Stage::Done : Stage::Failed;
  out.detail = report.failure;
  out.finished = true;
  out.report = &report;
  out.failure = report.failure_kind;
  out.failed_stage = report.failed_stage.value_or(Stage::Init);
  std::ifstream json(options_.out_dir + "/report.json");
  std::stringstream js;
  js << json.rdbuf();
  out.json = js.str();
  ports_.publishProgress(out);
  stage_ = out.stage;
  ports_.onStage(out.stage);
  if (!report.ok) {
    failure_ = report.failure;
    failure_kind_ = report.failure_kind;
    failed_stage_ = out.failed_stage;
  }
  if (started_) ports_.sendCommand(Command::Release, campaignId(), report.ok ? "done" : "failed");
  if (journal_) {  // the report is written: nothing left to resume but the fact
    journal_->clear();
    record_.stage = "done";
    journal_->update(record_);
  }
  log_.info("campaign finished", {{"ok", report.ok}, {"t_opt_s", report.plan.duration_s},
                                  {"wall_s", report.campaign_wall_s}, {"trials", report.trials},
                                  {"out_dir", options_.out_dir}, {"failure", report.failure}});
  return report.ok ? dds::exit_code::kDone : dds::exit_code::kFailed;
}

std::optional<PatternSample> SupervisorCore::takePattern() {
  auto p = ports_.takePattern(options_.poll);
  if (!p || p->campaign_id != campaignId()) return std::nullopt;
  by_id_[p->outcome.motion_id] = p->outcome;
  return p;
}

template <class Sample>
std::optional<std::string> SupervisorCore::awaitRound(
    std::optional<Sample> (SupervisorPorts::*take)(std::chrono::milliseconds), int round, std::optional<Sample>& out) {
  while (!out) {
    if (auto why = interrupted()) return why;
    auto s = (ports_.*take)(options_.poll);
    if (s && s->campaign_id == campaignId() && s->round == round) out = std::move(*s);
  }
  return std::nullopt;
}

std::optional<std::string> SupervisorCore::awaitPattern(const std::string& id, campaign::LearningOutcome& out) {
  while (by_id_.count(id) == 0) {
    if (auto why = interrupted()) return why;
    takePattern();
  }
  out = by_id_.at(id);
  return std::nullopt;
}

std::optional<std::string> SupervisorCore::refine(campaign::CampaignReport& report, const campaign::TruthModel& truth) {
  const campaign::RefinementSettings& rs = settings_.refinement;
  for (int k = 1; k <= rs.rounds(); ++k) {
    // Rounds finished before a restart are replayed; the journal keeps its stage.
    if (k >= resume_round_) replaying_ = false;
    enter(Stage::Refine, "round " + std::to_string(k), replaying_ ? record_.stage : "refine:" + std::to_string(k));
    ports_.onRoundStarted(k);
    campaign::RefinementRound round;
    round.round = k;
    const std::vector<campaign::RefinementCopy> copies =
        campaign::beginRefinementRound(round, report.plan, report.signature, rs, settings_.trial);
    bool learned = !copies.empty();
    if (learned && k >= resume_round_) ports_.requestRefinement(copies, k, campaignId(), report.base.grid, rs);
    for (std::size_t i = 0; learned && i < copies.size(); ++i) {
      bound("learning_motion_s", options_.stage_timeouts.learning_motion_s, "copy " + copies[i].motion.id + " learned");
      campaign::LearningOutcome p;
      if (auto why = awaitPattern(copies[i].motion.id, p)) return why;
      log_.info("copy learned", {{"motion", p.motion_id}, {"round", k}, {"trials", p.trials},
                                 {"final_rms_mm", p.rms_mm.empty() ? -1.0 : p.rms_mm.back()}});
      learned = campaign::absorbRefinementCopy(round, p, rs);
    }
    if (learned) {
      ports_.requestSignature(copies, k, campaignId(), report.signature, campaign::refinementLambdaMin(report.plan, rs));
      std::optional<SignatureSample> sig;
      bound("signature_s", options_.stage_timeouts.signature_s, "the signature of round " + std::to_string(k));
      if (auto why = awaitRound(&SupervisorPorts::takeSignature, k, sig)) return why;
      if (!sig->failure.empty()) {
        campaign::failRefinementRound(round, sig->failure);
      } else {
        std::optional<PlanSample> plan;
        bound("plan_s", options_.stage_timeouts.plan_s, "the plan of round " + std::to_string(k));
        if (auto why = awaitRound(&SupervisorPorts::takePlan, k, plan)) return why;
        if (campaign::finishRefinementRound(round, plan->plan)) {
          report.signature = std::move(sig->signature);
          report.plan = std::move(plan->plan);
        }
      }
    }
    campaign::applyRoundTruth(round, report, settings_, truth);
    report.trials += round.trials;
    ports_.onRoundPlanned(k, report.plan.duration_s);
    log_.info("refinement " + campaign::refinementSummary(round),
              {{"round", k}, {"accepted", round.accepted}, {"t_opt_s", report.plan.duration_s},
               {"trials", round.trials}, {"reason", round.reason}});
    const bool stop = campaign::refinementStops(round, rs, &report.refinement_converged);
    report.refinement.push_back(std::move(round));
    if (stop) break;
  }
  return std::nullopt;
}

std::string SupervisorCore::missing(const std::vector<campaign::ServiceStatus>& statuses) const {
  std::string m;
  for (const auto& name : options_.watch) {
    bool alive = false;
    for (const auto& s : statuses) alive = alive || (s.service == name && s.alive);
    if (!alive) m += (m.empty() ? "" : ", ") + name;
  }
  return m;
}

std::optional<std::string> SupervisorCore::interrupted() {
  const std::vector<campaign::ServiceStatus> statuses = ports_.services();
  ports_.onPeers(statuses);
  interrupted_kind_ = Failure::Stopped;
  if (ports_.stopRequested()) return std::string("stopped by signal");  // CAMPAIGN_STOP already sent
  if (auto why = pausedByOperator()) return why;
  interrupted_kind_ = Failure::CampaignTimeout;
  if (Clock::now() > deadline_) return std::string("campaign_timeout_s exceeded in state ") + toString(stage_);
  interrupted_kind_ = Failure::StageTimeout;
  if (!stage_key_.empty() && Clock::now() > stage_deadline_) {
    std::ostringstream why;
    why << "stage_timeouts." << stage_key_ << " (" << stage_seconds_ << " s) exceeded in state " << toString(stage_)
        << ": waiting for " << stage_what_;
    return why.str();
  }
  // A service of another interface version, or one that reports an error it
  // cannot recover from by itself, ends the campaign now.
  interrupted_kind_ = Failure::Service;
  if (auto why = campaign::peerProblem(statuses, options_.watch, options_.interface_version)) return why;
  interrupted_kind_ = Failure::None;
  const std::string m = missing(statuses);
  if (m != last_missing_) {
    if (!m.empty()) log_.warn("services silent", {{"services", m}, {"state", toString(stage_)}});
    else log_.info("all services alive", {{"state", toString(stage_)}});
    if (m.empty()) {
      ports_.setOwnStatus(campaign::HealthState::Ok, campaign::ServiceActivity::Working, toString(stage_),
                          campaign::ServiceError::None);
    } else {
      ports_.setOwnStatus(campaign::HealthState::Degraded, campaign::ServiceActivity::Working, "silent: " + m,
                          campaign::ServiceError::PeersSilent);
    }
    last_missing_ = m;
  }
  return std::nullopt;
}

void SupervisorCore::enter(Stage s, const std::string& detail, const std::string& journal_stage_in) {
  stage_ = s;
  ports_.onStage(s);
  ports_.setOwnStatus(campaign::HealthState::Ok, campaign::ServiceActivity::Working, toString(s),
                      campaign::ServiceError::None);
  log_.info("campaign state", {{"state", toString(s)}, {"detail", detail}, {"campaign", campaignId()}});
  // Replaying what a restart found finished, the journal keeps its stage.
  const std::string journal_stage = !journal_stage_in.empty() ? journal_stage_in : replaying_ ? record_.stage : toString(s);
  if (journal_ && record_.stage != journal_stage) {
    record_.stage = journal_stage;
    journal_->update(record_);
  }
  publishStage(s, detail);
}

void SupervisorCore::publishStage(Stage stage, const std::string& detail, bool finished) {
  Progress r;
  r.campaign_id = campaignId();
  r.stage = stage;
  r.detail = detail;
  r.finished = finished;
  ports_.publishProgress(r);
}

std::optional<Progress> SupervisorCore::owningCampaign() {
  while (auto p = ports_.takeCampaignProgress(std::chrono::milliseconds(0))) others_[p->campaign_id] = *p;
  for (const auto& [other, p] : others_) {
    if (other == campaignId() || p.finished) continue;
    if (p.stage != Stage::WaitServices || other < campaignId()) return p;
  }
  return std::nullopt;
}

int SupervisorCore::refuse(const Progress& owner) {
  stage_ = Stage::Refused;
  ports_.onStage(Stage::Refused);
  failure_ = "the arm is owned by campaign " + std::to_string(owner.campaign_id) + " (state " + toString(owner.stage) + ")";
  log_.error("campaign refused: the arm is owned by another campaign",
             {{"campaign", campaignId()}, {"owner", owner.campaign_id}, {"owner_state", toString(owner.stage)},
              {"owner_detail", owner.detail}});
  publishStage(Stage::Refused, failure_, true);
  if (journal_ && !resumed_) journal_->clear();
  return dds::exit_code::kRefused;
}

std::optional<std::string> SupervisorCore::pausedByOperator() {
  std::optional<OperatorCommand> pause;
  while (auto c = ports_.takeOperatorCommand(std::chrono::milliseconds(0))) {
    if (c->command != Command::Start) pause = *c;
  }
  if (!pause) return std::nullopt;
  const bool estop = pause->command == Command::Estop;
  if (estop) ports_.onOperatorEstop();
  const auto paused_at = Clock::now();
  const std::string what = std::string(estop ? "e-stop" : "stop") + " by " + pause->issuer;
  log_.warn("campaign paused by an operator", {{"campaign", campaignId()}, {"kind", estop ? "estop" : "stop"},
                                               {"issuer", pause->issuer}, {"note", pause->note}, {"state", toString(stage_)}});
  ports_.setOwnStatus(campaign::HealthState::Ok, campaign::ServiceActivity::Idle, "stopped", campaign::ServiceError::None);
  publishStage(Stage::Stopped, what + " in " + toString(stage_) + "; `undertow resume` continues");
  for (;;) {
    ports_.onPeers(ports_.services());
    if (ports_.stopRequested()) return std::string("stopped by signal (paused: ") + what + ")";
    auto c = ports_.takeOperatorCommand(options_.poll);
    if (c && c->command == Command::Start && c->command_id == campaignId()) {
      deadline_ += Clock::now() - paused_at;
      stage_deadline_ += Clock::now() - paused_at;
      log_.info("campaign resumed by an operator", {{"campaign", campaignId()}, {"issuer", c->issuer}, {"state", toString(stage_)}});
      ports_.setOwnStatus(campaign::HealthState::Ok, campaign::ServiceActivity::Working, toString(stage_),
                          campaign::ServiceError::None);
      publishStage(stage_, "resumed by " + c->issuer);
      return std::nullopt;
    }
  }
}

void SupervisorCore::sendStop(const std::string& note) {
  if (stop_sent_.exchange(true)) return;
  ports_.sendCommand(Command::Stop, campaignId() + 1, note);
}

int SupervisorCore::fail(const std::string& why, Failure kind) {
  sendStop(why);
  failure_ = why;
  const bool stopped = ports_.stopRequested();
  failure_kind_ = stopped ? Failure::Stopped
                  : kind != Failure::None ? kind
                  : interrupted_kind_ != Failure::None ? interrupted_kind_
                                                        : Failure::Result;
  interrupted_kind_ = Failure::None;
  const Stage was = stage_;
  failed_stage_ = was;
  stage_ = Stage::Failed;
  ports_.onStage(Stage::Failed);
  log_.error("campaign failed", {{"state", toString(was)}, {"failure", toString(failure_kind_)}, {"reason", why}});
  Progress r;
  r.campaign_id = campaignId();
  r.stage = Stage::Failed;
  r.detail = why;
  r.finished = true;
  r.failure = failure_kind_;
  r.failed_stage = was;
  // The report file says it too (a failure before the report has no figures).
  campaign::FailedCampaign record{campaignId(), why, failure_kind_, was, settings_.source_file, elapsedS()};
  try {
    if (!options_.out_dir.empty()) campaign::writeFailureReport(record, options_.out_dir);
    std::ifstream json(options_.out_dir + "/report.json");
    std::stringstream js;
    js << json.rdbuf();
    r.json = js.str();
  } catch (const std::exception& e) {
    log_.warn("cannot write the failure report", {{"out_dir", options_.out_dir}, {"error", e.what()}});
  }
  ports_.publishProgress(r);
  // A failed campaign is not resumed; one stopped by a signal is.
  if (!stopped && started_) ports_.sendCommand(Command::Release, campaignId(), "failed");
  if (journal_ && !stopped) journal_->clear();
  return stopped ? dds::exit_code::kStopped : dds::exit_code::kFailed;
}

}  // namespace undertow::supervisor
