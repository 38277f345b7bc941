#pragma once
// HardwareBackend on the analytic reference arm (math/reference_arm_dynamics.hpp:
// the paper's yaw-pitch-pitch arm of Table I in water, rigid bodies with added
// mass, quadratic drag, buoyancy, viscous and Coulomb joint friction) by its
// own forward dynamics, with exact sensors and no command delay: the noise-free
// reference on which the method's own errors can be told from the plant's
// realism (MujocoBackend has encoder, velocity filter, current noise, delay).
//
// Motor currents u [A] act as torques tau = k u [N m] (k per joint,
// `current_to_torque_Nm_per_A`). Each control period is integrated by
// `substeps` classical Runge-Kutta steps of
//     M(q) qdd = tau - bodyForces(q, qd, 0) - staticLoad(q) - B qd - H tanh(qd / eps)
// (massMatrix, bodyForces, staticLoad of ReferenceArmDynamics; its Coulomb
// term H sgn(qd) smoothed over eps = `coulomb_smoothing_rad_s`, as the MuJoCo
// plant's is, so that an arm held at rest does not chatter). The current is
// held over the period (zero-order hold), as a drive holds its command.
// read() returns the exact state (has_truth, q_true = q). Deterministic: no
// noise, so setNoiseSeed() is declined (returns false).
//
// Config section (`gateway.analytic`, see config/gateway/analytic.yaml):
//   current_to_torque_Nm_per_A: [5.85, 5.85, 5.85]
//   coulomb_smoothing_rad_s: 0.01
//   substeps: 4

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "undertow/gateway/hardware_backend.hpp"
#include "undertow/math/cartesian_path.hpp"
#include "undertow/math/dynamics_signature.hpp"
#include "undertow/math/reference_arm_dynamics.hpp"

namespace undertow::gateway {

struct AnalyticBackendOptions {
  ReferenceArmParameters arm;              ///< the paper's arm (defaults, Table I)
  Eigen::Vector3d current_to_torque{5.85, 5.85, 5.85};  ///< k [N m/A] per joint, > 0
  double coulomb_smoothing_rad_s = 0.01;   ///< eps of H tanh(qd / eps), > 0
  int substeps = 4;                        ///< RK4 steps per control period, 1 .. 100

  /// Reads a `gateway.analytic` node (schema above). Throws config::ConfigError.
  static AnalyticBackendOptions fromConfig(const config::Node& node);
};

/// The arm's current need [A] along a motion (joints x samples of q, qd,
/// qdd): (bodyForces + staticLoad + B qd + H tanh(qd / eps)) / k, the exact
/// inverse of the backend's dynamics (the ground truth of the reports).
Eigen::MatrixXd analyticArmCurrent(const AnalyticBackendOptions& options, const Eigen::MatrixXd& q,
                                   const Eigen::MatrixXd& qd, const Eigen::MatrixXd& qdd);

/// The arm's exact signature [A] along a base path (3 joints), the terms of
/// analyticArmCurrent at the base motion's speed: f1 = (staticLoad + H
/// tanh(q1' / eps)) / k, f2 = B q1' / k, f3 = bodyForces(q1, q1', q1'') / k,
/// f4 = M(q1) q1' / k (signatureFromModel with the smoothed Coulomb term).
DynamicsSignature analyticArmSignature(const AnalyticBackendOptions& options, const JointPath& base);

class AnalyticBackend final : public HardwareBackend {
 public:
  AnalyticBackend();
  /// Configures from options directly (tests); same as configure() with a node.
  bool configure(const AnalyticBackendOptions& options);
  using HardwareBackend::configure;

  std::string kind() const override { return "analytic"; }
  int joints() const override { return 3; }
  /// The reference arm's forward kinematics at q against p (<= 1e-6 m);
  /// throws "arm model mismatch ..." naming the worst sample otherwise. Its
  /// tip has no orientation to check (a position path only).
  ArmModelCheck checkArmModel(const Eigen::MatrixXd& q, const Eigen::MatrixXd& p,
                              const std::vector<Eigen::Matrix3d>& orientations, double dt) const override;
  const AnalyticBackendOptions& options() const { return options_; }

 protected:
  void onConfigure(const config::Node& node) override;
  void onStartTrial(const Eigen::VectorXd& q_start, double period_s) override;
  bool onRead(JointMeasurement& out) override;
  bool onWrite(const Eigen::VectorXd& current_A) override;

 private:
  Eigen::Matrix<double, 6, 1> derivative(const Eigen::Matrix<double, 6, 1>& x, const Eigen::Vector3d& tau) const;

  AnalyticBackendOptions options_;
  std::unique_ptr<AnalyticBackendOptions> direct_options_;  ///< set only inside configure(options)
  ReferenceArmDynamics model_;
  Eigen::Matrix<double, 6, 1> state_ = Eigen::Matrix<double, 6, 1>::Zero();  ///< (q, qd)
  double period_s_ = 0.0;
  double time_s_ = 0.0;
};

/// Registers kind "analytic" with the gateway's backend factory (idempotent).
/// Linking undertow::analytic_autoregister does it at static initialisation.
void registerAnalyticBackend();

}  // namespace undertow::gateway
