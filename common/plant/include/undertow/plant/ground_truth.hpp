#pragma once
// Model-based dynamics signature of a path on the MuJoCo plant: the truth the
// model-free result is compared against. FOR VALIDATION ONLY.
//
// Along the base motion q1(t) (joints x samples, with q1', q1'' in base time),
// the current that realises the path on a time scale with a = 1/lambda,
// b = lambda' is (docs/maths.md, (S))
//
//     u = f1 + a f2 + a^2 f3 - a^3 b f4 .
//
// Computed term by term from the plant's inverse dynamics ID(q, qd, qdd) with
// the Coulomb term switched off (it is the one term not exactly of this form):
//     g(a, b) = ID(q1, a q1', a^2 q1'' - a^3 b q1')
//     f1 = g(0, 0)                                  (gravity, buoyancy)
//     f3 = (g(2, 0) - 2 g(1, 0) + g(0, 0)) / 2      (inertia, Coriolis, drag)
//     f2 = g(1, 0) - g(0, 0) - f3                   (viscous)
//     f4 = g(1, 0) - g(1, 1)                        (M q1')
// which is exact because ID is linear in qdd and, without Coulomb and lift
// terms, a quadratic polynomial in a along the path. The Coulomb torque is then
// added to f1 at its base-motion value Fc tanh(q1' / eps) / c (c the current
// per torque): this equals Fc sgn(q1') wherever |q1'| >> eps, so for any time
// scale the only mismatch between (S) with this signature and the plant is
// Fc (tanh(a q1'/eps) - tanh(q1'/eps)) / c, confined to the instants where the
// path is within a few eps of rest (measured in tests/plant).

#include <utility>

#include <Eigen/Core>

#include "undertow/math/dynamics_signature.hpp"
#include "undertow/math/resampling.hpp"
#include "undertow/plant/underwater_arm_plant.hpp"

namespace undertow::plant {

/// f1..f4 [A] of the base path (q1, q1d, q1dd: joints x grid.samples, base
/// time) on `plant` (see file header). condition_number = 1. Throws
/// std::invalid_argument on size mismatches or non-finite input.
DynamicsSignature groundTruthSignature(const UnderwaterArmPlant& plant, const BaseGrid& grid,
                                       const Eigen::MatrixXd& q1, const Eigen::MatrixXd& q1d,
                                       const Eigen::MatrixXd& q1dd);

/// The smooth Coulomb friction of every joint as a current, the term of the
/// inverse dynamics not of the form (S): Fc tanh(qd / eps) / c with
/// amplitude Fc / c [A] (first) and smoothing eps [rad/s] (second). The
/// signature above carries it at the base path's speed; along a motion at
/// a = 1/lambda it is Fc tanh(a q1' / eps) / c (campaign::TruthCoulomb).
std::pair<Eigen::VectorXd, Eigen::VectorXd> coulombCurrentTerm(const UnderwaterArmPlant& plant);

/// The plant's exact current [A] along a reference in its own time: the
/// inverse dynamics (inverseDynamicsCurrent, Coulomb friction included) at
/// (q, qd, qdd) of every sample; joints x samples. The truth a plan's
/// current is checked against (not (S): no signature in between).
Eigen::MatrixXd groundTruthCurrent(const UnderwaterArmPlant& plant, const MotionReference& reference);

/// The current [A] that (S) predicts from a signature at base sample k for
/// speed ratio a = 1/lambda and b = lambda' (a convenience for tests/reports).
Eigen::VectorXd currentFromSignature(const DynamicsSignature& signature, int k, double a, double b);

}  // namespace undertow::plant
