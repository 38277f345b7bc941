#pragma once
// Reads the arm's serial chain from its own model file, the one source of the
// arm's geometry: MJCF (the MuJoCo model the plant simulates; parsed here as
// XML with tinyxml2, MuJoCo is not linked) or URDF (parsed with urdfdom).
//
// MJCF subset (MuJoCo 2.2.2 semantics):
//   - <compiler angle="degree|radian"> (MuJoCo's default is degree: it applies
//     to euler, axisangle and hinge ranges), eulerseq (default "xyz"; lower case
//     = rotating axes, upper case = fixed axes), autolimits; coordinate="global"
//     is refused.
//   - <body> pos, quat (w x y z), euler, axisangle; xyaxes/zaxis are refused.
//   - <joint> type hinge (the only type accepted on the chain), pos (anchor in
//     the body frame), axis (normalised like MuJoCo), range + limited (or
//     autolimits); a nonzero ref is refused (MuJoCo rotates by qpos - ref).
//     Several joints in one body compose in document order, each about its own
//     anchor, exactly as mj_kinematics.
//   - <default> classes (nested, inherited), `class` and `childclass` for
//     joint and site attributes.
//   - The chain is the path from <worldbody> to the body holding the tip
//     <site name=tip_name> (pos, quat/euler/axisangle). Joints off that path
//     are not part of the chain (the plant refuses such models anyway).
//   - <include> is refused (the model must be one file).
// URDF: the chain from the root link to the link named tip_name; revolute and
// continuous joints (continuous = unlimited), fixed joints folded into the
// next placement; prismatic, floating and planar joints are refused.
//
// Why our own chain type and not KDL's: one FK/Jacobian/IK for both formats
// (KDL has no MJCF reader), with the DLS + null-space + limit IK the campaign
// needs along paths. The tests check this chain against KDL (orocos-kdl) built
// from the same URDF.

#include <stdexcept>
#include <string>

#include "undertow/kinematics/serial_chain.hpp"

namespace undertow::kinematics {

/// A model file that cannot give a 1..7 revolute-joint chain: names the file,
/// the element and what was expected.
class ModelFileError : public std::runtime_error {
 public:
  ModelFileError(const std::string& file, const std::string& element, const std::string& expectation);
  const std::string& file() const { return file_; }
  const std::string& element() const { return element_; }

 private:
  std::string file_;
  std::string element_;
};

/// Reads an MJCF file. Throws ModelFileError.
SerialChain loadMjcfChain(const std::string& path, const std::string& tip_site = "tip");
/// Reads a URDF file. Throws ModelFileError.
SerialChain loadUrdfChain(const std::string& path, const std::string& tip_link = "tip");
/// By extension: .urdf -> URDF, .xml / .mjcf -> MJCF. Also refuses chains of
/// fewer than 3 or more than 7 joints (the range the campaign supports).
SerialChain loadArmChain(const std::string& path, const std::string& tip_name = "tip");

}  // namespace undertow::kinematics
