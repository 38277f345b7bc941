// undertow_supervisor: runs the campaign over the other services and writes
// the report. The state machine, the journal, resume and the decisions are
// the DDS-free SupervisorCore (undertow/supervisor/supervisor_core.hpp, read
// its header); this file is its DDS adapter: DdsPorts maps the core's ports
// onto topics (heartbeats through a HealthMonitor, latched patterns,
// signatures and plans, commands, refinement and signature requests,
// DdsTrialExecutor for the trials, ut/campaign_report for progress and, read
// back, the other supervisors' campaigns (one campaign per arm),
// ut/campaign_command from other issuers for an operator's stop/e-stop/resume),
// its own heartbeat and its metrics.
//
// Exit codes (services/common/include/undertow/dds_runtime/exit_codes.hpp):
// 0 done, 1 failed (CAMPAIGN_STOP sent), 3 stopped by SIGINT/SIGTERM
// (CAMPAIGN_STOP sent at once from the signal thread: the gateway aborts a
// running trial into the safe hold, learning stops; the durable state is
// kept), 4 refused (another campaign owns the arm; nothing sent).
// Config: supervisor_service.{campaign_config, watch, startup_timeout_s,
// campaign_timeout_s, out_dir, truth, state_dir, start_resend_s,
// ownership_listen_s}; env
// UNDERTOW_OUT_DIR overrides out_dir, UNDERTOW_STATE_DIR the state root
// (undertow_launch --state-dir), UNDERTOW_RESTART_COUNT marks a launcher restart.
// Env UNDERTOW_LINGER_S=N (undertow_launch --linger N): after the campaign
// (done or failed) keep running, heartbeat and metrics live, for N seconds
// or until SIGINT/SIGTERM, so a dashboard or a test can scrape the final
// figures of every service; the exit code stays the campaign's.
// Metrics: campaign state (init, wait_services, learning, signature, plan,
// refine, execute, report, done, failed), refinement round and T_opt per
// round, peer healthy per watched service (updated while the campaign waits,
// and while lingering), e-stops per reason (operator, timeout, service_error:
// created at 0; "operator" counts the operators' e-stops it saw; this
// supervisor stops a campaign with CAMPAIGN_STOP and issues no e-stop itself).
// A refused campaign shows as "failed" in the state metric.

#include <algorithm>
#include <map>
#include <memory>
#include <mutex>

#include "undertow/config/environment.hpp"
#include "undertow/dds_runtime/campaign_conversions.hpp"
#include "undertow/dds_runtime/conversions.hpp"
#include "undertow/dds_runtime/dds_trial_executor.hpp"
#include "undertow/dds_runtime/heartbeat.hpp"
#include "undertow/dds_runtime/service.hpp"
#include "undertow/dds_runtime/topics.hpp"
#include "undertow/service_metrics/campaign_metrics.hpp"
#include "undertow/service_metrics/service_metrics.hpp"
#include "undertow/supervisor/supervisor_core.hpp"

namespace ud = undertow::dds;
namespace idl = undertow::idl;
namespace campaign = undertow::campaign;
namespace sv = undertow::supervisor;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
namespace cat = undertow::metrics::catalog;

