#pragma once
// The gateway service: undertow::gateway::TrialRunner on the configured
// HardwareBackend, driven over DDS.
//
//   ut/trial_request  (in)   executed one at a time, in arrival order
//   ut/trial_result   (out)  one per request, same trial_id
//   ut/joint_state    (out)  at each trial's start and end and every
//                            joint_state_period_ms while idle (the runner's
//                            loop is not interrupted to publish); idle
//                            samples carry the last trial's id, running false;
//                            during a trial every 1/joint_state_rate_hz from
//                            a thread of its own (running true): the newest
//                            executed sample, read through the runner's
//                            progress counter (TrialRunner::setProgress: one
//                            atomic store per period, no lock in the loop)
//   ut/heartbeat      (out)
//   ut/campaign_command (in) CAMPAIGN_ESTOP: a running trial stops at once
//                            into the safe hold (AbortSignal), and every later
//                            request is rejected ("e-stop active") until a
//                            CAMPAIGN_START; CAMPAIGN_STOP: the same, reason
//                            "campaign stop", rejected "campaign stopped"
//                            until a CAMPAIGN_START (which clears both);
//                            such results carry operator_hold ESTOP / STOP
//                            (learning repeats them after the resume)
//   ut/heartbeat        (in) the topside's heartbeats feed the link watchdog
//
// Link watchdog (the tether): while a trial runs, a thread checks every
// check_period_ms that at least one watched topside service (learning,
// supervisor: those that send trials) has beaten within timeout_ms
// (gateway::LinkWatchdog). If none has, the tether (or the whole topside) is
// gone: the trial's AbortSignal is raised, the runner stops feedforward at the
// next period and holds the measured position with PD under the current
// limits for hold_time_s (trial_runner.hpp), and the result says
// TRIAL_ABORTED with reason "abort requested: watchdog: ...". The result is
// published as usual: reliable DDS delivers it when the tether returns.
// Worst-case detection = timeout_ms + check_period_ms + one control period
// after the last heartbeat that arrived.
//
// SIGINT/SIGTERM: a running trial stops at once into the safe hold (reason
// "abort requested: shutdown (SIGTERM)", from the signal thread through the
// same AbortSignal), its result is published, and the service exits 3
// (stopped, exit_codes.hpp; 0 when no trial was interrupted) after the hold (GatewayConfig::hold_time_s); a request arriving meanwhile is
// rejected ("gateway shutting down"). The log line "trial aborted on request:
// safe hold" carries signal_unix_ns and hold_start_unix_ns (first hold
// command) for every abort by signal, stop, e-stop or watchdog.
//
// Arms and claim (gateway/arm_claim.hpp): the gateway serves the arm
// gateway_service.arm_name (default "arm"); its Runtime drops every sample of
// another arm (runtime.hpp), so a request for another arm is never seen nor
// answered. With a campaign configured its campaign.arm_name must be this
// arm (else exit 2 naming arm_name). The first trial request with a
// campaign_id claims the arm for that campaign; the claim's lease
// (claim_lease_ms, default 3000) is renewed by that campaign's requests and by
// heartbeats of this arm carrying its campaign_id, and freed by its
// CAMPAIGN_RELEASE. A request of another campaign, or one without a campaign
// while the arm is claimed, is answered TRIAL_REJECTED with claim_refusal
// (OTHER_CAMPAIGN / NO_CAMPAIGN) and claimed_by, counted as
// requests_rejected{reason="claimed"}. A CAMPAIGN_START of another campaign
// than the holder is ignored (it would clear the holder's stop or e-stop).
//
// Duplicate requests: the results of the last 8 trials are kept by trial_id; a
// request whose trial_id is among them (a requester re-sending after a tether
// cut or after it lost sight of the gateway) gets that result again, and is
// not executed twice. After a gateway restart the cache is empty and the
// re-sent trial runs again (in simulation bit-identically: per-trial noise).
//
// A malformed request (wrong sizes, NaN, non-positive period, limits
// inconsistent, feedforward beyond the current limits: the structure check of
// conversions.hpp, then gateway::validateTrialRequest) is answered with a
// TRIAL_REJECTED result whose reason names the field, and is never executed.
//
// Config (config/services/gateway.yaml):
//   gateway_service:
//     arm_name: arm                          # see "Arms and claim"
//     claim_lease_ms: 3000                   # [100, 600000]
//     core_config: ../gateway/gateway.yaml   # GatewayConfig + backend section (env
//                                            # UNDERTOW_GATEWAY_CORE_CONFIG overrides: another arm)
//     joint_state_period_ms: 100
//     joint_state_rate_hz: 0                 # during trials [Hz], 0 = only at start and end (default 50 without the key)
//     arm_model: ../arm/paper_arm.xml        # MJCF/URDF for the tracking metric without a
//                                            # campaign (optional; with one: the campaign's arm)
//     campaign_config: ../campaign/paper.yaml  # optional; env UNDERTOW_CAMPAIGN_CONFIG (the
//                                            # launcher's --campaign) overrides, as for every service
//     watchdog: {enabled: true, peers: [learning, supervisor], timeout_ms: 1000, check_period_ms: 2}
// Start-up arm check: with a campaign (campaign_config or the environment),
// the backend's arm must be the campaign's: the same joint count, and a
// backend that simulates a model (MuJoCo) must put its tip on the campaign's
// path at the path's joint configurations to 1e-6 m, and on a position +
// orientation path its tip frame on the path's orientation to 1e-6 rad
// (HardwareBackend::checkArmModel, plant/tip_path_check.hpp). Otherwise the
// service does not start: a config::ConfigError naming core_config and
// "arm model mismatch" with the worst sample (exit code 2). The check's
// deviation is logged ("arm model checked").
//   (env UNDERTOW_GATEWAY_WATCHDOG_TIMEOUT_MS overrides timeout_ms: the
//   vehicle profile's tether setting)
//   metrics: {enabled: true, bind_address: 127.0.0.1, port: 9464}   # service_metrics.hpp
//
// Priorities: the core's realtime_priority (SCHED_FIFO of the control loop,
// real-time clock) is tried at start-up on a thread of its own; where it is
// not permitted the service warns ("realtime_priority not permitted: the
// control loop runs on the normal scheduler", with the error and what grants
// it) and runs its loops on the normal scheduler instead of refusing every
// trial. dds.thread_priority / UNDERTOW_DDS_THREAD_PRIORITY (runtime.hpp;
// 10 in deploy/vehicle.yaml: the e-stop's discovery, handshake and delivery on
// a busy vehicle computer) warns the same way ("dds.thread_priority not
// permitted: ...") and the participant runs on the normal scheduler.
//
// Metrics (catalog gateway*), all updated between trials, never inside the
// runner's control loop: trials started/completed/aborted{reason}, requests
// rejected{reason}, control period (three observations per trial: period +
// the trial's median, p99 and max wake-up lateness), saturated samples and
// peak |u|/limit per joint, joint angle and commanded current at the last
// executed sample per joint, tracking error (end-effector distance at the last
// executed sample, |tip(q_ref) - tip(q)| of the chain read from
// `gateway_service.arm_model`, any joint count; not published without that
// key), backend state, and what the backend refused on its wire
// (backend_rejected{reason}, HardwareBackend::inputRejections(), read on each
// scrape; trials aborted{reason="non_finite"} for a non-finite measurement or
// command).

