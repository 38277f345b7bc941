#include "undertow/service_metrics/campaign_metrics.hpp"

#include <chrono>
#include <cmath>

#include "undertow/metrics/catalog.hpp"

namespace undertow::service_metrics {

namespace cat = metrics::catalog;

namespace {

const campaign::ExecutionOutcome* execution(const campaign::CampaignReport& r, const std::string& id) {
  for (const auto& e : r.executions) {
    if (e.id == id) return &e;
  }
  return nullptr;
}

}  // namespace

std::vector<CampaignFigure> campaignFigures(const campaign::CampaignReport& r, const campaign::CampaignSettings& settings,
                                            const StageSeconds& stages) {
  std::vector<CampaignFigure> out;
  auto add = [&out](const metrics::MetricSpec& spec, const std::string& figure, double value,
                    metrics::Labels labels = {}) {
    labels[cat::kLabelFigure] = figure;
    out.push_back({&spec, std::move(labels), value});
  };
  auto perJoint = [&](const std::string& figure, const Eigen::VectorXd& peak_A) {
    const Eigen::VectorXd& limit = settings.planner_limits.u_max;
    for (Eigen::Index j = 0; j < peak_A.size() && j < limit.size(); ++j) {
      if (limit[j] > 0) add(cat::supervisorCampaignCurrentRatio(), figure, peak_A[j] / limit[j], {{cat::kLabelJoint, std::to_string(j + 1)}});
    }
  };
  const campaign::ExecutionOutcome* ff = execution(r, "ff_fb");
  const campaign::ExecutionOutcome* fb = execution(r, "fb_only");

  add(cat::supervisorCampaignMotionDuration(), "t_base", r.T_base_s);
  add(cat::supervisorCampaignMotionDuration(), "t_opt", r.plan.duration_s);
  if (r.truth_plan) add(cat::supervisorCampaignMotionDuration(), "t_star", r.truth_plan->duration_s);
  if (r.truth_plan && r.truth_plan->duration_s > 0) {
    add(cat::supervisorCampaignRatio(), "t_opt_over_t_star", r.plan.duration_s / r.truth_plan->duration_s);
  }
  for (std::size_t i = 0; i < r.learning.size(); ++i) {
    const auto& rms = r.learning[i].rms_mm;
    if (rms.empty()) continue;
    const metrics::Labels motion{{cat::kLabelMotion, std::to_string(i + 1)}};
    add(cat::supervisorCampaignIlcRmsError(), "first", rms.front() * 1e-3, motion);
    add(cat::supervisorCampaignIlcRmsError(), "final", rms.back() * 1e-3, motion);
  }
  if (ff) add(cat::supervisorCampaignTrackingRmsError(), "ff_fb", ff->rms_mm * 1e-3);
  if (fb) add(cat::supervisorCampaignTrackingRmsError(), "fb_only", fb->rms_mm * 1e-3);
  if (ff && fb && ff->rms_mm > 0) add(cat::supervisorCampaignRatio(), "tracking_fb_only_over_ff_fb", fb->rms_mm / ff->rms_mm);
  if (r.u_opt_motion.size()) perJoint("plan_peak", r.u_opt_motion.cwiseAbs().rowwise().maxCoeff());
  if (ff) perJoint("applied_ff_fb", ff->peak_applied_A);
  if (fb) perJoint("applied_fb_only", fb->peak_applied_A);
  for (const auto& [stage, seconds] : stages) {
    out.push_back({&cat::supervisorCampaignStageDuration(), {{cat::kLabelStage, stage}}, seconds});
  }
  out.push_back({&cat::supervisorCampaignStageDuration(), {{cat::kLabelStage, "total"}}, r.campaign_wall_s});
  add(cat::supervisorCampaignFigure(), "ok", r.ok ? 1.0 : 0.0);
  add(cat::supervisorCampaignFigure(), "trials", r.trials);
  add(cat::supervisorCampaignFigure(), "signature_condition_number", r.signature.condition_number);
  return out;
}

void publishCampaignFigures(metrics::MetricsRegistry& registry, const std::string& campaign_id,
                            const campaign::CampaignReport& report, const campaign::CampaignSettings& settings,
                            const StageSeconds& stages) {
  for (CampaignFigure& f : campaignFigures(report, settings, stages)) {
    if (!std::isfinite(f.value)) continue;
    f.labels[cat::kLabelCampaign] = campaign_id;
    registry.gauge(*f.spec, f.labels).set(f.value);
  }
  const double now_s = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  registry.gauge(cat::supervisorCampaignFinishedTime(), {{cat::kLabelCampaign, campaign_id}}).set(now_s);
}

}  // namespace undertow::service_metrics
