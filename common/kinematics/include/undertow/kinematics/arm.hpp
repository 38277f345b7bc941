#pragma once
// The arm a campaign plans for, from its own model file: its serial chain
// (model_file.hpp) for the tip position (the error (18), the tracking metric)
// and the joint-space image of the campaign's path, any joint count 3..7.
//
// The paper's yaw-pitch-pitch arm stays a checked special case: when the
// chain has exactly that structure (yaw_pitch_pitch.hpp) the closed forms of
// undertow/math/arm_kinematics.hpp are used (tip position, closed-form IK and
// J^-1 rates: bit for bit what the campaign computed before the model file
// existed). Every other chain uses SerialChain's FK and the IK of
// inverse_kinematics.hpp along the path (chain_paths.hpp: exact rates, for
// redundant chains from the posture criterion's Lagrange system).
//
// Units: metres, radians, seconds; world frame of the model.

#include <optional>
#include <string>

#include <Eigen/Core>

#include "undertow/kinematics/chain_paths.hpp"
#include "undertow/kinematics/inverse_kinematics.hpp"
#include "undertow/kinematics/serial_chain.hpp"
#include "undertow/math/arm_kinematics.hpp"
#include "undertow/math/cartesian_path.hpp"

namespace undertow::kinematics {

/// The chain of the yaw-pitch-pitch arm of `geometry` (yawPitchPitchGeometry
/// of it returns the geometry again).
SerialChain yawPitchPitchChain(const ArmGeometry& geometry);

class Arm {
 public:
  /// The paper arm of Table I (ArmGeometry's defaults).
  Arm();
  /// The yaw-pitch-pitch arm typed as lengths (older campaign files): closed form.
  explicit Arm(const ArmGeometry& geometry);
  /// A chain read from a model file. Closed form when it is the yaw-pitch-pitch
  /// arm (elbow branch `elbow_up`), else `ik` (task forced per path) along
  /// paths, starting the first sample's IK at `q_start` (empty: ik.posture,
  /// i.e. mid-range). Throws std::invalid_argument for a q_start of the wrong
  /// size or non-finite, or bad IK options.
  Arm(SerialChain chain, bool elbow_up, IkOptions ik = {}, Eigen::VectorXd q_start = {});

  int joints() const { return chain_.joints(); }
  const SerialChain& chain() const { return chain_; }
  /// Set when the closed form is used.
  const std::optional<ArmGeometry>& closedForm() const { return closed_; }
  const IkOptions& ikOptions() const { return ik_; }
  /// IK start of the first path sample [rad] (posture when not configured).
  const Eigen::VectorXd& qStart() const { return q_start_; }

  /// Tip position [m, world]; q needs joints() entries (std::invalid_argument).
  Eigen::Vector3d tipPosition(const Eigen::VectorXd& q) const;
  /// The path on the grid: q, qd, qdd (exceptions of sampleJointPath).
  JointPath sample(const CartesianPath& path, BaseGrid grid) const;
  /// A pose path (6 or more joints).
  JointPath sample(const PosePath& path, BaseGrid grid) const;

 private:
  SerialChain chain_;
  std::optional<ArmGeometry> closed_;
  std::optional<YawPitchPitchArm> closed_arm_;
  IkOptions ik_;
  Eigen::VectorXd q_start_;
};

/// (18) for any arm: endEffectorRmsErrorMm with the arm's tip position.
double endEffectorRmsErrorMm(const Arm& arm, const Eigen::MatrixXd& q_ref, const Eigen::MatrixXd& q, double period);

}  // namespace undertow::kinematics
