#include "gateway_service.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <csignal>
#include <cstdlib>
#include <sstream>

#include "undertow/config/environment.hpp"
#include "undertow/config/realtime_priority.hpp"
#include "undertow/dds_runtime/campaign_conversions.hpp"
#include "undertow/dds_runtime/conversions_gateway.hpp"
#include "undertow/dds_runtime/exit_codes.hpp"
#include "undertow/dds_runtime/topics.hpp"
#include "undertow/gateway/gateway_config.hpp"
#include "undertow/kinematics/model_file.hpp"

namespace undertow::services {

namespace {
struct CoreParts {
  gateway::GatewayConfig config;
  std::unique_ptr<gateway::HardwareBackend> backend;
  std::optional<kinematics::SerialChain> arm;
  gateway::ArmModelCheck arm_check;  ///< backend tip vs campaign path; negative = not checked
  std::string campaign_file;
};
namespace cat = metrics::catalog;

const std::vector<std::string> kAbortReasons = {"position_limit", "velocity_limit", "current_limit", "non_finite",
                                                "backend_fault", "watchdog", "estop", "stop", "shutdown", "other"};
const std::vector<std::string> kRejectReasons = {"estop", "stopped", "shutdown", "malformed", "invalid",
                                                 "backend_not_ready", "claimed"};
const std::vector<std::string> kBackendStates = {"unconfigured", "inactive", "idle", "running", "error"};

/// Bounded reason label of a runner abort (TrialRunner's reason texts).
std::string abortReason(const std::string& reason) {
  auto has = [&](const char* s) { return reason.find(s) != std::string::npos; };
  if (has("abort requested: watchdog")) return "watchdog";
  if (has("abort requested: e-stop")) return "estop";
  if (has("abort requested: campaign stop")) return "stop";
  if (has("abort requested: shutdown")) return "shutdown";
  if (has("non-finite")) return "non_finite";
  if (has("backend")) return "backend_fault";  // also a demand the backend refused ("... beyond max_current_mA")
  if (has("position")) return "position_limit";
  if (has("velocity")) return "velocity_limit";
  if (has("saturation") || has("current")) return "current_limit";
  return "other";
}

struct WatchdogSettings {
  bool enabled = true;
  std::vector<std::string> peers{"learning", "supervisor"};
  std::int64_t timeout_ms = 1000;
  std::int64_t check_period_ms = 2;
};

WatchdogSettings loadWatchdog(const dds::ServiceContext& ctx) {
  WatchdogSettings w;
  const config::Node svc = ctx.config.child("gateway_service");
  if (svc.has("watchdog")) {
    const config::Node n = svc.child("watchdog");
    n.rejectUnknownKeys({"enabled", "peers", "timeout_ms", "check_period_ms"});
    w.enabled = n.get<bool>("enabled", w.enabled);
    if (n.has("peers")) {
      w.peers.clear();
      const config::Node p = n.child("peers");
      for (std::size_t i = 0; i < p.size(); ++i) w.peers.push_back(p.at(i).as<std::string>());
      if (w.peers.empty()) n.fail("peers", "a non-empty list of service names");
    }
    w.timeout_ms = n.get<long>("timeout_ms", 1000);
    if (w.timeout_ms < 10 || w.timeout_ms > 600000) n.fail("timeout_ms", "an integer in [10, 600000] [ms]");
    w.check_period_ms = n.get<long>("check_period_ms", 2);
    if (w.check_period_ms < 1 || w.check_period_ms > 100) n.fail("check_period_ms", "an integer in [1, 100] [ms]");
  }
  if (const auto v = config::envInteger("UNDERTOW_GATEWAY_WATCHDOG_TIMEOUT_MS", 10, 600000)) w.timeout_ms = *v;
  return w;
}

std::int64_t unixNs(std::int64_t monotonic_ns) {
  if (monotonic_ns == 0) return 0;
  const std::int64_t now_unix = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                    std::chrono::system_clock::now().time_since_epoch()).count();
  return now_unix - (gateway::monotonicNowNs() - monotonic_ns);
}

double peakRatio(const Eigen::MatrixXd& u, int cols, const Eigen::VectorXd& u_min, const Eigen::VectorXd& u_max) {
  double worst = 0.0;
  for (int k = 0; k < std::min<int>(cols, static_cast<int>(u.cols())); ++k) {
    for (int j = 0; j < std::min<int>(static_cast<int>(u.rows()), static_cast<int>(u_max.size())); ++j) {
      const double v = u(j, k);
      if (!std::isfinite(v)) continue;
      worst = std::max(worst, v >= 0 ? v / u_max[j] : v / u_min[j]);
    }
  }
  return worst;
}

/// The Runtime's options with this gateway's arm (gateway_service.arm_name, default "arm").
dds::RuntimeOptions armRuntimeOptions(dds::ServiceContext& ctx) {
  const config::Node svc = ctx.config.child("gateway_service");
  ctx.arm = svc.get<std::string>("arm_name", "arm");
  if (!gateway::isArmName(ctx.arm)) svc.fail("arm_name", gateway::kArmNameExpectation);
  return ctx.runtimeOptions();
}

std::int64_t loadLeaseNs(const dds::ServiceContext& ctx) {
  const config::Node svc = ctx.config.child("gateway_service");
  const long lease_ms = svc.get<long>("claim_lease_ms", 3000);
  if (lease_ms < 100 || lease_ms > 600000) svc.fail("claim_lease_ms", "an integer in [100, 600000] [ms]");
  return static_cast<std::int64_t>(lease_ms) * 1000000;
}

CoreParts loadCore(const dds::ServiceContext& ctx, int& joint_state_period_ms, double& joint_state_rate_hz) {
  const config::Node svc = ctx.config.child("gateway_service");
  svc.rejectUnknownKeys({"arm_name", "claim_lease_ms", "core_config", "joint_state_period_ms", "joint_state_rate_hz",
                         "watchdog", "arm_model", "campaign_config"});
  joint_state_period_ms = svc.get<int>("joint_state_period_ms", 100);
  if (joint_state_period_ms < 1) svc.fail("joint_state_period_ms", "an integer >= 1 [ms]");
  joint_state_rate_hz = svc.get<double>("joint_state_rate_hz", 50.0);
  if (!(joint_state_rate_hz >= 0.0) || joint_state_rate_hz > 500.0)
    svc.fail("joint_state_rate_hz", "a rate in [0, 500] [Hz] (0 = only at each trial's start and end)");
  std::string core_file = svc.resolvePath(svc.get<std::string>("core_config"));
  if (const char* env = config::envValue("UNDERTOW_GATEWAY_CORE_CONFIG")) core_file = env;
  const config::Node core_root = config::Node::loadFile(core_file);
  const config::Node gw = core_root.child("gateway");
  CoreParts parts;
  parts.config = gateway::GatewayConfig::fromConfig(gw);
  parts.backend = gateway::createConfiguredBackend(gw);
  if (!parts.backend->activate()) throw std::runtime_error("gateway backend: " + parts.backend->lastError());
  // With a campaign (as every service reads it) its arm is the gateway's:
  // the backend must be that arm (checkArmModel: a simulated tip on the path)
  // and the tracking metric uses its chain; arm_model serves runs without one.
  const char* campaign_env = config::envValue("UNDERTOW_CAMPAIGN_CONFIG");
  const bool campaign_from_env = campaign_env != nullptr && *campaign_env != '\0';
  if (svc.has("campaign_config") || campaign_from_env) {
    const campaign::CampaignSettings settings =
        svc.has("campaign_config") ? dds::loadCampaignSettings(svc) : campaign::CampaignSettings::loadFile(campaign_env);
    const std::string key = svc.has("core_config") ? "core_config" : "campaign_config";
    if (settings.arm_name != ctx.arm) {
      svc.fail("arm_name", "the arm the campaign names ('" + settings.arm_name + "' in " + settings.source_file +
                               "), this gateway serves '" + ctx.arm + "'");
    }
    if (settings.arm.joints() != parts.backend->joints()) {
      svc.fail(key, "a backend with the " + std::to_string(settings.arm.joints()) + " joints of the campaign's arm '" +
                        settings.arm.chain().name() + "' (" + settings.source_file + "), it has " +
                        std::to_string(parts.backend->joints()));
    }
    const JointPath base = campaign::makeBasePath(settings);
    try {
      parts.arm_check = parts.backend->checkArmModel(base.q, campaign::basePathPoints(settings),
                                                     campaign::basePathOrientations(settings), base.grid.dt);
    } catch (const std::exception& e) {
      svc.fail(key, "a backend whose arm is the campaign's (" + settings.source_file + "): " + e.what());
    }
    // The campaign's noise seed (campaign.seed) replaces the gateway file's.
    if (settings.noise_seed) parts.backend->setNoiseSeed(*settings.noise_seed);
    parts.arm.emplace(settings.arm.chain());
    parts.campaign_file = settings.source_file;
    return parts;
  }
  if (svc.has("arm_model")) {
    try {
      parts.arm.emplace(kinematics::loadArmChain(svc.resolvePath(svc.get<std::string>("arm_model"))));
    } catch (const kinematics::ModelFileError& e) {
      svc.fail("arm_model", std::string("the arm's MJCF or URDF (") + e.what() + ")");
    }
    if (parts.arm->joints() != parts.backend->joints()) {
      svc.fail("arm_model", "a model with the backend's " + std::to_string(parts.backend->joints()) + " joints, it has " +
                                std::to_string(parts.arm->joints()));
    }
  }
  return parts;
}
/// "" when a thread may switch to SCHED_FIFO `priority`, else why not (tried
/// on a thread of its own, so no thread of the service changes).
std::string fifoRefusal(int priority) {
  std::string why;
  std::thread probe([&why, priority] { why = config::ScopedRealtimePriority(priority, "the control loop").error(); });
  probe.join();
  return why;
}
}  // namespace

