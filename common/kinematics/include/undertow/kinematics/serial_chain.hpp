#pragma once
// A serial chain of revolute joints read from the arm's own model file (MJCF or
// URDF, model_file.hpp): forward kinematics, the geometric Jacobian and its time
// derivative. Plain C++17 on Eigen: no MuJoCo, no DDS.
//
// Frames and units: world frame of the model (MJCF worldbody, URDF root link),
// metres, radians. The chain is
//     T_tip(q) = base * prod_i ( joint_i.placement * Rot(joint_i.axis, q_i) ) * tip
// where placement_i maps the frame after joint i-1 to joint i's frame (origin on
// the joint axis), Rot(a, q) is the rotation by q about the unit axis a through
// that origin, and `tip` places the tip (MJCF site, URDF tip link) in the frame
// after the last joint. MJCF joints with a `pos` (anchor off the body origin)
// and several joints in one body are expressed exactly in this form by the
// loader (model_file.cpp).
//
// Jacobian (world frame, rows: linear velocity of the tip point [m/s per rad/s],
// then angular velocity [rad/s per rad/s]):
//     J_v,i = z_i x (p_tip - o_i),   J_w,i = z_i
// with z_i the world joint axis and o_i a point on it.

#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace undertow::kinematics {

/// One revolute joint of the chain.
struct RevoluteJoint {
  std::string name;
  Eigen::Isometry3d placement = Eigen::Isometry3d::Identity();  ///< previous joint's frame -> this joint's frame
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  ///< unit axis in this joint's frame
  double lower = -std::numeric_limits<double>::infinity();  ///< [rad]
  double upper = std::numeric_limits<double>::infinity();   ///< [rad]
  bool limited() const { return std::isfinite(lower) || std::isfinite(upper); }
};

/// Tip pose, joint axes and joint origins at one configuration (world frame).
struct ChainFrames {
  Eigen::Isometry3d tip = Eigen::Isometry3d::Identity();
  std::vector<Eigen::Vector3d> axis;    ///< z_i, unit
  std::vector<Eigen::Vector3d> origin;  ///< o_i, on the axis [m]
};

class SerialChain {
 public:
  using Matrix6X = Eigen::Matrix<double, 6, Eigen::Dynamic>;
  using Vector6 = Eigen::Matrix<double, 6, 1>;

  /// Throws std::invalid_argument for fewer than 1 joint, a non-unit or
  /// non-finite axis, lower > upper or non-finite transforms.
  SerialChain(std::string name, Eigen::Isometry3d base, std::vector<RevoluteJoint> joints, Eigen::Isometry3d tip);

  const std::string& name() const { return name_; }
  int joints() const { return static_cast<int>(joints_.size()); }
  const std::vector<RevoluteJoint>& jointList() const { return joints_; }
  const Eigen::Isometry3d& base() const { return base_; }
  const Eigen::Isometry3d& tip() const { return tip_; }
  /// Moves the chain's root (e.g. the plant's configured base position).
  void setBase(const Eigen::Isometry3d& base);
  Eigen::VectorXd lowerLimits() const;  ///< [rad], -inf where unlimited
  Eigen::VectorXd upperLimits() const;  ///< [rad], +inf where unlimited

  /// Throws std::invalid_argument unless q has joints() finite entries.
  ChainFrames frames(const Eigen::VectorXd& q) const;
  Eigen::Isometry3d tipPose(const Eigen::VectorXd& q) const;
  Eigen::Vector3d tipPosition(const Eigen::VectorXd& q) const;
  /// 6 x n geometric Jacobian (see the file header).
  Matrix6X jacobian(const Eigen::VectorXd& q) const;
  /// Jdot(q, qd) qd: the velocity-product part of the tip's linear and angular
  /// acceleration, [p''; w'] = J q'' + Jdot qd. Analytic:
  ///     z_i' = w_(i-1) x z_i,  o_i' = v(o_i),  w_(i-1) = sum_(k<i) z_k qd_k
  ///     (J_v,i)' = z_i' x (p - o_i) + z_i x (p' - o_i'),  (J_w,i)' = z_i'
  Vector6 jacobianDotTimesVelocity(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) const;

 private:
  void checkQ(const Eigen::VectorXd& q, const char* who) const;
  std::string name_;
  Eigen::Isometry3d base_;
  std::vector<RevoluteJoint> joints_;
  Eigen::Isometry3d tip_;
};

/// Orientation error log(R_target R^T) as a rotation vector [rad], world frame:
/// the angular velocity that, held for 1 s, turns R into R_target.
Eigen::Vector3d orientationError(const Eigen::Matrix3d& target, const Eigen::Matrix3d& current);

}  // namespace undertow::kinematics
