// undertow::campaign_metrics: a finished campaign's report becomes the
// catalog's undertow_supervisor_campaign_* gauges, labelled by campaign id,
// with the report's own numbers (report.json's), in base units.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "undertow/metrics/catalog.hpp"
#include "undertow/metrics/registry.hpp"
#include "undertow/service_metrics/campaign_metrics.hpp"

namespace sm = undertow::service_metrics;
namespace cat = undertow::metrics::catalog;
namespace m = undertow::metrics;
namespace campaign = undertow::campaign;

namespace {

/// A report with figures that differ from each other, so a mixed-up field shows.
campaign::CampaignReport sampleReport() {
  campaign::CampaignReport r;
  r.T_base_s = 1.8;
  r.plan.duration_s = 0.541;
  r.truth_plan = undertow::Plan{};
  r.truth_plan->duration_s = 0.511;
  for (int i = 0; i < 4; ++i) {
    campaign::LearningOutcome o;
    o.motion_id = "r" + std::to_string(i + 1);
    o.rms_mm = {13.9 + i, 2.0, 0.111 * (i + 1)};
    r.learning.push_back(o);
  }
  campaign::ExecutionOutcome ff;
  ff.id = "ff_fb";
  ff.rms_mm = 0.63;
  ff.peak_applied_A = Eigen::Vector3d(0.5, 1.0, 0.25);
  campaign::ExecutionOutcome fb;
  fb.id = "fb_only";
  fb.rms_mm = 15.4;
  fb.peak_applied_A = Eigen::Vector3d(0.2, 0.9, 0.1);
  r.executions = {ff, fb};
  r.u_opt_motion = Eigen::MatrixXd(3, 2);
  r.u_opt_motion << 0.4, -0.8, 1.0, -0.2, 0.1, 0.05;
  r.signature.condition_number = 58.7;
  r.campaign_wall_s = 4.2;
  r.trials = 62;
  r.ok = true;
  return r;
}

campaign::CampaignSettings sampleSettings() {
  campaign::CampaignSettings s;
  s.planner_limits.u_min = Eigen::Vector3d::Constant(-2.0);
  s.planner_limits.u_max = Eigen::Vector3d::Constant(2.0);
  return s;
}

/// name{label=value,...} (sorted, service included) -> value, of every series.
std::map<std::string, double> seriesOf(const m::AtomicRegistry& registry) {
  std::map<std::string, double> out;
  for (const auto& family : registry.snapshot()) {
    for (const auto& series : family.series) {
      std::string key = family.spec.name + "{";
      for (const auto& [k, v] : series.labels) key += k + "=" + v + ",";
      out[key + "}"] = series.value;
    }
  }
  return out;
}

}  // namespace

TEST(CampaignMetrics, EveryFigureOfTheReportUnderItsCampaignId) {
  m::AtomicRegistry registry(m::Labels{{cat::kLabelService, "supervisor"}});
  const sm::StageSeconds stages = {{"wait_services", 0.5}, {"learning", 3.0}, {"execute", 0.4}};
  sm::publishCampaignFigures(registry, "42", sampleReport(), sampleSettings(), stages);
  const auto s = seriesOf(registry);
  auto at = [&](const std::string& key) {
    const auto it = s.find(key);
    if (it == s.end()) {
      ADD_FAILURE() << "missing series " << key;
      return std::nan("");
    }
    return it->second;
  };
  const std::string c = "campaign=42,";
  const std::string sv = "service=supervisor,";
  EXPECT_DOUBLE_EQ(at("undertow_supervisor_campaign_motion_duration_seconds{" + c + "figure=t_base," + sv + "}"), 1.8);
  EXPECT_DOUBLE_EQ(at("undertow_supervisor_campaign_motion_duration_seconds{" + c + "figure=t_opt," + sv + "}"), 0.541);
  EXPECT_DOUBLE_EQ(at("undertow_supervisor_campaign_motion_duration_seconds{" + c + "figure=t_star," + sv + "}"), 0.511);
  EXPECT_DOUBLE_EQ(at("undertow_supervisor_campaign_ratio{" + c + "figure=t_opt_over_t_star," + sv + "}"), 0.541 / 0.511);
  EXPECT_DOUBLE_EQ(at("undertow_supervisor_campaign_ratio{" + c + "figure=tracking_fb_only_over_ff_fb," + sv + "}"),
                   15.4 / 0.63);
  // ILC: first and final trial per motion, in meters; motions numbered in learning order.
  EXPECT_DOUBLE_EQ(at("undertow_supervisor_campaign_ilc_rms_error_meters{" + c + "figure=first,motion=1," + sv + "}"), 13.9e-3);
  EXPECT_DOUBLE_EQ(at("undertow_supervisor_campaign_ilc_rms_error_meters{" + c + "figure=final,motion=1," + sv + "}"), 0.111e-3);
  EXPECT_DOUBLE_EQ(at("undertow_supervisor_campaign_ilc_rms_error_meters{" + c + "figure=first,motion=4," + sv + "}"), 16.9e-3);
  EXPECT_DOUBLE_EQ(at("undertow_supervisor_campaign_ilc_rms_error_meters{" + c + "figure=final,motion=4," + sv + "}"), 0.444e-3);
  EXPECT_DOUBLE_EQ(at("undertow_supervisor_campaign_tracking_rms_error_meters{" + c + "figure=ff_fb," + sv + "}"), 0.63e-3);
  EXPECT_DOUBLE_EQ(at("undertow_supervisor_campaign_tracking_rms_error_meters{" + c + "figure=fb_only," + sv + "}"), 15.4e-3);
  // Current ratios: max |u_opt| per joint (row) / u_max; applied peaks / u_max.
  EXPECT_DOUBLE_EQ(at("undertow_supervisor_campaign_current_ratio{" + c + "figure=plan_peak,joint=1," + sv + "}"), 0.4);
  EXPECT_DOUBLE_EQ(at("undertow_supervisor_campaign_current_ratio{" + c + "figure=plan_peak,joint=2," + sv + "}"), 0.5);
  EXPECT_DOUBLE_EQ(at("undertow_supervisor_campaign_current_ratio{" + c + "figure=plan_peak,joint=3," + sv + "}"), 0.05);
  EXPECT_DOUBLE_EQ(at("undertow_supervisor_campaign_current_ratio{" + c + "figure=applied_ff_fb,joint=2," + sv + "}"), 0.5);
  EXPECT_DOUBLE_EQ(at("undertow_supervisor_campaign_current_ratio{" + c + "figure=applied_fb_only,joint=3," + sv + "}"), 0.05);
  EXPECT_DOUBLE_EQ(at("undertow_supervisor_campaign_stage_duration_seconds{" + c + sv + "stage=learning,}"), 3.0);
  EXPECT_DOUBLE_EQ(at("undertow_supervisor_campaign_stage_duration_seconds{" + c + sv + "stage=total,}"), 4.2);
  EXPECT_DOUBLE_EQ(at("undertow_supervisor_campaign_figure{" + c + "figure=ok," + sv + "}"), 1.0);
  EXPECT_DOUBLE_EQ(at("undertow_supervisor_campaign_figure{" + c + "figure=trials," + sv + "}"), 62);
  EXPECT_DOUBLE_EQ(at("undertow_supervisor_campaign_figure{" + c + "figure=signature_condition_number," + sv + "}"), 58.7);
  EXPECT_GT(at("undertow_supervisor_campaign_finished_time_seconds{" + c + sv + "}"), 1.6e9);
  // 3 motion durations + 2 ratios + 8 ILC + 2 tracking + 9 current ratios + 4 stages + 3 figures + finished time.
  EXPECT_EQ(s.size(), 32u);
}