namespace {

using Stage = campaign::CampaignStage;

std::vector<std::string> stageNames() {
  std::vector<std::string> names;
  for (int s = static_cast<int>(Stage::Init); s <= static_cast<int>(Stage::Failed); ++s) {
    names.emplace_back(toString(static_cast<Stage>(s)));
  }
  return names;
}

/// The executions' executor: a result is awaited at most stage_timeouts.execution_s
/// beyond the trial (default 30 s), so that the core sees the stage's bound pass.
ud::DdsTrialExecutorOptions executorOptions(const sv::Options& options) {
  ud::DdsTrialExecutorOptions o;
  const auto bound = std::chrono::milliseconds(static_cast<long long>(options.stage_timeouts.execution_s * 1000));
  o.result_timeout = std::min(o.result_timeout, bound);
  return o;
}

/// The core's ports over DDS, and this service's heartbeat and metrics.
class DdsPorts final : public sv::SupervisorPorts {
 public:
  DdsPorts(ud::ServiceContext& ctx, const sv::Options& options, const campaign::CampaignSettings& settings)
      : ctx_(ctx),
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
        campaigns_(rt_.makeReader<idl::CampaignReport>(ud::topics::kCampaignReport, ud::topics::kProfileLatched,
                                                       [](const idl::CampaignReport& r) { return ud::check(r); })),
        patterns_(rt_.makeReader<idl::LearnedPattern>(ud::topics::kLearnedPattern, ud::topics::kProfileLatched,
                                                      [](const idl::LearnedPattern& p) { return ud::check(p); })),
        signatures_(rt_.makeReader<idl::DynamicsSignature>(ud::topics::kSignature, ud::topics::kProfileLatched,
                                                           [](const idl::DynamicsSignature& s) { return ud::check(s); })),
        plans_(rt_.makeReader<idl::Plan>(ud::topics::kPlan, ud::topics::kProfileLatched,
                                         [](const idl::Plan& p) { return ud::check(p); })),
        executor_(rt_, executorOptions(options)),
        heartbeat_(rt_, ctx.info.name, std::chrono::milliseconds(ctx.dds.heartbeat_period_ms)),
        metrics_(ctx, rt_),
        settings_(settings),
        m_state_(metrics_.registry(), cat::supervisorCampaignState(), stageNames(), toString(Stage::Init)),
        m_round_(metrics_.registry().gauge(cat::supervisorRefinementRound())) {
    for (int k = 0; k <= settings.refinement.rounds(); ++k) {
      m_round_t_opt_.push_back(
          metrics_.registry().gauge(cat::supervisorRefinementOptimalDuration(), {{cat::kLabelRound, std::to_string(k)}}));
    }
    for (const auto& peer : options.watch) {
      m_peer_healthy_.emplace_back(peer, metrics_.registry().gauge(cat::supervisorPeerHealthy(), {{cat::kLabelPeer, peer}}));
    }
    for (const char* reason : {"operator", "timeout", "service_error"}) {
      m_estops_.emplace(reason, metrics_.registry().counter(cat::supervisorEstops(), {{cat::kLabelReason, reason}}));
    }
  }

  ~DdsPorts() override {
    heartbeat_.stop();
    rt_.shutdown();
  }