GatewayService::GatewayService(dds::ServiceContext& ctx)
    : ctx_(ctx),
      claim_(loadLeaseNs(ctx)),
      runtime_(armRuntimeOptions(ctx)),
      metrics_(ctx, runtime_),
      requests_(runtime_.makeReader<idl::TrialRequest>(dds::topics::kTrialRequest, dds::topics::kProfileTrial)),
      results_(runtime_.makeWriter<idl::TrialResult>(dds::topics::kTrialResult, dds::topics::kProfileTrial)),
      state_(runtime_.makeWriter<idl::JointState>(dds::topics::kJointState, dds::topics::kProfileState,
                                                  [](const idl::JointState& s) { return dds::check(s); })),
      commands_(runtime_.makeReader<idl::CampaignCommand>(dds::topics::kCampaignCommand, dds::topics::kProfileCommand,
                                                          [](const idl::CampaignCommand& c) { return dds::check(c); },
                                                          [this](const idl::CampaignCommand& c) { onCommand(c); })),
      heartbeat_(runtime_, ctx.info.name, std::chrono::milliseconds(ctx.dds.heartbeat_period_ms)) {
  CoreParts core = loadCore(ctx, joint_state_period_ms_, joint_state_rate_hz_);
  const WatchdogSettings wd = loadWatchdog(ctx);
  if (wd.enabled) {
    watchdog_ = std::make_unique<gateway::LinkWatchdog>(wd.peers, wd.timeout_ms);
    watchdog_check_ms_ = wd.check_period_ms;
  }
  // The topside's heartbeats (of this arm: runtime.hpp) feed the watchdog and renew the claim.
  runtime_.makeReader<idl::Heartbeat>(dds::topics::kHeartbeat, dds::topics::kProfileHeartbeat,
                                      [](const idl::Heartbeat& h) { return dds::check(h); },
                                      [this](const idl::Heartbeat& h) {
                                        if (h.state() == idl::HEALTH_STOPPING) return;
                                        const std::int64_t now = gateway::monotonicNowNs();
                                        if (watchdog_) watchdog_->beat(h.service(), now);
                                        std::lock_guard<std::mutex> lock(claim_mutex_);
                                        claim_.renew(h.campaign_id(), now);
                                      });
  if (core.arm_check.position_m >= 0.0) {
    std::ostringstream dev_m, dev_rad;
    dev_m << core.arm_check.position_m;
    dev_rad << core.arm_check.orientation_rad;
    if (core.arm_check.orientation_rad >= 0.0) {
      ctx.log.info("arm model checked: the simulated tip follows the campaign path (position and orientation)",
                   {{"campaign", core.campaign_file}, {"max_deviation_m", dev_m.str()},
                    {"max_orientation_deviation_rad", dev_rad.str()}});
    } else {
      ctx.log.info("arm model checked: the simulated tip follows the campaign path",
                   {{"campaign", core.campaign_file}, {"max_deviation_m", dev_m.str()}});
    }
  }
  if (!runtime_.threadPriorityProblem().empty()) {
    ctx.log.warn("dds.thread_priority not permitted: the DDS threads run on the normal scheduler",
                 {{"thread_priority", static_cast<long>(ctx.dds.thread_priority)}, {"error", runtime_.threadPriorityProblem()}});
  }
  // A loop that may not have its SCHED_FIFO runs on the normal scheduler (a
  // warning naming the key, not a refused trial): more jitter, the same limits.
  if (core.config.clock == gateway::ClockMode::RealTime && core.config.realtime_priority > 0) {
    if (const std::string why = fifoRefusal(core.config.realtime_priority); !why.empty()) {
      ctx.log.warn("realtime_priority not permitted: the control loop runs on the normal scheduler",
                   {{"realtime_priority", static_cast<long>(core.config.realtime_priority)}, {"error", why},
                    {"hint", "root, CAP_SYS_NICE or RLIMIT_RTPRIO >= realtime_priority (systemd LimitRTPRIO)"}});
      core.config.realtime_priority = 0;
    }
  }
  backend_ = std::move(core.backend);
  arm_ = std::move(core.arm);
  runner_ = std::make_unique<gateway::TrialRunner>(*backend_, core.config);
  runner_->setAbortSignal(&abort_);
  runner_->setProgress(&progress_);
  const int n = backend_->joints();
  metrics::AtomicRegistry& reg = metrics_.registry();
  m_.started = reg.counter(cat::gatewayTrialsStarted());
  m_.completed = reg.counter(cat::gatewayTrialsCompleted());
  for (const auto& r : kAbortReasons) m_.aborted[r] = reg.counter(cat::gatewayTrialsAborted(), {{cat::kLabelReason, r}});
  for (const auto& r : kRejectReasons) m_.rejected[r] = reg.counter(cat::gatewayRequestsRejected(), {{cat::kLabelReason, r}});
  m_.period = reg.histogram(cat::gatewayControlPeriod());
  for (int j = 0; j < n; ++j) {
    const metrics::Labels joint{{cat::kLabelJoint, std::to_string(j + 1)}};
    m_.saturated.push_back(reg.counter(cat::gatewaySaturatedSamples(), joint));
    m_.peak_ratio.push_back(reg.gauge(cat::gatewayPeakCurrentRatio(), joint));
    m_.joint_position.push_back(reg.gauge(cat::gatewayJointPosition(), joint));
    m_.joint_current.push_back(reg.gauge(cat::gatewayJointCurrent(), joint));
  }
  m_.tracking_error = reg.gauge(cat::gatewayTrackingError());
  m_.backend_state = std::make_unique<service_metrics::StateGauge>(reg, cat::gatewayBackendState(), kBackendStates, "idle");
  // The backend's wire rejections (atomics of its own) copied on each scrape;
  // every reason it counts is a series from the start.
  for (const auto& r : backend_->inputRejections()) {
    m_.backend_rejected.push_back(reg.counter(cat::gatewayBackendRejected(), {{cat::kLabelReason, r.reason}}));
  }
  reg.addCollectHook([this] {
    const auto now = backend_->inputRejections();
    for (std::size_t i = 0; i < now.size() && i < m_.backend_rejected.size(); ++i) {
      m_.backend_rejected[i].raiseTo(static_cast<double>(now[i].count));
    }
  });
  setBackendState(false);
  last_q_ = Eigen::VectorXd::Zero(n);
  last_qd_ = Eigen::VectorXd::Zero(n);
  last_u_ = Eigen::VectorXd::Zero(n);
  beatIdle();
  if (watchdog_) watchdog_thread_ = std::thread([this] { watchdogLoop(); });
  if (joint_state_rate_hz_ > 0) state_thread_ = std::thread([this] { stateLoop(); });
  // SIGINT/SIGTERM: a running trial stops at once into the safe hold (in the
  // signal thread: run() returns only after the trial's hold).
  ctx_.shutdown.onRequest([this](int sig) {
    if (trial_running_.load()) abort_.trigger(sig == 0 ? "shutdown requested" : sig == SIGINT ? "shutdown (SIGINT)" : "shutdown (SIGTERM)");
  });
  std::string peers;
  for (const auto& p : wd.peers) peers += (peers.empty() ? "" : ",") + p;
  ctx_.log.info("gateway ready", {{"arm", ctx_.arm}, {"claim_lease_ms", static_cast<long>(claim_.leaseNs() / 1000000)},
                                  {"backend", backend_->kind()}, {"joints", n},
                                  {"clock", gateway::toString(core.config.clock)},
                                  {"watchdog_peers", wd.enabled ? peers : std::string("off")},
                                  {"watchdog_timeout_ms", static_cast<long>(wd.timeout_ms)}});
}

