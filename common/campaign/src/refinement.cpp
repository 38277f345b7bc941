#include "undertow/campaign/refinement.hpp"

#include "undertow/campaign/campaign.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <Eigen/QR>

#include "undertow/config/node.hpp"
#include "undertow/math/resampling.hpp"
#include "undertow/math/signature.hpp"

namespace undertow::campaign {

RefinementSettings RefinementSettings::fromConfig(const config::Node& r) {
  r.rejectUnknownKeys({"slowdowns", "time_tolerance", "iterations", "average_last", "q_cutoff_hz", "max_rms_mm",
                       "max_rms_ratio", "trust_region", "correction", "q_filter",
                       "copy_edges_s", "switch_guard_periods", "switch_jump_A"});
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
  s.max_rms_mm = r.get<double>("max_rms_mm", s.max_rms_mm);
  if (!(s.max_rms_mm > 0.0) || !std::isfinite(s.max_rms_mm)) r.fail("max_rms_mm", "an error > 0 [mm]");
  s.max_rms_ratio = r.get<double>("max_rms_ratio", s.max_rms_ratio);
  if (!(s.max_rms_ratio > 0.0) || !std::isfinite(s.max_rms_ratio)) r.fail("max_rms_ratio", "a ratio > 0");
  s.trust_region = r.get<double>("trust_region", s.trust_region);
  if (!(s.trust_region == 0.0 || s.trust_region > 1.0) || !std::isfinite(s.trust_region)) {
    r.fail("trust_region", "0 (none) or a factor > 1");
  }
  const std::string correction = r.get<std::string>("correction", "f3");
  if (correction == "f3") {
    s.correction = RefinementSettings::Correction::F3;
  } else if (correction == "static") {
    s.correction = RefinementSettings::Correction::Static;
    for (const std::vector<double>& round : s.slowdowns) {
      if (round.size() != 1 || round[0] != 1.0) {
        r.fail("slowdowns", "one copy per round at c = 1.0 ([[1.0], [1.0], ...]) with correction: static");
      }
    }
  } else {
    r.fail("correction", "f3 or static");
  }
  const std::string q_filter = r.get<std::string>("q_filter", "pattern");
  if (q_filter != "pattern" && q_filter != "correction") r.fail("q_filter", "pattern or correction");
  s.q_filter_correction_only = q_filter == "correction";
  if (r.has("copy_edges_s")) {
    const std::vector<double> edges = r.getVector("copy_edges_s", 2);
    if (edges.size() != 2 || !(edges[0] >= 0.0) || !(edges[1] >= 0.0) || !std::isfinite(edges[0]) ||
        !std::isfinite(edges[1])) {
      r.fail("copy_edges_s", "[start, end]: two durations >= 0 [s]");
    }
    s.edge_start_s = edges[0];
    s.edge_end_s = edges[1];
  }
  s.switch_guard_periods = r.get<int>("switch_guard_periods", s.switch_guard_periods);
  if (s.switch_guard_periods < 0) r.fail("switch_guard_periods", "an integer >= 0 (control periods)");
  s.switch_jump_A = r.get<double>("switch_jump_A", s.switch_jump_A);
  if (!(s.switch_jump_A > 0.0) || !std::isfinite(s.switch_jump_A)) r.fail("switch_jump_A", "a current > 0 [A]");
  const bool static_only = r.has("copy_edges_s") || r.has("switch_guard_periods") || r.has("switch_jump_A");
  if (static_only && s.correction != RefinementSettings::Correction::Static) {
    r.fail(r.has("copy_edges_s") ? "copy_edges_s" : r.has("switch_guard_periods") ? "switch_guard_periods" : "switch_jump_A",
           "only with correction: static");
  }
  return s;
}

std::string refinementMotionId(int round, int index) {
  return "q" + std::to_string(round) + "_" + std::to_string(index + 1);
}

BasicMotion slowedCopy(const Plan& plan, double c, const std::string& id) {
  if (!(c >= 1.0) || !std::isfinite(c)) throw std::invalid_argument("slowedCopy: factor c must be finite and >= 1");
  if (plan.status != PlanStatus::Optimal) throw std::invalid_argument("slowedCopy: the plan is not optimal");
  // x and its bend scale by 1 / c^2.
  const Eigen::VectorXd bend = plan.bend / (c * c);
  return {id, TimeScale::fromSquaredSpeedSamples(plan.grid, (c * plan.lambda).array().square().inverse().matrix(), bend)};
}

namespace {

Eigen::MatrixXd withinDriveLimits(Eigen::MatrixXd u, const TimeScale& scale, const TrialSettings& trial,
                                  const std::vector<double>& times) {
  for (Eigen::Index k = 0; k < u.cols(); ++k) {
    for (Eigen::Index j = 0; j < u.rows(); ++j) {
      if (!(u(j, k) >= trial.u_min(j) && u(j, k) <= trial.u_max(j))) {
        std::ostringstream os;
        os << "the copy " << scale.describe() << " needs " << u(j, k) << " A on joint " << j + 1 << " at s = "
           << times[static_cast<std::size_t>(k)] << " s, outside the drive limits [" << trial.u_min(j) << ", "
           << trial.u_max(j) << "] A (slow it down: larger refinement.slowdowns)";
        throw std::invalid_argument(os.str());
      }
    }
  }
  return u;
}

}  // namespace

Eigen::MatrixXd copyInitialFeedforward(const DynamicsSignature& signature, const TimeScale& scale,
                                       const TrialSettings& trial) {
  const Eigen::Index columns = motionSampleCount(scale, signature.grid.duration(), trial.period_s);
  std::vector<double> times(static_cast<std::size_t>(columns));
  for (Eigen::Index k = 0; k < columns; ++k) times[static_cast<std::size_t>(k)] = static_cast<double>(k) * trial.period_s;
  return withinDriveLimits(predictedCopyPattern(signature, scale, trial.period_s, columns), scale, trial, times);
}

Eigen::MatrixXd copyRestFeedforward(const DynamicsSignature& signature, const TimeScale& scale,
                                    const TrialSettings& trial) {
  Eigen::MatrixXd rest(signature.f1.rows(), 2);
  rest << signature.f1.col(0), signature.f1.col(signature.f1.cols() - 1);
  return withinDriveLimits(rest, scale, trial, {0.0, scale.r(signature.grid.duration())});
}

LearningSettings copyLearningSettings(const LearningSettings& learning, const RefinementSettings& refinement) {
  LearningSettings s = learning;
  s.iterations = refinement.iterations;
  s.average_last = refinement.average_last;
  s.tolerance_mm = 0.0;
  if (refinement.q_cutoff_hz > 0.0) s.gains.q_cutoff_hz = refinement.q_cutoff_hz;
  s.q_filter_correction_only = refinement.q_filter_correction_only;
  return s;
}

std::string copyRejection(const LearningOutcome& copy, const RefinementSettings& refinement) {
  if (!copy.failure.empty()) return copy.failure;
  if (copy.clamped_feedforward_samples > 0) {
    return "copy " + copy.motion_id + ": the ILC pushed " + std::to_string(copy.clamped_feedforward_samples) +
           " feedforward samples beyond the drive limits (the arm cannot follow it)";
  }
  if (copy.last_trial_saturation_samples > 0) {
    return "copy " + copy.motion_id + ": the drive clamped " + std::to_string(copy.last_trial_saturation_samples) +
           " samples of its last trial (the arm needs more current than the drive gives)";
  }
  if (copy.rms_mm.empty() || !(copy.rms_mm.back() <= refinement.max_rms_mm)) {
    std::ostringstream os;
    os << "copy " << copy.motion_id << ": last trial's error (18) "
       << (copy.rms_mm.empty() ? NAN : copy.rms_mm.back()) << " mm > refinement.max_rms_mm "
       << refinement.max_rms_mm << " mm (the arm did not follow it)";
    return os.str();
  }
  if (copy.rms_mm.size() >= 2 && !(copy.rms_mm.back() <= refinement.max_rms_ratio * copy.rms_mm.front())) {
    std::ostringstream os;
    os << "copy " << copy.motion_id << ": its ILC did not learn: last trial's error (18) " << copy.rms_mm.back()
       << " mm > refinement.max_rms_ratio " << refinement.max_rms_ratio << " x the first trial's "
       << copy.rms_mm.front() << " mm (the signature's prediction already tracked at the noise floor)";
    return os.str();
  }
  return "";
}

Eigen::MatrixXd predictedCopyPattern(const DynamicsSignature& signature, const TimeScale& scale, double period,
                                     Eigen::Index columns) {
  constexpr int kSub = 8;
  if (!(period > 0.0) || columns < 1) throw std::invalid_argument("predictedCopyPattern: period > 0 and columns >= 1");
  return periodMeans(synthesize(signature, scale, period / kSub), kSub, columns);
}

namespace {

// Step 3' of the file header in the copy's own time: the error of the
// prediction, without the copy's edges and its switches.
Eigen::MatrixXd staticCopyError(const DynamicsSignature& previous, const LearnedPattern& copy,
                                const RefinementSettings& refinement) {
  const Eigen::MatrixXd predicted = predictedCopyPattern(previous, copy.scale, copy.period, copy.u.cols());
  Eigen::MatrixXd e = copy.u - predicted;
  const Eigen::Index M = e.cols();
  const double T = static_cast<double>(M - 1) * copy.period;
  const auto ramp = [](double from_edge, double edge) {
    return edge > 0.0 ? std::clamp((from_edge - edge) / edge, 0.0, 1.0) : 1.0;
  };
  for (Eigen::Index k = 0; k < M; ++k) {
    const double t = static_cast<double>(k) * copy.period;
    e.col(k) *= std::min(ramp(t, refinement.edge_start_s), ramp(T - t, refinement.edge_end_s));
  }
  const int w = refinement.switch_guard_periods;
  if (w == 0) return e;
  for (Eigen::Index j = 0; j < e.rows(); ++j) {
    std::vector<char> guarded(static_cast<std::size_t>(M), 0);
    for (Eigen::Index k = 0; k + 1 < M; ++k) {
      if (std::abs(predicted(j, k + 1) - predicted(j, k)) > refinement.switch_jump_A) {
        for (Eigen::Index q = std::max<Eigen::Index>(0, k - w); q <= std::min<Eigen::Index>(M - 1, k + 1 + w); ++q) {
          guarded[static_cast<std::size_t>(q)] = 1;
        }
      }
    }
    for (Eigen::Index k = 0; k < M;) {
      if (!guarded[static_cast<std::size_t>(k)]) {
        ++k;
        continue;
      }
      Eigen::Index end = k;
      while (end < M && guarded[static_cast<std::size_t>(end)]) ++end;
      const double a = k > 0 ? e(j, k - 1) : (end < M ? e(j, end) : 0.0);
      const double b = end < M ? e(j, end) : a;
      for (Eigen::Index q = k; q < end; ++q) {
        e(j, q) = a + (b - a) * static_cast<double>(q - k + 1) / static_cast<double>(end - k + 1);
      }
      k = end;
    }
  }
  return e;
}

}  // namespace

DynamicsSignature refinedSignature(const DynamicsSignature& previous, const std::vector<LearnedPattern>& copies,
                                   const std::vector<double>& slowdowns, const RefinementSettings& refinement) {
  const int P = static_cast<int>(copies.size());
  if (P < 1 || static_cast<int>(slowdowns.size()) != P) {
    throw std::invalid_argument("refinedSignature: needs one slow-down factor per copy and at least one copy");
  }
  if (refinement.correction == RefinementSettings::Correction::Static) {
    if (P != 1 || slowdowns[0] != 1.0) {
      throw std::invalid_argument("refinedSignature: a static correction needs exactly one copy at c = 1");
    }
    const LearnedPattern& p = copies[0];
    if (p.u.rows() != previous.joints()) throw std::invalid_argument("refinedSignature: the copy has another joint count");
    DynamicsSignature out = previous;
    out.f1 += resampleToBaseGrid(staticCopyError(previous, p, refinement), p.period, p.scale, previous.grid);
    return out;
  }
  const BaseGrid& grid = previous.grid;
  const int n = previous.joints();
  std::vector<Eigen::MatrixXd> e;
  std::vector<Eigen::VectorXd> lambda;
  for (int i = 0; i < P; ++i) {
    const LearnedPattern& p = copies[static_cast<std::size_t>(i)];
    if (p.u.rows() != n) throw std::invalid_argument("refinedSignature: copy " + std::to_string(i) + " has another joint count");
    Eigen::VectorXd l(grid.samples), dl(grid.samples);
    for (int k = 0; k < grid.samples; ++k) {
      l[k] = p.scale.lambda(grid.time(k));
      dl[k] = p.scale.dlambda(grid.time(k));
    }
    e.push_back(resampleToBaseGrid(p.u, p.period, p.scale, grid) - synthesizeOnBaseGrid(previous, l, dl));
    lambda.push_back(l);
    for (int j = 0; j < i; ++j) {
      if (std::abs(slowdowns[static_cast<std::size_t>(i)] - slowdowns[static_cast<std::size_t>(j)]) < 1e-3) {
        throw std::invalid_argument("refinedSignature: copies " + std::to_string(j) + " and " + std::to_string(i) +
                                    " have the same slow-down factor: delta_f2 and delta_f3 not separable");
      }
    }
  }
  DynamicsSignature out = previous;
  Eigen::MatrixXd A(P, 2);
  Eigen::VectorXd y(P);
  for (int k = 0; k < grid.samples; ++k) {
    for (int i = 0; i < P; ++i) {
      const double a = 1.0 / lambda[static_cast<std::size_t>(i)][k];
      A(i, 0) = a;
      A(i, 1) = a * a;
    }
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < P; ++i) y[i] = e[static_cast<std::size_t>(i)](j, k);
      if (P == 1) {
        out.f3(j, k) += y[0] / A(0, 1);
      } else {
        const Eigen::Vector2d d = A.colPivHouseholderQr().solve(y);
        out.f2(j, k) += d[0];
        out.f3(j, k) += d[1];
      }
    }
  }
  return out;
}

