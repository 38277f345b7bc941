#include "undertow/campaign/report.hpp"

#include "undertow/campaign/journal.hpp"
#include "undertow/persistence/digest.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace undertow::campaign {
namespace {

std::string num(double v) {
  if (!std::isfinite(v)) return "null";
  std::ostringstream s;
  s << std::setprecision(10) << v;
  return s.str();
}

std::string str(const std::string& v) {
  std::string out = "\"";
  for (char c : v) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      out += ' ';
    } else {
      out += c;
    }
  }
  return out + "\"";
}

template <typename V>
std::string list(const V& v) {
  std::string out = "[";
  for (Eigen::Index i = 0; i < static_cast<Eigen::Index>(v.size()); ++i) {
    out += (i ? ", " : "") + num(v[static_cast<std::size_t>(i)]);
  }
  return out + "]";
}
std::string list(const Eigen::VectorXd& v) {
  std::string out = "[";
  for (Eigen::Index i = 0; i < v.size(); ++i) out += (i ? ", " : "") + num(v(i));
  return out + "]";
}

std::ofstream openFile(const std::string& dir, const std::string& name) {
  const std::string path = (std::filesystem::path(dir) / name).string();
  std::ofstream f(path);
  if (!f) throw std::runtime_error("cannot write " + path);
  f << std::setprecision(12);
  return f;
}

const ExecutionOutcome* execution(const CampaignReport& r, const std::string& id) {
  for (const auto& e : r.executions) {
    if (e.id == id) return &e;
  }
  return nullptr;
}

