// undertow_supervisor: runs the campaign as a state machine over the other
// services and writes the report.
//
//   wait_services -> learning (CAMPAIGN_START; the learning service publishes
//   one pattern per motion) -> signature (synthesis service) -> plan (planner
//   service) -> refine (refinement rounds, campaign.refinement) -> execute the
//   optimum FF+FB and FB-only on the gateway (over DDS) -> report
//   (campaign::writeReport into out_dir) -> done
//
// Refinement round k (refinement.hpp, the same decision functions as the
// in-process campaign, so both give identical results): the copies of the
// kept plan and their u_0 (beginRefinementRound; refused before any trial if
// a u_0 leaves the drive limits) go to learning as one RefinementRequest;
// each copy's LearnedPattern is judged (absorbRefinementCopy: a refused copy
// rolls the round back); then a SignatureRequest (the kept signature, the
// copies with their factors, the trust region refinementLambdaMin) goes to
// synthesis, and the round's DynamicsSignature (a failed recovery rolls
// back) and Plan (finishRefinementRound) are awaited by their round number.
// With a truth model (the simulated plant) each accepted round's true peak
// current is computed as in process (campaign::applyRoundTruth). Log line "refinement round k: ..." per round. The journal
// stage is "refine:<k>" during round k: a restarted supervisor replays the
// rounds before k from the latched copies' patterns (no request re-sent),
// asks synthesis again for every round's signature (round 0 included: the
// latched one is the last round's), and re-sends the request of round k
// (learning ignores nothing: a copy already learned is only republished).
// Watches every service's heartbeat (logs a service that goes silent; a
// replacement that joins late gets the latched patterns/signature and the
// campaign continues); the decisions on them are campaign/supervisor.hpp's
// (typed fields, never the text `detail`): a watched service of another
// interface version (Heartbeat.interface_version != idl::UNDERTOW_INTERFACE_VERSION)
// ends the campaign with "interface version mismatch: ...", one DEGRADED with
// an error that endsCampaign (SERVICE_ERROR_SIGNATURE) with that error.
// SIGINT/SIGTERM: CAMPAIGN_STOP
// at once (from the signal thread: the gateway aborts a running trial into the
// safe hold, learning stops), then exit 3 (stopped; the durable state is kept).
// A failed campaign also sends CAMPAIGN_STOP and exits 1. Exit codes:
// services/common/include/undertow/dds_runtime/exit_codes.hpp.
// One campaign per arm: before it sends its START the supervisor listens to
// ut/campaign_report for at least ownership_listen_s (default 1 s, while it
// waits for the services): another supervisor's unfinished campaign that is
// past wait_services, or that started earlier (smaller id) and waits too,
// owns the arm; this one then exits 4 (refused, exit_codes.hpp) with a log
// line naming that campaign, its state and detail, sends no command and
// publishes a report with stage STAGE_REFUSED (a new campaign's journal record is
// cleared; a resumed one's is kept). Two supervisors started at once: the
// later one yields.
// Operator commands (ut/campaign_command from another issuer, the `undertow`
// CLI): CAMPAIGN_STOP or CAMPAIGN_ESTOP pause the campaign (the gateway holds
// the arm and refuses trials, learning stops between trials; report state
// "stopped", the campaign timeout does not run meanwhile) until a
// CAMPAIGN_START with this campaign's id (`undertow resume`), which continues
// it where it was (an aborted trial is repeated as after a tether cut), or
// SIGINT/SIGTERM (exit 3).
// Publishes progress on ut/campaign_report (latched, key campaign_id, stage enum).
// While waiting for the patterns it re-sends the campaign's START (same id,
// at most once per start_resend_s, default 0.25 s) whenever the learning service's heartbeat
// says ACTIVITY_IDLE: a restarted learning service then resumes from its checkpoint
// (commands are volatile; learning_service.cpp ignores a START of the
// campaign it is running).
//
// Durable state (campaign::CampaignJournal) in <root>/supervisor, root = env
// UNDERTOW_STATE_DIR (undertow_launch --state-dir) or supervisor_service.state_dir
// ("" = none, the default): the campaign record (id, start time, stage) and
// the results of the FF+FB / FB-only executions. A restarted supervisor with
// an unfinished campaign of the same configuration resumes the SAME campaign
// (same id, START re-sent, the latched patterns/signature/plan received
// again, executions already done not run again) and measures campaign_wall_s
// from the original start. Once the report is written the state is reduced
// to the campaign record with stage "done": a launcher restart of this
// service (env UNDERTOW_RESTART_COUNT > 0, killed before it could exit) then
// exits 0 at once, any other start begins a new campaign. A failed campaign's
// state is cleared; a stop by SIGINT/SIGTERM keeps it (the next start
// resumes). Damaged files are logged (file, status) and not loaded: a damaged
// campaign record starts a new campaign, a damaged execution result re-runs
// that execution.
// Config: supervisor_service.{campaign_config, watch, startup_timeout_s,
// campaign_timeout_s, out_dir, truth, state_dir, start_resend_s}; env UNDERTOW_OUT_DIR overrides out_dir;
// metrics: (service_metrics.hpp).
// Env UNDERTOW_LINGER_S=N (undertow_launch --linger N): after the campaign
// (done or failed) keep running, heartbeat and metrics live, for N seconds
// or until SIGINT/SIGTERM, so a dashboard or a test can scrape the final
// figures of every service; the exit code stays the campaign's.
// Metrics: campaign state (init, wait_services, learning, signature, plan,
// refine, execute, report, done, failed), refinement round and T_opt per
// round, peer healthy per watched service (updated
// every 100 ms while the campaign waits, and while lingering), e-stops per
// reason (operator, timeout, service_error: created at 0; "operator" counts
// the operators' e-stops it saw; this supervisor stops a campaign with
// CAMPAIGN_STOP and issues no e-stop itself).

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>

