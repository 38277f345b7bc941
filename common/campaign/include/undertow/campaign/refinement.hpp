#pragma once
// Refinement rounds: learning where the optimum runs (docs/maths.md,
// "Refinement").
//
// The basic motions run at lambda = 1 ... 3, the optimum at lambda ~ 0.1 near
// the rest ends: a signature recovered from the basic motions alone is
// extrapolated by a factor ~10 in the speed ratio a = 1/lambda there, and its
// errors in f3 and f4 are multiplied by a^2 ~ 100. A round therefore learns
// motions in the optimum's own regime and re-plans:
//
//   1. slowed copies of the current plan P: r_c(t) = c r_P(t) for the round's
//      factors c >= 1 (lambda_c = c lambda_P, lambda_c' = c lambda_P'); with
//      a = 1/lambda_P their current is
//          u_c = f1 + (a/c) f2 + (a^2 f3 - a^3 lambda_P' f4) / c^2,
//      so copies at c close to 1 measure exactly the combination of f3, f4
//      that P needs, at a speed the arm can follow (the plan's own current may
//      be far above the drive limit before the first round);
//   2. each copy is learned by the same ILC, starting from the current the
//      present signature synthesises for it (u_0 != 0, fewer trials);
//   3. the signature is recovered again from ALL patterns by least squares
//      weighted towards the fastest pattern at each base sample
//      (localSpeedWeights in undertow/math/signature.hpp);
//   4. the planner re-plans on it.
// Rounds stop when T changes by less than time_tolerance (relative), or after
// the configured rounds. A round whose copies the arm cannot follow (a failed
// trial, a feedforward the drive limit would clamp, or a last-trial error (18)
// above max_rms_mm) or whose re-plan fails is rolled back: the previous plan
// stays, and the reason is reported. rounds: 0 is the paper's method.
//
// Plain C++ on the core types: the in-process campaign (campaign.hpp) and the
// supervisor service call the same functions.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "undertow/campaign/learning.hpp"
#include "undertow/math/dynamics_signature.hpp"
#include "undertow/planner/planner.hpp"

namespace undertow::config {
class Node;
}

namespace undertow::campaign {

/// `campaign.refinement` (config/campaign/paper.yaml documents every key).
struct RefinementSettings {
  /// Slow-down factors c (>= 1) of the copies learned in each round; the
  /// number of lists is the largest number of rounds. Empty: no refinement.
  std::vector<std::vector<double>> slowdowns;
  double time_tolerance = 1e-3;  ///< stop once |T_k - T_{k-1}| / T_k is below [-]
  int iterations = 6;            ///< ILC trials per copy
  int average_last = 3;          ///< learned pattern = mean of the last taught feedforwards
  double q_cutoff_hz = 0.0;      ///< Q-filter cutoff of the copies' ILC [Hz]; 0 = learning's
  double weight_width = 0.35;    ///< width of the local weights in ln(a) [-]
  double weight_floor = 1e-3;    ///< weight every pattern keeps [-]
  double max_rms_mm = 2.0;       ///< a copy whose last trial's (18) is above was not followed [mm]

  int rounds() const { return static_cast<int>(slowdowns.size()); }
  /// Reads `refinement` (absent = no rounds). Throws config::ConfigError.
  static RefinementSettings fromConfig(const config::Node& node);
};

/// One refinement round, as reported.
struct RefinementRound {
  int round = 0;                          ///< 1-based
  std::vector<LearningOutcome> learning;  ///< the copies learned in this round
  std::vector<double> slowdowns;          ///< their factors c
  double T_before_s = 0.0;                ///< T of the plan the copies were made of [s]
  double T_after_s = 0.0;                 ///< T of the re-plan [s] (NaN if none)
  double relative_change = 0.0;           ///< |T_after - T_before| / T_after
  int trials = 0;
  bool accepted = false;                  ///< false: rolled back (reason says why)
  std::string reason;                     ///< why the round was rolled back, or ""
};

/// Motion id of copy `index` (0-based) of round `round`: "q<round>_<index+1>".
std::string refinementMotionId(int round, int index);

/// The copy r_c = c r_P of a plan (see the file header). Throws
/// std::invalid_argument unless c >= 1 is finite and the plan is optimal.
BasicMotion slowedCopy(const Plan& plan, double c, const std::string& id);

/// u_0 of a copy: the current `signature` synthesises for it, in its own time
/// at the control period. Throws std::invalid_argument (naming the joint, the
/// time and the value) if it leaves the drive limits of `trial`: the learner
/// would clamp it, and a clamped pattern is not the current the arm needs.
Eigen::MatrixXd copyInitialFeedforward(const DynamicsSignature& signature, const TimeScale& scale,
                                       const TrialSettings& trial);

/// The learning settings of the copies: `learning` with the refinement's
/// iterations, average_last and Q-filter cutoff.
LearningSettings copyLearningSettings(const LearningSettings& learning, const RefinementSettings& refinement);

/// Why a learned copy cannot enter the synthesis ("" = it can): a failed
/// trial, clamped feedforward samples, or a last-trial error above max_rms_mm.
std::string copyRejection(const LearningOutcome& copy, const RefinementSettings& refinement);

/// The signature from all patterns (basic motions and copies) by the local
/// weighted least squares of the file header.
DynamicsSignature refinedSignature(const std::vector<LearnedPattern>& patterns, const BaseGrid& grid,
                                   const RefinementSettings& refinement, double max_condition);

}  // namespace undertow::campaign