  std::vector<campaign::ServiceStatus> services() override {
    std::vector<campaign::ServiceStatus> out;
    for (const auto& h : health_.snapshot()) out.push_back(ud::toCore(h));
    return out;
  }
  bool waitFor(std::chrono::milliseconds timeout) override { return ctx_.shutdown.waitFor(timeout); }
  bool stopRequested() override { return ctx_.shutdown.requested(); }
  bool learnerListening(std::chrono::milliseconds timeout) override { return commands_.waitForReaders(1, timeout); }
  void sendCommand(sv::Command command, std::uint64_t command_id, const std::string& note) override {
    idl::CampaignCommand c;
    c.command_id(command_id);
    c.kind(command == sv::Command::Start  ? idl::CAMPAIGN_START
           : command == sv::Command::Stop   ? idl::CAMPAIGN_STOP
           : command == sv::Command::Estop  ? idl::CAMPAIGN_ESTOP
                                            : idl::CAMPAIGN_RELEASE);
    if (command == sv::Command::Start) {  // the campaign's trials and beats claim the gateway (arm_claim.hpp)
      executor_.setCampaign(command_id);
      heartbeat_.setCampaign(command_id);
    } else if (command == sv::Command::Release) {
      heartbeat_.setCampaign(0);
    }
    c.issuer(ctx_.info.name);
    c.note(note);
    std::lock_guard<std::mutex> lock(command_mutex_);
    commands_.write(c);
  }
  void requestRefinement(const std::vector<campaign::RefinementCopy>& copies, int round, std::uint64_t campaign_id,
                         const undertow::BaseGrid& grid, const campaign::RefinementSettings& refinement) override {
    refinement_requests_.write(ud::toIdl(copies, round, campaign_id, grid, refinement));
  }
  void requestSignature(const std::vector<campaign::RefinementCopy>& copies, int round, std::uint64_t campaign_id,
                        const undertow::DynamicsSignature& previous, const Eigen::VectorXd& lambda_min) override {
    signature_requests_.write(ud::toIdl(copies, round, campaign_id, previous, lambda_min));
  }
  void requestBasicSignature(const std::vector<std::string>& motion_ids, std::uint64_t campaign_id) override {
    signature_requests_.write(ud::basicSignatureRequest(motion_ids, campaign_id));
  }
  std::optional<sv::PatternSample> takePattern(std::chrono::milliseconds timeout) override {
    auto p = patterns_.take(timeout);
    if (!p) return std::nullopt;
    return sv::PatternSample{p->campaign_id(), ud::toOutcome(*p)};
  }
  std::optional<sv::SignatureSample> takeSignature(std::chrono::milliseconds timeout) override {
    auto s = signatures_.take(timeout);
    if (!s) return std::nullopt;
    sv::SignatureSample out;
    out.campaign_id = s->campaign_id();
    out.round = static_cast<int>(s->round());
    out.failure = s->failure();
    if (out.failure.empty()) out.signature = ud::toCore(*s);
    return out;
  }
  std::optional<sv::PlanSample> takePlan(std::chrono::milliseconds timeout) override {
    auto p = plans_.take(timeout);
    if (!p) return std::nullopt;
    return sv::PlanSample{p->campaign_id(), static_cast<int>(p->round()), ud::toCore(*p)};
  }
  std::optional<sv::OperatorCommand> takeOperatorCommand(std::chrono::milliseconds timeout) override {
    const auto end = Clock::now() + timeout;
    for (;;) {
      auto c = operator_commands_.take(std::max(std::chrono::milliseconds(0),
                                                std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now())));
      if (!c) return std::nullopt;
      if (c->issuer() == ctx_.info.name) continue;  // this supervisor's own START/STOP
      if (c->kind() == idl::CAMPAIGN_RELEASE) continue;  // for the gateway's claim
      sv::OperatorCommand out;
      out.command = c->kind() == idl::CAMPAIGN_START ? sv::Command::Start
                    : c->kind() == idl::CAMPAIGN_STOP ? sv::Command::Stop
                                                      : sv::Command::Estop;
      out.command_id = c->command_id();
      out.issuer = c->issuer();
      out.note = c->note();
      return out;
    }
  }
  std::optional<sv::Progress> takeCampaignProgress(std::chrono::milliseconds timeout) override {
    auto r = campaigns_.take(timeout);
    if (!r) return std::nullopt;
    sv::Progress out;
    out.campaign_id = r->campaign_id();
    out.stage = ud::toCore(r->stage());
    out.detail = r->detail();
    out.finished = r->finished();
    return out;
  }
  campaign::TrialExecutor& executor(const std::string& motion_id, const std::string& purpose) override {
    executor_.setLabel(motion_id, purpose);
    return executor_;
  }
  void publishProgress(const sv::Progress& p) override {
    idl::CampaignReport r;
    r.campaign_id(p.campaign_id);
    r.stage(ud::toIdl(p.stage));
    r.detail(p.detail);
    r.finished(p.finished);
    r.failure(ud::toIdl(p.failure));
    r.failed_stage(ud::toIdl(p.failed_stage));
    if (const campaign::CampaignReport* report = p.report) {
      r.t_base_s(report->T_base_s);
      r.t_opt_s(report->plan.duration_s);
      r.tracking_rms_ff_fb_mm(report->executions.size() > 0 ? report->executions[0].rms_mm : 0.0);
      r.tracking_rms_fb_only_mm(report->executions.size() > 1 ? report->executions[1].rms_mm : 0.0);
      r.planner_solve_ms(report->plan.solve_time_ms);
      r.campaign_wall_s(report->campaign_wall_s);
      r.trials(static_cast<uint32_t>(report->trials));
      r.json(p.json);
    }
    reports_.write(r);
  }
  void setOwnStatus(campaign::HealthState state, campaign::ServiceActivity activity, const std::string& detail,
                    campaign::ServiceError error) override {
    heartbeat_.setState(ud::toIdl(state), ud::toIdl(activity), detail, ud::toIdl(error));
  }
  void onStage(Stage s) override { m_state_.set(toString(s == Stage::Refused ? Stage::Failed : s)); }
  void onOperatorEstop() override { m_estops_.at("operator").inc(); }
  void onRoundStarted(int round) override { m_round_.set(round); }
  void onRoundPlanned(int round, double t_opt_s) override {
    if (round >= 0 && static_cast<std::size_t>(round) < m_round_t_opt_.size()) {
      m_round_t_opt_[static_cast<std::size_t>(round)].set(t_opt_s);
    }
  }
  void onPeers(const std::vector<campaign::ServiceStatus>& statuses) override {
    for (auto& [peer, gauge] : m_peer_healthy_) {
      bool alive = false;
      for (const auto& s : statuses) alive = alive || (s.service == peer && s.alive);
      gauge.set(alive ? 1.0 : 0.0);
    }
  }
  void onFinished(const campaign::CampaignReport& report, std::uint64_t campaign_id) override {
    undertow::service_metrics::publishCampaignFigures(metrics_.registry(), std::to_string(campaign_id), report, settings_,
                                                      m_state_.secondsPerState());
  }