void GatewayService::onCommand(const idl::CampaignCommand& c) {
  if (c.kind() == idl::CAMPAIGN_RELEASE) {
    std::lock_guard<std::mutex> lock(claim_mutex_);
    if (claim_.release(c.command_id())) ctx_.log.info("claim released", {{"campaign", c.command_id()}, {"note", c.note()}});
    return;
  }
  if (c.kind() == idl::CAMPAIGN_START) {
    // Only the claim's holder (or any campaign while the arm is free) clears a
    // stop or an e-stop; a START claims nothing (the campaign's first trial does).
    std::uint64_t holder = 0;
    {
      std::lock_guard<std::mutex> lock(claim_mutex_);
      holder = claim_.holder(gateway::monotonicNowNs());
    }
    if (holder != 0 && holder != c.command_id()) {
      ctx_.log.warn("campaign start ignored: the arm is claimed", {{"campaign", c.command_id()}, {"claimed_by", holder},
                                                                   {"issuer", c.issuer()}});
      return;
    }
  }
  if (c.kind() == idl::CAMPAIGN_ESTOP) {
    const bool was = estopped_.exchange(true);
    if (trial_running_.load()) abortForOperator(gateway::OperatorHold::Estop, "e-stop (CAMPAIGN_ESTOP)");
    if (!was) {
      beatIdle();
      ctx_.log.warn("e-stop", {{"issuer", c.issuer()}, {"note", c.note()}});
    }
  } else if (c.kind() == idl::CAMPAIGN_STOP) {
    const bool was = stopped_.exchange(true);
    if (trial_running_.load()) {
      abortForOperator(gateway::OperatorHold::Stop, ("campaign stop (CAMPAIGN_STOP from " + c.issuer() + ")").c_str());
    }
    if (!was) ctx_.log.warn("campaign stop", {{"issuer", c.issuer()}, {"note", c.note()}, {"trial_running", trial_running_.load()}});
  } else if (c.kind() == idl::CAMPAIGN_START) {
    stopped_ = false;
    if (estopped_.exchange(false)) {
      beatIdle();
      ctx_.log.info("e-stop cleared", {{"issuer", c.issuer()}});
    }
  }
}

