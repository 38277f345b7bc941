#pragma once
// Inverse kinematics for any SerialChain (serial_chain.hpp): damped least
// squares with a null-space posture term and the joint limits, and its use
// along a sampled path (warm-started from the previous sample, so the solution
// is continuous along the path).
//
// One iteration, task error e (tip position [m], plus orientationError [rad]
// times orientation_scale [m/rad] for the Pose task), task Jacobian J (3 x n or
// 6 x n, columns of joints locked at a limit zeroed):
//     dq = J^T (J J^T + mu^2 I)^-1 e  +  N k (q_posture - q)
//     N  = I - J^+ J                    (exact null-space projector, by SVD)
// then q += dq (|dq| capped at max_step) and q clamped to [lower, upper]. A
// joint whose step would leave its range is locked for that iteration and the
// step recomputed (active set). For a non-redundant task (n = task dims, full
// rank) N = 0 and this is plain DLS. Converged when |e| <= tolerance and the
// posture step |N k (q_posture - q)| <= null_tolerance, i.e. at a point of the
// task's self-motion manifold where the posture criterion
//     h(q) = 1/2 |q - q_posture|^2
// is stationary (locally minimal). The posture defaults to the middle of each
// limited joint's range and 0 for unlimited joints.

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "undertow/kinematics/serial_chain.hpp"

namespace undertow::kinematics {

enum class IkTask {
  Position,  ///< 3 task dims: tip position
  Pose,      ///< 6 task dims: tip position and orientation
};

struct IkOptions {
  IkTask task = IkTask::Position;
  double damping = 1e-3;          ///< mu [m/rad]
  double tolerance = 1e-12;       ///< task residual [m] (orientation: [rad] x orientation_scale)
  double null_tolerance = 1e-11;  ///< posture step at convergence [rad]
  int max_iterations = 500;
  double max_step = 0.2;          ///< cap on |dq| per iteration [rad]
  double posture_gain = 0.5;      ///< k, in (0, 1]
  Eigen::VectorXd posture;        ///< q_posture [rad]; empty = mid-range / 0
  double orientation_scale = 0.3; ///< [m/rad], weights orientation against position rows
};

struct IkResult {
  Eigen::VectorXd q;               ///< [rad]
  double position_error = 0.0;     ///< |p_target - p(q)| [m]
  double orientation_error = 0.0;  ///< |log(R_target R(q)^T)| [rad] (0 for Position)
  int iterations = 0;
  bool converged = false;
};

class ChainIk {
 public:
  /// Throws std::invalid_argument for bad options (sizes, signs) or a task with
  /// more dimensions than the chain has joints.
  ChainIk(SerialChain chain, IkOptions options = {});

  const SerialChain& chain() const { return chain_; }
  const IkOptions& options() const { return options_; }
  int taskDimensions() const { return options_.task == IkTask::Pose ? 6 : 3; }
  /// q_posture in use (the option, or mid-range / 0) [rad].
  const Eigen::VectorXd& posture() const { return posture_; }

  /// Solves from q_initial (clamped into the limits first). Only the target's
  /// translation is used for the Position task. Never throws for
  /// non-convergence: check IkResult::converged.
  IkResult solve(const Eigen::Isometry3d& target, const Eigen::VectorXd& q_initial) const;
  IkResult solve(const Eigen::Vector3d& target, const Eigen::VectorXd& q_initial) const;

 private:
  SerialChain chain_;
  IkOptions options_;
  Eigen::VectorXd lower_, upper_, posture_;
};

/// IK along a sampled path: column k of the result solves targets[k], warm
/// started from column k-1 (column 0 from q_start).
struct TrackedPath {
  Eigen::MatrixXd q;                 ///< joints x samples [rad]
  double max_position_error = 0.0;   ///< [m]
  double max_orientation_error = 0.0;  ///< [rad]
  double max_joint_step = 0.0;       ///< max_k |q_k - q_(k-1)|_inf [rad]: continuity
};

/// Throws std::domain_error naming the sample (and its target) where IK does not
/// converge or a joint jumps by more than max_joint_step [rad] between samples
/// (a branch switch or a pass through a singularity).
TrackedPath trackPath(const ChainIk& ik, const std::vector<Eigen::Isometry3d>& targets,
                      const Eigen::VectorXd& q_start, double max_joint_step = 0.2);

}  // namespace undertow::kinematics
