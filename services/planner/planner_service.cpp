// undertow_planner: dynamics signature (+ limits) -> time-optimal plan.
//
//   in : ut/signature (latched), ut/plan_request (latched: limits override)
//   out: ut/plan (latched: a restarted supervisor or a late joiner gets it)
//
// Plans with campaign::planWith (the configured solver, limits from the
// campaign config unless a PlanRequest gives others) whenever a new signature
// or plan request arrives; the plan carries the signature's campaign and
// refinement round (0 = the basic motions), and is planned no faster than the
// signature's lambda_min_samples (a round's trust region, refinement.hpp;
// empty = none). A PlanRequest is checked against the campaign config it
// falls back on (conversions.hpp): a current-rate limit with bend passes
// (asked for, or the config's through bend_passes -1) is rejected, since the
// rate limit plans without bends. The plan's bends (planner.bend_passes) go out in
// Plan.x_bend, so the supervisor executes the plan the in-process pipeline
// would. A signature whose recovery failed (failure set) is not
// planned on: the supervisor rolls that round back. A replacement planner started mid-campaign
// receives the latched signature and publishes the same plan.
// Its heartbeat reads working while it plans (a current-rate limit takes
// seconds), waiting otherwise.
// Config: planner_service.campaign_config; metrics: (service_metrics.hpp).
// Metrics: solve time of every plan, T_opt and per-joint limit margin
// (min over the plan's samples of the distance of u_opt to the nearer
// current limit [A]) of the last optimal plan, infeasible plan count (any
// status other than optimal, or an error).

#include <algorithm>
#include <stdexcept>
#include <string>

#include "undertow/dds_runtime/campaign_conversions.hpp"
#include "undertow/dds_runtime/conversions.hpp"
#include "undertow/dds_runtime/heartbeat.hpp"
#include "undertow/dds_runtime/service.hpp"
#include "undertow/dds_runtime/topics.hpp"
#include "undertow/service_metrics/service_metrics.hpp"

namespace ud = undertow::dds;
namespace idl = undertow::idl;
namespace cat = undertow::metrics::catalog;
using namespace std::chrono_literals;

