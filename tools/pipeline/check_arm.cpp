#include "check_arm.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <stdexcept>
#include <vector>

#include <Eigen/SVD>

#include "undertow/campaign/campaign.hpp"
#include "undertow/config/node.hpp"
#include "undertow/plant/ground_truth.hpp"
#include "undertow/plant/tip_path_check.hpp"
#include "undertow/plant/underwater_arm_plant.hpp"

namespace undertow::tools {
namespace {

double peakAbs(const Eigen::MatrixXd& m, Eigen::Index row) { return m.row(row).cwiseAbs().maxCoeff(); }

}  // namespace

int runCheckArm(const CheckArmOptions& options, std::ostream& out) {
  const campaign::CampaignSettings s = campaign::CampaignSettings::loadFile(options.campaign_config);
  std::string plant_yaml = options.plant_config;
  if (plant_yaml.empty()) {
    if (s.gateway_config.empty()) throw std::runtime_error("check-arm: no --plant and no campaign.gateway_config");
    const config::Node gw = config::Node::loadFile(s.gateway_config).child("gateway");
    if (!gw.has("mujoco")) throw std::runtime_error("check-arm: the campaign's gateway has no mujoco plant; pass --plant");
    plant_yaml = gw.child("mujoco").resolvePath(gw.child("mujoco").get<std::string>("plant_config"));
  }
  const plant::UnderwaterArmPlant plant = plant::UnderwaterArmPlant::fromConfig(plant_yaml);
  const kinematics::SerialChain& chain = s.arm.chain();
  const int n = s.arm.joints();
  bool ok = true;
  out << std::fixed << std::setprecision(3);
  out << "check-arm: campaign " << options.campaign_config << "\n  arm model " << (s.arm_model.empty() ? "(typed)" : s.arm_model)
      << ", " << n << " joints" << (s.arm.closedForm() ? " (the paper arm: closed-form IK)" : "") << "\n  plant "
      << plant_yaml << "\n";
  for (const std::string& line : plant.overrides()) out << "  plant YAML overrides the model: " << line << "\n";

  JointPath base;
  try {
    base = campaign::makeBasePath(s);
  } catch (const std::exception& e) {
    out << "  reachability: FAILS: " << e.what() << "\n";
    return 1;
  }
  const int task_rows = s.path_kind == "pose_line" ? 6 : 3;
  double worst_ratio = std::numeric_limits<double>::infinity();
  int worst_k = 0;
  Eigen::VectorXd limit_margin = Eigen::VectorXd::Constant(n, std::numeric_limits<double>::infinity());
  const Eigen::VectorXd lo = chain.lowerLimits(), hi = chain.upperLimits();
  for (int k = 0; k < base.grid.samples; ++k) {
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(chain.jacobian(base.q.col(k)).topRows(task_rows));
    const auto& sv = svd.singularValues();
    const double r = sv[sv.size() - 1] / sv[0];
    if (r < worst_ratio) {
      worst_ratio = r;
      worst_k = k;
    }
    for (int j = 0; j < n; ++j) {
      limit_margin[j] = std::min({limit_margin[j], base.q(j, k) - lo[j], hi[j] - base.q(j, k)});
    }
  }
  if (s.path_kind == "joint_waypoints") {
    out << "  reachability: a joint-space path (no IK), " << base.grid.samples << " samples\n";
  } else {
    out << "  reachability: IK along the path at all " << base.grid.samples << " samples ("
        << (task_rows == 6 ? "position + orientation" : "position") << ")\n";
  }
  out << "  singularity margin: sigma_min / sigma_max of the task Jacobian >= " << worst_ratio << " (worst at t = "
      << base.grid.time(worst_k) << " s)" << (worst_ratio < 0.01 ? "  LOW" : "") << "\n";
  if (worst_ratio < 0.01) ok = false;
  const Eigen::MatrixXd points = campaign::basePathPoints(s);
  const std::vector<Eigen::Matrix3d> orientations = campaign::basePathOrientations(s);
  {
    double worst_p = 0.0, worst_r = 0.0;
    for (int k = 0; k < base.grid.samples; ++k) {
      worst_p = std::max(worst_p, (s.arm.tipPosition(base.q.col(k)) - points.col(k)).norm());
      if (!orientations.empty()) {
        const Eigen::Matrix3d r = chain.tipPose(base.q.col(k)).linear();
        worst_r = std::max(worst_r, kinematics::orientationError(orientations[static_cast<std::size_t>(k)], r).norm());
      }
    }
    out << "  IK/FK round trip along the path (the campaign's kinematics): " << std::scientific << std::setprecision(1)
        << worst_p << " m";
    if (!orientations.empty()) out << ", " << worst_r << " rad";
    out << std::fixed << std::setprecision(3) << (worst_p <= 1e-9 && worst_r <= 1e-9 ? "" : "  ABOVE 1e-9") << "\n";
    if (!(worst_p <= 1e-9 && worst_r <= 1e-9)) ok = false;
  }
  try {
    const plant::TipPathCheck c = plant::checkTipFollowsPath(plant, base.q, points, orientations, base.grid.dt);
    out << "  plant tip on the campaign path to " << std::scientific << std::setprecision(1) << c.max_deviation_m
        << " m";
    if (c.orientation_checked) out << ", its orientation to " << c.max_orientation_deviation_rad << " rad";
    out << std::fixed << std::setprecision(3) << "\n";
  } catch (const std::exception& e) {
    out << "  plant tip: FAILS: " << e.what() << "\n";
    return 1;
  }

  const DynamicsSignature sig = plant::groundTruthSignature(plant, base.grid, base.q, base.qd, base.qdd);
  const Eigen::VectorXd& c2t = plant.currentToTorque();
  plant::InverseDynamicsTerms rest;
  rest.fluid = rest.added_inertia = rest.coulomb = rest.joint_damping = false;
  plant::InverseDynamicsTerms weight_only = rest;
  weight_only.buoyancy = false;
  Eigen::MatrixXd weight(n, base.grid.samples), net(n, base.grid.samples);
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
  for (int k = 0; k < base.grid.samples; ++k) {
    weight.col(k) = plant.inverseDynamicsTorque(base.q.col(k), zero, zero, weight_only);
    net.col(k) = plant.inverseDynamicsTorque(base.q.col(k), zero, zero, rest);
  }
  const Eigen::MatrixXd u_base = sig.f1 + sig.f2 + sig.f3;  // (S) at a = 1, b = 0 [A]
  out << "  base motion (T1 = " << base.grid.duration() << " s), per joint:\n"
      << "    joint            peak torque [N m]: static  viscous  dynamic    total | suggested c2t [N m/A] for "
      << options.target_peak_A << " A | weight / buoyancy [N m] (cancelled)\n";
  for (int j = 0; j < n; ++j) {
    const double total = peakAbs(u_base, j) * c2t[j];
    const double w = peakAbs(weight, j), b = peakAbs(weight - net, j);
    out << "    " << std::left << std::setw(14) << chain.jointList()[static_cast<std::size_t>(j)].name << std::right
        << "                " << std::setw(8) << peakAbs(sig.f1, j) * c2t[j] << " " << std::setw(8)
        << peakAbs(sig.f2, j) * c2t[j] << " " << std::setw(8) << peakAbs(sig.f3, j) * c2t[j] << " " << std::setw(8)
        << total << " | " << std::setw(8) << total / options.target_peak_A << "  (now " << c2t[j] << ") | " << w
        << " / " << b << " (" << std::setprecision(0) << (w > 0 ? 100.0 * b / w : 0.0) << " %)" << std::setprecision(3)
        << "\n";
  }
  out << "  feasibility at the base speed under the limits:\n";
  const PlannerLimits& pl = s.planner_limits;
  for (int j = 0; j < n; ++j) {
    const double u_hi = u_base.row(j).maxCoeff(), u_lo = u_base.row(j).minCoeff();
    const double qd_peak = peakAbs(base.qd, j);
    const bool current_ok = u_hi <= pl.u_max[j] && u_lo >= pl.u_min[j];
    const bool speed_ok = qd_peak <= s.trial.qd_max[j] && (!pl.joint_velocity_max || qd_peak <= (*pl.joint_velocity_max)[j]);
    const bool range_ok = base.q.row(j).minCoeff() >= s.trial.q_min[j] && base.q.row(j).maxCoeff() <= s.trial.q_max[j];
    out << "    joint " << j + 1 << ": current " << u_lo << " .. " << u_hi << " A (limits " << pl.u_min[j] << " .. "
        << pl.u_max[j] << ")" << (current_ok ? "" : "  EXCEEDS") << ", speed " << qd_peak << " rad/s (trial "
        << s.trial.qd_max[j] << ")" << (speed_ok ? "" : "  EXCEEDS") << ", q " << base.q.row(j).minCoeff() << " .. "
        << base.q.row(j).maxCoeff() << " rad (trial " << s.trial.q_min[j] << " .. " << s.trial.q_max[j] << ")"
        << (range_ok ? "" : "  OUTSIDE") << ", model-limit margin " << limit_margin[j] << " rad\n";
    ok = ok && current_ok && speed_ok && range_ok;
  }
  out << "  " << (ok ? "ok: the base motion is feasible" : "NOT ok: see the lines marked above") << "\n";
  return ok ? 0 : 1;
}

}  // namespace undertow::tools
