#pragma once
// Paths for any SerialChain and their joint-space image on the base grid
// (undertow::JointPath of common/math: q, dq/dt, d2q/dt2 per sample).
//
//   - Cartesian position paths (undertow::CartesianPath: PaperPath, PolylinePath)
//     for 3-joint chains: exact derivatives qd = J^-1 p', qdd = J^-1 (p'' - Jdot qd).
//   - Position + orientation paths (PosePath) for 6-joint chains: the same with
//     the 6 x 6 Jacobian and [p'; w], [p''; w'].
//   - Joint-space waypoint paths (JointWaypointPath) for any chain.
//   - Redundant chains (more joints than task dimensions m: a position path
//     on 4..7 joints, a pose path on 7): q by the posture-criterion IK
//     (inverse_kinematics.hpp), warm-started along the path, i.e. the point of
//     the self-motion manifold where h(q) = 1/2 |q - q_posture|^2 is
//     stationary. Its Lagrange conditions
//         x(q) = x_d(t),     q - q_posture = J(q)^T mu     (mu in R^m)
//     define q(t) smoothly; differentiating them gives qd, qdd from linear
//     systems (no numerical differentiation of IK):
//         [ J      0   ] [qd ]   [ x_d'               ]
//         [ I - A  -J^T] [mu'] = [ 0                  ]
//         [ J      0   ] [qdd]   [ x_d'' - Jdot qd                       ]
//         [ I - A  -J^T] [mu''] = [ (dA/dq qd) qd + 2 A(q, mu') qd        ]
//     with A(q, mu)_ij = mu . dJ_i/dq_j (so (dJ/dt)^T mu = A qd), analytic:
//         dJ_v,i/dq_j = z_lo x (z_hi x (p - o_hi)),  lo = min(i, j), hi = max(i, j)
//         dJ_w,i/dq_j = z_j x z_i for j < i, else 0.
//     The one derivative of A along qd, (dA/dq qd), is a central difference
//     of the analytic A at q +- h qd (h = 1e-5 s: error ~1e-10, a smooth
//     function, no IK in between). The solution must stay strictly inside the
//     joint limits (an active limit makes qd jump): std::domain_error naming
//     the joint and the time otherwise.
// Units: metres, radians, seconds; world frame of the chain.

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "undertow/kinematics/inverse_kinematics.hpp"
#include "undertow/kinematics/serial_chain.hpp"
#include "undertow/math/cartesian_path.hpp"

namespace undertow::kinematics {

/// A rest-to-rest tip pose path, t in [0, duration()] (outside: std::out_of_range).
class PosePath {
 public:
  virtual ~PosePath() = default;
  virtual double duration() const = 0;                            ///< [s]
  virtual Eigen::Isometry3d pose(double t) const = 0;             ///< [m], world
  virtual Eigen::Matrix<double, 6, 1> velocity(double t) const = 0;      ///< [p' m/s; w rad/s], world
  virtual Eigen::Matrix<double, 6, 1> acceleration(double t) const = 0;  ///< [p'' m/s^2; w' rad/s^2], world
};

/// Straight line in position and a single-axis rotation in orientation, both
/// with the quintic blend sigma(t / T):
///     p(t) = p_a + sigma (p_b - p_a),   R(t) = R_a Rot(u, sigma theta)
/// with u theta = log(R_a^T R_b) (theta < pi), so w = R_a u theta sigma' (world).
/// Throws std::invalid_argument for duration <= 0, non-finite poses or a
/// rotation of exactly pi (axis undefined).
class LinePosePath final : public PosePath {
 public:
  LinePosePath(const Eigen::Isometry3d& from, const Eigen::Isometry3d& to, double duration);
  double duration() const override { return duration_; }
  Eigen::Isometry3d pose(double t) const override;
  Eigen::Matrix<double, 6, 1> velocity(double t) const override;
  Eigen::Matrix<double, 6, 1> acceleration(double t) const override;

 private:
  void check(double t) const;
  Eigen::Isometry3d from_;
  Eigen::Vector3d dp_;
  Eigen::Vector3d axis_world_;  // R_a u
  Eigen::Vector3d axis_local_;  // u
  double angle_ = 0.0;          // theta
  double duration_;
};

/// Joint-space path through waypoints q_0 .. q_n (each `joints` long), each
/// segment rest-to-rest with the quintic blend, segment durations proportional
/// to max_j |q_(i+1),j - q_i,j| (equal peak speed of the busiest joint).
/// Throws std::invalid_argument for < 2 waypoints, size mismatches, non-finite
/// values, a segment without motion, or duration <= 0.
class JointWaypointPath {
 public:
  JointWaypointPath(std::vector<Eigen::VectorXd> waypoints, double duration);
  double duration() const { return duration_; }
  int joints() const { return static_cast<int>(waypoints_.front().size()); }
  Eigen::VectorXd position(double t) const;      ///< [rad]
  Eigen::VectorXd velocity(double t) const;      ///< [rad/s]
  Eigen::VectorXd acceleration(double t) const;  ///< [rad/s^2]
  double waypointTime(int i) const { return times_.at(static_cast<std::size_t>(i)); }
  /// q, qd, qdd on the grid (grid.duration() == duration() to 1e-9 s).
  JointPath sample(BaseGrid grid) const;

 private:
  struct Local { std::size_t segment; double tau; double length; };
  Local locate(double t) const;
  std::vector<Eigen::VectorXd> waypoints_;
  std::vector<double> times_;
  double duration_;
};

/// Position path for a chain with 3 or more joints. q by IK (ChainIk, Position
/// task) warm-started from q_start and then from the previous sample; exact
/// qd, qdd as in the file header (3 joints: J^-1; more: the Lagrange system).
/// Throws std::invalid_argument for a chain of fewer than 3 joints or a grid
/// not spanning the path, std::domain_error naming the time where IK fails, a
/// joint jumps (> 0.2 rad between samples), the Jacobian is near-singular
/// (sigma_min / sigma_max < 1e-6), a joint reaches its limit (redundant chains)
/// or the posture is not a strict minimum on the self-motion manifold.
JointPath sampleJointPath(const CartesianPath& path, const SerialChain& chain, BaseGrid grid,
                          const Eigen::VectorXd& q_start, const IkOptions& options = {});
/// Pose path for a chain with 6 or more joints (Pose task), as above.
JointPath sampleJointPath(const PosePath& path, const SerialChain& chain, BaseGrid grid,
                          const Eigen::VectorXd& q_start, IkOptions options = {});

/// A(q, mu) of the file header: n x n with (dJ/dt)^T mu = A(q, mu) qd, J the
/// first `task_rows` (3 or 6) rows of the geometric Jacobian.
Eigen::MatrixXd jacobianTransposeDerivative(const SerialChain& chain, const Eigen::VectorXd& q, const Eigen::VectorXd& mu,
                                            int task_rows);

}  // namespace undertow::kinematics