#include "undertow/config/environment.hpp"
#include "undertow/campaign/journal.hpp"
#include "undertow/campaign/refinement.hpp"
#include "undertow/campaign/report.hpp"
#include "undertow/campaign/supervisor.hpp"
#include "undertow/persistence/state_dir.hpp"
#include "undertow/dds_runtime/campaign_conversions.hpp"
#include "undertow/dds_runtime/conversions.hpp"
#include "undertow/dds_runtime/dds_trial_executor.hpp"
#include "undertow/dds_runtime/exit_codes.hpp"
#include "undertow/dds_runtime/heartbeat.hpp"
#include "undertow/dds_runtime/service.hpp"
#include "undertow/dds_runtime/topics.hpp"
#include "undertow/service_metrics/campaign_metrics.hpp"
#include "undertow/service_metrics/service_metrics.hpp"
#include "undertow/math/resampling.hpp"
#include "undertow/campaign/model_truth.hpp"

namespace ud = undertow::dds;
namespace idl = undertow::idl;
namespace campaign = undertow::campaign;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
namespace cat = undertow::metrics::catalog;

namespace {

struct Options {
  std::vector<std::string> watch;
  double startup_timeout_s = 30;
  double campaign_timeout_s = 600;
  std::string out_dir = "out";
  bool truth = true;
  std::string state_dir;       ///< this service's state directory ("" = none)
  double start_resend_s = 0.25; ///< minimum interval between re-sent STARTs [s]
  double ownership_listen_s = 1.0; ///< listen for another campaign on the arm before START [s]
};

Options readOptions(const undertow::config::Node& svc) {
  svc.rejectUnknownKeys({"campaign_config", "watch", "startup_timeout_s", "campaign_timeout_s", "out_dir", "truth",
                         "state_dir", "start_resend_s", "ownership_listen_s"});
  Options o;
  const auto w = svc.child("watch");
  for (std::size_t i = 0; i < w.size(); ++i) o.watch.push_back(w.at(i).as<std::string>());
  o.startup_timeout_s = svc.getPositive("startup_timeout_s");
  o.campaign_timeout_s = svc.getPositive("campaign_timeout_s");
  o.out_dir = svc.get<std::string>("out_dir", "out");
  if (const char* env = undertow::config::envValue("UNDERTOW_OUT_DIR"); env != nullptr && *env != '\0') o.out_dir = env;
  o.truth = svc.get<bool>("truth", true);
  o.state_dir = undertow::persistence::serviceStateDirectory(svc.get<std::string>("state_dir", ""),
                                                             undertow::config::envValue("UNDERTOW_STATE_DIR"), "supervisor");
  if (svc.has("start_resend_s")) o.start_resend_s = svc.getPositive("start_resend_s");
  if (svc.has("ownership_listen_s")) o.ownership_listen_s = svc.getPositive("ownership_listen_s");
  return o;
}

class Supervisor {
 public:
  Supervisor(ud::ServiceContext& ctx)
      : ctx_(ctx),
        svc_(ctx.config.child("supervisor_service")),
        options_(readOptions(svc_)),
        settings_(ud::loadCampaignSettings(svc_)),
        rt_(ctx.runtimeOptions()),
        health_(rt_, std::chrono::milliseconds(std::max(1000, 5 * ctx.dds.heartbeat_period_ms))),
        commands_(rt_.makeWriter<idl::CampaignCommand>(ud::topics::kCampaignCommand, ud::topics::kProfileCommand)),
        reports_(rt_.makeWriter<idl::CampaignReport>(ud::topics::kCampaignReport, ud::topics::kProfileLatched)),
        refinement_requests_(
            rt_.makeWriter<idl::RefinementRequest>(ud::topics::kRefinementRequest, ud::topics::kProfileLatched)),
        signature_requests_(
            rt_.makeWriter<idl::SignatureRequest>(ud::topics::kSignatureRequest, ud::topics::kProfileLatched)),
        operator_commands_(rt_.makeReader<idl::CampaignCommand>(ud::topics::kCampaignCommand, ud::topics::kProfileCommand,
                                                                [](const idl::CampaignCommand& c) { return ud::check(c); })),
        patterns_(rt_.makeReader<idl::LearnedPattern>(ud::topics::kLearnedPattern, ud::topics::kProfileLatched,
                                                      [](const idl::LearnedPattern& p) { return ud::check(p); })),
        signatures_(rt_.makeReader<idl::DynamicsSignature>(ud::topics::kSignature, ud::topics::kProfileLatched,
                                                           [](const idl::DynamicsSignature& s) { return ud::check(s); })),
        plans_(rt_.makeReader<idl::Plan>(ud::topics::kPlan, ud::topics::kProfileLatched,
                                         [](const idl::Plan& p) { return ud::check(p); })),
        executor_(rt_),
        heartbeat_(rt_, ctx.info.name, std::chrono::milliseconds(ctx.dds.heartbeat_period_ms)),
        metrics_(ctx, rt_),
        m_state_(metrics_.registry(), cat::supervisorCampaignState(), stageNames(), toString(Stage::Init)),
        m_round_(metrics_.registry().gauge(cat::supervisorRefinementRound())),
        campaigns_(rt_.makeReader<idl::CampaignReport>(ud::topics::kCampaignReport, ud::topics::kProfileLatched,
                                                       [](const idl::CampaignReport& r) { return ud::check(r); })) {
    for (int k = 0; k <= settings_.refinement.rounds(); ++k) {
      m_round_t_opt_.push_back(
          metrics_.registry().gauge(cat::supervisorRefinementOptimalDuration(), {{cat::kLabelRound, std::to_string(k)}}));
    }
    for (const auto& peer : options_.watch) {
      m_peer_healthy_.emplace_back(peer, metrics_.registry().gauge(cat::supervisorPeerHealthy(), {{cat::kLabelPeer, peer}}));
    }
    for (const char* reason : {"operator", "timeout", "service_error"}) {
      m_estops_.emplace(reason, metrics_.registry().counter(cat::supervisorEstops(), {{cat::kLabelReason, reason}}));
    }
    ctx_.shutdown.onRequest([this](int sig) { sendStop(sig == 0 ? "shutdown requested" : "signal " + std::to_string(sig)); });
  }