std::vector<RefinementCopy> beginRefinementRound(RefinementRound& round, const Plan& plan,
                                                 const DynamicsSignature& signature,
                                                 const RefinementSettings& refinement, const TrialSettings& trial) {
  round.slowdowns = refinement.slowdowns.at(static_cast<std::size_t>(round.round - 1));
  round.T_before_s = plan.duration_s;
  round.T_after_s = std::numeric_limits<double>::quiet_NaN();
  std::vector<RefinementCopy> copies;
  for (std::size_t i = 0; i < round.slowdowns.size(); ++i) {
    RefinementCopy copy;
    copy.slowdown = round.slowdowns[i];
    copy.motion = slowedCopy(plan, copy.slowdown, refinementMotionId(round.round, static_cast<int>(i)));
    try {
      copy.u0 = copyInitialFeedforward(signature, copy.motion.scale, trial);
      copy.u0_rest = copyRestFeedforward(signature, copy.motion.scale, trial);
    } catch (const std::invalid_argument& e) {
      round.reason = e.what();
      return {};
    }
    copies.push_back(std::move(copy));
  }
  return copies;
}

bool absorbRefinementCopy(RefinementRound& round, LearningOutcome copy, const RefinementSettings& refinement) {
  round.trials += copy.trials;
  const std::string why = copyRejection(copy, refinement);
  round.learning.push_back(std::move(copy));
  if (why.empty()) return true;
  round.reason = why;
  return false;
}