#include <atomic>
#include <deque>
#include <map>
#include <thread>
#include <string>
#include <vector>
#include <memory>
#include <mutex>
#include <optional>

#include "undertow/dds_runtime/heartbeat.hpp"
#include "undertow/dds_runtime/runtime.hpp"
#include "undertow/dds_runtime/service.hpp"
#include "undertow/gateway/arm_claim.hpp"
#include "undertow/gateway/link_watchdog.hpp"
#include "undertow/gateway/trial_runner.hpp"
#include "undertow/kinematics/serial_chain.hpp"
#include "undertow/service_metrics/service_metrics.hpp"

namespace undertow::services {

class GatewayService {
 public:
  explicit GatewayService(dds::ServiceContext& ctx);
  ~GatewayService();
  /// Serves requests until ctx.shutdown is requested.
  int run();

  /// Handles one request (public for tests): the result that was published.
  idl::TrialResult handle(const idl::TrialRequest& request);

 private:
  void publishState(const Eigen::VectorXd& q, const Eigen::VectorXd& qd, const Eigen::VectorXd& u,
                    unsigned long long trial_id, bool running, double time_s);
  void recordTrial(const gateway::TrialRequest& request);
  /// Publishes a trial's result (executed, rejected or sent again) by
  /// Writer::writeAnswer: with no result reader matched yet it first waits
  /// up to topics::kAnswerMatchWait for one; logs a write error.
  void publishResult(const idl::TrialResult& result);
  void reject(const std::string& reason_label);
  void setBackendState(bool running);
  void onCommand(const idl::CampaignCommand& c);
  void watchdogLoop();
  void stateLoop();  ///< joint state during trials (joint_state_rate_hz)
  /// The heartbeat between trials: OK/IDLE, or DEGRADED/SERVICE_ERROR_ESTOP while an e-stop is latched.
  void beatIdle();

