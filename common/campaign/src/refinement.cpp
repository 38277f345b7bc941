#include "undertow/campaign/refinement.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "undertow/config/node.hpp"
#include "undertow/math/resampling.hpp"
#include "undertow/math/signature.hpp"

namespace undertow::campaign {

RefinementSettings RefinementSettings::fromConfig(const config::Node& r) {
  r.rejectUnknownKeys({"slowdowns", "time_tolerance", "iterations", "average_last", "q_cutoff_hz", "weight_width",
                       "weight_floor", "max_rms_mm"});
  RefinementSettings s;
  if (r.has("slowdowns")) {
    const config::Node rounds = r.child("slowdowns");
    if (!rounds.isSequence()) r.fail("slowdowns", "a list of rounds, each a list of slow-down factors >= 1");
    for (std::size_t i = 0; i < rounds.size(); ++i) {
      const config::Node round = rounds.at(i);
      if (!round.isSequence() || round.size() < 1) {
        r.fail("slowdowns", "a list of rounds, each a non-empty list of slow-down factors >= 1");
      }
      std::vector<double> cs;
      for (std::size_t j = 0; j < round.size(); ++j) {
        const double c = round.at(j).as<double>();
        if (!(c >= 1.0) || !std::isfinite(c)) r.fail("slowdowns", "slow-down factors c >= 1 (finite)");
        cs.push_back(c);
      }
      s.slowdowns.push_back(cs);
    }
  }
  s.time_tolerance = r.get<double>("time_tolerance", s.time_tolerance);
  if (!(s.time_tolerance > 0.0) || !std::isfinite(s.time_tolerance)) r.fail("time_tolerance", "a ratio > 0");
  s.iterations = r.get<int>("iterations", s.iterations);
  if (s.iterations < 1) r.fail("iterations", "an integer >= 1");
  s.average_last = r.get<int>("average_last", s.average_last);
  if (s.average_last < 1 || s.average_last > s.iterations) r.fail("average_last", "an integer in 1 .. iterations");
  s.q_cutoff_hz = r.get<double>("q_cutoff_hz", s.q_cutoff_hz);
  if (!(s.q_cutoff_hz >= 0.0) || !std::isfinite(s.q_cutoff_hz)) r.fail("q_cutoff_hz", "a frequency >= 0 [Hz]");
  s.weight_width = r.get<double>("weight_width", s.weight_width);
  if (!(s.weight_width > 0.0) || !std::isfinite(s.weight_width)) r.fail("weight_width", "a width > 0 in ln(a)");
  s.weight_floor = r.get<double>("weight_floor", s.weight_floor);
  if (!(s.weight_floor > 0.0) || !std::isfinite(s.weight_floor)) r.fail("weight_floor", "a weight > 0");
  s.max_rms_mm = r.get<double>("max_rms_mm", s.max_rms_mm);
  if (!(s.max_rms_mm > 0.0) || !std::isfinite(s.max_rms_mm)) r.fail("max_rms_mm", "an error > 0 [mm]");
  return s;
}

std::string refinementMotionId(int round, int index) {
  return "q" + std::to_string(round) + "_" + std::to_string(index + 1);
}

BasicMotion slowedCopy(const Plan& plan, double c, const std::string& id) {
  if (!(c >= 1.0) || !std::isfinite(c)) throw std::invalid_argument("slowedCopy: factor c must be finite and >= 1");
  if (plan.status != PlanStatus::Optimal) throw std::invalid_argument("slowedCopy: the plan is not optimal");
  return {id, TimeScale::fromLambdaSamples(plan.grid, c * plan.lambda, c * plan.dlambda)};
}

Eigen::MatrixXd copyInitialFeedforward(const DynamicsSignature& signature, const TimeScale& scale,
                                       const TrialSettings& trial) {
  const Eigen::MatrixXd u = synthesize(signature, scale, trial.period_s);
  for (Eigen::Index k = 0; k < u.cols(); ++k) {
    for (Eigen::Index j = 0; j < u.rows(); ++j) {
      if (!(u(j, k) >= trial.u_min(j) && u(j, k) <= trial.u_max(j))) {
        std::ostringstream os;
        os << "the copy " << scale.describe() << " needs " << u(j, k) << " A on joint " << j + 1 << " at s = "
           << static_cast<double>(k) * trial.period_s << " s, outside the drive limits [" << trial.u_min(j) << ", "
           << trial.u_max(j) << "] A (slow it down: larger refinement.slowdowns)";
        throw std::invalid_argument(os.str());
      }
    }
  }
  return u;
}

LearningSettings copyLearningSettings(const LearningSettings& learning, const RefinementSettings& refinement) {
  LearningSettings s = learning;
  s.iterations = refinement.iterations;
  s.average_last = refinement.average_last;
  s.tolerance_mm = 0.0;
  if (refinement.q_cutoff_hz > 0.0) s.gains.q_cutoff_hz = refinement.q_cutoff_hz;
  return s;
}

std::string copyRejection(const LearningOutcome& copy, const RefinementSettings& refinement) {
  if (!copy.failure.empty()) return copy.failure;
  if (copy.clamped_feedforward_samples > 0) {
    return "copy " + copy.motion_id + ": the ILC pushed " + std::to_string(copy.clamped_feedforward_samples) +
           " feedforward samples beyond the drive limits (the arm cannot follow it)";
  }
  if (copy.rms_mm.empty() || !(copy.rms_mm.back() <= refinement.max_rms_mm)) {
    std::ostringstream os;
    os << "copy " << copy.motion_id << ": last trial's error (18) "
       << (copy.rms_mm.empty() ? NAN : copy.rms_mm.back()) << " mm > refinement.max_rms_mm "
       << refinement.max_rms_mm << " mm (the arm did not follow it)";
    return os.str();
  }
  return "";
}

DynamicsSignature refinedSignature(const std::vector<LearnedPattern>& patterns, const BaseGrid& grid,
                                   const RefinementSettings& refinement, double max_condition) {
  std::vector<TimeScale> scales;
  std::vector<Eigen::MatrixXd> ys;
  for (const LearnedPattern& p : patterns) {
    scales.push_back(p.scale);
    ys.push_back(resampleToBaseGrid(p.u, p.period, p.scale, grid));
  }
  const Eigen::MatrixXd w = localSpeedWeights(scales, grid, refinement.weight_width, refinement.weight_floor);
  return recoverSignatureOnBaseGrid(scales, ys, grid, w, max_condition);
}

}  // namespace undertow::campaign
