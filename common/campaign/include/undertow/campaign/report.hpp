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
// Each CSV has a header row. Plots: scripts/plot_report.py reads these.

#include <ostream>
#include <string>

#include "undertow/campaign/campaign.hpp"

namespace undertow::campaign {

struct ReportContext {
  std::string model_file;             ///< the MJCF the plant loaded
  Eigen::VectorXd current_to_torque;  ///< per joint [N m / A at the joint]
};

/// Writes the files into `directory` (created if missing). Throws
/// std::runtime_error naming the file on I/O failure.
void writeReport(const CampaignReport& report, const CampaignSettings& settings, const ReportContext& context,
                 const std::string& directory);

/// The human table next to the paper's numbers.
void printSummary(const CampaignReport& report, const CampaignSettings& settings, std::ostream& out);

}  // namespace undertow::campaign
