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
/// Buckets resolve 1 ms +- 1 us .. +- 1 ms.
const MetricSpec& gatewayControlPeriod();
/// undertow_gateway_saturated_samples_total{service,joint}: control samples
/// whose commanded current reached that joint's limit.
const MetricSpec& gatewaySaturatedSamples();
/// undertow_gateway_peak_current_ratio{service,joint}: peak |u| / limit of the
/// last trial (1 = at the limit).
const MetricSpec& gatewayPeakCurrentRatio();
/// undertow_gateway_tracking_error_meters{service}: end-effector
/// tracking error of the running trial (latest sample).
const MetricSpec& gatewayTrackingError();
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

/// Every spec above, sorted by name.
const std::vector<const MetricSpec*>& all();
/// The specs `service` registers: the common ones (process*, dds*) plus
/// `undertow_<service>_*`. Throws MetricsError for an unknown service.
std::vector<const MetricSpec*> forService(const std::string& service);

}  // namespace undertow::metrics::catalog
