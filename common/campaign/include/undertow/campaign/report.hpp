#pragma once
// Writes a campaign's results for anyone to check with their own tools:
//   report.json   T_base_s, T_opt_s, T_star_s, ilc_rms_mm, tracking_rms_mm,
//                 peak_current_ratio, planner_solve_ms, campaign_wall_s, trials,
//                 model_file, current_to_torque, ... (every key: writeReport),
//                 pattern_digest {motion: 16 hex digits, FNV-1a-64 of the learned
//                 pattern's doubles (journal.hpp patternDigest)} to compare runs bit for bit
//   path.csv      base time, q1, q1', q1'' per joint
//   signature.csv base time, learned f1..f4 per joint [A]
//   plan.csv      base time, lambda_opt, u_opt per joint [A]
//   tracking.csv  motion time, end-effector error FF+FB and FB-only [mm]
//   learning.csv  motion, iteration, rms_mm
//   phase.csv     base time, lambda bounds of the feasible region (for Fig. 4)
//   currents.csv  motion time of the optimum, per joint: planned u_opt, applied
//                 FF+FB, and (when a truth model is known) the true current [A]
//   refinement.csv round, T before/after, change, trials, accepted, reason
//
// Honest current figures (report.json), all in the optimum's own time at the
// control period; "ratio" is per joint max over samples of u/u_max (u > 0) or
// u/u_min (u < 0), so 1 is on the limit:
//   applied_*    from the executed FF+FB trial's measured (applied) current,
//                which a real arm reports too, against the DRIVE limit
//                (campaign.trial.current_limit_A): applied_peak_current_ratio,
//                applied_time_over_limit_s (time at or beyond it, i.e. clamped),
//                applied_saturation_samples; and against the PLAN limit
//                (campaign.planner.current_limit_A): applied_peak_over_plan_limit,
//                applied_time_over_plan_limit_s;
//   plan_true_*  the plant's exact current along the executed plan (simulated
//                gateway with a truth model only, else null) against the plan
//                limit: plan_true_peak_current_ratio, plan_true_time_over_limit_s
//                (time beyond it by more than 0.1 %), and the same for the
//                first plan (before refinement): first_plan_true_*, and along
//                the T* plan: star_plan_true_peak_current_ratio;
//   truth_plan_coulomb_replans  re-plans of T* with the truth's Coulomb term
//                at the T* plan's own speed (campaign.hpp applyTruth);
//   u_opt_roughness  per joint, total variation of u_opt over that of the
//                truth optimum's current (1 = as smooth as the model-based optimum).
// Each CSV has a header row. Plots: scripts/plot_report.py reads these.

#include <ostream>
#include <string>

#include "undertow/campaign/campaign.hpp"

namespace undertow::campaign {

struct ReportContext {
  std::string model_file;             ///< the MJCF the plant loaded
  Eigen::VectorXd current_to_torque;  ///< per joint [N m / A at the joint]
};

/// Peak ratio and time beyond the limits of a current (joints x samples at
/// `period`), see the file header. Beyond = outside [(1 + tol) u_min, (1 + tol) u_max].
struct CurrentFigures {
  Eigen::VectorXd peak_ratio;  ///< per joint [-]
  double time_over_s = 0.0;    ///< samples with any joint beyond, times period [s]
  int samples_over = 0;
};
CurrentFigures currentFigures(const Eigen::MatrixXd& u, const Eigen::VectorXd& u_min, const Eigen::VectorXd& u_max,
                              double period, double tol);

/// Per joint total variation sum_m |u(m+1) - u(m)| of `u` over that of
/// `reference` (NaN where the reference's is 0 or either is empty).
Eigen::VectorXd roughness(const Eigen::MatrixXd& u, const Eigen::MatrixXd& reference);

/// Writes the files into `directory` (created if missing). Throws
/// std::runtime_error naming the file on I/O failure.
void writeReport(const CampaignReport& report, const CampaignSettings& settings, const ReportContext& context,
                 const std::string& directory);

/// A campaign that failed or was stopped before its report
/// (the supervisor's SupervisorCore::fail).
struct FailedCampaign {
  std::uint64_t campaign_id = 0;
  std::string reason;                                 ///< what stopped it (the log's reason)
  CampaignFailure kind = CampaignFailure::Result;
  CampaignStage stage = CampaignStage::Init;          ///< the stage it failed in
  std::string config_file;
  double campaign_wall_s = 0.0;
};
/// report.json of such a campaign in `directory` (created if missing):
/// "ok": false, "campaign_id", "failure" (the reason), "failure_kind"
/// (toString(CampaignFailure): "stage_timeout", "stopped", ...), "failed_stage"
/// (toString(CampaignStage)), "config_file", "campaign_wall_s"; no figures.
/// A full report (writeReport) has the same first keys ("failure_kind"
/// "none" and "failed_stage" null when ok). Throws std::runtime_error naming the file.
void writeFailureReport(const FailedCampaign& failed, const std::string& directory);

/// The human table next to the paper's numbers.
void printSummary(const CampaignReport& report, const CampaignSettings& settings, std::ostream& out);

}  // namespace undertow::campaign
