#pragma once
// Cartesian end-effector paths in base time t in [0, T1] and their joint-space
// image on the base grid (the base motion q1(t) of docs/maths.md, section 1).
//
// Units: metres, seconds, radians; world frame of arm_kinematics.hpp (z up).

#include <memory>
#include <vector>

#include <Eigen/Core>

#include "undertow/math/arm_kinematics.hpp"
#include "undertow/math/dynamics_signature.hpp"

namespace undertow {

/// The quintic rest-to-rest blend sigma(tau) = 6 tau^5 - 15 tau^4 + 10 tau^3,
/// tau in [0, 1], and its first three tau-derivatives.
struct QuinticBlend { double s, d1, d2, d3; };
QuinticBlend quinticBlend(double tau);

/// A rest-to-rest end-effector path p(t), t in [0, duration()], with analytic
/// derivatives. Arguments outside [0, duration()] throw std::out_of_range.
class CartesianPath {
 public:
  virtual ~CartesianPath() = default;
  virtual double duration() const = 0;                        ///< T1 [s]
  virtual Eigen::Vector3d position(double t) const = 0;       ///< [m]
  virtual Eigen::Vector3d velocity(double t) const = 0;       ///< [m/s]
  virtual Eigen::Vector3d acceleration(double t) const = 0;   ///< [m/s^2]
  virtual Eigen::Vector3d jerk(double t) const = 0;           ///< [m/s^3]

 protected:
  void checkTime(double t, const char* who) const;
};

/// The paper's path (16):
///     p1(t) = [0.35, -0.25 + 0.5 sin theta(t), 0.75]   [m]
///     theta(t) = pi/2 (6 tau^5 - 15 tau^4 + 10 tau^3),  tau = t / T1,  T1 = 1.8 s
/// a straight 0.5 m line along world y, at rest (velocity and acceleration
/// zero) at both ends. All derivatives are analytic.
class PaperPath final : public CartesianPath {
 public:
  explicit PaperPath(double T1 = 1.8);
  double duration() const override { return T1_; }
  Eigen::Vector3d position(double t) const override;
  Eigen::Vector3d velocity(double t) const override;
  Eigen::Vector3d acceleration(double t) const override;
  Eigen::Vector3d jerk(double t) const override;

 private:
  double T1_;
};

/// A path through Cartesian waypoints w_0 .. w_n (n >= 1 segments), straight
/// between them. Timing: each segment is traversed rest-to-rest with the
/// quintic blend sigma(tau) = 6 tau^5 - 15 tau^4 + 10 tau^3 over its own
/// duration, segment durations proportional to segment length (equal peak
/// speeds, 1.875 L/T), total = `duration`. The arm therefore STOPS at every
/// interior waypoint: corners are not blended, and the path is C^2 in time
/// (velocity and acceleration vanish at each corner) with a jerk jump there.
/// Throws std::invalid_argument for < 2 waypoints, a zero-length segment,
/// non-finite input or duration <= 0.
class PolylinePath final : public CartesianPath {
 public:
  PolylinePath(std::vector<Eigen::Vector3d> waypoints, double duration);
  double duration() const override { return duration_; }
  Eigen::Vector3d position(double t) const override;
  Eigen::Vector3d velocity(double t) const override;
  Eigen::Vector3d acceleration(double t) const override;
  Eigen::Vector3d jerk(double t) const override;
  /// Base time at which waypoint i is reached [s].
  double waypointTime(int i) const { return times_.at(static_cast<std::size_t>(i)); }

 private:
  struct Local { int segment; double tau; double seg_duration; };
  Local locate(double t) const;
  std::vector<Eigen::Vector3d> waypoints_;
  std::vector<double> times_;  // waypoint arrival times, times_[0] = 0
  double duration_;
};

/// The base motion q1(t) on the base grid: joints x samples, column k at t_k.
struct JointPath {
  BaseGrid grid;
  Eigen::MatrixXd q;    ///< [rad]
  Eigen::MatrixXd qd;   ///< dq1/dt [rad/s]
  Eigen::MatrixXd qdd;  ///< d2q1/dt2 [rad/s^2]

  int joints() const { return static_cast<int>(q.rows()); }
};

/// A base motion through joint-space waypoints q_0 .. q_n (n >= 1 segments,
/// each a vector of the arm's joint angles [rad]), straight in joint space
/// between them: no inverse kinematics, the path is the joints' own. Timing as
/// PolylinePath: each segment rest-to-rest with the quintic blend over its own
/// duration, durations proportional to the segment's largest joint
/// displacement |q_{i+1} - q_i|_inf (equal peak joint speeds, 1.875 d / T),
/// total = `duration`; the arm stops at every interior waypoint. Sampled
/// exactly (analytic derivatives) at t_k = k grid.dt. Throws
/// std::invalid_argument for < 2 waypoints, waypoints of different sizes or
/// not finite, a segment that moves no joint (< 1e-12 rad), duration <= 0,
/// or a grid that does not span the duration (|grid.duration() - duration| > 1e-9 s).
JointPath sampleJointWaypointPath(const std::vector<Eigen::VectorXd>& waypoints, double duration, BaseGrid grid);

/// Samples the path at t_k = k grid.dt with the arm's closed-form inverse:
///     q = IK(p(t)),  qd = J^-1 p'(t),  qdd = J^-1 (p''(t) - Jdot(q, qd) qd)
/// (exact derivatives, no finite differences). The grid must span the path:
/// |grid.duration() - path.duration()| <= 1e-9 s, else std::invalid_argument.
/// Throws std::domain_error naming the time if a point is unreachable or the
/// Jacobian is near-singular (manipulability < 1e-6).
JointPath sampleJointPath(const CartesianPath& path, const YawPitchPitchArm& arm, BaseGrid grid);

/// The paper's base grid: dt (default 0.0025 s) over T1 = 1.8 s, i.e.
/// round(T1/dt) + 1 samples (721 for the default). Throws std::invalid_argument
/// if T1 / dt is not an integer to 1e-9.
BaseGrid paperGrid(double dt = 0.0025, double T1 = 1.8);

}  // namespace undertow
