#pragma once
// The dynamics signature of a fixed path (docs/maths.md, section 2).
//
// Along the base motion q1(t), t in [0, T1], the input (motor current [A], or
// joint torque [N m]: whatever unit the learned patterns carry) that realises
// the same path on a time scale r(t) with lambda = r', a = 1/lambda, b = r'' is
//
//     u(r(t)) = f1(t) + a f2(t) + a^2 f3(t) - a^3 b f4(t)                  (S)
//
// f1 static (Coulomb sign, gravity, buoyancy), f2 viscous, f3 inertial and
// quadratic (Coriolis, drag), f4 the inertial term multiplying r''.
// Every matrix is joints x samples: column k is base time t_k = k * dt.

#include <Eigen/Core>

namespace undertow {

/// A uniform grid of base time: t_k = k * dt, k = 0 .. samples - 1, so the
/// base motion lasts T1 = (samples - 1) * dt [s].
struct BaseGrid {
  double dt = 0.0025;  ///< base-time step [s]
  int samples = 0;     ///< number of grid points (intervals + 1)

  double duration() const { return dt * (samples - 1); }
  double time(int k) const { return dt * k; }
};

/// f1..f4 of (S) on a base grid, in the unit of the patterns they came from.
struct DynamicsSignature {
  BaseGrid grid;
  Eigen::MatrixXd f1;  ///< static term, joints x samples
  Eigen::MatrixXd f2;  ///< multiplies a = 1/lambda
  Eigen::MatrixXd f3;  ///< multiplies a^2
  Eigen::MatrixXd f4;  ///< multiplies -a^3 b  (b = lambda')
  /// Worst (largest) 2-norm condition number of the per-sample design matrix
  /// used to recover the signature (1 for a signature computed from a model).
  double condition_number = 1.0;

  int joints() const { return static_cast<int>(f1.rows()); }
};

}  // namespace undertow
