#pragma once
// Time-optimal speed pattern along a fixed path (docs/maths.md, section 5;
// the paper, section III, eqs. (11)-(15)).
//
// Given the dynamics signature f1..f4 of the base motion q1(t), t in [0, T1]
// (undertow/math/dynamics_signature.hpp), the input of the motion with time
// scale r0, lambda = r0' > 0, lambda' = r0'', at the instant of base time t is
//
//     u = f1 + f2/lambda + f3/lambda^2 - (lambda'/lambda^3) f4          (note, 4)
//       = X1(t, lambda) lambda' + X2(t, lambda)                           (paper (10))
//
// and the planner minimises the motion's duration
//
//     T = r0(T1) = integral_0^T1 lambda dt                                (paper (15))
//
// subject to, for every joint j and every base sample t_k,
//
//     u_min_j <= u_j <= u_max_j                                           (paper (11))
//     |q1_j'(t)| / lambda <= v_max_j             (optional velocity limit)
//     lambda_min <= lambda <= lambda_max          (explicit speed / slowness bounds)
//
// Units: u, u_min, u_max and f1..f4 share the pattern unit (motor current [A]
// in the paper, or [N m]); t, T, dt in [s]; lambda dimensionless (lambda < 1
// is faster than the base motion); lambda' in [1/s]; q1' and v_max in [rad/s].
//
// Two solvers, same problem, same outputs:
//
// (b) planTimeOptimal / ReachabilityPlanner (the default). TOPP-RA style
//     reachability in x = 1/lambda^2 = a^2 (squared speed ratio). With
//     x' = dx/dt = -2 lambda'/lambda^3,
//
//         u = f4 (x'/2) + f3 x + f2 sqrt(x) + f1.
//
//     Discretisation: x_k at the grid points t_k = k dt. On interval k
//     (k = 0 .. N-2) x is linear, x' = (x_{k+1} - x_k)/dt, and (11) is imposed
//     at grid point k with that forward difference:
//
//         u_k = f4_k (x_{k+1} - x_k)/(2 dt) + f3_k x_k + f2_k sqrt(x_k) + f1_k.
//
//     At the last grid point x' = 0 is used (the base path is at rest there, so
//     f4 = 0 and the term vanishes anyway; for a learned signature f4(T1) is
//     only approximately 0). The sqrt(x) viscous term is kept exactly: in
//     w = sqrt(x) every condition of a stage is a quadratic inequality, solved
//     in closed form (no linearisation, no dropped term).
//     Backward pass: controllable sets K_k = [x_k^min, x_k^max] (states from
//     which the end can be reached inside every constraint), K_{N-1} from the
//     static condition at the end. Because of the sqrt term the admissible set
//     of a stage need not be one interval; the solver keeps its lowest
//     connected component (the slow side, which always contains the
//     continuation it was computed from) and counts the stages where a faster,
//     disconnected island existed (Plan::skipped_island_stages; 0 means the
//     result is the exact optimum of the discrete problem).
//     Forward pass: x_0 = x_0^max (x is free at both ends: the base path is
//     rest-to-rest, so any finite lambda is rest-to-rest), then greedily the
//     largest admissible x_{k+1} in K_{k+1}. Cost O(N n^2), no allocation in
//     the passes (ReachabilityPlanner keeps the workspace).
//     Plan::dlambda is defined from the same forward difference,
//         dlambda_k = -lambda_k^3 (x_{k+1} - x_k) / (2 dt),  dlambda_{N-1} = 0,
//     so the synthesis formula above with (lambda_k, dlambda_k) reproduces the
//     planned u_k exactly (the plan's u is what the constraints were imposed on).
//
// (a) planGridReference: the paper's "iterative counting" on the (t, lambda)
//     plane (d lambda = 0.002, dt = 0.0025), implemented as a minimum-integral
//     path search: dynamic programming over lambda cells lambda_i = lambda_lo +
//     i d lambda; a transition from cell i at t_k to cell i' at t_{k+1} is
//     admissible when (11) holds at t_k with the first-order step lambda' =
//     (lambda_i' - lambda_i)/dt (paper (12)-(13)); cost dt (lambda_i +
//     lambda_i')/2. It checks (11) only at the grid points and its result moves
//     with d lambda (it can fall below the true optimum as d lambda shrinks,
//     docs/maths.md section 5): a plausibility reference. Compare the two
//     at converged resolutions.
//
// Infinite speed at rest. Where f2 = f3 = f4 = 0 at a sample (the base path at
// rest with zero acceleration, e.g. the ends of a quintic) no constraint bounds
// lambda from below there (the continuous optimum has lambda -> 0 at such a
// point). Such a "free" sample is tied to its neighbour: it takes the
// neighbour's x (x' = 0 on the interval joining them, so the neighbour's stage
// condition is the static one). This keeps lambda > 0 and finite for the
// time-scale library; the samples are counted in Plan::unbounded_samples. If
// lambda is unbounded below at a sample where the path moves, the status is
// Unbounded: give lambda_min or velocity limits.
//
// Singular stages. Near rest points |f4| is small against 2 dt |f3| (and a
// noisy learned f4 can change sign there); at such a stage a larger x_k can
// shrink the largest reachable x_{k+1}, and the greedy choice is not optimal
// (it trades one fast sample for a very slow next one). The backward pass
// flags these stages; from 4 stages before a run of them to 4 after (at most
// 48 stages) the forward pass solves a local dynamic programme instead: 32
// values of x per sample, uniform in sqrt(x) over K_k, exact transition test,
// minimum sum of lambda over the window (and, within 2 samples of a singular
// stage, each greedy step takes the x minimising lambda over a 2-sample greedy
// continuation rather than the largest x). The plan with these windows is kept
// only if it is shorter than the pure greedy one (the windows' stages are then
// counted in Plan::lookahead_stages). Finally an isolated slow sample
// (x_k < min(x_{k-1}, x_{k+1}) / 4) is repaired by re-choosing (x_{k-2},
// x_{k-1}, x_k) with x_{k-3} and x_{k+1} fixed (also counted). Where lookahead_stages = 0 and
// skipped_island_stages = 0 the result is the exact optimum of the discrete
// problem; otherwise it is feasible and near-optimal (to the level spacing;
// tests compare against an exhaustive search).

