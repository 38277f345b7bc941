#pragma once
// An ANALYTIC underwater plant for the yaw-pitch-pitch arm (no MuJoCo): the
// inverse dynamics of paper (1) for test references and demos.
//
// Frames and geometry: arm_kinematics.hpp. Each link is a uniform box of
// square cross-section width x width and its length; link 1 is the vertical
// column (rotates about world z only, centre on the yaw axis), link 2 runs
// shoulder -> elbow, link 3 elbow -> tip; centres at half length.
//
//     tau = sum_i  Jv_i^T F_i + Jw_i^T N_i  +  B qd + H sgn(qd)
//
// with, for link i (centre velocity v, acceleration a, angular velocity w,
// angular acceleration alpha, all world frame; R the link frame, link x axis
// along the link):
//     F_i = m a + d/dt(R MA R^T v) + R D (|R^T v| o R^T v) + (m - rho V) g ez
//         d/dt(R MA R^T v) = R MA R^T a + w x (R MA R^T v) - R MA R^T (w x v)
//     N_i = (I + IA) alpha + w x ((I + IA) w)          (world-frame inertia)
// MA = diag(added mass along, across, across) [kg], D = diag(drag) [kg/m] in
// the link frame, o the elementwise product, IA an added rotational inertia
// about the link's transverse axes, g = 9.81 m/s^2, buoyancy rho V g at the
// centre. sgn(0) = 0 exactly.
// Units: N m, rad, s. Every term scales with a fixed power of the speed
// ratio, so (S) of docs/maths.md holds exactly.

#include <array>

#include <Eigen/Core>

#include "undertow/math/arm_kinematics.hpp"
#include "undertow/math/cartesian_path.hpp"
#include "undertow/math/dynamics_signature.hpp"

namespace undertow {

struct ReferenceArmParameters {
  ArmGeometry geometry{};
  std::array<double, 3> mass{1.69, 1.56, 1.56};  ///< Table I [kg]
  double width = 0.05;                           ///< square section [m] (Table I)
  double fluid_density = 1000.0;                 ///< [kg/m^3]
  double gravity = 9.81;                         ///< [m/s^2]
  double added_mass_axial = 0.1;       ///< C_a along the link (x rho V)
  double added_mass_transverse = 1.0;  ///< C_a across the link (x rho V)
  double drag_axial = 0.2;             ///< C_d along the link (x 0.5 rho width^2)
  double drag_transverse = 1.2;        ///< C_d across the link (x 0.5 rho width length)
  Eigen::Vector3d viscous{0.8, 0.8, 0.6};  ///< B diagonal [N m s/rad]
  Eigen::Vector3d coulomb{0.3, 0.3, 0.2};  ///< H diagonal [N m]
  /// Suggested symmetric input limits |u_j| <= torque_limit_j [N m] for demos
  /// and planner tests (not used by the dynamics). With the defaults, the
  /// paper's base motion (T1 = 1.8 s) needs at most (3.14, 4.46, 1.65) N m,
  /// so it is feasible, while the uniform speed-up r = 0.8 t (1.44 s) needs
  /// (4.06, 4.63, 1.83) N m and is not: the time-optimal motion lies between.
  Eigen::Vector3d torque_limit{3.5, 5.0, 2.5};
};

/// Inverse dynamics of the analytic plant. Immutable; cheap to copy.
class ReferenceArmDynamics {
 public:
  explicit ReferenceArmDynamics(ReferenceArmParameters params = {});
  const ReferenceArmParameters& parameters() const { return params_; }
  const YawPitchPitchArm& arm() const { return arm_; }

  /// Full inverse dynamics tau(q, qd, qdd) [N m] of (1).
  Eigen::Vector3d inverseDynamics(const Eigen::Vector3d& q, const Eigen::Vector3d& qd,
                                  const Eigen::Vector3d& qdd) const;
  /// The moving-body part only: rigid and added inertia, (hydrodynamic)
  /// Coriolis and centripetal terms, quadratic drag. Linear in qdd, and
  /// homogeneous of degree 2 in qd.
  Eigen::Vector3d bodyForces(const Eigen::Vector3d& q, const Eigen::Vector3d& qd, const Eigen::Vector3d& qdd) const;
  /// Gravity minus buoyancy g(q) + b(q) [N m].
  Eigen::Vector3d staticLoad(const Eigen::Vector3d& q) const;
  /// B qd + H sgn(qd) [N m] with sgn(0) = 0.
  Eigen::Vector3d friction(const Eigen::Vector3d& qd) const;
  /// Inertia matrix incl. added mass, M(q) = d bodyForces / d qdd.
  Eigen::Matrix3d massMatrix(const Eigen::Vector3d& q) const;

 private:
  Eigen::Vector3d linkForces(const Eigen::Vector3d& q, const Eigen::Vector3d& qd, const Eigen::Vector3d& qdd,
                             bool with_static) const;
  ReferenceArmParameters params_;
  YawPitchPitchArm arm_;
  std::array<double, 3> volume_{};
  std::array<Eigen::Vector3d, 3> inertia_{};     // body-frame principal (x along link) [kg m^2], incl. added
  std::array<Eigen::Vector3d, 3> added_mass_{};  // body-frame diag [kg]
  std::array<Eigen::Vector3d, 3> drag_{};        // body-frame diag [kg/m]
};

/// f1..f4 of the base motion `path` computed from the model (note, section 2):
///     f1 = staticLoad(q1) + H sgn(q1'),   f2 = B q1',
///     f3 = bodyForces(q1, q1', q1''),     f4 = bodyForces(q1, 0, q1') = M(q1) q1'.
DynamicsSignature signatureFromModel(const ReferenceArmDynamics& model, const JointPath& path);

}  // namespace undertow
