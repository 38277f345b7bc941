#include "undertow/metrics/catalog.hpp"

#include <algorithm>

namespace undertow::metrics::catalog {

namespace {

MetricSpec make(const char* name, const char* help, MetricKind kind, const char* unit,
                std::vector<std::string> labels, std::vector<double> buckets = {}) {
  MetricSpec spec{name, help, kind, unit, std::move(labels), std::move(buckets)};
  validateSpec(spec);
  return spec;
}

constexpr MetricKind C = MetricKind::counter;
constexpr MetricKind G = MetricKind::gauge;
constexpr MetricKind H = MetricKind::histogram;

}  // namespace

const std::vector<double>& latencyBuckets() {
  static const std::vector<double> bounds = {1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3, 1e-2, 2e-2,
                                             5e-2, 0.1,  0.2,  0.5,  1.0,  2.0,  5.0,  10.0};
  return bounds;
}

const std::vector<double>& controlPeriodBuckets() {
  static const std::vector<double> bounds = [] {
    std::vector<double> b = latencyBuckets();
    b.insert(b.end(), {9e-4, 9.9e-4, 9.99e-4, 1.001e-3, 1.01e-3, 1.1e-3});
    std::sort(b.begin(), b.end());
    return b;
  }();
  return bounds;
}

const std::vector<std::string> kServices = {"gateway", "learning", "synthesis", "planner", "supervisor"};

#define UNDERTOW_METRIC(fn, ...)            \
  const MetricSpec& fn() {                  \
    static const MetricSpec spec = make(__VA_ARGS__); \
    return spec;                            \
  }

UNDERTOW_METRIC(processUp, "undertow_process_up", "1 while the service process serves metrics", G, "",
                {kLabelService})
UNDERTOW_METRIC(processStartTime, "undertow_process_start_time_seconds",
                "Start time of the service process since the Unix epoch", G, "seconds", {kLabelService})
UNDERTOW_METRIC(processCpuSeconds, "undertow_process_cpu_seconds_total",
                "User and system CPU time used by the service process", C, "seconds", {kLabelService})
UNDERTOW_METRIC(ddsSamplesSent, "undertow_dds_samples_sent_total", "DDS samples written, per topic", C, "",
                {kLabelService, kLabelTopic})
UNDERTOW_METRIC(ddsSamplesReceived, "undertow_dds_samples_received_total",
                "DDS samples received and accepted, per topic", C, "", {kLabelService, kLabelTopic})
UNDERTOW_METRIC(ddsSamplesRejected, "undertow_dds_samples_rejected_total",
                "DDS samples received but dropped as invalid, per topic and reason", C, "",
                {kLabelService, kLabelTopic, kLabelReason})
UNDERTOW_METRIC(ddsSamplesOtherArm, "undertow_dds_samples_other_arm_total",
                "DDS samples of another arm dropped unseen (several arms on one domain), per topic", C, "",
                {kLabelService, kLabelTopic})
UNDERTOW_METRIC(ddsMatchedPeers, "undertow_dds_matched_peers",
                "Matched remote DDS endpoints (readers for a writer, writers for a reader), per topic", G, "",
                {kLabelService, kLabelTopic})

UNDERTOW_METRIC(gatewayTrialsStarted, "undertow_gateway_trials_started_total", "Trials the gateway started", C, "",
                {kLabelService})
UNDERTOW_METRIC(gatewayTrialsCompleted, "undertow_gateway_trials_completed_total",
                "Trials the gateway ran to the end", C, "", {kLabelService})
UNDERTOW_METRIC(gatewayTrialsAborted, "undertow_gateway_trials_aborted_total",
                "Trials the gateway stopped early, per reason", C, "", {kLabelService, kLabelReason})
UNDERTOW_METRIC(gatewayRequestsRejected, "undertow_gateway_requests_rejected_total",
                "Malformed trial requests refused before execution, per reason", C, "",
                {kLabelService, kLabelReason})
UNDERTOW_METRIC(gatewayControlPeriod, "undertow_gateway_control_period_seconds",
                "Measured time between consecutive control steps", H, "seconds", {kLabelService},
                controlPeriodBuckets())
UNDERTOW_METRIC(gatewaySaturatedSamples, "undertow_gateway_saturated_samples_total",
                "Control samples whose commanded current reached the joint's limit", C, "",
                {kLabelService, kLabelJoint})
UNDERTOW_METRIC(gatewayPeakCurrentRatio, "undertow_gateway_peak_current_ratio",
                "Peak absolute commanded current over its limit in the last trial, per joint", G, "ratio",
                {kLabelService, kLabelJoint})
UNDERTOW_METRIC(gatewayJointPosition, "undertow_gateway_joint_position_radians",
                "Measured joint angle at the last executed sample of the last trial", G, "radians",
                {kLabelService, kLabelJoint})
UNDERTOW_METRIC(gatewayJointCurrent, "undertow_gateway_joint_current_amperes",
                "Commanded joint current at the last executed sample of the last trial", G, "amperes",
                {kLabelService, kLabelJoint})
UNDERTOW_METRIC(gatewayTrackingError, "undertow_gateway_tracking_error_meters",
                "End-effector tracking error at the last executed sample of the last trial", G, "meters", {kLabelService})
UNDERTOW_METRIC(gatewayBackendRejected, "undertow_gateway_backend_rejected_total",
                "Input the hardware backend refused on its wire (non-finite values, broken or stray frames, "
                "refused demands), per reason",
                C, "", {kLabelService, kLabelReason})
UNDERTOW_METRIC(gatewayBackendState, "undertow_gateway_backend_state",
                "1 for the hardware backend's current state, 0 for the others", G, "",
                {kLabelService, kLabelState})

UNDERTOW_METRIC(learningIteration, "undertow_learning_iteration", "ILC iteration last completed, per motion", G,
                "", {kLabelService, kLabelMotion})
UNDERTOW_METRIC(learningRmsError, "undertow_learning_rms_error_meters",
                "RMS end-effector tracking error of the last ILC trial, per motion", G, "meters",
                {kLabelService, kLabelMotion})
UNDERTOW_METRIC(learningIterationRmsError, "undertow_learning_iteration_rms_error_meters",
                "RMS end-effector tracking error per motion and ILC iteration", G, "meters",
                {kLabelService, kLabelMotion, kLabelIteration})
UNDERTOW_METRIC(learningTrialDuration, "undertow_learning_trial_duration_seconds",
                "Wall time per trial, request sent to result received", H, "seconds", {kLabelService},
                latencyBuckets())

UNDERTOW_METRIC(synthesisConditionNumber, "undertow_synthesis_signature_condition_number",
                "Worst condition number of the per-sample signature recovery", G, "", {kLabelService})
UNDERTOW_METRIC(synthesisDuration, "undertow_synthesis_duration_seconds",
                "Time to recover the signature or synthesize one torque pattern", H, "seconds", {kLabelService},
                latencyBuckets())

UNDERTOW_METRIC(plannerSolveDuration, "undertow_planner_solve_duration_seconds", "Time-optimal planner solve time",
                H, "seconds", {kLabelService}, latencyBuckets())
UNDERTOW_METRIC(plannerOptimalDuration, "undertow_planner_optimal_duration_seconds",
                "Duration T_opt of the last time-optimal plan", G, "seconds", {kLabelService})
UNDERTOW_METRIC(plannerLimitMargin, "undertow_planner_limit_margin_amperes",
                "Smallest distance of the planned current to its limit over the plan, per joint", G, "amperes",
                {kLabelService, kLabelJoint})
UNDERTOW_METRIC(plannerInfeasible, "undertow_planner_infeasible_total", "Plan requests without a feasible plan",
                C, "", {kLabelService})

UNDERTOW_METRIC(supervisorCampaignState, "undertow_supervisor_campaign_state",
                "1 for the campaign's current state, 0 for the others", G, "", {kLabelService, kLabelState})
UNDERTOW_METRIC(supervisorPeerHealthy, "undertow_supervisor_peer_healthy",
                "1 while the watched service's heartbeat is live, 0 when lost", G, "", {kLabelService, kLabelPeer})
UNDERTOW_METRIC(supervisorEstops, "undertow_supervisor_estops_total", "Emergency stops, per reason", C, "",
                {kLabelService, kLabelReason})
UNDERTOW_METRIC(supervisorRefinementRound, "undertow_supervisor_refinement_round",
                "Refinement round running or last finished, 0 before the first", G, "", {kLabelService})
UNDERTOW_METRIC(supervisorRefinementOptimalDuration, "undertow_supervisor_refinement_t_opt_seconds",
                "T_opt of the plan kept after each refinement round (round 0 = the first plan)", G, "seconds",
                {kLabelService, kLabelRound})

UNDERTOW_METRIC(supervisorCampaignMotionDuration, "undertow_supervisor_campaign_motion_duration_seconds",
                "Motion durations of the last campaign: t_base, t_opt (learned), t_star (model-based)", G, "seconds",
                {kLabelService, kLabelCampaign, kLabelFigure})
UNDERTOW_METRIC(supervisorCampaignStageDuration, "undertow_supervisor_campaign_stage_duration_seconds",
                "Wall time of each stage of the last campaign (total = the whole campaign)", G, "seconds",
                {kLabelService, kLabelCampaign, kLabelStage})
UNDERTOW_METRIC(supervisorCampaignIlcRmsError, "undertow_supervisor_campaign_ilc_rms_error_meters",
                "RMS end-effector error of the first and final ILC trial per motion of the last campaign", G,
                "meters", {kLabelService, kLabelCampaign, kLabelMotion, kLabelFigure})
UNDERTOW_METRIC(supervisorCampaignTrackingRmsError, "undertow_supervisor_campaign_tracking_rms_error_meters",
                "RMS end-effector error of the optimum run FF+FB and FB only in the last campaign", G, "meters",
                {kLabelService, kLabelCampaign, kLabelFigure})
UNDERTOW_METRIC(supervisorCampaignCurrentRatio, "undertow_supervisor_campaign_current_ratio",
                "Peak absolute current over its limit per joint in the last campaign (planned, applied)", G, "ratio",
                {kLabelService, kLabelCampaign, kLabelJoint, kLabelFigure})
UNDERTOW_METRIC(supervisorCampaignRatio, "undertow_supervisor_campaign_ratio",
                "Dimensionless comparisons of the last campaign (T_opt over T*, FB-only over FF+FB tracking)", G,
                "ratio", {kLabelService, kLabelCampaign, kLabelFigure})
UNDERTOW_METRIC(supervisorCampaignFigure, "undertow_supervisor_campaign_figure",
                "Counts and flags of the last campaign (ok, trials, signature condition number, ...)", G, "",
                {kLabelService, kLabelCampaign, kLabelFigure})
UNDERTOW_METRIC(supervisorCampaignFinishedTime, "undertow_supervisor_campaign_finished_time_seconds",
                "Time the last campaign's report was written since the Unix epoch", G, "seconds",
                {kLabelService, kLabelCampaign})

#undef UNDERTOW_METRIC

const std::vector<const MetricSpec*>& all() {
  static const std::vector<const MetricSpec*> specs = [] {
    std::vector<const MetricSpec*> v = {
        &processUp(),          &processStartTime(),        &processCpuSeconds(),       &ddsSamplesSent(),
        &ddsSamplesReceived(), &ddsSamplesRejected(),      &ddsSamplesOtherArm(),      &ddsMatchedPeers(),         &gatewayTrialsStarted(),
        &gatewayTrialsCompleted(), &gatewayTrialsAborted(), &gatewayRequestsRejected(), &gatewayControlPeriod(),
        &gatewaySaturatedSamples(), &gatewayPeakCurrentRatio(), &gatewayTrackingError(), &gatewayBackendState(), &gatewayBackendRejected(),
        &gatewayJointPosition(), &gatewayJointCurrent(),
        &learningIteration(),  &learningRmsError(),        &learningIterationRmsError(), &learningTrialDuration(),
        &synthesisConditionNumber(), &synthesisDuration(), &plannerSolveDuration(),    &plannerOptimalDuration(),
        &plannerLimitMargin(), &plannerInfeasible(),       &supervisorCampaignState(), &supervisorPeerHealthy(),
        &supervisorEstops(),   &supervisorCampaignMotionDuration(), &supervisorCampaignStageDuration(),
        &supervisorCampaignIlcRmsError(), &supervisorCampaignTrackingRmsError(), &supervisorCampaignCurrentRatio(),
        &supervisorCampaignRatio(), &supervisorCampaignFigure(), &supervisorCampaignFinishedTime(),
        &supervisorRefinementRound(), &supervisorRefinementOptimalDuration()};
    std::sort(v.begin(), v.end(), [](const MetricSpec* a, const MetricSpec* b) { return a->name < b->name; });
    return v;
  }();
  return specs;
}

std::vector<const MetricSpec*> forService(const std::string& service) {
  if (std::find(kServices.begin(), kServices.end(), service) == kServices.end()) {
    std::string known;
    for (const auto& s : kServices) known += (known.empty() ? "" : ", ") + s;
    throw MetricsError("metrics catalog: unknown service '" + service + "' (known: " + known + ")");
  }
  const std::string own = "undertow_" + service + "_";
  std::vector<const MetricSpec*> out;
  for (const MetricSpec* spec : all()) {
    const std::string& n = spec->name;
    if (n.rfind("undertow_process_", 0) == 0 || n.rfind("undertow_dds_", 0) == 0 || n.rfind(own, 0) == 0) {
      out.push_back(spec);
    }
  }
  return out;
}

}  // namespace undertow::metrics::catalog