// Validation (both solvers): u is re-evaluated at every sample, and on a grid
// PlannerOptions::validation_refinement times finer where f1..f4 are linearly
// interpolated and lambda between samples is lambda = 1/sqrt(x) with x linear
// (the discretisation's own model of the interval, x' constant); the worst
// margins are reported. Bad sizes, non-finite values or inconsistent limits
// throw std::invalid_argument naming the field, joint and sample.

#include <Eigen/Core>

#include <optional>
#include <string>
#include <vector>

#include "undertow/math/dynamics_signature.hpp"

namespace undertow {

/// The limits of one planning problem. Every speed bound is explicit here.
struct PlannerLimits {
  /// Input limits per joint, pattern units (the paper: [-1, 1] A). Size =
  /// joints, u_min_j < u_max_j.
  Eigen::VectorXd u_min, u_max;
  /// Optional joint velocity limits [rad/s], size = joints, > 0. Imposes
  /// |q1_j'(t_k)| / lambda_k <= v_max_j, i.e. x_k <= (v_max_j / |q1_j'(t_k)|)^2.
  /// Needs base_joint_velocity.
  std::optional<Eigen::VectorXd> joint_velocity_max;
  /// q1'(t_k) of the base motion [rad/s], joints x samples; required iff
  /// joint_velocity_max is set.
  Eigen::MatrixXd base_joint_velocity;
  /// Explicit lower bound on lambda (a speed cap: the motion is never more
  /// than 1/lambda_min times faster than the base). 0 = none.
  double lambda_min = 0.0;
  /// Explicit upper bound on lambda: the slowest allowed instant, lambda_max
  /// times slower than the base. Finite and > lambda_min. A problem that
  /// needs slower motion somewhere is reported Infeasible; Plan::
  /// slow_bound_active says when it binds. It also keeps the discrete
  /// problem from trading one nearly stopped sample for faster neighbours at
  /// singular stages of noisy learned signatures (raise it only if needed).
  double lambda_max = 10.0;
};

struct PlannerOptions {
  /// Validation grid refinement factor (>= 1; 1 = samples only).
  int validation_refinement = 4;
  /// A joint "rides its limit" at a sample when its margin is below this
  /// [pattern units]; used for Plan::binding_joint and binding_fraction.
  double binding_tolerance = 1e-3;
  /// Fine-grid tightening (explicit, off by default): when > 0, up to this
  /// many re-plans in which the limits at both ends of every interval whose
  /// interior violates them on the validation grid (by more than
  /// fine_grid_tolerance) are tightened by the violation. Near rest points,
  /// where lambda -> 0, the first-order step leaves O(1) violations between
  /// samples that do not shrink with dt; this removes them at a small cost in
  /// T. Plan::tightening_iterations says how many re-plans were made.
  int fine_grid_tightening = 0;
  double fine_grid_tolerance = 1e-6;  ///< [pattern units]
};

struct GridSearchOptions {
  /// lambda cell size (the paper: 0.002).
  double dlambda = 0.002;
  /// Search time step [s] (the paper: 0.0025). The signature is linearly
  /// resampled to the nearest step that divides T1 when it differs from the
  /// signature's dt; <= 0 means: use the signature's grid.
  double dt = 0.0025;
  /// Upper end of the searched lambda range (the search also respects
  /// PlannerLimits::lambda_max; the smaller is used). Plan::slow_bound_active
  /// tells when the optimum touched it.
  double lambda_search_max = 4.0;
  int validation_refinement = 4;
  double binding_tolerance = 1e-3;
};

enum class PlanStatus { Optimal, Infeasible, Unbounded };

const char* toString(PlanStatus status);

/// A speed pattern and its input. Vectors have grid.samples entries; for a
/// status other than Optimal they are empty and duration_s is NaN.
struct Plan {
  BaseGrid grid;              ///< base grid of the plan (the signature's for (b))
  Eigen::VectorXd lambda;     ///< lambda(t_k) = r0'(t_k) > 0
  Eigen::VectorXd dlambda;    ///< lambda'(t_k) [1/s], see the header comment
  /// T_opt = integral lambda dt by the trapezoid rule on the grid [s].
  double duration_s = 0.0;
  /// Synthesised u_opt(r0(t_k)) = f1 + f2/l + f3/l^2 - (l'/l^3) f4, joints x samples.
  Eigen::MatrixXd u;
  PlanStatus status = PlanStatus::Infeasible;
  std::string message;        ///< human-readable result; names joint and time on failure
  int infeasible_joint = -1;  ///< 0-based joint that cannot be satisfied, -1 if none
  double infeasible_time_s = 0.0;  ///< base time [s] where it fails
  /// min over samples and joints of the distance to the nearest limit
  /// (pattern units; negative = violation). At the grid samples.
  double worst_margin = 0.0;
  /// The same on the refined validation grid (includes the samples).
  double worst_margin_fine = 0.0;
  /// Joint with the most samples within binding_tolerance of a limit.
  int binding_joint = -1;
  /// Fraction of samples at which binding_joint is within binding_tolerance.
  double binding_fraction = 0.0;
  /// A speed bound (lambda_min or a velocity limit) is active at some sample.
  bool speed_bound_active = false;
  int speed_bound_samples = 0;
  /// lambda_max (or, for the grid search, the top of its lambda range) is
  /// active at some sample.
  bool slow_bound_active = false;
  int skipped_island_stages = 0;  ///< see header comment, reachability only
  int unbounded_samples = 0;      ///< see header comment
  /// Stages planned by the local dynamic programme at singular stages (see
  /// header comment), reachability only.
  int lookahead_stages = 0;
  /// Re-plans made by PlannerOptions::fine_grid_tightening (0 if off).
  int tightening_iterations = 0;
  double solve_time_ms = 0.0;     ///< wall time of the whole call [ms]
};

/// Throws std::invalid_argument on bad sizes, non-finite values or
/// inconsistent limits (message names the field, joint and sample).
void validatePlannerInput(const DynamicsSignature& signature, const PlannerLimits& limits);

/// Re-evaluates the plan's input against the limits (fills u, worst_margin,
/// worst_margin_fine, binding_joint, binding_fraction from lambda/dlambda).
/// Used by both solvers; public so that callers can validate any plan.
void evaluatePlan(const DynamicsSignature& signature, const PlannerLimits& limits,
                  int validation_refinement, double binding_tolerance, Plan& plan);

namespace detail {
/// Up to two disjoint closed intervals [a0, b0] u [a1, b1] (a0 <= b0 < a1 <= b1).
struct IntervalPair {
  double a0 = 0, b0 = 0, a1 = 0, b1 = 0;
  int n = 0;
};
}  // namespace detail

/// Solver (b) with a reusable, preallocated workspace: repeated solves of the
/// same size do not allocate (except Plan::message on failure).
class ReachabilityPlanner {
 public:
  explicit ReachabilityPlanner(PlannerOptions options = {});
  /// Solves into `plan` (its storage is reused when the sizes match).
  void solve(const DynamicsSignature& signature, const PlannerLimits& limits, Plan& plan);
  Plan solve(const DynamicsSignature& signature, const PlannerLimits& limits);

 private:
  PlannerOptions options_;
  Eigen::VectorXd x_lo_, x_hi_, x_cap_, x_, x_greedy_;  // per sample: K_k, speed cap, solution
  Eigen::MatrixXd joint_;  // 6 x joints: per-stage constraint coefficients
  Eigen::MatrixXd tighten_lo_, tighten_hi_;  // joints x samples, fine-grid tightening
  Eigen::VectorXi singular_;                 // per stage: see "Singular stages"
  Eigen::MatrixXd dp_value_, dp_table_;      // local DP workspace
  Eigen::MatrixXi dp_arg_, dp_table_arg_;
  std::vector<detail::IntervalPair> sets_;  // one per stage condition
};

/// Solver (b), the default.
Plan planTimeOptimal(const DynamicsSignature& signature, const PlannerLimits& limits,
                     const PlannerOptions& options = {});

/// Solver (a), the paper's grid search (reference; slower, O(N M log M) for M
/// lambda cells).
Plan planGridReference(const DynamicsSignature& signature, const PlannerLimits& limits,
                       const GridSearchOptions& options = {});

}  // namespace undertow
