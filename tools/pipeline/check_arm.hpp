#pragma once
// `undertow_pipeline check-arm --config FILE [--plant FILE] [--target-peak-A A]`:
// what a new arm needs before its first trial, from the campaign's arm model,
// path and limits and the plant (the MuJoCo model and its YAML; default the
// campaign's gateway_config mujoco.plant_config). Printed per joint, along the
// base motion (the path at T1, a = 1, b = 0, docs/maths.md (S)):
//   - peak torque [N m] split into static f1 (weight - buoyancy, Coulomb),
//     viscous f2 (linear in speed) and dynamic f3 (inertia, Coriolis, drag),
//     from the plant's exact inverse dynamics (plant/ground_truth.hpp), and
//     the peak of their sum;
//   - the suggested current_to_torque_Nm_per_A = peak torque / target peak
//     current (default 0.7 A: the paper arm's design, 70 % of its 1 A limit);
//   - buoyancy/weight balance: peak torque of the links' weight and of their
//     buoyancy at rest along the path, and the fraction buoyancy cancels;
//   - feasibility at the base speed: peak current with the plant's
//     current_to_torque against planner.current_limit_A (u_min), peak speed
//     against planner.joint_velocity_max and trial.qd_max, joint range
//     against trial.q_min / q_max.
// And for the whole path: reachability (IK along it, kinematics/arm.hpp),
// the singularity margin sigma_min / sigma_max of the task Jacobian (worst
// sample), the joint-limit margin to the model's limits, the IK/FK round trip
// (the campaign kinematics' tip at the IK solutions against the path: position
// [m], and orientation [rad] on a pose path; above 1e-9 fails), and the plant
// tip on the path, position and (pose path) orientation
// (plant/tip_path_check.hpp). Returns 0 when everything passes, 1
// when something does not (each failing line says which), 2 for errors.

#include <ostream>
#include <string>

namespace undertow::tools {

struct CheckArmOptions {
  std::string campaign_config;
  std::string plant_config;      ///< "" = the campaign's gateway_config mujoco.plant_config
  double target_peak_A = 0.7;    ///< for the suggested current_to_torque
};

int runCheckArm(const CheckArmOptions& options, std::ostream& out);

}  // namespace undertow::tools
