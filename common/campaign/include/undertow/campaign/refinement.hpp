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
//   3. the signature is corrected along the plan's ray: with e_i(t) the
//      learned pattern of copy i on the base grid minus what the present
//      signature synthesises for it, at every base sample and joint
//          delta_f2 (a/c_i) + delta_f3 (a/c_i)^2 = e_i        (least squares
//      over the round's copies; one copy: delta_f3 alone), f2 += delta_f2,
//      f3 += delta_f3. f1 (static, measured well by the slow basic motions)
//      and f4 stay: uniform slow-downs of one scale cannot separate f3 from
//      f4 (both go with 1/c^2), so a correction that also moved f4 would be
//      fixed by noise alone, and the planner would exploit it (measured: true
//      peaks of 4-36 A on re-plans of a freely weighted least-squares fit).
//      On the plan's own ray the corrected signature reproduces the copies
//      exactly, so at a fixed point of the rounds the plan's predicted current
//      is the plant's (a modifier-adaptation scheme);
//   4. the planner re-plans on it, at most trust_region times faster than P at
//      every sample (the copies say nothing about faster motion: without this
//      the re-plan ran 3-5x faster than P where the correction was noise and
//      needed 4-20 A on the plant).
// correction: static (RefinementSettings::Correction::Static) replaces step 3
// for rounds of one copy at c = 1, the plan itself:
//   3'. e(s) = the copy's learned pattern minus what the present signature
//       predicts for it at every control sample (predictedCopyPattern: the
//       mean of the synthesised current over the period, the zero-order hold
//       a trial applies), in the copy's own time; e is not used within
//       copy_edges_s of the copy's start and end (blended in linearly over
//       the next as long), nor within switch_guard_periods of a jump of the
//       prediction by more than switch_jump_A in one period (a bang-bang
//       switch; e is interpolated linearly across), then brought onto the
//       base grid and added to f1: a current offset per sample, independent
//       of the speed. A time-optimal plan rides its limits, so once the
//       plan's predicted current equals the plant's along the plan, the plan
//       is the plant's optimum (zeroth-order modifier adaptation), and a
//       re-plan that changes the speed near a rest (a ~ 10-100) does not
//       rescale the correction by (a_new / a_old)^2 as delta_f3 does.
//   Measured on the analytic arm (README "Refinement"): with the plant's exact
//   current as the copy the rounds converge to T* within 0.03 %; the f3 form
//   wandered between 1.2 and 1.7 x the limit with the same data.
// Rounds stop when T changes by less than time_tolerance (relative), or after
// the configured rounds. A round whose copies the arm cannot follow (a failed
// trial, a feedforward the drive limit would clamp, or a last-trial error (18)
// above max_rms_mm), whose copies did not learn (a last trial's error above
// max_rms_ratio x the first's: the signature's prediction was already at the
// noise floor) or whose re-plan fails is rolled back: the previous plan
// stays, and the reason is reported. rounds: 0 is the paper's method.
//
// Plain C++ on the core types: the in-process campaign (campaign.hpp) and the
// supervisor service take every decision of a round with the same functions,
// in this order: beginRefinementRound (the copies and their u_0, or the
// round refused before any trial), absorbRefinementCopy per learned copy (a
// refused copy ends the round, no further copy is learned), refinedSignature
// (failRefinementRound when it throws), the re-plan with
// refinementLambdaMin, finishRefinementRound, refinementStops.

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
  double max_rms_mm = 2.0;       ///< a copy whose last trial's (18) is above was not followed [mm]
  /// A copy whose last trial's (18) is above max_rms_ratio x its first
  /// trial's taught nothing the signature did not predict: its first trial,
  /// on u_0, already tracked at the arm's noise floor, and the ILC's later
  /// trials learn the sensor noise (MuJoCo plant, README "Refinement":
  /// 0.59 -> 0.64 mm, the copy 0.048 A RMS off the plant where u_0 was
  /// 0.010 A off; the analytic arm: 0.30 -> 0.008 mm). The round is rolled
  /// back. Checked with at least 2 trials.
  double max_rms_ratio = 0.8;
  /// Trust region of a re-plan: at every sample at most this many times
  /// faster than the plan whose copies were learned (lambda >= lambda_P /
  /// trust_region; the copies, c >= 1, say nothing about faster motion).
  /// 0 = none. Slowing down is never limited.
  double trust_region = 1.05;
  /// Where a round's correction goes: F3 (step 3 of the file header) or
  /// Static (3': one copy at c = 1 per round, its error added to f1).
  enum class Correction { F3, Static };
  Correction correction = Correction::F3;
  /// The copies' ILC filters only its correction of u_0 (`q_filter:
  /// correction`, LearningSettings::q_filter_correction_only): the plan's
  /// bang-bang steps stay in the learned pattern instead of being smoothed a
  /// little more by every trial. `q_filter: pattern` (false) is the classic law.
  bool q_filter_correction_only = false;
  /// Static: the copy's first / last seconds of its own time that correct
  /// nothing (3'), [start, end] [s], >= 0.
  double edge_start_s = 0.0;
  double edge_end_s = 0.0;
  /// Static: control periods on each side of a jump of the prediction whose
  /// error is interpolated instead of used (3'); 0 = none.
  int switch_guard_periods = 0;
  /// Static: a jump of the prediction by more than this in one control
  /// period is a switch [A], > 0.
  double switch_jump_A = 0.05;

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
  /// Comparison only (a truth model known): the plant's exact peak current
  /// over the plan limit along the re-plan, per joint (empty otherwise).
  Eigen::VectorXd true_peak_ratio;
  /// Comparison only: per copy, the largest |learned pattern - the plant's
  /// exact current along the copy, its mean over each control period (the
  /// zero-order hold, as predictedCopyPattern)| over joints and samples [A]
  /// (how well the ILC learned what the arm needs; empty without a truth model).
  std::vector<double> copy_true_error_A;
};