void failRefinementRound(RefinementRound& round, const std::string& what) { round.reason = "signature: " + what; }

Eigen::VectorXd refinementLambdaMin(const Plan& kept, const RefinementSettings& refinement) {
  if (!(refinement.trust_region > 1.0)) return Eigen::VectorXd();
  return kept.lambda / refinement.trust_region;
}

bool finishRefinementRound(RefinementRound& round, const Plan& plan) {
  if (plan.status != PlanStatus::Optimal) {
    round.reason = "plan: " + plan.message;
    return false;
  }
  try {
    planTimeScale(plan).validateOn(plan.grid.duration());
  } catch (const std::exception& e) {
    round.reason = std::string("plan: not a valid time scale: ") + e.what();
    return false;
  }
  round.T_after_s = plan.duration_s;
  round.relative_change = std::abs(plan.duration_s - round.T_before_s) / plan.duration_s;
  round.accepted = true;
  return true;
}

bool refinementStops(const RefinementRound& round, const RefinementSettings& refinement, bool* converged) {
  const bool settled = round.accepted && round.relative_change < refinement.time_tolerance;
  if (converged != nullptr) *converged = settled;
  return !round.accepted || settled || round.round >= refinement.rounds();
}

std::string refinementSummary(const RefinementRound& round) {
  return "round " + std::to_string(round.round) +
         (round.accepted ? ": T_opt " + std::to_string(round.T_after_s) + " s, change " + std::to_string(round.relative_change)
                         : ": rolled back: " + round.reason);
}

}  // namespace undertow::campaign
