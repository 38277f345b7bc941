#pragma once
// The metric catalog: every metric an undertow service exposes, by name, help,
// unit, kind and labels. Services register exactly these (no ad-hoc names),
// and deploy/grafana/undertow.json queries exactly these; tests/metrics checks
// both (promtool on the exposition of the whole catalog, and every dashboard
// query against a real Prometheus).
//
// Labels (values are free text, but keep them bounded: they are series):
//   service   exporting service: gateway, learning, synthesis, planner, supervisor
//             (filled in by the registry's constant labels, never by hand)
//   motion    basic motion id, "1".."4" (the paper's four time-scaled motions)
//   joint     joint number, "1".."3"
//   topic     DDS topic name
//   reason    why something was rejected/aborted/stopped: short snake_case
//             (e.g. "wrong_size", "nan", "current_limit", "timeout", "operator")
//   state     current state name of a state machine; the gauge is 1 for the
//             current state, 0 for the others (Prometheus' enum pattern)
//   peer      a service another one watches (supervisor health)
//   iteration ILC iteration number "0".."N" (bounded by the configured count)
//   campaign  campaign id (decimal, the supervisor's CAMPAIGN_START id): one
//             supervisor process runs one campaign, so a process exports the
//             series of one campaign id; Prometheus keeps the earlier ones
//   figure    which figure of a campaign family (short snake_case, fixed in
//             services/metrics/include/undertow/service_metrics/campaign_metrics.hpp)
//   stage     a campaign stage (the supervisor's states, "total" = wall time)
//   round     refinement round "0".."R" (0 = the first plan; bounded by the
//             configured rounds)
//
// Which service registers what:
//   every service:  process* (by undertow::metrics_prometheus::PrometheusExporter),
//                   dds* (by undertow::metrics_dds::exportDdsCounters from dds::Runtime)
//   gateway:        gateway*      learning: learning*    synthesis: synthesis*
//   planner:        planner*      supervisor: supervisor*
//
// Register every series at start-up with the label values known then (joints,
// motions, every reason the service can report, every state): a series that
// does not exist yet shows "No data" on its panel, not 0.
//
// Units follow metric_spec.hpp: base units only (seconds, amperes, meters,
// ratio); lengths in meters (the dashboard shows mm). A service converts its
// mm figures: gauge.set(rms_mm * 1e-3).
// Every function returns a reference to one immutable spec (safe to call from
// static initialisers).

#include <string>
#include <vector>

#include "undertow/metrics/metric_spec.hpp"