/// Motion id of copy `index` (0-based) of round `round`: "q<round>_<index+1>".
std::string refinementMotionId(int round, int index);

/// The copy r_c = c r_P of a plan (see the file header), x = 1/(c lambda_P)^2
/// linear between samples like planTimeScale (campaign.hpp). Throws
/// std::invalid_argument unless c >= 1 is finite and the plan is optimal.
BasicMotion slowedCopy(const Plan& plan, double c, const std::string& id);

/// u_0 of a copy: what `signature` predicts its learned pattern to be
/// (predictedCopyPattern: the mean of the synthesised current over each
/// control period, the zero-order hold that moves the arm as the continuous
/// current does), in its own time at the control period. Not the current at
/// the sample instants: a fast plan leaves rest with a step of the current
/// inside its first period, and the instant's value there is the holding
/// current (on the analytic arm 0.5 A below the period's mean on joint 1, a
/// lag the copy's PD-type ILC then spent its trials on, README
/// "Refinement"). Throws std::invalid_argument (naming the joint, the time
/// and the value) if it leaves the drive limits of `trial`: the learner
/// would clamp it, and a clamped pattern is not the current the arm needs.
Eigen::MatrixXd copyInitialFeedforward(const DynamicsSignature& signature, const TimeScale& scale,
                                       const TrialSettings& trial);

/// The current a copy's trial holds in its rests before and after the motion
/// (LearningSettings::dwell_s), joints x 2: the static current f1 of
/// `signature` at the path's two ends, where the base motion rests. Not u_0's
/// first / last column: the last control sample falls up to one period
/// before the motion's end, where a fast plan still brakes at its limit
/// (0.79 A off the static current on the paper arm). Same refusal as
/// copyInitialFeedforward (time: the start and the end of the copy).
Eigen::MatrixXd copyRestFeedforward(const DynamicsSignature& signature, const TimeScale& scale,
                                    const TrialSettings& trial);

/// The learning settings of the copies: `learning` with the refinement's
/// iterations, average_last and Q-filter cutoff.
LearningSettings copyLearningSettings(const LearningSettings& learning, const RefinementSettings& refinement);