void GatewayService::abortForOperator(gateway::OperatorHold hold, const char* reason) {
  if (abort_.trigger(reason)) abort_hold_.store(hold);
}

void GatewayService::beatIdle() {
  if (estopped_.load()) {
    heartbeat_.setState(idl::HEALTH_DEGRADED, idl::ACTIVITY_IDLE, "e-stop active", idl::SERVICE_ERROR_ESTOP);
  } else {
    heartbeat_.setState(idl::HEALTH_OK, idl::ACTIVITY_IDLE, "idle");
  }
}

void GatewayService::watchdogLoop() {
  bool reported = false;
  while (!stop_watchdog_.load()) {
    // Idle: a slow poll (the watchdog is armed at each trial's start anyway).
    std::this_thread::sleep_for(std::chrono::milliseconds(trial_running_.load() ? watchdog_check_ms_ : 20));
    if (!trial_running_.load()) {
      reported = false;
      continue;
    }
    const auto status = watchdog_->check(gateway::monotonicNowNs());
    if (status.lost && !abort_.triggered() && !reported) {
      char reason[160];
      std::snprintf(reason, sizeof reason, "watchdog: no heartbeat from the topside for %lld ms (timeout %lld ms)",
                    static_cast<long long>(status.silent_ms), static_cast<long long>(watchdog_->timeoutMs()));
      abort_.trigger(reason);
      reported = true;
    }
  }
}

