#include "undertow/kinematics/arm.hpp"

#include <stdexcept>
#include <utility>

#include "undertow/kinematics/yaw_pitch_pitch.hpp"
#include "undertow/math/ilc.hpp"

namespace undertow::kinematics {

SerialChain yawPitchPitchChain(const ArmGeometry& g) {
  const auto at = [](double x, double y, double z) {
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.translation() = Eigen::Vector3d(x, y, z);
    return t;
  };
  std::vector<RevoluteJoint> joints(3);
  joints[0].name = "j1";
  joints[0].axis = Eigen::Vector3d::UnitZ();
  joints[1].name = "j2";
  joints[1].placement = at(0.0, 0.0, g.l1);
  joints[1].axis = Eigen::Vector3d(0.0, -1.0, 0.0);
  joints[2].name = "j3";
  joints[2].placement = at(g.l2, 0.0, 0.0);
  joints[2].axis = Eigen::Vector3d(0.0, -1.0, 0.0);
  return SerialChain("yaw_pitch_pitch", at(g.base.x(), g.base.y(), g.base.z()), std::move(joints), at(g.l3, 0.0, 0.0));
}

Arm::Arm() : Arm(ArmGeometry{}) {}

Arm::Arm(const ArmGeometry& geometry)
    : chain_(yawPitchPitchChain(geometry)), closed_(geometry), closed_arm_(YawPitchPitchArm(geometry)) {
  q_start_ = Eigen::VectorXd::Zero(3);
}

Arm::Arm(SerialChain chain, bool elbow_up, IkOptions ik, Eigen::VectorXd q_start)
    : chain_(std::move(chain)), ik_(std::move(ik)), q_start_(std::move(q_start)) {
  try {
    closed_ = yawPitchPitchGeometry(chain_, elbow_up);
    closed_arm_.emplace(*closed_);
  } catch (const std::invalid_argument&) {
    closed_.reset();
  }
  const ChainIk solver(chain_, ik_);  // validates the options
  if (q_start_.size() == 0) {
    q_start_ = solver.posture();
  } else if (q_start_.size() != chain_.joints() || !q_start_.allFinite()) {
    throw std::invalid_argument("Arm: q_start needs " + std::to_string(chain_.joints()) + " finite joint values");
  }
}

Eigen::Vector3d Arm::tipPosition(const Eigen::VectorXd& q) const {
  if (q.size() != joints()) {
    throw std::invalid_argument("Arm::tipPosition: q needs " + std::to_string(joints()) + " entries, got " +
                                std::to_string(q.size()));
  }
  if (closed_arm_) return closed_arm_->forward(q.head<3>());
  return chain_.tipPosition(q);
}

JointPath Arm::sample(const CartesianPath& path, BaseGrid grid) const {
  if (closed_arm_) return sampleJointPath(path, *closed_arm_, grid);
  return sampleJointPath(path, chain_, grid, q_start_, ik_);
}

JointPath Arm::sample(const PosePath& path, BaseGrid grid) const {
  return sampleJointPath(path, chain_, grid, q_start_, ik_);
}

double endEffectorRmsErrorMm(const Arm& arm, const Eigen::MatrixXd& q_ref, const Eigen::MatrixXd& q, double period) {
  if (arm.closedForm()) return undertow::endEffectorRmsErrorMm(YawPitchPitchArm(*arm.closedForm()), q_ref, q, period);
  return undertow::endEffectorRmsErrorMm([&arm](const Eigen::VectorXd& qk) { return arm.tipPosition(qk); }, q_ref, q,
                                         period);
}

}  // namespace undertow::kinematics