/// Why a learned copy cannot enter the synthesis ("" = it can): a failed
/// trial, clamped feedforward samples, a last trial the drive clamped, a
/// last-trial error above max_rms_mm, or one above max_rms_ratio x the
/// first trial's.
std::string copyRejection(const LearningOutcome& copy, const RefinementSettings& refinement);

/// `previous` corrected by one round's learned copies and their factors
/// (step 3 of the file header, or 3' when refinement.correction is Static;
/// its edges and switch guard are read from `refinement`, the rest of it is
/// not used). Throws std::invalid_argument for no copies, sizes that differ,
/// factors that do not separate delta_f2 from delta_f3 (two copies with the
/// same c), or, for Static, anything but one copy at c = 1.
DynamicsSignature refinedSignature(const DynamicsSignature& previous, const std::vector<LearnedPattern>& copies,
                                   const std::vector<double>& slowdowns,
                                   const RefinementSettings& refinement = RefinementSettings());

/// What `signature` predicts a copy's learned pattern to be (3'): at every
/// control sample k of the copy's own time, the mean of the current it
/// synthesises over [k, k+1) periods (trapezoid rule on 8 sub-steps), the
/// zero-order hold that moves the arm as the continuous current does. Next
/// to a rest one period of a fast plan spans up to ~8 base samples, and the
/// current changes within it. `columns` samples (the learned pattern's).
Eigen::MatrixXd predictedCopyPattern(const DynamicsSignature& signature, const TimeScale& scale, double period,
                                     Eigen::Index columns);

/// A copy of a round, ready to learn.
struct RefinementCopy {
  BasicMotion motion;  ///< refinementMotionId, the scale of slowedCopy
  double slowdown = 1.0;  ///< its factor c
  Eigen::MatrixXd u0;  ///< copyInitialFeedforward [A], joints x samples of the copy's own time
  Eigen::MatrixXd u0_rest;  ///< copyRestFeedforward [A], joints x 2 (before, after the motion)
};

/// Starts round `round.round` (1-based) of `plan` (the kept plan, on
/// `signature`): fills slowdowns and T_before_s (T_after_s = NaN) and returns
/// every copy with its u_0. If a copy's u_0 leaves the drive limits the round
/// is refused before any trial: reason set, no copy returned.
std::vector<RefinementCopy> beginRefinementRound(RefinementRound& round, const Plan& plan,
                                                 const DynamicsSignature& signature,
                                                 const RefinementSettings& refinement, const TrialSettings& trial);

/// Records a learned copy (its outcome and trials) in the round. Returns
/// false, with round.reason = copyRejection, when it cannot enter the
/// synthesis: the round is rolled back and no further copy is learned.
bool absorbRefinementCopy(RefinementRound& round, LearningOutcome copy, const RefinementSettings& refinement);

/// refinedSignature threw `what`: the round is rolled back with "signature: <what>".
void failRefinementRound(RefinementRound& round, const std::string& what);

/// The re-plan's lower speed bound per base sample (the trust region):
/// kept.lambda / trust_region, empty when trust_region <= 1 (none).
Eigen::VectorXd refinementLambdaMin(const Plan& kept, const RefinementSettings& refinement);

/// Judges the re-plan on the round's signature: accepted (T_after_s,
/// relative_change set) when it is optimal and a valid time scale, else
/// rolled back with "plan: ...". Returns round.accepted.
bool finishRefinementRound(RefinementRound& round, const Plan& plan);

/// True when no further round runs after `round`: rolled back, converged
/// (relative change below time_tolerance) or the last configured round.
/// *converged (if given) = accepted and below time_tolerance.
bool refinementStops(const RefinementRound& round, const RefinementSettings& refinement, bool* converged = nullptr);

/// The progress line of a finished round ("round k: T_opt ... s, change ..."
/// or "round k: rolled back: <reason>").
std::string refinementSummary(const RefinementRound& round);

}  // namespace undertow::campaign