void GatewayService::stateLoop() {
  const auto period = std::chrono::nanoseconds(static_cast<long long>(1e9 / joint_state_rate_hz_));
  auto next = std::chrono::steady_clock::now();
  Eigen::VectorXd q, qd, u;
  while (!stop_watchdog_.load()) {
    next += period;
    std::this_thread::sleep_until(next);
    if (!trial_running_.load()) continue;
    int done = 0;
    double period_s = 0;
    unsigned long long id = 0;
    {
      std::lock_guard<std::mutex> lock(tap_mutex_);
      done = progress_.load(std::memory_order_acquire);
      if (done > 0) {
        q = result_.q.col(done - 1);
        qd = result_.qd.col(done - 1);
        u = result_.u.col(done - 1);
        period_s = tap_period_s_;
        id = tap_trial_id_;
      }
    }
    if (done > 0) publishState(q, qd, u, id, true, done * period_s);
  }
}

GatewayService::~GatewayService() {
  ctx_.shutdown.onRequest({});
  stop_watchdog_ = true;
  if (watchdog_thread_.joinable()) watchdog_thread_.join();
  if (state_thread_.joinable()) state_thread_.join();
  heartbeat_.stop();
  runtime_.shutdown();  // no callback may run into members being destroyed
  if (backend_) backend_->deactivate();
}