TEST(CampaignMetrics, MissingSourcesLeaveNoSeriesRatherThanZero) {
  campaign::CampaignReport r = sampleReport();
  r.truth_plan.reset();      // no model-based truth (a real arm)
  r.executions.resize(1);    // no FB-only run
  r.ok = false;
  const auto figures = sm::campaignFigures(r, sampleSettings(), {});
  for (const auto& f : figures) {
    const std::string figure = f.labels.count(cat::kLabelFigure) ? f.labels.at(cat::kLabelFigure) : "";
    EXPECT_NE(figure, "t_star");
    EXPECT_NE(figure, "t_opt_over_t_star");
    EXPECT_NE(figure, "fb_only");
    EXPECT_NE(figure, "applied_fb_only");
    EXPECT_NE(figure, "tracking_fb_only_over_ff_fb");
    if (figure == "ok") {
      EXPECT_EQ(f.value, 0.0);
    }
  }
  m::AtomicRegistry registry(m::Labels{{cat::kLabelService, "supervisor"}});
  r.plan.duration_s = std::nan("");  // a non-finite figure is skipped, not exported
  sm::publishCampaignFigures(registry, "7", r, sampleSettings(), {});
  for (const auto& [key, value] : seriesOf(registry)) EXPECT_TRUE(std::isfinite(value)) << key;
  EXPECT_EQ(seriesOf(registry).count("undertow_supervisor_campaign_motion_duration_seconds{campaign=7,figure=t_opt,service=supervisor,}"), 0u);
}

TEST(CampaignMetrics, EveryFamilyIsTheSupervisorsAndLabelledByCampaign) {
  for (const m::MetricSpec* spec : cat::forService("supervisor")) {
    if (spec->name.rfind("undertow_supervisor_campaign_", 0) != 0 || spec->name == "undertow_supervisor_campaign_state") continue;
    EXPECT_EQ(spec->kind, m::MetricKind::gauge) << spec->name;
    EXPECT_NE(std::find(spec->label_names.begin(), spec->label_names.end(), cat::kLabelCampaign), spec->label_names.end())
        << spec->name;
  }
}

TEST(CatalogBuckets, PeriodsAndRoundTripsFrom100MicrosecondsTo10Seconds) {
  for (const m::MetricSpec* spec : {&cat::gatewayControlPeriod(), &cat::learningTrialDuration(),
                                    &cat::synthesisDuration(), &cat::plannerSolveDuration()}) {
    const auto& b = spec->bucket_upper_bounds;
    ASSERT_FALSE(b.empty()) << spec->name;
    EXPECT_DOUBLE_EQ(b.front(), 1e-4) << spec->name;
    EXPECT_DOUBLE_EQ(b.back(), 10.0) << spec->name;
    for (std::size_t i = 1; i < b.size(); ++i) EXPECT_LE(b[i] / b[i - 1], 2.5 + 1e-12) << spec->name << " bound " << i;
  }
  // The control period resolves its jitter around 1 ms: a p99 of 1.05 ms is
  // not reported as "somewhere up to 2 ms".
  const auto& p = cat::gatewayControlPeriod().bucket_upper_bounds;
  for (double bound : {9e-4, 9.99e-4, 1.001e-3, 1.01e-3, 1.1e-3}) {
    EXPECT_NE(std::find(p.begin(), p.end(), bound), p.end()) << bound;
  }
}
