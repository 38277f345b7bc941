#pragma once
// The paper's yaw-pitch-pitch arm (undertow/math/arm_kinematics.hpp) as a
// checked special case of a SerialChain read from a model file: if the chain
// has exactly that structure, its lengths and base are read off the model, so
// the campaign can keep the closed-form IK with the model file as the one source
// of the geometry.

#include "undertow/kinematics/serial_chain.hpp"
#include "undertow/math/arm_kinematics.hpp"

namespace undertow::kinematics {

/// The ArmGeometry of a chain of the structure of arm_kinematics.hpp:
///   joint 1 at `base` about world +z; joint 2 at (0, 0, l1) from joint 1 and
///   joint 3 at (l2, 0, 0) from joint 2, both about (0, -1, 0); the tip at
///   (l3, 0, 0) from joint 3; every placement and the base without rotation.
/// Structure is checked to 1e-12 (m, and unit-vector components); the lengths
/// and the base are the model's own numbers (bit-exact for an MJCF that writes
/// them as the paper arm's does). elbow_up is set from the argument.
/// Throws std::invalid_argument naming the first joint (or the tip) that
/// differs, and how.
ArmGeometry yawPitchPitchGeometry(const SerialChain& chain, bool elbow_up = true);

}  // namespace undertow::kinematics