void GatewayService::publishState(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, const Eigen::VectorXd& u,
                                  unsigned long long trial_id, bool running, double time_s) {
  idl::JointState s;
  s.source(ctx_.info.name);
  s.trial_id(trial_id);
  s.sequence_number(++state_seq_);
  s.time_s(time_s);
  s.q_rad(dds::toStd(q));
  s.qd_rad_s(dds::toStd(qd));
  s.u_A(dds::toStd(u));
  s.running(running);
  state_.write(s);
}

void GatewayService::setBackendState(bool running) {
  switch (backend_->state()) {
    case gateway::BackendState::Unconfigured: m_.backend_state->set("unconfigured"); break;
    case gateway::BackendState::Inactive: m_.backend_state->set("inactive"); break;
    case gateway::BackendState::Error: m_.backend_state->set("error"); break;
    case gateway::BackendState::Active: m_.backend_state->set(running ? "running" : "idle"); break;
  }
}

void GatewayService::reject(const std::string& reason_label) { m_.rejected.at(reason_label).inc(); }

void GatewayService::recordTrial(const gateway::TrialRequest& request) {
  const gateway::TrialResult& r = result_;
  // Rejected by the runner, or failed before its loop started (abort_ns
  // marks a loop that stopped early): the request never ran.
  if (r.status == gateway::TrialStatus::Rejected || (r.status == gateway::TrialStatus::Failed && r.abort_ns == 0)) {
    reject("backend_not_ready");
    return;
  }
  m_.started.inc();
  if (r.status == gateway::TrialStatus::Completed) m_.completed.inc();
  else m_.aborted.at(abortReason(r.reason)).inc();
  // Jitter figures of the trial (lateness against the absolute deadlines;
  // zeros in fast-clock mode), as periods.
  for (double late : {r.median_period_jitter_s, r.p99_period_jitter_s, r.max_period_jitter_s}) {
    m_.period.observe(r.period_s + late);
  }
  const int n = std::min<int>(static_cast<int>(m_.saturated.size()), static_cast<int>(r.saturation_count.size()));
  for (int j = 0; j < n; ++j) m_.saturated[static_cast<std::size_t>(j)].inc(static_cast<double>(r.saturation_count[j]));
  const int done = std::min(r.samples_completed, static_cast<int>(r.u.cols()));
  if (done > 0 && r.u.rows() == request.u_max.size()) {
    for (int j = 0; j < std::min<int>(n, static_cast<int>(r.u.rows())); ++j) {
      const double limit = std::max(std::abs(request.u_min[j]), std::abs(request.u_max[j]));
      const double peak = r.u.row(j).leftCols(done).cwiseAbs().maxCoeff();
      if (limit > 0 && std::isfinite(peak)) m_.peak_ratio[static_cast<std::size_t>(j)].set(peak / limit);
      m_.joint_current[static_cast<std::size_t>(j)].set(r.u(j, done - 1));
      if (r.q.rows() == r.u.rows() && r.q.cols() >= done) m_.joint_position[static_cast<std::size_t>(j)].set(r.q(j, done - 1));
    }
  }
  if (arm_ && done > 0 && r.q.rows() == arm_->joints() && request.q_ref.rows() == arm_->joints() &&
      r.q.col(done - 1).allFinite() && request.q_ref.col(done - 1).allFinite()) {
    const double error_m =
        (arm_->tipPosition(request.q_ref.col(done - 1)) - arm_->tipPosition(r.q.col(done - 1))).norm();
    if (std::isfinite(error_m)) m_.tracking_error.set(error_m);
  }
}