namespace undertow::metrics::catalog {

inline constexpr const char* kLabelService = "service";
inline constexpr const char* kLabelMotion = "motion";
inline constexpr const char* kLabelJoint = "joint";
inline constexpr const char* kLabelTopic = "topic";
inline constexpr const char* kLabelReason = "reason";
inline constexpr const char* kLabelState = "state";
inline constexpr const char* kLabelPeer = "peer";
inline constexpr const char* kLabelIteration = "iteration";
inline constexpr const char* kLabelCampaign = "campaign";
inline constexpr const char* kLabelFigure = "figure";
inline constexpr const char* kLabelStage = "stage";

/// Histogram bounds of every time the services measure, 100 us .. 10 s
/// (1-2-5 steps; +Inf implicit): a fast-mode answer of 0.2 ms and a stalled
/// real-time round trip of seconds both land inside the buckets.
const std::vector<double>& latencyBuckets();
/// Bounds of the control period, 100 us .. 10 s: latencyBuckets() plus fine
/// steps around the 1 ms period (0.9, 0.99, 0.999, 1.001, 1.01, 1.1 ms), so
/// p99 of a real-time loop resolves its jitter and a stall up to 10 s shows.
const std::vector<double>& controlPeriodBuckets();
inline constexpr const char* kLabelRound = "round";

/// The five services, as used in the `service` label and in deploy/*.yaml.
extern const std::vector<std::string> kServices;

// --- every service ---------------------------------------------------------
/// undertow_process_up{service}: 1 while the process serves metrics.
const MetricSpec& processUp();
/// undertow_process_start_time_seconds{service}: Unix time the process started.
const MetricSpec& processStartTime();
/// undertow_process_cpu_seconds_total{service}: user + system CPU time.
const MetricSpec& processCpuSeconds();
/// undertow_dds_samples_sent_total{service,topic}
const MetricSpec& ddsSamplesSent();
/// undertow_dds_samples_received_total{service,topic}: accepted samples.
const MetricSpec& ddsSamplesReceived();
/// undertow_dds_samples_rejected_total{service,topic,reason}: received but
/// dropped (wrong size, NaN, unknown id, ...).
const MetricSpec& ddsSamplesRejected();
/// undertow_dds_samples_other_arm_total{service,topic}: samples of another
/// arm (several arms on one domain) that a reader dropped before anything read
/// them (dds::Runtime's arm filter); not an error.
const MetricSpec& ddsSamplesOtherArm();
/// undertow_dds_matched_peers{service,topic}: matched remote readers+writers.
const MetricSpec& ddsMatchedPeers();

// --- gateway ---------------------------------------------------------------
/// undertow_gateway_trials_started_total{service}
const MetricSpec& gatewayTrialsStarted();
/// undertow_gateway_trials_completed_total{service}: ran to the end.
const MetricSpec& gatewayTrialsCompleted();
/// undertow_gateway_trials_aborted_total{service,reason}: stopped early
/// (e-stop, current limit, backend fault).
const MetricSpec& gatewayTrialsAborted();
/// undertow_gateway_requests_rejected_total{service,reason}: malformed trial
/// requests refused before execution.
const MetricSpec& gatewayRequestsRejected();
/// undertow_gateway_control_period_seconds{service}: measured time between
/// consecutive control steps (jitter = spread around the nominal period).
/// Buckets: controlPeriodBuckets() (1 ms +- 1 us .. +- 0.1 ms, up to 10 s).
const MetricSpec& gatewayControlPeriod();
/// undertow_gateway_saturated_samples_total{service,joint}: control samples
/// whose commanded current reached that joint's limit.
const MetricSpec& gatewaySaturatedSamples();
/// undertow_gateway_peak_current_ratio{service,joint}: peak |u| / limit of the
/// last trial (1 = at the limit).
const MetricSpec& gatewayPeakCurrentRatio();
/// undertow_gateway_joint_position_radians{service,joint}: measured joint
/// angle at the last executed sample of the last trial.
const MetricSpec& gatewayJointPosition();
/// undertow_gateway_joint_current_amperes{service,joint}: commanded current
/// (FF + PD, after the limits) at the last executed sample of the last trial.
const MetricSpec& gatewayJointCurrent();
/// undertow_gateway_tracking_error_meters{service}: end-effector
/// tracking error at the last executed sample of the last trial (the whole
/// trial's RMS of the optimum: supervisorCampaignTrackingRmsError()).
const MetricSpec& gatewayTrackingError();
/// undertow_gateway_backend_rejected_total{service,reason}: input the
/// hardware backend refused on its wire (HardwareBackend::inputRejections():
/// for BPL non-finite states, malformed / fragment / truncated datagrams,
/// unknown devices, unrequested or stale states, refused demands).
const MetricSpec& gatewayBackendRejected();
/// undertow_gateway_backend_state{service,state}: 1 for the backend's state
/// (idle, running, fault, ...), 0 otherwise.
const MetricSpec& gatewayBackendState();

// --- learning --------------------------------------------------------------
/// undertow_learning_iteration{service,motion}: ILC iteration last completed.
const MetricSpec& learningIteration();
/// undertow_learning_rms_error_meters{service,motion}: RMS tracking error
/// of the last trial (the learning curve over time).
const MetricSpec& learningRmsError();
/// undertow_learning_iteration_rms_error_meters{service,motion,iteration}:
/// RMS tracking error of each iteration (the learning curve by iteration).
const MetricSpec& learningIterationRmsError();
/// undertow_learning_trial_duration_seconds{service}: wall time per trial
/// (request sent -> result received).
const MetricSpec& learningTrialDuration();

// --- synthesis -------------------------------------------------------------
/// undertow_synthesis_signature_condition_number{service}: worst condition
/// number of the per-sample signature recovery (docs/maths.md); large =
/// the four motions do not separate f1..f4 well.
const MetricSpec& synthesisConditionNumber();
/// undertow_synthesis_duration_seconds{service}: time to recover the
/// signature or synthesize one torque pattern.
const MetricSpec& synthesisDuration();

// --- planner ---------------------------------------------------------------
/// undertow_planner_solve_duration_seconds{service}
const MetricSpec& plannerSolveDuration();
/// undertow_planner_optimal_duration_seconds{service}: T_opt of the last plan.
const MetricSpec& plannerOptimalDuration();
/// undertow_planner_limit_margin_amperes{service,joint}: min over the plan of
/// (current limit - |u_opt|); the worst margin is the min over joints.
const MetricSpec& plannerLimitMargin();
/// undertow_planner_infeasible_total{service}: plan requests with no feasible plan.
const MetricSpec& plannerInfeasible();

// --- supervisor ------------------------------------------------------------
/// undertow_supervisor_campaign_state{service,state}: 1 for the campaign's state.
const MetricSpec& supervisorCampaignState();
/// undertow_supervisor_peer_healthy{service,peer}: 1 while the watched
/// service's heartbeat is live, 0 when it is lost.
const MetricSpec& supervisorPeerHealthy();
/// undertow_supervisor_estops_total{service,reason}
const MetricSpec& supervisorEstops();
/// undertow_supervisor_refinement_round{service}: the refinement round
/// running or last finished (0 = none yet).
const MetricSpec& supervisorRefinementRound();
/// undertow_supervisor_refinement_t_opt_seconds{service,round}: T_opt of the
/// plan kept after each round (round "0" = the first plan; a rolled-back
/// round keeps the previous plan's T).
const MetricSpec& supervisorRefinementOptimalDuration();

// --- supervisor: the figures of the last finished campaign -------------------
// Gauges set once, when the campaign's report is written (a fast campaign can
// finish between two scrapes: these keep its result after the counters'
// rates are gone), labelled by campaign id. Which `figure` values exist is
// campaign_metrics.hpp's (services/metrics).
/// undertow_supervisor_campaign_motion_duration_seconds{service,campaign,figure}:
/// t_base (the base motion), t_opt (the optimum on the learned signature),
/// t_star (the same planner on the model-based truth, simulation only).
const MetricSpec& supervisorCampaignMotionDuration();
/// undertow_supervisor_campaign_stage_duration_seconds{service,campaign,stage}:
/// wall time the supervisor spent in each stage; stage "total" = campaign_wall_s.
const MetricSpec& supervisorCampaignStageDuration();
/// undertow_supervisor_campaign_ilc_rms_error_meters{service,campaign,motion,figure}:
/// RMS end-effector error (18) of the first and the final ILC trial per motion.
const MetricSpec& supervisorCampaignIlcRmsError();
/// undertow_supervisor_campaign_tracking_rms_error_meters{service,campaign,figure}:
/// RMS end-effector error (18) of the optimum run ff_fb and fb_only.
const MetricSpec& supervisorCampaignTrackingRmsError();
/// undertow_supervisor_campaign_current_ratio{service,campaign,joint,figure}:
/// peak |current| / limit per joint (plan_peak: the planned u_opt; applied_ff_fb,
/// applied_fb_only: the currents the gateway applied in those runs).
const MetricSpec& supervisorCampaignCurrentRatio();
/// undertow_supervisor_campaign_ratio{service,campaign,figure}: dimensionless
/// comparisons (t_opt_over_t_star, tracking_fb_only_over_ff_fb).
const MetricSpec& supervisorCampaignRatio();
/// undertow_supervisor_campaign_figure{service,campaign,figure}: counts and
/// flags (ok 1/0, trials, signature_condition_number, ...).
const MetricSpec& supervisorCampaignFigure();
/// undertow_supervisor_campaign_finished_time_seconds{service,campaign}: Unix
/// time the report was written (the latest campaign is the largest).
const MetricSpec& supervisorCampaignFinishedTime();

/// Every spec above, sorted by name.
const std::vector<const MetricSpec*>& all();
/// The specs `service` registers: the common ones (process*, dds*) plus
/// `undertow_<service>_*`. Throws MetricsError for an unknown service.
std::vector<const MetricSpec*> forService(const std::string& service);

}  // namespace undertow::metrics::catalog
