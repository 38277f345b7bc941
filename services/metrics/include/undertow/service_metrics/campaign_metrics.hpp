#pragma once
// The figures of a finished campaign as Prometheus gauges (the catalog's
// undertow_supervisor_campaign_* families), labelled by campaign id.
//
// A fast-mode campaign (62 trials in ~4 s) can start and finish between two
// scrapes: rate() of the gateway's counters then shows nothing and the
// running-trial gauges show only the last trial. These gauges hold the
// campaign's result (what report.json says) for as long as the supervisor
// serves them, and Prometheus keeps them per campaign id afterwards.
//
// The supervisor calls, once, where it writes the report:
//
//   service_metrics::publishCampaignFigures(registry, std::to_string(id), report, settings, m_state_.secondsPerState());
//
// Figures (family: `figure` label values; lengths in meters, as everywhere):
//   motion_duration_seconds   t_base, t_opt, t_star (t_star only with a model-based truth plan)
//   stage_duration_seconds    one per stage the supervisor was in (label `stage`), plus total = campaign_wall_s
//   ilc_rms_error_meters      first, final per motion (label motion "1".."N", the learning order)
//   tracking_rms_error_meters ff_fb, fb_only
//   current_ratio             plan_peak (max |u_opt| / u_max), applied_ff_fb, applied_fb_only
//                             (max |u| the gateway applied / u_max), per joint "1".."n"
//   ratio                     t_opt_over_t_star, tracking_fb_only_over_ff_fb
//   figure                    ok (1/0), trials, signature_condition_number
//   finished_time_seconds     Unix time of the call (no figure label)
// A figure whose source is missing (no truth plan, no FB-only run, a zero
// divisor) is not set at all: no series rather than a made-up 0.
//
// Adding a figure is one line in campaignFigures() (campaign_metrics.cpp), in
// an existing family (no catalog change; the Grafana panels of the family
// show it by its label), e.g.
//   add(cat::supervisorCampaignFigure(), "refinement_rounds", r.refinement_rounds);
//   add(cat::supervisorCampaignFigure(), "refinement_rollbacks", r.refinement_rollbacks);  // alerts.yml: UndertowRefinementRolledBack
//   perJoint("applied_peak", r.applied_peak_current_ratio.cwiseProduct(u_max));             // per joint, as a ratio of u_max
// A new family needs its catalog entry and a Grafana panel (tests/metrics
// checks that every catalog metric is on one).
//
// Plain C++ on the metrics facade and the campaign core: no DDS, no HTTP.

#include <string>
#include <utility>
#include <vector>

#include "undertow/campaign/campaign.hpp"
#include "undertow/metrics/registry.hpp"

namespace undertow::service_metrics {

/// One gauge value: family, labels other than `service` and `campaign`, value.
struct CampaignFigure {
  const metrics::MetricSpec* spec = nullptr;
  metrics::Labels labels;
  double value = 0.0;
};

/// Seconds spent per stage, in the order the stages were entered.
using StageSeconds = std::vector<std::pair<std::string, double>>;

/// Every figure of `report` listed above (finished_time_seconds excepted).
/// `settings` gives the current limits (planner_limits.u_max) of the ratios.
std::vector<CampaignFigure> campaignFigures(const campaign::CampaignReport& report,
                                            const campaign::CampaignSettings& settings, const StageSeconds& stages);

/// Sets campaignFigures() and finished_time_seconds on `registry` with
/// campaign=`campaign_id`. Non-finite values are skipped. Throws
/// metrics::MetricsError only for a registry that refuses the catalog specs
/// (a programming error).
void publishCampaignFigures(metrics::MetricsRegistry& registry, const std::string& campaign_id,
                            const campaign::CampaignReport& report, const campaign::CampaignSettings& settings,
                            const StageSeconds& stages);

}  // namespace undertow::service_metrics