 private:
  ud::ServiceContext& ctx_;
  ud::Runtime rt_;
  ud::HealthMonitor health_;
  ud::Writer<idl::CampaignCommand>& commands_;
  std::mutex command_mutex_;
  ud::Writer<idl::CampaignReport>& reports_;
  ud::Writer<idl::RefinementRequest>& refinement_requests_;
  ud::Writer<idl::SignatureRequest>& signature_requests_;
  ud::Reader<idl::CampaignCommand>& operator_commands_;  ///< ut/campaign_command: an operator's stop/e-stop/resume
  ud::Reader<idl::CampaignReport>& campaigns_;           ///< every supervisor's reports (this one's too): ownership
  ud::Reader<idl::LearnedPattern>& patterns_;
  ud::Reader<idl::DynamicsSignature>& signatures_;
  ud::Reader<idl::Plan>& plans_;
  ud::DdsTrialExecutor executor_;
  ud::HeartbeatPublisher heartbeat_;
  undertow::service_metrics::ServiceMetrics metrics_;  // after rt_: destroyed before it
  const campaign::CampaignSettings& settings_;
  undertow::service_metrics::StateGauge m_state_;
  undertow::metrics::Gauge m_round_;
  std::vector<undertow::metrics::Gauge> m_round_t_opt_;  // round 0 .. rounds
  std::vector<std::pair<std::string, undertow::metrics::Gauge>> m_peer_healthy_;
  std::map<std::string, undertow::metrics::Counter> m_estops_;  ///< by reason
};

int runSupervisor(ud::ServiceContext& ctx) {
  const undertow::config::Node svc = ctx.config.child("supervisor_service");
  const sv::Options options = sv::readOptions(svc, idl::UNDERTOW_INTERFACE_VERSION);
  const campaign::CampaignSettings settings = ud::loadCampaignSettings(svc);
  ctx.arm = settings.arm_name;  // samples of other arms (their campaigns too) are not seen (runtime.hpp)
  DdsPorts ports(ctx, options, settings);
  sv::SupervisorCore core(options, settings, ports, ctx.log);
  ctx.shutdown.onRequest([&core](int sig) { core.sendStop(sig == 0 ? "shutdown requested" : "signal " + std::to_string(sig)); });
  const int rc = core.run();
  double linger_s = 0;
  if (const char* env = undertow::config::envValue("UNDERTOW_LINGER_S"); env != nullptr && *env != '\0') {
    char* end = nullptr;
    linger_s = std::strtod(env, &end);
    if (end == env || *end != '\0' || !(linger_s >= 0)) {
      ctx.log.error("ignoring UNDERTOW_LINGER_S", {{"value", env}, {"expected", "seconds >= 0"}});
      linger_s = 0;
    }
  }
  if (linger_s > 0) {
    ctx.log.info("lingering after the campaign", {{"seconds", linger_s}});
    const auto end = Clock::now() + std::chrono::milliseconds(static_cast<long long>(linger_s * 1000));
    while (Clock::now() < end && !ctx.shutdown.waitFor(100ms)) ports.onPeers(ports.services());
  }
  ctx.shutdown.onRequest({});
  return rc;
}

}  // namespace

int main(int argc, char** argv) {
  return ud::runService(argc, argv, {"supervisor", "Runs the campaign over the services and writes the report."},
                        runSupervisor);
}