namespace {

int serve(ud::ServiceContext& ctx) {
  const undertow::config::Node svc = ctx.config.child("planner_service");
  svc.rejectUnknownKeys({"campaign_config"});
  auto settings = ud::loadCampaignSettings(svc);
  const undertow::JointPath base = undertow::campaign::makeBasePath(settings);

  ctx.arm = settings.arm_name;  // samples of other arms are not seen (runtime.hpp)
  ud::Runtime rt(ctx.runtimeOptions());
  undertow::service_metrics::ServiceMetrics metrics(ctx, rt);
  auto& reg = metrics.registry();
  const auto m_solve = reg.histogram(cat::plannerSolveDuration());
  const auto m_t_opt = reg.gauge(cat::plannerOptimalDuration());
  const auto m_infeasible = reg.counter(cat::plannerInfeasible());
  std::vector<undertow::metrics::Gauge> m_margin;
  for (Eigen::Index j = 0; j < settings.planner_limits.u_max.size(); ++j) {
    m_margin.push_back(reg.gauge(cat::plannerLimitMargin(), {{cat::kLabelJoint, std::to_string(j + 1)}}));
  }
  auto& signatures = rt.makeReader<idl::DynamicsSignature>(ud::topics::kSignature, ud::topics::kProfileLatched,
                                                           [](const idl::DynamicsSignature& s) { return ud::check(s); });
  const undertow::PlannerOptions config_options = settings.planner_options;  // what a request's 0s mean
  // A request is checked with the config's options it falls back on (a rate
  // limit with the config's bend passes is refused, conversions.hpp); the
  // validator holds a copy: the reader is destroyed after config_options.
  auto& requests = rt.makeReader<idl::PlanRequest>(
      ud::topics::kPlanRequest, ud::topics::kProfileLatched,
      [config_options](const idl::PlanRequest& r) { return ud::check(r, config_options); });
  auto& plans = rt.makeWriter<idl::Plan>(ud::topics::kPlan, ud::topics::kProfileLatched);
  signatures.onRejected([&ctx](const std::string& why) {
    ctx.log.warn("sample rejected", {{"topic", ud::topics::kSignature}, {"reason", why}});
  });
  requests.onRejected([&ctx](const std::string& why) {
    ctx.log.warn("sample rejected", {{"topic", ud::topics::kPlanRequest}, {"reason", why}});
  });
  ud::HeartbeatPublisher heartbeat(rt, ctx.info.name, std::chrono::milliseconds(ctx.dds.heartbeat_period_ms));
  heartbeat.setState(idl::HEALTH_OK, idl::ACTIVITY_WAITING, "waiting for a signature");

  std::optional<idl::DynamicsSignature> signature;
  unsigned long long request_id = 0;
  while (!ctx.shutdown.requested()) {
    bool replan = false;
    if (auto s = signatures.take(20ms)) {
      if (s->failure().empty()) {
        signature = std::move(*s);
        replan = true;
      } else {
        ctx.log.info("failed signature not planned", {{"campaign", s->campaign_id()}, {"round", s->round()},
                                                       {"failure", s->failure()}});
      }
    }
    if (auto r = requests.take(0ms)) {
      const undertow::PlannerLimits limits = ud::toCore(*r);
      settings.planner_limits.u_min = limits.u_min;
      settings.planner_limits.u_max = limits.u_max;
      settings.planner_limits.lambda_min = limits.lambda_min;
      settings.planner_limits.lambda_max = limits.lambda_max;
      settings.planner_limits.u_min_path = limits.u_min_path;  // checked against the signature by the planner
      settings.planner_limits.u_max_path = limits.u_max_path;
      settings.planner_limits.x_start_min = limits.x_start_min;
      settings.planner_limits.x_start_max = limits.x_start_max;
      settings.planner_limits.x_end_min = limits.x_end_min;
      settings.planner_limits.x_end_max = limits.x_end_max;
      if (limits.joint_velocity_max) settings.planner_limits.joint_velocity_max = limits.joint_velocity_max;
      // subdivision 0 and bend_passes -1 keep the campaign config's; the rate limit is the request's (0 = none).
      settings.planner_options = ud::toCore(*r, config_options);
      request_id = r->request_id();
      replan = true;
      ctx.log.info("plan request", {{"request", request_id}});
    }
    if (!replan || !signature) continue;
    // A rate-limited plan takes seconds (planner.hpp): the heartbeat says so meanwhile.
    heartbeat.setState(idl::HEALTH_OK, idl::ACTIVITY_WORKING, "planning round " + std::to_string(signature->round()));
    idl::Plan out;
    const auto t0 = std::chrono::steady_clock::now();
    try {
      const undertow::Plan plan = undertow::campaign::planWith(
          settings, ud::toCore(*signature), base,
          ud::toEigen(signature->lambda_min_samples(), "DynamicsSignature.lambda_min_samples"));
      m_solve.observe(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      if (plan.status == undertow::PlanStatus::Optimal) {
        m_t_opt.set(plan.duration_s);
        const auto& lim = settings.planner_limits;
        for (Eigen::Index j = 0; j < std::min<Eigen::Index>(plan.u.rows(), lim.u_max.size()); ++j) {
          if (plan.u.cols() == 0) break;
          const double margin = std::min((lim.u_max[j] - plan.u.row(j).array()).minCoeff(),
                                         (plan.u.row(j).array() - lim.u_min[j]).minCoeff());
          m_margin[static_cast<std::size_t>(j)].set(margin);
        }
      } else {
        m_infeasible.inc();
      }
      out = ud::toIdl(plan, request_id);
    } catch (const std::exception& e) {
      m_solve.observe(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      m_infeasible.inc();
      out.request_id(request_id);
      out.status(idl::PLAN_ERROR);
      out.reason(e.what());
      out.t_opt_s(-1.0);
      out.infeasible_joint(-1);
      out.infeasible_time_s(-1.0);
    }
    out.campaign_id(signature->campaign_id());
    out.round(signature->round());
    std::string why;
    if (!plans.write(out, &why)) ctx.log.error("cannot publish plan", {{"error", why}});
    if (out.status() == idl::PLAN_OPTIMAL) {
      heartbeat.setState(idl::HEALTH_OK, idl::ACTIVITY_WAITING, "plan published");
    } else {
      heartbeat.setState(idl::HEALTH_DEGRADED, idl::ACTIVITY_WAITING, out.reason(), idl::SERVICE_ERROR_PLAN);
    }
    ctx.log.info("plan published", {{"campaign", out.campaign_id()}, {"round", out.round()}, {"status", static_cast<int>(out.status())},
                                    {"t_opt_s", out.t_opt_s()}, {"solve_ms", out.solve_time_ms()},
                                    {"reason", out.reason()}});
  }
  heartbeat.stop();
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return ud::runService(argc, argv, {"planner", "Publishes the time-optimal plan for the latest signature and limits."},
                        serve);
}
