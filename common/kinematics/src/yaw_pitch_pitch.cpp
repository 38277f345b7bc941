#include "undertow/kinematics/yaw_pitch_pitch.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace undertow::kinematics {
namespace {

constexpr double kTol = 1e-12;

bool close(const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return (a - b).cwiseAbs().maxCoeff() <= kTol; }

bool unrotated(const Eigen::Isometry3d& t) {
  return (t.linear() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() <= kTol;
}

}  // namespace

ArmGeometry yawPitchPitchGeometry(const SerialChain& chain, bool elbow_up) {
  auto fail = [&](const std::string& why) {
    throw std::invalid_argument("chain '" + chain.name() + "' is not the yaw-pitch-pitch arm of arm_kinematics.hpp: " + why);
  };
  if (chain.joints() != 3) fail("it has " + std::to_string(chain.joints()) + " joints, not 3");
  const auto& j = chain.jointList();
  const Eigen::Vector3d down_y(0.0, -1.0, 0.0);
  if (!unrotated(chain.base())) fail("the chain's base is rotated");
  const char* names[] = {"1 (yaw)", "2 (shoulder pitch)", "3 (elbow pitch)"};
  for (std::size_t i = 0; i < 3; ++i) {
    if (!unrotated(j[i].placement)) fail("joint " + std::string(names[i]) + " '" + j[i].name + "' is placed with a rotation");
  }
  // The tip frame may be rotated: only its position enters the position task.
  if (!close(j[0].axis, Eigen::Vector3d::UnitZ())) fail("joint 1 '" + j[0].name + "' is not about +z");
  if (!close(j[1].axis, down_y) || !close(j[2].axis, down_y)) {
    std::ostringstream os;
    os << "joints 2 and 3 ('" << j[1].name << "', '" << j[2].name << "') must be about (0, -1, 0), are about ("
       << j[1].axis.transpose() << ") and (" << j[2].axis.transpose() << ")";
    fail(os.str());
  }
  const Eigen::Vector3d p2 = j[1].placement.translation(), p3 = j[2].placement.translation();
  const Eigen::Vector3d pt = chain.tip().translation();
  if (!(std::abs(p2.x()) <= kTol && std::abs(p2.y()) <= kTol)) fail("joint 2 is not straight above joint 1 (0, 0, l1)");
  if (!(std::abs(p3.y()) <= kTol && std::abs(p3.z()) <= kTol)) fail("joint 3 is not at (l2, 0, 0) from joint 2");
  if (!(std::abs(pt.y()) <= kTol && std::abs(pt.z()) <= kTol)) fail("the tip is not at (l3, 0, 0) from joint 3");
  ArmGeometry g;
  g.base = chain.base().translation() + j[0].placement.translation();
  g.l1 = p2.z();
  g.l2 = p3.x();
  g.l3 = pt.x();
  g.elbow_up = elbow_up;
  if (!(g.l1 > 0.0 && g.l2 > 0.0 && g.l3 > 0.0)) fail("a link length l1, l2 or l3 is not positive");
  return g;
}

}  // namespace undertow::kinematics