  dds::ServiceContext& ctx_;
  // Touched by DDS listener threads and the watchdog thread: before runtime_.
  std::atomic<bool> estopped_{false};
  std::mutex claim_mutex_;   ///< guards claim_ (main thread, command and heartbeat listeners)
  gateway::ArmClaim claim_;  ///< one campaign at a time (arm_claim.hpp)
  std::atomic<bool> stopped_{false};
  bool interrupted_by_shutdown_ = false;  ///< a trial was aborted by SIGINT/SIGTERM: exit 3  ///< CAMPAIGN_STOP received, cleared by CAMPAIGN_START
  gateway::AbortSignal abort_;
  /// The operator's command whose trigger of abort_ won (None: another cause, or none).
  std::atomic<gateway::OperatorHold> abort_hold_{gateway::OperatorHold::None};
  /// Raises abort_ for an operator's STOP/E-STOP; remembers `hold` if it was first.
  void abortForOperator(gateway::OperatorHold hold, const char* reason);
  std::unique_ptr<gateway::LinkWatchdog> watchdog_;  ///< set before any reader exists; null = disabled
  std::int64_t watchdog_check_ms_ = 2;
  std::atomic<bool> trial_running_{false};
  std::atomic<bool> stop_watchdog_{false};
  std::unique_ptr<gateway::HardwareBackend> backend_;
  std::unique_ptr<gateway::TrialRunner> runner_;
  gateway::TrialResult result_;
  int joint_state_period_ms_ = 100;
  double joint_state_rate_hz_ = 50.0;
  std::atomic<int> progress_{0};      ///< TrialRunner::setProgress: samples recorded in result_
  std::mutex tap_mutex_;              ///< held by the state thread while it reads result_, and around run()'s start and end
  double tap_period_s_ = 0.001;       ///< of the running trial (under tap_mutex_)
  unsigned long long tap_trial_id_ = 0;
  dds::Runtime runtime_;
  service_metrics::ServiceMetrics metrics_;  // after runtime_: destroyed before it
  struct Metrics {
    metrics::Counter started, completed;
    std::map<std::string, metrics::Counter> aborted, rejected;  ///< by reason label, all created at start-up
    metrics::Histogram period;
    std::vector<metrics::Counter> saturated;
    std::vector<metrics::Gauge> peak_ratio;
    std::vector<metrics::Gauge> joint_position, joint_current;  ///< last executed sample, per joint
    metrics::Gauge tracking_error;
    std::unique_ptr<service_metrics::StateGauge> backend_state;
    std::vector<metrics::Counter> backend_rejected;  ///< one per HardwareBackend::inputRejections() reason, same order
  } m_;
  std::optional<kinematics::SerialChain> arm_;  ///< from gateway_service.arm_model, for the tracking metric
  dds::Reader<idl::TrialRequest>& requests_;
  dds::Writer<idl::TrialResult>& results_;
  dds::Writer<idl::JointState>& state_;
  dds::Reader<idl::CampaignCommand>& commands_;
  std::deque<idl::TrialResult> recent_;  ///< duplicate cache, newest last
  dds::HeartbeatPublisher heartbeat_;
  std::atomic<unsigned long long> state_seq_{0};
  unsigned long long trials_ = 0;
  unsigned long long last_trial_id_ = 0;  ///< idle joint state carries it (running = false)
  Eigen::VectorXd last_q_, last_qd_, last_u_;
  std::thread watchdog_thread_;  // last: started when everything else exists
  std::thread state_thread_;
};

}  // namespace undertow::services