/// Fastest feasible lambda at base sample k ignoring lambda' (X1 = 0 part of
/// (11) with the acceleration term at its most favourable): the boundary of
/// the region where (13) admits some lambda' (the paper's Fig. 4).
double fastestFeasibleLambda(const DynamicsSignature& s, const PlannerLimits& lim, int k) {
  const auto feasible = [&](double l) {
    double lo = -std::numeric_limits<double>::infinity(), hi = std::numeric_limits<double>::infinity();
    for (int j = 0; j < s.joints(); ++j) {
      const double x2 = s.f1(j, k) + s.f2(j, k) / l + s.f3(j, k) / (l * l);
      const double x1 = -s.f4(j, k) / (l * l * l);
      if (std::abs(x1) < 1e-12) {
        if (x2 < lim.u_min(j) || x2 > lim.u_max(j)) return false;
        continue;
      }
      double a = (lim.u_min(j) - x2) / x1, b = (lim.u_max(j) - x2) / x1;
      if (a > b) std::swap(a, b);
      lo = std::max(lo, a);
      hi = std::min(hi, b);
    }
    return lo <= hi;
  };
  for (double l = 0.05; l <= 4.0; l += 0.002) {
    if (feasible(l)) return l;
  }
  return std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

CurrentFigures currentFigures(const Eigen::MatrixXd& u, const Eigen::VectorXd& u_min, const Eigen::VectorXd& u_max,
                              double period, double tol) {
  CurrentFigures f;
  f.peak_ratio = Eigen::VectorXd::Zero(u.rows());
  for (Eigen::Index m = 0; m < u.cols(); ++m) {
    bool over = false;
    for (Eigen::Index j = 0; j < u.rows(); ++j) {
      const double v = u(j, m);
      const double r = v >= 0.0 ? v / u_max(j) : v / u_min(j);
      f.peak_ratio(j) = std::max(f.peak_ratio(j), r);
      if (!(v <= (1.0 + tol) * u_max(j) && v >= (1.0 + tol) * u_min(j))) over = true;
    }
    if (over) ++f.samples_over;
  }
  f.time_over_s = period * f.samples_over;
  return f;
}

Eigen::VectorXd roughness(const Eigen::MatrixXd& u, const Eigen::MatrixXd& reference) {
  const auto tv = [](const Eigen::MatrixXd& x) {
    if (x.cols() < 2) return Eigen::VectorXd(Eigen::VectorXd::Zero(x.rows()));
    return Eigen::VectorXd((x.rightCols(x.cols() - 1) - x.leftCols(x.cols() - 1)).cwiseAbs().rowwise().sum());
  };
  Eigen::VectorXd out = Eigen::VectorXd::Constant(u.rows(), std::numeric_limits<double>::quiet_NaN());
  if (u.size() == 0 || reference.rows() != u.rows()) return out;
  const Eigen::VectorXd a = tv(u), b = tv(reference);
  for (Eigen::Index j = 0; j < u.rows(); ++j) {
    if (b(j) > 0.0) out(j) = a(j) / b(j);
  }
  return out;
}

void writeFailureReport(const FailedCampaign& failed, const std::string& directory) {
  std::filesystem::create_directories(directory);
  std::ofstream f = openFile(directory, "report.json");
  f << "{\n";
  f << "  \"ok\": false,\n";
  f << "  \"campaign_id\": " << failed.campaign_id << ",\n";
  f << "  \"failure\": " << str(failed.reason) << ",\n";
  f << "  \"failure_kind\": " << str(toString(failed.kind)) << ",\n";
  f << "  \"failed_stage\": " << str(toString(failed.stage)) << ",\n";
  f << "  \"config_file\": " << str(failed.config_file) << ",\n";
  f << "  \"campaign_wall_s\": " << num(failed.campaign_wall_s) << "\n";
  f << "}\n";
  if (!f) throw std::runtime_error("cannot write " + (std::filesystem::path(directory) / "report.json").string());
}

void writeReport(const CampaignReport& r, const CampaignSettings& settings, const ReportContext& context,
                 const std::string& directory) {
  std::filesystem::create_directories(directory);
  const int n = r.base.joints();
  const BaseGrid& g = r.base.grid;
  const ExecutionOutcome* ff = execution(r, "ff_fb");
  const ExecutionOutcome* fb = execution(r, "fb_only");

  {
    std::ofstream f = openFile(directory, "report.json");
    f << "{\n";
    f << "  \"ok\": " << (r.ok ? "true" : "false") << ",\n";
    f << "  \"failure\": " << str(r.failure) << ",\n";
    f << "  \"failure_kind\": " << str(toString(r.failure_kind)) << ",\n";
    f << "  \"failed_stage\": " << (r.failed_stage ? str(toString(*r.failed_stage)) : "null") << ",\n";
    f << "  \"config_file\": " << str(settings.source_file) << ",\n";
    f << "  \"model_file\": " << str(context.model_file) << ",\n";
    f << "  \"current_to_torque\": " << list(context.current_to_torque) << ",\n";
    f << "  \"T_base_s\": " << num(r.T_base_s) << ",\n";
    f << "  \"T_opt_s\": " << num(r.plan.duration_s) << ",\n";
    f << "  \"T_star_s\": " << (r.truth_plan ? num(r.truth_plan->duration_s) : "null") << ",\n";
    f << "  \"truth_plan_coulomb_replans\": " << r.truth_plan_coulomb_replans << ",\n";
    f << "  \"T_opt_over_T_star\": "
      << (r.truth_plan ? num(r.plan.duration_s / r.truth_plan->duration_s) : "null") << ",\n";
    f << "  \"ilc_rms_mm\": {";
    for (std::size_t i = 0; i < r.learning.size(); ++i) {
      f << (i ? ", " : "") << str(r.learning[i].motion_id) << ": " << list(r.learning[i].rms_mm);
    }
    f << "},\n";
    f << "  \"pattern_digest\": {";
    for (std::size_t i = 0; i < r.learning.size(); ++i) {
      f << (i ? ", " : "") << str(r.learning[i].motion_id) << ": "
        << str(persistence::hex64(patternDigest(r.learning[i].pattern)));
    }
    f << "},\n";
    f << "  \"tracking_rms_mm\": {\"ff_fb\": " << (ff ? num(ff->rms_mm) : "null")
      << ", \"fb_only\": " << (fb ? num(fb->rms_mm) : "null") << "},\n";
    Eigen::VectorXd ratio = Eigen::VectorXd::Zero(n);
    if (r.u_opt_motion.size()) {
      ratio = r.u_opt_motion.cwiseAbs().rowwise().maxCoeff().cwiseQuotient(settings.planner_limits.u_max);
    }
    f << "  \"peak_current_ratio\": " << list(ratio) << ",\n";
    f << "  \"peak_applied_current_A\": {\"ff_fb\": " << (ff ? list(ff->peak_applied_A) : "null")
      << ", \"fb_only\": " << (fb ? list(fb->peak_applied_A) : "null") << "},\n";
    f << "  \"saturation_count\": {\"ff_fb\": "
      << (ff ? list(Eigen::VectorXd(ff->result.saturation_count.cast<double>())) : "null")
      << ", \"fb_only\": " << (fb ? list(Eigen::VectorXd(fb->result.saturation_count.cast<double>())) : "null")
      << "},\n";
    f << "  \"planner_solve_ms\": " << num(r.plan.solve_time_ms) << ",\n";
    f << "  \"planner_worst_margin_A\": " << num(r.plan.worst_margin) << ",\n";
    f << "  \"planner_worst_margin_fine_A\": " << num(r.plan.worst_margin_fine) << ",\n";
    f << "  \"planner_binding_joint\": " << r.plan.binding_joint + 1 << ",\n";
    f << "  \"signature_condition_number\": " << num(r.signature.condition_number) << ",\n";
    f << "  \"current_limit_A\": " << list(settings.planner_limits.u_max) << ",\n";
    f << "  \"campaign_wall_s\": " << num(r.campaign_wall_s) << ",\n";
    const double period = settings.trial.period_s;
    const PlannerLimits& pl = settings.planner_limits;
    if (ff && ff->result.samples_completed > 0) {
      const Eigen::MatrixXd u = ff->result.u.leftCols(ff->result.samples_completed);
      const CurrentFigures drive = currentFigures(u, settings.trial.u_min, settings.trial.u_max, period, -1e-9);
      const CurrentFigures plan_lim = currentFigures(u, pl.u_min, pl.u_max, period, 0.0);
      f << "  \"applied_peak_current_ratio\": " << list(drive.peak_ratio) << ",\n";
      f << "  \"applied_time_over_limit_s\": " << num(drive.time_over_s) << ",\n";
      f << "  \"applied_saturation_samples\": " << ff->result.saturation_count.sum() << ",\n";
      f << "  \"applied_peak_over_plan_limit\": " << list(plan_lim.peak_ratio) << ",\n";
      f << "  \"applied_time_over_plan_limit_s\": " << num(plan_lim.time_over_s) << ",\n";
    } else {
      for (const char* k : {"applied_peak_current_ratio", "applied_time_over_limit_s", "applied_saturation_samples",
                            "applied_peak_over_plan_limit", "applied_time_over_plan_limit_s"}) {
        f << "  \"" << k << "\": null,\n";
      }
    }
    const auto truthFigures = [&](const char* prefix, const Eigen::MatrixXd& u) {
      if (u.size() == 0) {
        f << "  \"" << prefix << "peak_current_ratio\": null,\n  \"" << prefix << "time_over_limit_s\": null,\n";
        return;
      }
      const CurrentFigures t = currentFigures(u, pl.u_min, pl.u_max, period, 1e-3);
      f << "  \"" << prefix << "peak_current_ratio\": " << list(t.peak_ratio) << ",\n";
      f << "  \"" << prefix << "time_over_limit_s\": " << num(t.time_over_s) << ",\n";
    };
    truthFigures("plan_true_", r.u_true_motion);
    truthFigures("first_plan_true_", r.u_true_first_motion);
    truthFigures("star_plan_true_", r.u_true_star_motion);
    f << "  \"u_opt_roughness\": "
      << (r.u_star_motion.size() ? list(roughness(r.u_opt_motion, r.u_star_motion)) : "null") << ",\n";
    f << "  \"T_first_opt_s\": " << num(r.first_plan.duration_s) << ",\n";
    f << "  \"T_first_opt_over_T_star\": "
      << (r.truth_plan ? num(r.first_plan.duration_s / r.truth_plan->duration_s) : "null") << ",\n";
    f << "  \"refinement\": {\"rounds\": " << r.refinement.size()
      << ", \"converged\": " << (r.refinement_converged ? "true" : "false") << ", \"round\": [";
    for (std::size_t i = 0; i < r.refinement.size(); ++i) {
      const RefinementRound& rr = r.refinement[i];
      f << (i ? ", " : "") << "{\"round\": " << rr.round << ", \"slowdowns\": " << list(rr.slowdowns)
        << ", \"T_before_s\": " << num(rr.T_before_s) << ", \"T_after_s\": " << num(rr.T_after_s)
        << ", \"relative_change\": " << num(rr.relative_change) << ", \"trials\": " << rr.trials
        << ", \"accepted\": " << (rr.accepted ? "true" : "false") << ", \"reason\": " << str(rr.reason)
        << ", \"true_peak_current_ratio\": " << (rr.true_peak_ratio.size() ? list(rr.true_peak_ratio) : "null")
        << ", \"copy_true_error_A\": " << list(rr.copy_true_error_A)
        << ", \"ilc_rms_mm\": {";
      for (std::size_t c = 0; c < rr.learning.size(); ++c) {
        f << (c ? ", " : "") << str(rr.learning[c].motion_id) << ": " << list(rr.learning[c].rms_mm);
      }
      f << "}}";
    }
    f << "]},\n";
    f << "  \"trials\": " << r.trials << "\n";
    f << "}\n";
  }
  {
    std::ofstream f = openFile(directory, "path.csv");
    f << "t_s";
    for (int j = 1; j <= n; ++j) f << ",q" << j << "_rad";
    for (int j = 1; j <= n; ++j) f << ",qd" << j << "_rad_s";
    for (int j = 1; j <= n; ++j) f << ",qdd" << j << "_rad_s2";
    f << "\n";
    for (int k = 0; k < g.samples; ++k) {
      f << g.time(k);
      for (int j = 0; j < n; ++j) f << "," << r.base.q(j, k);
      for (int j = 0; j < n; ++j) f << "," << r.base.qd(j, k);
      for (int j = 0; j < n; ++j) f << "," << r.base.qdd(j, k);
      f << "\n";
    }
  }
  if (r.signature.f1.size()) {
    std::ofstream f = openFile(directory, "signature.csv");
    f << "t_s";
    for (int i = 1; i <= 4; ++i) {
      for (int j = 1; j <= n; ++j) f << ",f" << i << "_j" << j << "_A";
    }
    if (r.truth_signature) {
      for (int i = 1; i <= 4; ++i) {
        for (int j = 1; j <= n; ++j) f << ",truth_f" << i << "_j" << j << "_A";
      }
    }
    f << "\n";
    const auto put = [&](const DynamicsSignature& s, int k) {
      for (const Eigen::MatrixXd* m : {&s.f1, &s.f2, &s.f3, &s.f4}) {
        for (int j = 0; j < n; ++j) f << "," << (*m)(j, k);
      }
    };
    for (int k = 0; k < g.samples; ++k) {
      f << g.time(k);
      put(r.signature, k);
      if (r.truth_signature) put(*r.truth_signature, k);
      f << "\n";
    }
  }
  if (r.plan.lambda.size()) {
    std::ofstream f = openFile(directory, "plan.csv");
    f << "t_s,lambda_opt,dlambda_opt_1_s";
    for (int j = 1; j <= n; ++j) f << ",u_opt" << j << "_A";
    if (r.truth_plan) f << ",lambda_star";
    f << "\n";
    for (int k = 0; k < r.plan.grid.samples; ++k) {
      f << r.plan.grid.time(k) << "," << r.plan.lambda(k) << "," << r.plan.dlambda(k);
      for (int j = 0; j < n; ++j) f << "," << r.plan.u(j, k);
      if (r.truth_plan) f << "," << r.truth_plan->lambda(k);
      f << "\n";
    }
    std::ofstream ph = openFile(directory, "phase.csv");
    ph << "t_s,lambda_fastest_feasible\n";
    for (int k = 0; k < g.samples; ++k) {
      ph << g.time(k) << "," << fastestFeasibleLambda(r.signature, settings.planner_limits, k) << "\n";
    }
  }
  if (ff && fb) {
    std::ofstream f = openFile(directory, "tracking.csv");
    f << "s_s,ee_error_ff_fb_mm,ee_error_fb_only_mm";
    for (int j = 1; j <= n; ++j) f << ",u_ff_fb" << j << "_A";
    f << "\n";
    const double period = ff->result.period_s;
    for (Eigen::Index k = 0; k < ff->ee_error_mm.size(); ++k) {
      f << period * static_cast<double>(k) << "," << ff->ee_error_mm(k) << ","
        << (k < fb->ee_error_mm.size() ? fb->ee_error_mm(k) : 0.0);
      for (int j = 0; j < n; ++j) f << "," << (k < ff->result.u.cols() ? ff->result.u(j, k) : 0.0);
      f << "\n";
    }
  }
  {
    std::ofstream f = openFile(directory, "learning.csv");
    f << "motion,iteration,rms_mm\n";
    const auto put = [&](const LearningOutcome& o) {
      for (std::size_t i = 0; i < o.rms_mm.size(); ++i) f << o.motion_id << "," << i + 1 << "," << o.rms_mm[i] << "\n";
    };
    for (const auto& o : r.learning) put(o);
    for (const auto& round : r.refinement) {
      for (const auto& o : round.learning) put(o);
    }
  }
  if (r.u_opt_motion.size()) {
    std::ofstream f = openFile(directory, "currents.csv");
    f << "s_s";
    for (int j = 1; j <= n; ++j) f << ",u_plan" << j << "_A";
    for (int j = 1; j <= n; ++j) f << ",u_applied" << j << "_A";
    if (r.u_true_motion.size()) {
      for (int j = 1; j <= n; ++j) f << ",u_true" << j << "_A";
    }
    f << "\n";
    const Eigen::Index applied = ff ? ff->result.samples_completed : 0;
    for (Eigen::Index m = 0; m < r.u_opt_motion.cols(); ++m) {
      f << settings.trial.period_s * static_cast<double>(m);
      for (int j = 0; j < n; ++j) f << "," << r.u_opt_motion(j, m);
      for (int j = 0; j < n; ++j) f << "," << (m < applied ? num(ff->result.u(j, m)) : "");
      if (r.u_true_motion.size()) {
        for (int j = 0; j < n; ++j) f << "," << (m < r.u_true_motion.cols() ? num(r.u_true_motion(j, m)) : "");
      }
      f << "\n";
    }
  }
  {
    std::ofstream f = openFile(directory, "refinement.csv");
    f << "round,T_before_s,T_after_s,relative_change,trials,accepted,reason\n";
    for (const auto& rr : r.refinement) {
      f << rr.round << "," << num(rr.T_before_s) << "," << num(rr.T_after_s) << "," << num(rr.relative_change) << ","
        << rr.trials << "," << (rr.accepted ? 1 : 0) << "," << str(rr.reason) << "\n";
    }
  }
}

void printSummary(const CampaignReport& r, const CampaignSettings& settings, std::ostream& out) {
  const double paper_ilc[] = {2.9, 2.5, 2.1, 2.3};
  out << std::fixed << std::setprecision(3);
  out << "\n                                   undertow      paper\n";
  for (std::size_t i = 0; i < r.learning.size(); ++i) {
    const auto& o = r.learning[i];
    out << "  ILC RMS (18) " << std::left << std::setw(4) << o.motion_id << " after " << std::setw(2)
        << o.rms_mm.size() << " it." << std::right << std::setw(10) << (o.rms_mm.empty() ? NAN : o.rms_mm.back())
        << " mm";
    if (i < 4) out << std::setw(8) << paper_ilc[i] << " mm  (first trial " << o.rms_mm.front() << " mm)";
    out << "\n";
  }
  out << "  T_base                         " << std::setw(9) << r.T_base_s << " s   " << std::setw(6) << 1.8
      << " s\n";
  out << "  T_opt (learned signature)      " << std::setw(9) << r.plan.duration_s << " s   " << std::setw(6) << 1.28
      << " s\n";
  if (r.truth_plan) {
    out << "  T* (model-based truth)         " << std::setw(9) << r.truth_plan->duration_s << " s\n";
    out << "  T_opt / T*                     " << std::setw(9) << r.plan.duration_s / r.truth_plan->duration_s
        << "\n";
  }
  out << "  T_opt / T_base                 " << std::setw(9) << r.plan.duration_s / r.T_base_s << "     "
      << std::setw(6) << 1.28 / 1.8 << "\n";
  const ExecutionOutcome* ff = execution(r, "ff_fb");
  const ExecutionOutcome* fb = execution(r, "fb_only");
  if (ff && fb) {
    out << "  tracking RMS (18) FF+FB        " << std::setw(9) << ff->rms_mm << " mm  " << std::setw(6) << 19.0
        << " mm\n";
    out << "  tracking RMS (18) FB only      " << std::setw(9) << fb->rms_mm << " mm  " << std::setw(6) << 94.4
        << " mm\n";
    out << "  FB-only / FF+FB                " << std::setw(9) << fb->rms_mm / ff->rms_mm << "     " << std::setw(6)
        << 94.4 / 19.0 << "\n";
  }
  if (r.u_opt_motion.size()) {
    const Eigen::VectorXd peak = r.u_opt_motion.cwiseAbs().rowwise().maxCoeff();
    out << "  peak |u_opt| / limit per joint ";
    for (int j = 0; j < peak.size(); ++j) {
      out << (j ? ", " : " ") << peak(j) << "/" << settings.planner_limits.u_max(j) << " A";
    }
    out << "\n";
  }
  for (const auto& rr : r.refinement) {
    out << "  refinement round " << rr.round << "             " << std::setw(9) << rr.T_after_s << " s   (from "
        << rr.T_before_s << " s, " << rr.trials << " trials" << (rr.accepted ? "" : ", rolled back: " + rr.reason)
        << ")\n";
  }
  if (!r.refinement.empty()) {
    out << "  refinement                     " << (r.refinement_converged ? "converged" : "NOT converged") << ", first T_opt "
        << r.first_plan.duration_s << " s\n";
  }
  const auto ratios = [&](const char* label, const Eigen::MatrixXd& u, const Eigen::VectorXd& lo,
                          const Eigen::VectorXd& hi, double tol) {
    if (u.size() == 0) return;
    const CurrentFigures c = currentFigures(u, lo, hi, settings.trial.period_s, tol);
    out << "  " << label;
    for (int j = 0; j < c.peak_ratio.size(); ++j) out << (j ? ", " : " ") << c.peak_ratio(j);
    out << "   (" << 1e3 * c.time_over_s << " ms over)\n";
  };
  ratios("true |u| / limit, first plan   ", r.u_true_first_motion, settings.planner_limits.u_min,
         settings.planner_limits.u_max, 1e-3);
  ratios("true |u| / limit, executed plan", r.u_true_motion, settings.planner_limits.u_min,
         settings.planner_limits.u_max, 1e-3);
  ratios("true |u| / limit, T* plan       ", r.u_true_star_motion, settings.planner_limits.u_min,
         settings.planner_limits.u_max, 1e-3);
  if (ff && ff->result.samples_completed > 0) {
    ratios("applied FF+FB / drive limit    ", ff->result.u.leftCols(ff->result.samples_completed), settings.trial.u_min,
           settings.trial.u_max, -1e-9);
  }
  if (r.u_star_motion.size()) {
    const Eigen::VectorXd rough = roughness(r.u_opt_motion, r.u_star_motion);
    out << "  u_opt roughness (TV / TV*)     ";
    for (int j = 0; j < rough.size(); ++j) out << (j ? ", " : " ") << rough(j);
    out << "\n";
  }
  out << "  planner solve                  " << std::setw(9) << r.plan.solve_time_ms << " ms   worst margin "
      << r.plan.worst_margin << " A (8x finer grid " << r.plan.worst_margin_fine << " A)\n";
  out << "  signature condition number     " << std::setw(9) << r.signature.condition_number << "\n";
  out << "  trials " << r.trials << ", campaign wall time " << r.campaign_wall_s << " s\n";
  if (!r.failure.empty()) out << "  FAILED: " << r.failure << "\n";
}

}  // namespace undertow::campaign