  int run() {
    const int rc = campaign();
    double linger_s = 0;
    if (const char* env = undertow::config::envValue("UNDERTOW_LINGER_S"); env != nullptr && *env != '\0') {
      char* end = nullptr;
      linger_s = std::strtod(env, &end);
      if (end == env || *end != '\0' || !(linger_s >= 0)) {
        ctx_.log.error("ignoring UNDERTOW_LINGER_S", {{"value", env}, {"expected", "seconds >= 0"}});
        linger_s = 0;
      }
    }
    if (linger_s > 0) {
      ctx_.log.info("lingering after the campaign", {{"seconds", linger_s}});
      const auto end = Clock::now() + ms(linger_s);
      while (Clock::now() < end && !ctx_.shutdown.waitFor(100ms)) updatePeerHealth();
    }
    return rc;
  }

  ~Supervisor() {
    ctx_.shutdown.onRequest({});
    heartbeat_.stop();
    rt_.shutdown();
  }

  static long long unixNs() {
    return std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch())
        .count();
  }

  /// Opens the journal; resumes its campaign or begins a new one. Returns
  /// false when this process is a launcher restart (env
  /// UNDERTOW_RESTART_COUNT > 0) of a supervisor whose campaign had already
  /// finished (killed between writing the report and exiting): nothing to do.
  bool beginOrResume() {
    const std::uint64_t fingerprint = campaign::campaignFingerprint(settings_);
    if (!options_.state_dir.empty()) {
      journal_ = std::make_unique<campaign::CampaignJournal>(
          options_.state_dir, [this](const std::string& key, undertow::persistence::ReadStatus status, const std::string& message) {
            ctx_.log.error("damaged state file not loaded",
                           {{"key", key}, {"status", undertow::persistence::toString(status)}, {"error", message}});
          });
      ctx_.log.info("state directory", {{"dir", options_.state_dir}, {"temp_files_removed", journal_->removedTempFiles()},
                                        {"damaged_files", journal_->damagedAtStartup().size()}});
      std::string why;
      const char* restarts = undertow::config::envValue("UNDERTOW_RESTART_COUNT");
      const bool restarted = restarts != nullptr && std::atoi(restarts) > 0;
      auto record = journal_->campaign(fingerprint, &why);
      if (record && record->stage == "done") {
        if (restarted) {
          ctx_.log.info("campaign already finished, nothing to resume",
                        {{"campaign", record->campaign_id}, {"restart", restarts}});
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
        ctx_.log.info("campaign resumed", {{"campaign", campaign_id_}, {"stage", record_.stage},
                                           {"elapsed_s", static_cast<double>(unixNs() - record_.start_unix_ns) * 1e-9}});
        return true;
      }
      if (!why.empty() && journal_->store().read("campaign").status != undertow::persistence::ReadStatus::Missing &&
          !journal_->campaign(fingerprint)) {
        ctx_.log.error("campaign state not resumed, starting a new campaign", {{"reason", why}});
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

  /// Seconds since the campaign's (original) start.
  double elapsedS() const { return static_cast<double>(unixNs() - record_.start_unix_ns) * 1e-9; }

  int campaign() {
    if (!beginOrResume()) return 0;
    state(Stage::WaitServices, "");
    const auto startup_deadline = Clock::now() + ms(options_.startup_timeout_s);
    const auto listen_until = Clock::now() + ms(options_.ownership_listen_s);
    for (;;) {
      if (auto owner = owningCampaign()) return refuse(*owner);
      const bool alive = health_.waitAlive(options_.watch, 100ms);
      updatePeerHealth();
      if (auto why = campaign::peerProblem(peerStatuses(), options_.watch, idl::UNDERTOW_INTERFACE_VERSION)) return fail(*why);
      if (alive && Clock::now() >= listen_until) break;
      if (alive) ctx_.shutdown.waitFor(20ms);
      if (ctx_.shutdown.requested()) return fail("stopped by signal");
      if (Clock::now() > startup_deadline) return fail("services not alive within startup_timeout_s: " + missing());
    }
    if (auto owner = owningCampaign()) return refuse(*owner);
    if (!commands_.waitForReaders(1, 10s)) return fail("no learning service reads campaign commands");
    idl::CampaignCommand start_cmd;
    start_cmd.command_id(campaign_id_);
    start_cmd.kind(idl::CAMPAIGN_START);
    start_cmd.issuer(ctx_.info.name);
    commands_.write(start_cmd);
    auto last_start = Clock::now();
    deadline_ = Clock::now() + ms(std::max(0.0, options_.campaign_timeout_s - elapsedS()));

    // 1. learning: one pattern per motion, of this campaign.
    state(Stage::Learning, "");
    std::map<std::string, idl::LearnedPattern> learned;  // basic motions by id
    auto isBasic = [this](const std::string& id) {
      for (const auto& m : settings_.motions) {
        if (m.id == id) return true;
      }
      return false;
    };
    while (learned.size() < settings_.motions.size()) {
      if (auto why = interrupted()) return fail(*why);
      if (Clock::now() - last_start > ms(options_.start_resend_s) && campaign::learnerIdle(peerStatuses())) {
        commands_.write(start_cmd);
        last_start = Clock::now();
        ctx_.log.info("campaign start re-sent", {{"campaign", campaign_id_}, {"reason", "learning idle"}});
      }
      auto p = takePattern(100ms);
      if (!p || !isBasic(p->motion_id())) continue;
      ctx_.log.info("motion learned", {{"motion", p->motion_id()}, {"trials", p->iterations()},
                                       {"final_rms_mm", p->learning_curve_rms_mm().empty() ? -1.0 : p->learning_curve_rms_mm().back()},
                                       {"failure", p->failure()}});
      if (!p->failure().empty()) return fail("learning " + p->motion_id() + ": " + p->failure());
      learned[p->motion_id()] = std::move(*p);
      state(Stage::Learning, std::to_string(learned.size()) + "/" + std::to_string(settings_.motions.size()) + " motions");
    }
    // 2-3. signature and plan from the other services.
    state(Stage::Signature, "");
    // After a restart past round 0 the latched signature is a later round's: ask again.
    if (resume_round_ > 0 && settings_.refinement.rounds() > 0) {
      std::vector<std::string> basics;
      for (const auto& m : settings_.motions) basics.push_back(m.id);
      signature_requests_.write(ud::basicSignatureRequest(basics, campaign_id_));
    }
    std::optional<idl::DynamicsSignature> signature;
    if (auto why = awaitRound(signatures_, 0, signature)) return fail(*why);
    if (!signature->failure().empty()) return fail("signature: " + signature->failure());
    state(Stage::Plan, "condition number " + std::to_string(signature->condition_number()));
    std::optional<idl::Plan> plan;
    if (auto why = awaitRound(plans_, 0, plan)) return fail(*why);
    if (plan->status() != idl::PLAN_OPTIMAL) return fail("plan: " + plan->reason());
    ctx_.log.info("plan received", {{"t_opt_s", plan->t_opt_s()}, {"solve_ms", plan->solve_time_ms()}});

    // 4. the optimum, FF+FB and FB-only, on the gateway.
    campaign::CampaignReport report;
    report.base = campaign::makeBasePath(settings_);
    report.T_base_s = report.base.grid.duration();
    for (const auto& motion : settings_.motions) {
      report.learning.push_back(ud::toOutcome(learned.at(motion.id)));
      report.trials += report.learning.back().trials;
    }
    report.signature = ud::toCore(*signature);
    report.plan = ud::toCore(*plan);
    report.first_plan = report.plan;
    if (!m_round_t_opt_.empty()) m_round_t_opt_[0].set(report.plan.duration_s);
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
        ctx_.log.warn("no model-based truth", {{"error", e.what()}});
      }
    }
    if (!plant_yaml.empty()) {
      truth.signature = [&plant_yaml, &model_truth](const undertow::JointPath& base) {
        model_truth = campaign::computeModelTruth(campaign::modelTruthHelperPath(), plant_yaml, base);
        return model_truth->signature;
      };
      truth.current = [&plant_yaml, &report](const undertow::MotionReference& ref) {
        return campaign::computeModelTruth(campaign::modelTruthHelperPath(), plant_yaml, report.base, {ref})
            .currents.at(0);
      };
    }
    if (auto why = refine(report, truth)) return fail(*why);
    replaying_ = false;
    const undertow::kinematics::Arm& arm = settings_.arm;
    const undertow::TimeScale opt = campaign::planTimeScale(report.plan);
    report.u_opt_motion = campaign::optimumFeedforward(report.plan, settings_.trial.period_s);
    for (const char* id : {"ff_fb", "fb_only"}) {
      if (auto why = interrupted()) return fail(*why);
      state(Stage::Execute, id);
      executor_.setLabel("", id);
      const bool ff = std::string(id) == "ff_fb";
      campaign::JournalingExecutor jexec(executor_, journal_ ? &journal_->store() : nullptr, "exec-trial",
                                         [this](const std::string& key, undertow::persistence::ReadStatus status,
                                                const std::string& message) {
                                           ctx_.log.error("damaged state file not loaded",
                                                          {{"key", key}, {"status", undertow::persistence::toString(status)},
                                                           {"error", message}});
                                         });
      // A trial that did not complete (aborted by the gateway's watchdog on a
      // tether cut, or no answer in time) is repeated, up to max_retries times
      // as in learning: in simulation the repeat is bit-identical.
      campaign::ExecutionOutcome e;
      for (int attempt = 0;; ++attempt) {
        e = campaign::executeMotion(jexec, report.base, arm, opt, ff ? report.u_opt_motion : Eigen::MatrixXd(),
                                    settings_.trial, id);
        ++report.trials;
        ctx_.log.info("optimum executed", {{"id", id}, {"rms_mm", e.rms_mm},
                                           {"status", undertow::gateway::toString(e.result.status)},
                                           {"replayed", jexec.lastReplayed()}, {"attempt", attempt + 1}});
        if (e.result.status == undertow::gateway::TrialStatus::Completed || attempt >= settings_.learning.max_retries) break;
        if (auto why = interrupted()) return fail(*why);
        ctx_.log.warn("execution did not complete, repeating it", {{"id", id}, {"reason", e.result.reason}});
      }
      if (e.result.status != undertow::gateway::TrialStatus::Completed && report.failure.empty()) {
        report.failure = std::string("execution ") + id + ": " + e.result.reason;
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
        ctx_.log.warn("no model-based truth", {{"error", e.what()}});
      }
    }
    m_state_.set(toString(Stage::Report));
    report.campaign_wall_s = elapsedS();
    campaign::writeReport(report, settings_, context, options_.out_dir);
    undertow::service_metrics::publishCampaignFigures(metrics_.registry(), std::to_string(campaign_id_), report, settings_, m_state_.secondsPerState());
    std::ostringstream summary;
    campaign::printSummary(report, settings_, summary);
    std::fputs(summary.str().c_str(), stdout);
    std::fflush(stdout);

    idl::CampaignReport out;
    out.campaign_id(campaign_id_);
    out.stage(ud::toIdl(report.ok ? Stage::Done : Stage::Failed));
    out.detail(report.failure);
    out.finished(true);
    out.t_base_s(report.T_base_s);
    out.t_opt_s(report.plan.duration_s);
    out.tracking_rms_ff_fb_mm(report.executions.size() > 0 ? report.executions[0].rms_mm : 0.0);
    out.tracking_rms_fb_only_mm(report.executions.size() > 1 ? report.executions[1].rms_mm : 0.0);
    out.planner_solve_ms(report.plan.solve_time_ms);
    out.campaign_wall_s(report.campaign_wall_s);
    out.trials(static_cast<uint32_t>(report.trials));
    std::ifstream json(options_.out_dir + "/report.json");
    std::stringstream js;
    js << json.rdbuf();
    out.json(js.str());
    reports_.write(out);
    m_state_.set(toString(report.ok ? Stage::Done : Stage::Failed));
    if (journal_) {  // the report is written: nothing left to resume but the fact
      journal_->clear();
      record_.stage = "done";
      journal_->update(record_);
    }
    ctx_.log.info("campaign finished", {{"ok", report.ok}, {"t_opt_s", report.plan.duration_s},
                                        {"wall_s", report.campaign_wall_s}, {"trials", report.trials},
                                        {"out_dir", options_.out_dir}, {"failure", report.failure}});
    return report.ok ? 0 : 1;
  }

 private:
  using Stage = campaign::CampaignStage;
  static std::chrono::milliseconds ms(double s) { return std::chrono::milliseconds(static_cast<long long>(s * 1000)); }

  static std::vector<std::string> stageNames() {
    std::vector<std::string> names;
    for (int s = static_cast<int>(Stage::Init); s <= static_cast<int>(Stage::Failed); ++s) {
      names.emplace_back(toString(static_cast<Stage>(s)));
    }
    return names;
  }

  /// The watched services' last heartbeats, typed (campaign/service_status.hpp).
  std::vector<campaign::ServiceStatus> peerStatuses() const {
    std::vector<campaign::ServiceStatus> out;
    for (const auto& h : health_.snapshot()) out.push_back(ud::toCore(h));
    return out;
  }

  /// The next LearnedPattern of this campaign (also kept by motion id).
  std::optional<idl::LearnedPattern> takePattern(std::chrono::milliseconds timeout) {
    auto p = patterns_.take(timeout);
    if (!p || p->campaign_id() != campaign_id_) return std::nullopt;
    by_id_[p->motion_id()] = *p;
    return p;
  }

  /// Waits for this campaign's sample of `round` on `reader` (signature or
  /// plan); the reason if interrupted.
  template <class T>
  std::optional<std::string> awaitRound(ud::Reader<T>& reader, int round, std::optional<T>& out) {
    while (!out) {
      if (auto why = interrupted()) return why;
      auto s = reader.take(100ms);
      if (s && s->campaign_id() == campaign_id_ && static_cast<int>(s->round()) == round) out = std::move(*s);
    }
    return std::nullopt;
  }

  /// Waits for the pattern named `name` of this campaign; the reason if interrupted.
  std::optional<std::string> awaitPattern(const std::string& name, idl::LearnedPattern& out) {
    while (by_id_.count(name) == 0) {
      if (auto why = interrupted()) return why;
      takePattern(100ms);
    }
    out = by_id_.at(name);
    return std::nullopt;
  }

  /// The refinement rounds over the services (see the file header): the same
  /// decisions as campaign.cpp's, from refinement.hpp. Fills report.refinement,
  /// and report.signature / plan / trials of the accepted rounds.
  std::optional<std::string> refine(campaign::CampaignReport& report, const campaign::TruthModel& truth) {
    const campaign::RefinementSettings& rs = settings_.refinement;
    for (int k = 1; k <= rs.rounds(); ++k) {
      // Rounds finished before a restart are replayed; the journal keeps its stage.
      if (k >= resume_round_) replaying_ = false;
      state(Stage::Refine, "round " + std::to_string(k), replaying_ ? record_.stage : "refine:" + std::to_string(k));
      m_round_.set(k);
      campaign::RefinementRound round;
      round.round = k;
      const std::vector<campaign::RefinementCopy> copies =
          campaign::beginRefinementRound(round, report.plan, report.signature, rs, settings_.trial);
      bool learned = !copies.empty();
      if (learned && k >= resume_round_) {
        refinement_requests_.write(ud::toIdl(copies, k, campaign_id_, report.base.grid, rs));
      }
      for (std::size_t i = 0; learned && i < copies.size(); ++i) {
        idl::LearnedPattern p;
        if (auto why = awaitPattern(copies[i].motion.id, p)) return why;
        ctx_.log.info("copy learned", {{"motion", p.motion_id()}, {"round", k}, {"trials", p.iterations()},
                                       {"final_rms_mm", p.learning_curve_rms_mm().empty() ? -1.0 : p.learning_curve_rms_mm().back()}});
        learned = campaign::absorbRefinementCopy(round, ud::toOutcome(p), rs);
      }
      if (learned) {
        signature_requests_.write(ud::toIdl(copies, k, campaign_id_, report.signature,
                                            campaign::refinementLambdaMin(report.plan, rs)));
        std::optional<idl::DynamicsSignature> sig;
        if (auto why = awaitRound(signatures_, k, sig)) return why;
        if (!sig->failure().empty()) {
          campaign::failRefinementRound(round, sig->failure());
        } else {
          std::optional<idl::Plan> plan;
          if (auto why = awaitRound(plans_, k, plan)) return why;
          undertow::Plan core = ud::toCore(*plan);
          if (campaign::finishRefinementRound(round, core)) {
            report.signature = ud::toCore(*sig);
            report.plan = std::move(core);
          }
        }
      }
      campaign::applyRoundTruth(round, report, settings_, truth);
      report.trials += round.trials;
      if (static_cast<std::size_t>(k) < m_round_t_opt_.size()) m_round_t_opt_[static_cast<std::size_t>(k)].set(report.plan.duration_s);
      ctx_.log.info("refinement " + campaign::refinementSummary(round),
                    {{"round", k}, {"accepted", round.accepted}, {"t_opt_s", report.plan.duration_s},
                     {"trials", round.trials}, {"reason", round.reason}});
      const bool stop = campaign::refinementStops(round, rs, &report.refinement_converged);
      report.refinement.push_back(std::move(round));
      if (stop) break;
    }
    return std::nullopt;
  }

  std::string missing() const {
    std::string m;
    for (const auto& s : options_.watch) {
      if (!health_.alive(s)) m += (m.empty() ? "" : ", ") + s;
    }
    return m;
  }

  /// Shutdown or timeout -> reason; also logs services that went silent.
  void updatePeerHealth() {
    for (auto& [peer, gauge] : m_peer_healthy_) gauge.set(health_.alive(peer) ? 1.0 : 0.0);
  }

  std::optional<std::string> interrupted() {
    updatePeerHealth();
    if (ctx_.shutdown.requested()) return std::string("stopped by signal");  // CAMPAIGN_STOP already sent
    if (auto why = pausedByOperator()) return why;
    if (Clock::now() > deadline_) return std::string("campaign_timeout_s exceeded in state ") + toString(state_);
    // A service of another interface version, or one that reports an error it
    // cannot recover from by itself, ends the campaign now.
    if (auto why = campaign::peerProblem(peerStatuses(), options_.watch, idl::UNDERTOW_INTERFACE_VERSION)) return why;
    const std::string m = missing();
    if (m != last_missing_) {
      if (!m.empty()) ctx_.log.warn("services silent", {{"services", m}, {"state", toString(state_)}});
      else ctx_.log.info("all services alive", {{"state", toString(state_)}});
      if (m.empty()) heartbeat_.setState(idl::HEALTH_OK, idl::ACTIVITY_WORKING, toString(state_));
      else heartbeat_.setState(idl::HEALTH_DEGRADED, idl::ACTIVITY_WORKING, "silent: " + m, idl::SERVICE_ERROR_PEERS_SILENT);
      last_missing_ = m;
    }
    return std::nullopt;
  }

  /// Enters stage `s`; the journal's stage becomes `stage` ("" = toString(s)).
  void state(Stage s, const std::string& detail, const std::string& stage = "") {
    state_ = s;
    m_state_.set(toString(s));
    heartbeat_.setState(idl::HEALTH_OK, idl::ACTIVITY_WORKING, toString(s));
    ctx_.log.info("campaign state", {{"state", toString(s)}, {"detail", detail}, {"campaign", campaign_id_}});
    // Replaying what a restart found finished, the journal keeps its stage.
    const std::string journal_stage = !stage.empty() ? stage : replaying_ ? record_.stage : toString(s);
    if (journal_ && record_.stage != journal_stage) {
      record_.stage = journal_stage;
      journal_->update(record_);
    }
    idl::CampaignReport r;
    r.campaign_id(campaign_id_);
    r.stage(ud::toIdl(s));
    r.detail(detail);
    reports_.write(r);
  }

  /// Another supervisor's unfinished campaign that owns the arm (see the
  /// file header), from the latched reports seen so far.
  std::optional<idl::CampaignReport> owningCampaign() {
    while (auto r = campaigns_.take(0ms)) others_[r->campaign_id()] = *r;
    for (const auto& [other, r] : others_) {
      if (other == campaign_id_ || r.finished()) continue;
      if (r.stage() != idl::STAGE_WAIT_SERVICES || other < campaign_id_) return r;
    }
    return std::nullopt;
  }

  /// Ends this supervisor without touching the arm: exit 4.
  int refuse(const idl::CampaignReport& owner) {
    m_state_.set(toString(Stage::Failed));
    const char* owner_stage = toString(ud::toCore(owner.stage()));
    ctx_.log.error("campaign refused: the arm is owned by another campaign",
                   {{"campaign", campaign_id_}, {"owner", owner.campaign_id()}, {"owner_state", owner_stage},
                    {"owner_detail", owner.detail()}});
    idl::CampaignReport r;
    r.campaign_id(campaign_id_);
    r.stage(idl::STAGE_REFUSED);
    r.detail("the arm is owned by campaign " + std::to_string(owner.campaign_id()) + " (state " + owner_stage + ")");
    r.finished(true);
    reports_.write(r);
    if (journal_ && !resumed_) journal_->clear();
    return ud::exit_code::kRefused;
  }

  /// An operator's STOP/E-STOP pauses the campaign here until its START
  /// (resume) or a signal (the reason then). See the file header.
  std::optional<std::string> pausedByOperator() {
    std::optional<idl::CampaignCommand> pause;
    while (auto c = operator_commands_.take(0ms)) {
      if (c->issuer() != ctx_.info.name && c->kind() != idl::CAMPAIGN_START) pause = *c;
    }
    if (!pause) return std::nullopt;
    const bool estop = pause->kind() == idl::CAMPAIGN_ESTOP;
    if (estop) m_estops_.at("operator").inc();
    const auto paused_at = Clock::now();
    const std::string what = std::string(estop ? "e-stop" : "stop") + " by " + pause->issuer();
    ctx_.log.warn("campaign paused by an operator", {{"campaign", campaign_id_}, {"kind", estop ? "estop" : "stop"},
                                                     {"issuer", pause->issuer()}, {"note", pause->note()}, {"state", toString(state_)}});
    heartbeat_.setState(idl::HEALTH_OK, idl::ACTIVITY_IDLE, "stopped");
    idl::CampaignReport r;
    r.campaign_id(campaign_id_);
    r.stage(idl::STAGE_STOPPED);
    r.detail(what + " in " + toString(state_) + "; `undertow resume` continues");
    reports_.write(r);
    for (;;) {
      updatePeerHealth();
      if (ctx_.shutdown.requested()) return std::string("stopped by signal (paused: ") + what + ")";
      auto c = operator_commands_.take(100ms);
      if (c && c->kind() == idl::CAMPAIGN_START && c->command_id() == campaign_id_ && c->issuer() != ctx_.info.name) {
        deadline_ += Clock::now() - paused_at;
        ctx_.log.info("campaign resumed by an operator", {{"campaign", campaign_id_}, {"issuer", c->issuer()}, {"state", toString(state_)}});
        heartbeat_.setState(idl::HEALTH_OK, idl::ACTIVITY_WORKING, toString(state_));
        idl::CampaignReport back;
        back.campaign_id(campaign_id_);
        back.stage(ud::toIdl(state_));
        back.detail("resumed by " + c->issuer());
        reports_.write(back);
        return std::nullopt;
      }
    }
  }

  /// CAMPAIGN_STOP of this campaign (once): the gateway aborts a running
  /// trial into the safe hold, learning stops. Thread-safe (the signal thread).
  void sendStop(const std::string& note) {
    if (stop_sent_.exchange(true)) return;
    idl::CampaignCommand stop;
    stop.command_id(campaign_id_ + 1);
    stop.kind(idl::CAMPAIGN_STOP);
    stop.issuer(ctx_.info.name);
    stop.note(note);
    commands_.write(stop);
  }

  int fail(const std::string& why) {
    sendStop(why);
    m_state_.set(toString(Stage::Failed));
    ctx_.log.error("campaign failed", {{"state", toString(state_)}, {"reason", why}});
    idl::CampaignReport r;
    r.campaign_id(campaign_id_);
    r.stage(idl::STAGE_FAILED);
    r.detail(why);
    r.finished(true);
    reports_.write(r);
    // A failed campaign is not resumed; one stopped by a signal is.
    if (journal_ && !ctx_.shutdown.requested()) journal_->clear();
    return ctx_.shutdown.requested() ? ud::exit_code::kStopped : ud::exit_code::kFailed;
  }

  ud::ServiceContext& ctx_;
  undertow::config::Node svc_;
  Options options_;
  campaign::CampaignSettings settings_;
  ud::Runtime rt_;
  ud::HealthMonitor health_;
  ud::Writer<idl::CampaignCommand>& commands_;
  ud::Writer<idl::CampaignReport>& reports_;
  ud::Writer<idl::RefinementRequest>& refinement_requests_;
  ud::Writer<idl::SignatureRequest>& signature_requests_;
  ud::Reader<idl::CampaignCommand>& operator_commands_;  ///< ut/campaign_command: an operator's stop/e-stop/resume
  ud::Reader<idl::LearnedPattern>& patterns_;
  ud::Reader<idl::DynamicsSignature>& signatures_;
  ud::Reader<idl::Plan>& plans_;
  ud::DdsTrialExecutor executor_;
  ud::HeartbeatPublisher heartbeat_;
  undertow::service_metrics::ServiceMetrics metrics_;  // after rt_: destroyed before it
  undertow::service_metrics::StateGauge m_state_;
  undertow::metrics::Gauge m_round_;
  std::vector<undertow::metrics::Gauge> m_round_t_opt_;  // round 0 .. rounds
  std::map<std::string, idl::LearnedPattern> by_id_;   // this campaign's patterns, by motion id
  int resume_round_ = 0;  // rounds before it were finished before a restart
  bool replaying_ = false;  // a restart is replaying the stages before resume_round_
  std::vector<std::pair<std::string, undertow::metrics::Gauge>> m_peer_healthy_;
  std::map<std::string, undertow::metrics::Counter> m_estops_;  ///< by reason
  ud::Reader<idl::CampaignReport>& campaigns_;  ///< every supervisor's reports (this one's too): ownership
  std::map<unsigned long long, idl::CampaignReport> others_;  ///< newest report per campaign id
  bool resumed_ = false;  ///< this campaign was resumed from the journal
  std::atomic<unsigned long long> campaign_id_{0};
  std::atomic<bool> stop_sent_{false};
  std::unique_ptr<campaign::CampaignJournal> journal_;
  undertow::persistence::CampaignRecord record_;
  Clock::time_point deadline_ = Clock::now() + 24h;
  Stage state_ = Stage::Init;
  std::string last_missing_;
};

}  // namespace

int main(int argc, char** argv) {
  return ud::runService(argc, argv, {"supervisor", "Runs the campaign over the services and writes the report."},
                        [](ud::ServiceContext& ctx) {
                          Supervisor s(ctx);
                          return s.run();
                        });
}
