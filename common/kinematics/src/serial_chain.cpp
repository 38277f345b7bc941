#include "undertow/kinematics/serial_chain.hpp"

#include <cmath>
#include <stdexcept>
#include <utility>

namespace undertow::kinematics {
namespace {

bool finiteTransform(const Eigen::Isometry3d& t) { return t.matrix().allFinite(); }

}  // namespace

SerialChain::SerialChain(std::string name, Eigen::Isometry3d base, std::vector<RevoluteJoint> joints,
                         Eigen::Isometry3d tip)
    : name_(std::move(name)), base_(base), joints_(std::move(joints)), tip_(tip) {
  const std::string who = "SerialChain '" + name_ + "': ";
  if (joints_.empty()) throw std::invalid_argument(who + "needs at least one joint");
  if (!finiteTransform(base_) || !finiteTransform(tip_)) throw std::invalid_argument(who + "non-finite base or tip");
  for (const RevoluteJoint& j : joints_) {
    if (!finiteTransform(j.placement) || !j.axis.allFinite() || std::abs(j.axis.norm() - 1.0) > 1e-12) {
      throw std::invalid_argument(who + "joint '" + j.name + "' needs a finite placement and a unit axis");
    }
    if (std::isnan(j.lower) || std::isnan(j.upper) || j.lower > j.upper) {
      throw std::invalid_argument(who + "joint '" + j.name + "' needs lower <= upper");
    }
  }
}

void SerialChain::setBase(const Eigen::Isometry3d& base) {
  if (!finiteTransform(base)) throw std::invalid_argument("SerialChain::setBase: non-finite transform");
  base_ = base;
}

Eigen::VectorXd SerialChain::lowerLimits() const {
  Eigen::VectorXd v(joints());
  for (int i = 0; i < joints(); ++i) v[i] = joints_[static_cast<std::size_t>(i)].lower;
  return v;
}

Eigen::VectorXd SerialChain::upperLimits() const {
  Eigen::VectorXd v(joints());
  for (int i = 0; i < joints(); ++i) v[i] = joints_[static_cast<std::size_t>(i)].upper;
  return v;
}

void SerialChain::checkQ(const Eigen::VectorXd& q, const char* who) const {
  if (q.size() != joints() || !q.allFinite()) {
    throw std::invalid_argument(std::string(who) + ": chain '" + name_ + "' needs " + std::to_string(joints()) +
                                " finite joint values, got " + std::to_string(q.size()));
  }
}

ChainFrames SerialChain::frames(const Eigen::VectorXd& q) const {
  checkQ(q, "SerialChain::frames");
  ChainFrames f;
  f.axis.reserve(joints_.size());
  f.origin.reserve(joints_.size());
  Eigen::Isometry3d t = base_;
  for (std::size_t i = 0; i < joints_.size(); ++i) {
    const RevoluteJoint& j = joints_[i];
    t = t * j.placement;
    f.axis.push_back(t.linear() * j.axis);
    f.origin.push_back(t.translation());
    t = t * Eigen::AngleAxisd(q[static_cast<Eigen::Index>(i)], j.axis);
  }
  f.tip = t * tip_;
  return f;
}

Eigen::Isometry3d SerialChain::tipPose(const Eigen::VectorXd& q) const { return frames(q).tip; }

Eigen::Vector3d SerialChain::tipPosition(const Eigen::VectorXd& q) const { return frames(q).tip.translation(); }

SerialChain::Matrix6X SerialChain::jacobian(const Eigen::VectorXd& q) const {
  const ChainFrames f = frames(q);
  const Eigen::Vector3d p = f.tip.translation();
  Matrix6X j(6, joints());
  for (std::size_t i = 0; i < joints_.size(); ++i) {
    const auto c = static_cast<Eigen::Index>(i);
    j.block<3, 1>(0, c) = f.axis[i].cross(p - f.origin[i]);
    j.block<3, 1>(3, c) = f.axis[i];
  }
  return j;
}

SerialChain::Vector6 SerialChain::jacobianDotTimesVelocity(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) const {
  checkQ(qd, "SerialChain::jacobianDotTimesVelocity");
  const ChainFrames f = frames(q);
  const Eigen::Vector3d p = f.tip.translation();
  const std::size_t n = joints_.size();
  // Tip linear velocity p' = sum z_k qd_k x (p - o_k).
  Eigen::Vector3d pd = Eigen::Vector3d::Zero();
  for (std::size_t k = 0; k < n; ++k) pd += qd[static_cast<Eigen::Index>(k)] * f.axis[k].cross(p - f.origin[k]);
  Vector6 out = Vector6::Zero();
  Eigen::Vector3d w = Eigen::Vector3d::Zero();   // angular velocity of the frame before joint i
  Eigen::Vector3d od = Eigen::Vector3d::Zero();  // velocity of o_i (accumulated below)
  for (std::size_t i = 0; i < n; ++i) {
    // o_i' = sum_(k<i) z_k qd_k x (o_i - o_k)
    od.setZero();
    for (std::size_t k = 0; k < i; ++k) od += qd[static_cast<Eigen::Index>(k)] * f.axis[k].cross(f.origin[i] - f.origin[k]);
    const Eigen::Vector3d zd = w.cross(f.axis[i]);
    const double qi = qd[static_cast<Eigen::Index>(i)];
    out.head<3>() += qi * (zd.cross(p - f.origin[i]) + f.axis[i].cross(pd - od));
    out.tail<3>() += qi * zd;
    w += qi * f.axis[i];
  }
  return out;
}

Eigen::Vector3d orientationError(const Eigen::Matrix3d& target, const Eigen::Matrix3d& current) {
  const Eigen::AngleAxisd aa(target * current.transpose());
  return aa.angle() * aa.axis();
}

}  // namespace undertow::kinematics
