#pragma once
// Recovering the dynamics signature f1..f4 from learned patterns and
// synthesising the input for a new speed pattern (docs/maths.md,
// sections 3 and 4). Every matrix is joints x samples.

#include <vector>

#include <Eigen/Core>

#include "undertow/math/cartesian_path.hpp"
#include "undertow/math/dynamics_signature.hpp"
#include "undertow/math/time_scale.hpp"

namespace undertow {

/// A learned input pattern of one basic motion, recorded in the motion's own
/// time: column m of u is s = m * period, m = 0 .. M-1 with
/// M = floor(r(T1)/period + 1e-9) + 1 (resampling.hpp).
struct LearnedPattern {
  TimeScale scale;       ///< the basic motion's time scale r_i
  double period = 0.0;   ///< sample period of u [s]
  Eigen::MatrixXd u;     ///< joints x M, in the patterns' unit (A or N m)
};

/// Recovers f1..f4 on `grid` from >= 4 patterns. Each pattern is first brought
/// onto the base grid, y_i(t_k) = u_i(r_i(t_k)) (resampleToBaseGrid), then at
/// every base sample t_k and for every joint
///     [1, a_i, a_i^2, -a_i^3 b_i] . [f1, f2, f3, f4]^T = y_i(t_k),
///     a_i = 1/lambda_i(t_k), b_i = lambda_i'(t_k),
/// is solved exactly (4 patterns, LU) or in the least-squares sense (more, QR).
/// The result's condition_number is the worst 2-norm condition number of the
/// per-sample design over the grid.
/// Throws std::invalid_argument (naming pattern / sample time / condition
/// number) for < 4 patterns, patterns with different joint counts, a bad
/// period or size, an invalid scale on [0, T1], or a design whose condition
/// number exceeds max_condition (singular when two uniform scales coincide or
/// when no scale has b != 0).
DynamicsSignature recoverSignature(const std::vector<LearnedPattern>& patterns, const BaseGrid& grid,
                                   double max_condition = 1e6);

/// The same solve for patterns already on the base grid: ys[i] is y_i
/// (joints x grid.samples) of scales[i].
DynamicsSignature recoverSignatureOnBaseGrid(const std::vector<TimeScale>& scales,
                                             const std::vector<Eigen::MatrixXd>& ys, const BaseGrid& grid,
                                             double max_condition = 1e6);

/// recoverSignature with the viscous term's structure imposed: joint viscous
/// friction, f2 = B q1' along the whole path with one constant B >= 0 per
/// joint (docs/maths.md 5e). Per joint, B minimises the sum over the base
/// samples of the least-squares residual of the per-sample fit of f1, f3, f4
/// (variable projection: with P_k the projector onto the complement of the
/// columns [1, a_i^2, -a_i^3 b_i] of sample k's design and w_k = [a_i] q1'(t_k),
///     B = sum_k (P_k y_k . P_k w_k) / sum_k |P_k w_k|^2 ),
/// then f1, f3, f4 come from that fit of y_i - a_i B q1'. A per-sample f2 is
/// the one unknown the basic motions (a <= 1) hardly separate from f3 (the
/// quadratic through a = 1/3, 2/3, 1), and the optimum runs at a ~ 3, where an
/// error of the split is multiplied by a and a^2 with opposite signs. Exact
/// where the only velocity-linear force is the joints' own damping (MuJoCo's
/// joint damping, a motor's viscous friction); a configuration-dependent
/// linear drag is left in f3's residual. B is clipped at 0 (friction only
/// dissipates). Throws as recoverSignature, and std::invalid_argument if the
/// base path's grid or joints differ from the patterns'.
DynamicsSignature recoverSignatureJointViscous(const std::vector<LearnedPattern>& patterns, const JointPath& base,
                                               double max_condition = 1e6);

/// A learned pattern referred to the arm's own timeline. The arm's drive acts
/// on a current command `delay_s` after it is written (the command delay of the
/// bus and drive plus half a period of zero-order hold), so the feedforward
/// the ILC converges to leads the current the motion needs by that delay:
/// u_ff(s) = u(s + delay). The signature is of u, so the patterns are delayed
/// back, u(s) = u_ff(s - delay), linearly interpolated between samples; before
/// the first sample + delay it holds the first column (the arm rests there,
/// at its holding current). delay_s = 0 returns the pattern unchanged, bit for
/// bit. Whoever executes a synthesised input then commands it `delay_s` early
/// (docs/maths.md 5f). Throws std::invalid_argument unless 0 <= delay_s is
/// finite and the pattern has a positive period and at least two samples.
LearnedPattern delayedPattern(const LearnedPattern& pattern, double delay_s);

/// Input on the base grid for a new scale r0 given lambda = r0' and
/// dlambda = r0'' at the grid's samples (note, section 4):
///     u0(r0(t_k)) = f1 + f2/lambda + f3/lambda^2 - (lambda'/lambda^3) f4.
/// Throws std::invalid_argument on size mismatch or lambda <= 0 / non-finite
/// (naming the sample).
Eigen::MatrixXd synthesizeOnBaseGrid(const DynamicsSignature& signature, const Eigen::VectorXd& lambda,
                                     const Eigen::VectorXd& dlambda);

/// The pattern for scale r0 in the motion's own time s_m = m * period
/// (joints x M): synthesizeOnBaseGrid with lambda, lambda' of `scale` at t_k,
/// then resampleToMotionTime.
Eigen::MatrixXd synthesize(const DynamicsSignature& signature, const TimeScale& scale, double period);

}  // namespace undertow