void GatewayService::publishResult(const idl::TrialResult& result) {
  bool unmatched = false;
  std::string why;
  const bool sent = results_.writeAnswer(result, dds::topics::kAnswerMatchWait, &unmatched, &why);
  if (unmatched) {
    ctx_.log.warn("trial result published with no reader matched",
                  {{"trial_id", result.trial_id()}, {"waited_ms", static_cast<int>(dds::topics::kAnswerMatchWait.count())}});
  }
  if (!sent) ctx_.log.error("cannot publish trial result", {{"trial_id", result.trial_id()}, {"error", why}});
}

idl::TrialResult GatewayService::handle(const idl::TrialRequest& request) {
  for (const auto& done : recent_) {
    if (done.trial_id() == request.trial_id() && request.trial_id() != 0) {
      ctx_.log.info("duplicate trial request: result sent again, not executed",
                    {{"trial_id", request.trial_id()}, {"status", static_cast<int>(done.status())}});
      publishResult(done);
      return done;
    }
  }
  std::string reason, reason_label;
  gateway::OperatorHold hold = gateway::OperatorHold::None;
  gateway::ClaimDecision claim;
  {
    std::lock_guard<std::mutex> lock(claim_mutex_);
    claim = claim_.request(request.campaign_id(), gateway::monotonicNowNs());
  }
  if (claim.claimed) ctx_.log.info("arm claimed", {{"campaign", request.campaign_id()}, {"trial_id", request.trial_id()}});
  if (!claim.accepted) {
    reason = claim.refusal == gateway::ClaimRefusal::OtherCampaign
                 ? "the arm is claimed by campaign " + std::to_string(claim.holder)
                 : "a request without campaign_id while campaign " + std::to_string(claim.holder) + " holds the arm";
    reason_label = "claimed";
  } else if (estopped_) {
    reason = "e-stop active: no trial runs until the next CAMPAIGN_START";
    reason_label = "estop";
    hold = gateway::OperatorHold::Estop;
  } else if (stopped_) {
    reason = "campaign stopped: no trial runs until the next CAMPAIGN_START";
    reason_label = "stopped";
    hold = gateway::OperatorHold::Stop;
  } else if (ctx_.shutdown.requested()) {
    reason = "gateway shutting down";
    reason_label = "shutdown";
  } else {
    reason = dds::check(request);
    reason_label = "malformed";
  }
  gateway::TrialRequest core;
  if (reason.empty()) {
    core = dds::toCore(request);
    reason = gateway::validateTrialRequest(core, backend_->joints());
    reason_label = "invalid";
  }
  if (!reason.empty()) {
    reject(reason_label);
    requests_.countRejected();
    ctx_.log.warn("trial rejected", {{"trial_id", request.trial_id()}, {"reason", reason}});
    idl::TrialResult rejected = dds::rejectedResult(request.trial_id(), request.motion_id(), reason);
    rejected.operator_hold(dds::toIdl(hold));
    rejected.campaign_id(request.campaign_id());
    rejected.claim_refusal(dds::toIdl(claim.refusal));
    rejected.claimed_by(claim.accepted ? 0 : claim.holder);
    publishResult(rejected);
    return rejected;
  }
  heartbeat_.setState(idl::HEALTH_OK, idl::ACTIVITY_WORKING, "running trial " + std::to_string(request.trial_id()));
  publishState(core.q_ref.col(0), Eigen::VectorXd::Zero(core.joints()), Eigen::VectorXd::Zero(core.joints()),
               request.trial_id(), true, 0.0);
  setBackendState(true);
  ctx_.log.info("trial started", {{"trial_id", request.trial_id()}, {"motion", request.motion_id()},
                                  {"purpose", request.purpose()}, {"samples", core.samples()}});
  abort_.reset();
  abort_hold_.store(gateway::OperatorHold::None);
  {
    std::lock_guard<std::mutex> lock(tap_mutex_);  // the state thread reads no column while run() sizes them
    progress_.store(0);
    tap_period_s_ = core.period_s;
    tap_trial_id_ = request.trial_id();
  }
  if (watchdog_) watchdog_->arm(gateway::monotonicNowNs());
  trial_running_ = true;
  if (estopped_.load()) abortForOperator(gateway::OperatorHold::Estop, "e-stop (CAMPAIGN_ESTOP)");
  if (stopped_.load()) abortForOperator(gateway::OperatorHold::Stop, "campaign stop (CAMPAIGN_STOP)");
  if (ctx_.shutdown.requested()) abort_.trigger("shutdown requested");
  runner_->run(core, result_);
  trial_running_ = false;
  // Only an abort on the signal the operator's command raised first.
  result_.operator_hold = result_.status == gateway::TrialStatus::Aborted && result_.abort_signal_ns != 0
                              ? abort_hold_.load()
                              : gateway::OperatorHold::None;
  {
    std::lock_guard<std::mutex> lock(tap_mutex_);
    progress_.store(0);
  }
  if (ctx_.shutdown.requested() && result_.status == gateway::TrialStatus::Aborted) interrupted_by_shutdown_ = true;
  setBackendState(false);
  if (result_.abort_signal_ns != 0) {
    const double hold_ms = result_.hold_start_ns != 0 ? static_cast<double>(result_.hold_start_ns - result_.abort_signal_ns) * 1e-6 : -1.0;
    ctx_.log.warn("trial aborted on request: safe hold", {
        {"trial_id", request.trial_id()}, {"reason", result_.reason}, {"sample", result_.samples_completed},
        {"signal_unix_ns", static_cast<long long>(unixNs(result_.abort_signal_ns))},
        {"hold_start_unix_ns", static_cast<long long>(unixNs(result_.hold_start_ns))},
        {"signal_to_hold_ms", hold_ms},
        {"hold_peak_current_ratio", peakRatio(result_.hold_u, static_cast<int>(result_.hold_u.cols()), core.u_min, core.u_max)}});
  }
  recordTrial(core);
  ++trials_;
  last_trial_id_ = request.trial_id();
  idl::TrialResult out = dds::toIdl(result_, request.trial_id(), request.motion_id());
  out.campaign_id(request.campaign_id());
  recent_.push_back(out);
  while (recent_.size() > 8) recent_.pop_front();
  publishResult(out);
  const int done = result_.samples_completed;
  if (done > 0) {
    last_q_ = result_.q.col(done - 1);
    last_qd_ = result_.qd.col(done - 1);
    last_u_ = result_.u.col(done - 1);
  }
  publishState(last_q_, last_qd_, last_u_, request.trial_id(), false, done * result_.period_s);
  beatIdle();
  ctx_.log.info("trial done", {{"trial_id", request.trial_id()}, {"motion", request.motion_id()},
                               {"purpose", request.purpose()}, {"status", gateway::toString(result_.status)},
                               {"samples", done}, {"rms_rad", result_.rms_joint_error_rad},
                               {"wall_s", result_.wall_time_s}, {"reason", result_.reason},
                               {"peak_current_ratio", peakRatio(result_.u, done, core.u_min, core.u_max)},
                               {"late_median_us", result_.median_period_jitter_s * 1e6},
                               {"late_p99_us", result_.p99_period_jitter_s * 1e6},
                               {"late_max_us", result_.max_period_jitter_s * 1e6},
                               {"work_median_us", result_.median_tick_work_s * 1e6},
                               {"work_p99_us", result_.p99_tick_work_s * 1e6},
                               {"handoff_median_ns", result_.median_handoff_s * 1e9},
                               {"handoff_p99_ns", result_.p99_handoff_s * 1e9}});
  return out;
}

int GatewayService::run() {
  auto last_state = std::chrono::steady_clock::now();
  while (!ctx_.shutdown.requested()) {
    auto req = requests_.take(std::chrono::milliseconds(std::min(joint_state_period_ms_, 100)));
    if (req) handle(*req);
    if (std::chrono::steady_clock::now() - last_state >= std::chrono::milliseconds(joint_state_period_ms_)) {
      publishState(last_q_, last_qd_, last_u_, last_trial_id_, false, 0.0);
      last_state = std::chrono::steady_clock::now();
    }
  }
  ctx_.log.info("gateway stopping", {{"trials", trials_}, {"trial_interrupted", interrupted_by_shutdown_}});
  return interrupted_by_shutdown_ ? dds::exit_code::kStopped : dds::exit_code::kDone;
}

}  // namespace undertow::services
