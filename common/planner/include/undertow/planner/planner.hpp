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
//     Discretisation (first-order hold): x_k at the grid points t_k = k dt,
//     x linear in base time t on each interval [t_k, t_{k+1}] (x' constant,
//     a_k = (x_{k+1} - x_k)/dt, i.e. constant path acceleration), and the
//     limits of (11) are imposed at BOTH ends of every interval with that
//     interval's slope:
//
//         u_k^+     = f4_k     a_k/2 + f3_k     x_k     + f2_k     sqrt(x_k)     + f1_k
//         u_{k+1}^- = f4_{k+1} a_k/2 + f3_{k+1} x_{k+1} + f2_{k+1} sqrt(x_{k+1}) + f1_{k+1}
//
//     and, third, at the interval's middle control point (detail::
//     intervalMargin): with f1..f4 and the limits linear in t on the interval
//     (the check grid's model), f3(t) x(t) is a quadratic in tau = (t - t_k)/dt
//     with Bernstein coefficients f3_k x_k, (f3_k x_{k+1} + f3_{k+1} x_k)/2,
//     f3_{k+1} x_{k+1}; the other terms are linear (f2 sqrt(x) up to its
//     small curvature). The condition
//
//         u_m = f4_m a_k/2 + (f3_k x_{k+1} + f3_{k+1} x_k)/2 + f2_m sqrt(x_m) + f1_m
//
//     (f4_m, f2_m, f1_m and the limits averaged, x_m = (x_k + x_{k+1})/2)
//     inside the averaged limits bounds u on the whole interval by the convex
//     hull of Bernstein coefficients. It matters next to rest ends with zero
//     acceleration (a quintic timing, the paper's path, polyline stops): x
//     grows without bound there while f3 -> 0, so the bend -tau (1 - tau)
//     (f3_{k+1} - f3_k)(x_{k+1} - x_k) is O(1) (a midpoint condition instead
//     left 0.03 A of excess there on the paper path). Elsewhere the bend is
//     O(dt^2) and so is what the control point costs. The plan is therefore
//     feasible between grid points (no tightening loop; Plan::
//     worst_excess_fine reports the check grid, ~1e-7 A at N >= 200 on the
//     paper path). The viscous sqrt(x) term is kept exactly at the three
//     points.
//
//     Accuracy: x linear per interval and feasible everywhere on it means,
//     along an arc that rides a limit, a_k <= the smaller of the slopes the
//     limit allows at t_k and t_{k+1}: explicit Euler, first order in dt. T is
//     therefore O(dt) above the converged optimum, whatever the solver (the
//     passes below find the optimum of the discretised problem exactly, test
//     MatchesExhaustiveSearchOnTinyProblems): on the paper path +0.90 % at
//     N = 201, +0.27 % at N = 721, +0.10 % at N = 2001 (docs/maths.md,
//     section 5, also where it comes from). No per-interval condition can
//     remove it (with f linear on the interval the current is the blend of
//     the two end currents plus the bend: both end conditions are
//     necessary); PlannerOptions::subdivision = m puts m knots of x in every
//     interval: +0.12 / +0.053 / +0.027 % at m = 2 / 4 / 6 against the 32x
//     grid, m times the cost. The bend pass below removes the first-order
//     term at 1.3-1.5x the cost of the plain hold (the default).
//
//     Bend correction (PlannerOptions::bend_passes, ReachabilityPlanner::
//     estimateBends): x gets a fixed bend b_k per interval,
//         x(t_k + tau dt) = (1 - tau) x_k + tau x_{k+1} + b_k tau (1 - tau),
//     so x' at the start and at the end of the interval differ by 2 b_k / dt.
//     With b_k fixed every condition above keeps its form with moved limits
//     (detail::bendLimits: the start current gains c_k b_k, the far one
//     loses c_{k+1} b_k, c = f4 / (2 dt); the cubic u(tau) keeps the hull
//     through the middle condition with its limits moved by the inner
//     Bernstein shares), so the same stage and step functions apply. After
//     the first solve, b_k = -d_k dt / 2 with d_k the change of chord slope
//     between neighbouring intervals (minmod of the one-sided differences:
//     0 at a switch; the next two at the path's ends; 0 where x varies by
//     more than 2x on the interval, |b_k| <= x / 4), i.e. -x'' dt^2 / 2 of
//     the plan: an arc that rides a limit meets it with the right slope at
//     both ends (trapezoid instead of explicit Euler). The bent plan is not
//     a second solve: the forward steps run again with these bends
//     (bentForward) inside sets that contain the first pass's sets K_k, so a
//     state without a bent step still has the unbent one into K_{k+1} (that
//     interval then stays straight). Where the first plan rides the top of a
//     set (from 2 stages before down to the first sample whose set top is its
//     box, beyond which the next set cannot matter), bentSets builds K_k
//     again with the bend from the bent K_{k+1} and unites it with the
//     unbent K_k (18 % of the stages on the paper path, 32-33 % on the
//     benchmark path at N = 100 .. 2000; all of them on a path that brakes at
//     its limit throughout); elsewhere
//     the first pass's sets stand, their tops above the plan. Kept if T is
//     lower, else the first plan. Against rebuilding every stage with its
//     bend (the design until session 12: 2x the plain cost) T is the same to
//     8 digits on the paper path and to 1e-9 in the test. The
//     plan stays feasible between samples on its own model (Plan::bend, the
//     check grid and campaign::planTimeScale use it). Paper path: T +0.22 /
//     +0.030 / +0.006 % above the converged optimum at N = 201 / 721 / 2001
//     (plain hold +0.90 / +0.27 / +0.10 %), worst excess on the 8x check
//     <= 2e-6 A at N >= 721 (`bench_planner --figures`; docs/maths.md,
//     section 5). Off with current_rate_max finite. The passes:
//       sampleBoxes       per-sample bounds [x_floor_k, x_cap_k] from
//                         lambda_max, lambda_min, velocity limits and the
//                         start / end bounds (x_start_*, x_end_*), and
//                         which samples are singular for greedyForward
//                         (detail::singularSample, below);
//       controllableSets  backward pass, K_{N-1} = its box, K_k = {x_k : some
//                         x_{k+1} in K_{k+1} satisfies interval k's
//                         conditions} (detail::controllableStage: in w =
//                         sqrt(x_k) every y-bound of an interval is quadratic,
//                         1-D Helly turns "a common x_{k+1} exists" into
//                         quadratic inequalities solved in closed form; the
//                         sqrt terms of the far end and the middle point are
//                         replaced by their chords from the bottom of K_{k+1}
//                         to the optimum's x_{k+1} (rounds until that point
//                         has converged to a relative 1e-10; three fixed
//                         rounds left the top of K_k up to 1e-5 A infeasible
//                         on a coarse grid), so the bound is exact at both
//                         ends. The chord points of the first round come from
//                         the previous stage's active structure (the lower /
//                         upper bound pair whose crossing set the top, and the
//                         largest lower bound there, ws.structure): that
//                         pair's two exact conditions are solved by Newton in
//                         (sqrt x_k, sqrt x_{k+1}) from the previous top, so
//                         the round only confirms them (1.01 rounds per stage
//                         on the bench paths instead of 2.6); other structures
//                         take Broyden steps on the chord map, and a round
//                         that does not confirm continues from its own
//                         structure (secant steps if that fails). An
//                         active-set walk from the bottom finds the first
//                         crossing pair: the last walk's pair first (its
//                         crossing stands where the gap holds at the bottom
//                         and just below it, one sweep over the bounds for
//                         both, two bounds at a time; 98-99 % of the walks on
//                         the bench and paper paths at N >= 720, 92 % at
//                         N = 100), else starting just above the predicted or
//                         the previous round's top; all pairs are built only
//                         when it cannot decide.
//                         The top of K_k is then lowered by a relative
//                         1e-12 (in sqrt x) so that the forward step never meets an empty
//                         set by rounding).
//                         The lowest connected component is kept; stages
//                         where a faster disconnected island existed are
//                         counted in Plan::skipped_island_stages;
//       greedyForward     x_0 = max K_0, then the largest x_{k+1} in K_{k+1}
//                         reachable from x_k, exactly (detail::reachHighestFrom
//                         with interval k's coefficients, which
//                         controllableSets wrote as a by-product of its stage:
//                         detail::controllableStage's reach_out;
//                         the far end is a quadratic in sqrt(x_{k+1}), the
//                         middle one in sqrt((x_k + x_{k+1})/2); the start
//                         end's range is the stage's own bound of it, stored
//                         in the row (ReachJoint::p1 .. y1hi: no division per
//                         step; a bend shifts it by -b_k); every condition is
//                         checked at its top first; below it the step moves
//                         down to the highest point of each condition it
//                         breaks until all hold, the condition that ended the
//                         interval's last walk first (StageWorkspace::
//                         walk_hint), building those conditions' sets only;
//                         the passes carry sqrt(x_k) from step to step,
//                         detail::reachHighestFromRoot). At a
//                         singular stage (detail::singularStage: near rest
//                         points with zero acceleration, where |f4|/(2 dt) <
//                         |f3|, a larger x_k can lower the reachable x_{k+1})
//                         and only if a slightly smaller x_k is really better
//                         there, x_k minimises the cost of its interval and
//                         the next two under the greedy continuation
//                         (chooseState: in sqrt(x_k) a 12-point scan, 16 at
//                         the first stage (12 missed a deeper basin there on
//                         the benchmark path at N = 100, test
//                         FirstStateLookAheadFindsTheDeepestBasin), fewer
//                         where the range is narrow (spacing at most
//                         sqrt(x_k's top) / 48, at least 6 points: on the
//                         bench path the look-ahead near its end, cost within
//                         3e-10 of the 12-point scan's, T within 1.1e-11),
//                         only its two ends where it is within the tolerance
//                         below, a point's reach steps skipped where the tops of
//                         K_{k+1}, K_{k+2} already bound its cost above the
//                         best so far, then steps to the kink of the secants
//                         or the parabola's vertex until the bracket is 1e-5
//                         sqrt(x_k) wide or the cost is within a relative
//                         1e-6 of its convex lower bound (detail::
//                         minimizeKinked; against 1e-7 and 1e-9 until session
//                         16: 41 instead of 50 evaluations per solve on the
//                         bench path at N = 100, the solve 7 % faster there;
//                         T lower on 42 of 72 problems, the quintic and paper
//                         paths at N = 41 .. 2000, f2 as is and 0, 0 .. 2 bend
//                         passes, by up to a relative 9.2e-6, higher on 30 by
//                         up to 3.9e-6 (8e-7 with one bend pass), the paper
//                         campaign's T 7.3e-6 s lower, compact4's and
//                         six_joint's 1e-6 relative higher (docs/maths.md,
//                         "What the speed target ..."); 1e-4 and 1e-5 saved 9
//                         more evaluations but left a two-link plan 1e-7
//                         above the current-rate solver's: the cost is a
//                         two-interval proxy of T, so its exact minimum is
//                         not the best T either); a stage's first reach step from its
//                         top is the previous stage's second where the state
//                         kept there reaches exactly that top (the same call,
//                         not repeated); counted in Plan::lookahead_stages);
//       estimateBends     the bends from the plan (above);
//       bentSets          K_k again with the bend next to the ridden tops,
//                         united with the unbent sets (above); its stages
//                         start from controllableSets' rows (reach_in);
//       bentForward       greedyForward's steps with the bends inside them,
//                         unbent where a bent step finds nothing (Plan::
//                         unbent_intervals), without the look-ahead: at the
//                         singular stages where greedyForward chose a state
//                         below the highest, the reachable state nearest to
//                         its choice; it sums the bent plan's exact duration
//                         as it goes (exactDuration's terms in its order, so
//                         its square roots overlap the steps);
//       raiseFirstState   last, on the plan kept (bent or not), where the
//                         look-ahead chose x_0 below the top of K_0: x_0
//                         raised to the highest state of K_0 that still meets
//                         the plan's x_1 (regula falsi on detail::
//                         intervalMargin of interval 0 with its bend; x_1 and
//                         all after it kept, so only interval 0 shortens and
//                         the plan is the one before with a faster start).
//                         The look-ahead's cost assumes the greedy (highest)
//                         continuation, but where the next stages are
//                         singular too their own look-aheads keep x_1 lower,
//                         which leaves x_0 room: on the paper path T -0.074 /
//                         -0.026 / -0.0038 / -0.0008 % at N = 100 / 201 / 721
//                         / 2000 (plain hold; with f2 = 0 about twice that),
//                         at N = 41 -0.31 %; no change on the quintic bench
//                         path or the paper campaign, whose x_0 binds
//                         interval 0 already. Last, so that the bends and
//                         the bend passes' choice are those of the plan before
//                         (raised before them, the bends near the start moved
//                         and the refined analytic campaign ended 1.5e-4
//                         slower); T keeps the forward passes' sum with
//                         interval 0's share replaced (exactDuration's to
//                         rounding; summed again it cost 80 instructions per
//                         point at N = 2000, where x_0 rises by 1.4e-8);
//       planFromStates    lambda, dlambda and the exact duration (below);
//       evaluatePlan      validation on the samples and the check grid in
//                         one pass, two samples at a time in SSE2 pairs (the
//                         same operations lane by lane; the check grid's
//                         interval ends are the one-sided currents at the
//                         samples; an interval's interior points are skipped
//                         where a lower bound on their margin shows they
//                         cannot change the worst margin or excess (above the
//                         lowest margin found so far and 0): same figures,
//                         fewer evaluations.
//                         The bound: u's cubic part, f1, f4 x'/2, f3 x and f2
//                         times the chord of sqrt(x), on the interior points'
//                         span [1/R, 1 - 1/R] within its inner Bernstein
//                         coefficients' range widened by the ends' weight
//                         (1 - 1/R)^3 + 1/R^3 times the ends' excess over it
//                         (per-sample limits: the interval's hull), else the
//                         span's own Bernstein hull; plus max |f2| times a
//                         bound of sqrt(x)'s distance to its chord: twice its
//                         middle's height over it (of the unbent x's where
//                         b < 0, plus the bend's share b / 4 max lambda)).
//     Cost O(N n^2), no allocation in the passes (ReachabilityPlanner keeps
//     the workspace, with one ReachJoint per interval and joint).
//
//     Duration: with x linear in t on an interval, lambda = 1/sqrt(x) and
//         T = sum_k 2 dt / (sqrt(x_k) + sqrt(x_{k+1}))   (detail::exactDuration)
//     exactly; finite where x = 0 at one end (a stop), no lambda_max needed.
//     A bent interval's time is exact too: dt (2 / S) (1 + h(b / S^2)), S =
//     sqrt(x_k) + sqrt(x_{k+1}), h(z) = atan(sqrt z)/sqrt z - 1 (undertow/math/
//     bent_interval.hpp; a series to z^12 where |z| <= 1/16, which |b| <= x / 4
//     ensures). Until session 16 its share was summed by 5-point Gauss-Legendre:
//     up to 5e-8 relative off on an interval where x doubles, T up to 5e-9
//     higher on the paper path at N = 41, and 5 % of the solve at N = 100.
//
//     Plan::lambda_k = 1/sqrt(x_k); Plan::dlambda_k = -lambda_k^3 x'_k / 2 with
//     x'_k the mean of the slopes x' of the two intervals meeting at t_k, at
//     t_k (with their bends; one-sided at the ends). synthesizeOnBaseGrid(sig,
//     lambda, dlambda) therefore gives u_k = (u_k^- + u_k^+)/2 at interior
//     samples (u_0^+, u_{N-1}^- at the ends): a convex combination of two
//     currents inside the limits, so inside them too, and exactly the Plan::u
//     that evaluatePlan reports. campaign::planTimeScale executes the plan's
//     own model (TimeScale::fromSquaredSpeedSamples with x_k and Plan::bend;
//     docs/maths.md 5a), whose r(T1) is Plan::duration_s.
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
// Infinite speed at rest. Where nothing bounds x (f2 = f3 = f4 = 0 around a
// sample and no speed cap) the reachable top is unbounded; the forward pass
// then holds x (x_{k+1} = x_k). If K_0 is unbounded the status is Unbounded:
// give lambda_min or velocity limits.

// Validation (both solvers, evaluatePlan): u is re-evaluated at every sample
// (Plan::u, from lambda and dlambda as above), and on a grid
// PlannerOptions::validation_refinement times finer (both ends of every
// interval included) where f1..f4 and per-sample limits are linearly
// interpolated and x is linear with the interval's slope (the
// discretisation's own model of the interval); the worst margins and the
// worst excess per joint are reported. Bad sizes, non-finite values or inconsistent limits
// throw std::invalid_argument naming the field, joint and sample.

#include <Eigen/Core>

#include <algorithm>
#include <limits>
#include <optional>
#include <string>
#include <type_traits>
#include <vector>

#include "undertow/math/dynamics_signature.hpp"

namespace undertow {

/// The limits of one planning problem. Every speed bound is explicit here.
struct PlannerLimits {
  /// Input limits per joint, pattern units (the paper: [-1, 1] A). Size =
  /// joints, u_min_j < u_max_j; asymmetric limits (u_min_j != -u_max_j) are
  /// allowed.
  Eigen::VectorXd u_min, u_max;
  /// Optional limits that vary along the path (e.g. from a thermal or payload
  /// model), joints x samples of the signature's grid, or empty (none). The
  /// limit of joint j at sample k is the tighter of u_min_j / u_max_j and
  /// these; between samples it is interpolated linearly (check grid).
  /// current_limit_table.hpp samples them from a table (configuration key
  /// planner.current_limit_path_csv).
  Eigen::MatrixXd u_min_path, u_max_path;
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
  /// Optional per-sample lower bound on lambda (size = samples, finite > 0,
  /// empty = none): lambda_k >= lambda_min_samples(k), a speed cap that varies
  /// along the path (refinement rounds use it as a trust region around the
  /// plan whose copies were learned). Reachability solver only. With
  /// PlannerOptions::subdivision = m it may also be on the finer grid
  /// ((samples - 1) m + 1 entries, a previous plan's lambda / factor).
  Eigen::VectorXd lambda_min_samples;
  /// Explicit upper bound on lambda: the slowest allowed instant, lambda_max
  /// times slower than the base. Finite and > lambda_min. A problem that
  /// needs slower motion somewhere is reported Infeasible; Plan::
  /// slow_bound_active says when it binds.
  double lambda_max = 10.0;
  /// Bounds on the speed ratio at the first / last sample, in x = 1/lambda^2
  /// (a motion that continues another, or is continued: x_0 = 1/lambda_0^2;
  /// min = max fixes it). Defaults: free. 0 <= min <= max, max > 0.
  double x_start_min = 0.0, x_start_max = std::numeric_limits<double>::infinity();
  double x_end_min = 0.0, x_end_max = std::numeric_limits<double>::infinity();
};

struct PlannerOptions {
  /// Check grid refinement factor (>= 1; 1 = samples only).
  int validation_refinement = 8;
  /// A joint "rides its limit" at a sample when its margin is below this
  /// [pattern units]; used for Plan::binding_joint and binding_fraction.
  double binding_tolerance = 1e-3;
  /// Unnecessary since the first-order-hold discretisation (the plan meets
  /// the limits at both ends of every interval); accepted and ignored so
  /// that old configurations still load. Plan::tightening_iterations is 0.
  int fine_grid_tightening = 0;
  double fine_grid_tolerance = 1e-6;  ///< ignored, see fine_grid_tightening
  /// Knots of x per signature interval (>= 1, reachability solver). With
  /// m > 1 the planner solves on the signature linearly interpolated to m
  /// sub-intervals per interval (f1..f4, u_min_path / u_max_path,
  /// base_joint_velocity and lambda_min_samples: the check grid's model of
  /// the interval), and Plan::grid, lambda, dlambda and u are on that finer
  /// grid (dt / m, (samples - 1) m + 1 samples). T is O(dt / m) above the
  /// converged optimum (header comment, "Accuracy") at m times the cost.
  int subdivision = 1;
  /// Optional current-rate limit R [pattern units per second of the planned
  /// motion's own time, A/s in the paper's units], > 0; infinity (the
  /// default) = none, and the plan is then exactly the one without it. With
  /// R finite the plan's sample currents (Plan::u) change by at most
  ///     |u_j(t_{k+1}) - u_j(t_k)| <= R (1 + 1e-3) dtau_k,
  ///     dtau_k = 2 dt / (sqrt(x_k) + sqrt(x_{k+1}))   (the interval's exact duration)
  /// for every joint and interval, which removes the bang-bang jumps of u_opt
  /// (a switch from one limit to the other takes at least (u_max - u_min)/R).
  /// Method (reachability solver, ReachabilityPlanner::solve), two stages:
  ///  1. Rounds: an outer iteration around the passes (the rate couples
  ///     x_{k-1} .. x_{k+2}, so it is not a condition of one interval). Each
  ///     round solves, then at every interval that breaks the rate it moves
  ///     the two samples' current limits (u_min_path / u_max_path) half the
  ///     excess towards each other, never past the static current f1 +/- 1 %
  ///     of the band; where they cannot move further it caps x at both
  ///     samples by rate / R (a per-sample speed cap, never below
  ///     1/lambda_max^2). If a round's narrowed limits leave no plan, that
  ///     narrowing is undone and only the caps move from then on. Limits only
  ///     tighten, so a plan of the rounds meets the original limits and the
  ///     rate, but its T is only an upper bound: the narrowing is local, a
  ///     ramp longer than a few samples is built by caps, and T grows far
  ///     beyond the optimum (jerk-limited double integrator, N = 1001: +0.24 /
  ///     +0.27 / +0.71 % where the switch ramps 2 U / R are 1.7 / 3.4 / 6.7 %
  ///     of T, no plan from 11 %; the paper path on the analytic arm, N = 361:
  ///     2.7x the time without the rate at R = 60 A/s, no plan at 30).
  ///  2. Interior point (rate_nlp_iterations_max > 0, the default): the same
  ///     problem stated whole, as a nonlinear program in x_0 .. x_{N-1}:
  ///     minimise T = sum_k 2 dt / (sqrt(x_k) + sqrt(x_{k+1})) within the
  ///     sample boxes (sampleBoxes), subject to every interval's three
  ///     first-order-hold conditions per joint (start end, far end, middle
  ///     point, as the passes; without bends) and the rate between the sample
  ///     currents above (exact first and second derivatives), from the
  ///     rounds' plan, or,
  ///     where the rounds found none, from the plan without the rate slowed
  ///     uniformly to about R (a jump's rate falls as the cube of the
  ///     slowing), then from the slowest motion (lambda_max everywhere).
  ///     Solver: a primal-dual interior point on the banded system first
  ///     (every row couples at most four neighbouring samples: with the
  ///     slacks and multipliers eliminated each Newton step factors one
  ///     banded N x N matrix; iterates strictly inside every band, barrier
  ///     merit, Ipopt's monotone barrier rule; stops at Ipopt's tolerance 1e-9
  ///     or its acceptable level 1e-6), Ipopt (Debian's coinor-libipopt-dev,
  ///     MUMPS) from the same start where it fails or with rate_nlp_banded
  ///     false. Both give T within 1.1e-6 relative of each other on the bench
  ///     paths (test RateLimitBandedSolverMatchesIpopt); Ipopt's KKT system
  ///     has N + 2m rows and MUMPS costs ~1.5 us per row whatever its
  ///     structure (10-20 ms per factorisation at 9001 rows). Its
  ///     plan is re-evaluated like any other (evaluatePlan, the rate on the
  ///     samples) and kept only if it meets the rate, exceeds the limits on
  ///     the check grid by at most 1e-5 of the band (the sqrt term's small
  ///     curvature between samples), and is faster than the rounds' plan.
  ///     It is a local optimum of the discretised problem: on the double
  ///     integrator +0.09 .. -0.02 % from the closed form for ramps 1.7 % to
  ///     half of the motion (N = 1001; the grid's share), on the paper path
  ///     1.003 / 1.011 / 1.052 / 1.12 / 1.21x the time without the rate at R
  ///     = 300 / 100 / 60 / 30 / 15 A/s (N = 361). Cost (`bench_planner
  ///     --rate-figures`): 27-83 banded iterations of ~1 ms at N = 361-1001,
  ///     40-111 ms per solve on the model paths (Ipopt alone: 0.4-2.3 s; the
  ///     rounds: 3-30 ms); where both solvers fail (an infeasible rate) Ipopt
  ///     still runs to its failure (2-13 s). The rate-limited T grows as the grid
  ///     refines next to the rest ends (the sampled rate sees more of the
  ///     start and stop: R = 100 A/s on the paper path 1.664 / 1.727 / 1.769 s
  ///     at N = 361 / 721 / 1441). Plan::rate_nlp_iterations counts them.
  /// Status Infeasible (message names the rate limit, the joint and the
  /// samples, and that the interior point found no plan either) where
  /// neither stage finds a plan, e.g. where the static currents alone change
  /// faster than R at lambda_max. Plan::rate_iterations counts the rounds (one
  /// solve each, typically 5-150), Plan::worst_rate is the rate reached.
  double current_rate_max = std::numeric_limits<double>::infinity();
  int rate_iterations_max = 400;  ///< rounds of the rate limit at most (>= 1)
  /// Interior-point iterations of the rate limit's second stage at most
  /// (>= 0; 0 = the rounds only, the plan as before).
  int rate_nlp_iterations_max = 500;
  /// The interior point's solver: the banded one first, Ipopt where it fails
  /// (true), or Ipopt alone (false: the reference, 10-40x slower).
  bool rate_nlp_banded = true;
  /// Bend passes (header comment, "Bend correction"): after the first-order-
  /// hold solve, x gets a fixed bend per interval estimated from that plan's
  /// slopes and the forward steps run again with it, inside the sets rebuilt
  /// with the bends where the plan rides their tops (>= 0; 0 = the plain
  /// first-order hold, Plan::bend empty). Ignored with current_rate_max
  /// finite.
  int bend_passes = 1;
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
  int validation_refinement = 8;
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
  /// T_opt = integral lambda dt [s]: for (b) exact for x linear per interval
  /// (header comment, "Duration"); for (a) the trapezoid rule on its grid.
  double duration_s = 0.0;
  /// Bend of x on each interval (x units, samples - 1 entries, or empty =
  /// none): x(t_k + tau dt) = (1 - tau) x_k + tau x_{k+1} + bend_k tau (1 - tau)
  /// (header comment, "Bend correction"); every figure of the plan (duration,
  /// dlambda, u, the check grid) uses it.
  Eigen::VectorXd bend;
  /// Synthesised u_opt(r0(t_k)) = f1 + f2/l + f3/l^2 - (l'/l^3) f4, joints x samples.
  Eigen::MatrixXd u;
  PlanStatus status = PlanStatus::Infeasible;
  std::string message;        ///< human-readable result; names joint and time on failure
  int infeasible_joint = -1;  ///< 0-based joint that cannot be satisfied, -1 if none
  double infeasible_time_s = 0.0;  ///< base time [s] where it fails
  /// min over samples and joints of the distance to the nearest limit
  /// (pattern units; negative = violation). At the grid samples.
  double worst_margin = 0.0;
  /// The same on the refined check grid (includes the samples and both ends
  /// of every interval with its own slope).
  double worst_margin_fine = 0.0;
  /// Per joint: the largest excess over the limits on the check grid
  /// (max(0, u - u_max, u_min - u), pattern units), size = joints.
  Eigen::VectorXd worst_excess_fine;
  /// Joint with the most samples within binding_tolerance of a limit.
  int binding_joint = -1;
  /// Fraction of samples at which binding_joint is within binding_tolerance
  /// (at the sample, or at the end of one of its two intervals).
  double binding_fraction = 0.0;
  /// A speed bound (lambda_min or a velocity limit) is active at some sample.
  bool speed_bound_active = false;
  int speed_bound_samples = 0;
  /// lambda_max (or, for the grid search, the top of its lambda range) is
  /// active at some sample.
  bool slow_bound_active = false;
  int skipped_island_stages = 0;  ///< see header comment, reachability only
  int unbounded_samples = 0;      ///< see header comment
  /// Samples where greedyForward chose x_k below the greedy maximum because
  /// the stage was singular (header comment), reachability only.
  int lookahead_stages = 0;
  /// Intervals of the bend pass whose bent step found nothing in the sets
  /// built without bends and that run unbent (Plan::bend 0), reachability only.
  int unbent_intervals = 0;
  /// Always 0: no tightening re-plans since the first-order hold.
  int tightening_iterations = 0;
  /// With PlannerOptions::current_rate_max: the solves of its outer
  /// iteration, and the largest |u_j(t_{k+1}) - u_j(t_k)| / dtau_k over
  /// joints and intervals [pattern units/s] of the plan; 0 / 0 without.
  int rate_iterations = 0;
  int rate_nlp_iterations = 0;  ///< the interior point's iterations (PlannerOptions::rate_nlp_iterations_max)
  double worst_rate = 0.0;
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

/// Fills lambda, dlambda and duration_s of `plan` from states x_k (size =
/// grid samples, > 0) and plan.bend (if it has samples - 1 entries), by the
/// conventions of the header comment. duration_s: detail::exactDuration of
/// these states and bends if the caller has it already (NaN = computed here).
void planFromStates(const DynamicsSignature& signature, const Eigen::VectorXd& x, Plan& plan,
                    double duration_s = std::numeric_limits<double>::quiet_NaN());

namespace detail {
/// Up to two disjoint closed intervals [a0, b0] u [a1, b1] (a0 <= b0 < a1 <= b1).
struct IntervalPair {
  double a0 = 0, b0 = 0, a1 = 0, b1 = 0;
  int n = 0;
};
/// {w in [lo, hi] : al w^2 + be w + ga >= 0}.
IntervalPair quadraticSet(double al, double be, double ga, double lo, double hi);
/// Lowest connected component [a, b] of the intersection of the sets within
/// [lo, hi]; false if the intersection is empty.
bool lowestComponent(const IntervalPair* sets, int count, double lo, double hi, double& a, double& b);
/// A bound on x_{k+1} as a function of w = sqrt(x_k): p w^2 + q w + r.
struct YBound {
  double p = 0, q = 0, r = 0;
  int source = -1;  ///< 3 j (start end), 3 j + 1 (far end), 3 j + 2 (midpoint), -1 (K_{k+1})
};
/// reachHighest's per-joint coefficients of interval k (start end, far end,
/// middle point; the same for every x_k).
struct ReachJoint {
  double c1 = 0, f3a = 0, f2a = 0, f1a = 0, A1 = 0, B1 = 0;
  double c2 = 0, al = 0, be = 0, f1b = 0, A2 = 0, B2 = 0;
  double cm = 0, am = 0, bm = 0, f1m = 0, f3d = 0, Am = 0, Bm = 0;
  /// The start end's range of x_{k+1} in w = sqrt(x_k), as controllableStage's
  /// bound of it: (p1 w + q1) w + y1lo <= x_{k+1} <= (p1 w + q1) w + y1hi
  /// (p1 = 1 - f3a / c1, q1 = -f2a / c1, the limits A1, B1 in the order the
  /// sign of c1 gives; where c1 = 0: 0, 0, -inf, +inf, the joint's start end
  /// bounds nothing in x_{k+1}).
  double p1 = 0, q1 = 0, y1lo = 0, y1hi = 0;
};
struct StageWorkspace {
  /// controllableStage's per-joint coefficients of interval k (the same in
  /// every chord round): the joints' ReachJoint rows (reach_out or
  /// stage_reach) and f3 at t_{k+1} (the signature's column); the midpoint's
  /// inertia term is (c1 + c2) / 2 there (ReachJoint::cm rounds (f4_k +
  /// f4_{k+1}) / (4 dt) differently).
  const ReachJoint* stage_rows = nullptr;
  const double* stage_f3b = nullptr;
  /// reachHighest's coefficients (scratch).
  std::vector<ReachJoint> reach;
  /// controllableStage's rows where it has no reach_out (scratch).
  std::vector<ReachJoint> stage_reach;
  /// controllableStage's bounds on x_{k+1} as functions of w = sqrt(x_k), one
  /// per condition m: p_m w^2 + q_m w + lo_m <= x_{k+1} <= p_m w^2 + q_m w +
  /// hi_m (hi_m = +inf: none); m = 0 is [L, H], then the start ends, the far
  /// ends and middle points (q = 0), then a neutral pad (0, [-inf, inf]);
  /// sources as YBound::source.
  std::vector<double> bound_p, bound_q, bound_lo, bound_hi;
  std::vector<int> bound_source;
  std::vector<IntervalPair> sets;
  /// controllableStage's last converged chord points / sqrt(top of K_{k+1})
  /// (0 = none): the next stage's first guess.
  double chord_hint_omega = 0.0, chord_hint_nu = 0.0;
  /// The same one stage before (the first guess extrapolates linearly).
  double chord_hint_omega_prev = 0.0, chord_hint_nu_prev = 0.0;
  /// Slope of the far-end chord point's map the last secant step measured
  /// (the next stage's first step).
  double chord_slope_omega = 0.0;
  /// The active structure of the last converged round (controllableStage):
  /// the sources (YBound::source) of the lower / upper bound whose crossing
  /// set the top (pair = false: a single-w set or the box did), of the
  /// largest lower bound there, and whether H clipped x_{k+1}; with the
  /// Jacobian of its chord map (Broyden): the next stage's prediction.
  struct Structure {
    int lower = -1, upper = -1, ymax = -1;
    bool pair = false, clip_H = false, valid = false;
    /// The pair that set the top of the last active-set walk (sources and
    /// indices, -1 = none; any round): the next walk tries its crossing first.
    int walk_lower = -1, walk_upper = -1, walk_lower_at = -1, walk_upper_at = -1;
    double jac[4] = {0, 0, 0, 0};
    bool jac_valid = false;
    double w = 0.0, omega = 0.0;  ///< its top sqrt(x_k) and sqrt(x_{k+1})
    /// The converged tops (w, omega) of the last two stages and their k (-1 =
    /// none): the next prediction extrapolates them.
    int k_last = -1, k_older = -1;
    double w_last = 0.0, omega_last = 0.0, w_older = 0.0, omega_older = 0.0;
  } structure;
  /// The condition whose highest point ended a forward step's walk (the lazy
  /// walk below the top, detail::reachHighestFrom) of interval k: 2 j for
  /// joint j's far end, 2 j + 1 for its middle point (-1 = none), one slot
  /// per parity of k (the look-ahead alternates two intervals); the next
  /// walk of that interval checks it first.
  struct WalkHint {
    int k = -1, condition = -1;
  };
  WalkHint walk_hint[2];
  void reserve(int joints);
};
/// The fixed bend of one interval (Plan::bend) and the x at its middle the
/// viscous term's share is evaluated at (the previous pass's); 0 = none.
struct IntervalBend {
  double beta = 0.0, xm = 0.0;
  /// sqrt(max(xm + beta/4, 0)) - sqrt(xm) (the viscous share per unit f2;
  /// ReachabilityPlanner keeps it per interval), NaN = bendLimits computes it.
  double root_shift = std::numeric_limits<double>::quiet_NaN();
};
/// Interval k's limits for its linear-x currents with bend b, from the
/// limits themselves: start end [A1, B1], far end [A2, B2], middle control
/// point [Am, Bm] (the average of the two). The bend adds c_k b (c = f4 /
/// (2 dt)) to the start current and -c_{k+1} b to the far one, and to the
/// inner Bernstein coefficients of the cubic u(tau) the shares
/// delta_1,2 = b ((c_{k+1} - c_k) + f3_{k,k+1}) / 2 (+ the viscous term's
/// f2_m (sqrt(xm + b/4) - sqrt(xm))): the limits move by minus these.
void bendLimits(const DynamicsSignature& signature, int k, int j, const IntervalBend& b, double& A1,
                double& B1, double& A2, double& B2, double& Am, double& Bm);
/// A ReachJoint's six limits (start end, far end, middle point).
struct ReachLimits {
  double A1 = 0, B1 = 0, A2 = 0, B2 = 0, Am = 0, Bm = 0;
};
/// bendLimits applied to the limits of interval k's row `c` of joint j (the
/// same values, from the row's coefficients and f3 at t_{k+1}).
ReachLimits bentReachLimits(const ReachJoint& c, const DynamicsSignature& signature, int k, int j,
                            const IntervalBend& b);
/// Effective limits of joint j at sample k (PlannerLimits::u_*_path).
inline double uMinAt(const PlannerLimits& limits, int j, int k) {
  return limits.u_min_path.size() == 0 ? limits.u_min(j) : std::max(limits.u_min(j), limits.u_min_path(j, k));
}
inline double uMaxAt(const PlannerLimits& limits, int j, int k) {
  return limits.u_max_path.size() == 0 ? limits.u_max(j) : std::min(limits.u_max(j), limits.u_max_path(j, k));
}
/// Worst margin of interval k's conditions (both ends) for x_k = s,
/// x_{k+1} = y; one joint or all (joint < 0).
double intervalMargin(const DynamicsSignature& signature, const PlannerLimits& limits, int k,
                      double s, double y, int joint = -1, const IntervalBend& bend = {});
/// One backward stage: [lo, hi] = the lowest component of {x_k in [s_lo,
/// s_hi] : some x_{k+1} in [L, H] (H may be infinite) meets interval k}.
/// only_joint >= 0 keeps that joint's conditions only (diagnosis). island:
/// set if a disjoint faster component exists. False if empty. reach_out
/// (joints entries, or null; only_joint < 0): interval k's ReachJoint, as
/// reachCoefficients with the same bend gives it (a by-product: the forward
/// pass reuses the backward pass's coefficients). reach_in (joints entries,
/// or null; only_joint < 0): interval k's ReachJoint without bend
/// (reachCoefficients' or an earlier stage's reach_out), taken instead of
/// the signature's columns (the bend moves its limits; the same values).
bool controllableStage(const DynamicsSignature& signature, const PlannerLimits& limits, int k,
                       double L, double H, double s_lo, double s_hi, StageWorkspace& ws,
                       double& lo, double& hi, int only_joint = -1, bool* island = nullptr,
                       const IntervalBend& bend = {}, ReachJoint* reach_out = nullptr,
                       const ReachJoint* reach_in = nullptr);
/// One forward step: y = the largest x_{k+1} in [L, H] reachable from x_k = s
/// (exact). False (y = the nearest bound) if none is, e.g. by rounding.
bool reachHighest(const DynamicsSignature& signature, const PlannerLimits& limits, int k, double s,
                  double L, double H, StageWorkspace& ws, double& y, double* y_low = nullptr,
                  const IntervalBend& bend = {});
/// ReachJoint of interval k for every joint (out: joints entries).
void reachCoefficients(const DynamicsSignature& signature, const PlannerLimits& limits, int k,
                       ReachJoint* out, const IntervalBend& bend = {});
/// reachHighest with the coefficients of interval k given (reachCoefficients
/// with the same bend).
bool reachHighestFrom(const ReachJoint* coef, const DynamicsSignature& signature,
                      const PlannerLimits& limits, int k, double s, double L, double H,
                      StageWorkspace& ws, double& y, double* y_low = nullptr,
                      const IntervalBend& bend = {});
/// reachHighestFrom with w = sqrt(s) given and wy = sqrt(y) returned: the
/// forward passes carry the root from step to step (one square root fewer
/// on their chain of dependent steps; the same y as reachHighestFrom's).
bool reachHighestFromRoot(const ReachJoint* coef, const DynamicsSignature& signature,
                          const PlannerLimits& limits, int k, double s, double w, double L, double H,
                          StageWorkspace& ws, double& y, double& wy, double* y_low = nullptr,
                          const IntervalBend& bend = {});
/// Stage k may be singular: for some joint at t_k or t_{k+1} the inertia
/// coefficient |f4|/(2 dt) is below |f3|, so a larger x_k can lower the
/// largest reachable x_{k+1} (near rest points with zero acceleration).
bool singularStage(const DynamicsSignature& signature, int k);
/// Some joint at t_k has |f4|/(2 dt) < |f3| (stage k is singular iff sample
/// k or k + 1 is).
bool singularSample(const DynamicsSignature& signature, int k);
/// A non-owning reference to a callable double(double w, double cutoff, bool&
/// exact) (no allocation; the callable must outlive the reference).
class FunctionRef {
 public:
  template <class F, class = std::enable_if_t<!std::is_same_v<std::decay_t<F>, FunctionRef>>>
  FunctionRef(F& f)
      : object_(&f), call_([](void* o, double w, double cutoff, bool& exact) {
          return (*static_cast<F*>(o))(w, cutoff, exact);
        }) {}
  double operator()(double w, double cutoff, bool& exact) const { return call_(object_, w, cutoff, exact); }

 private:
  void* object_;
  double (*call_)(void*, double, double, bool&);
};
/// The minimum of f on [lo, hi] for an f that is piecewise smooth with its
/// minimum at a kink or smooth (ReachabilityPlanner::chooseState's look-ahead
/// cost; f(hi) = f_hi given, f may be +inf). f(w, cutoff, exact) returns f(w)
/// (exact = true) or, where f(w) > cutoff and a cheaper lower bound above the
/// cutoff is known, that bound (exact = false); cutoff = +inf asks for f(w).
/// f at lo + (hi - lo) m / scan, m = scan - 1 .. 0 (only lo if hi - lo <=
/// tol), each with the best value so far as the cutoff; the bounds are then
/// made exact within two points of the best and dropped elsewhere (they
/// cannot be the best, and the steps read no farther). Then, around the best
/// point m so far (the bracket: its two neighbours), each step evaluates one
/// point: the crossing of the secants through the two nearest points on
/// either side (a kink) or the vertex of the parabola through the three best
/// points within two of m (a smooth minimum), whichever model predicts f(m)
/// better without m (the secants; the parabola through m's neighbours and the
/// nearer next point); a golden-section step into the bracket's larger side
/// where the bracket is not half as wide as two steps before; a point 0.45
/// tol beside m, on the larger side, where the model's point is within tol/4
/// of a known one. Stops when the bracket is at most tol wide, when f(m) is
/// within gap |f(m)| of the lower bound a convex f has from those secants
/// extended into the bracket, or after 48 evaluations. Returns the best point,
/// f_best its value; evaluations: the calls of f. On the planner's singular
/// stages 7-12 steps after the scan where 20 golden-section steps left a 100x
/// wider bracket.
double minimizeKinked(FunctionRef f, double lo, double hi, double f_hi, int scan, double tol,
                      double gap, double& f_best, int* evaluations = nullptr);
/// T = sum_k 2 dt / (sqrt(x_k) + sqrt(x_{k+1})) [s]; with bends (samples - 1
/// entries) plus each bent interval's share (header comment, "Duration").
double exactDuration(const Eigen::VectorXd& x, double dt, const Eigen::VectorXd* bend = nullptr);
}  // namespace detail

/// Solver (b) with a reusable, preallocated workspace: repeated solves of the
/// same size do not allocate (except Plan::message on failure).
class ReachabilityPlanner {
 public:
  explicit ReachabilityPlanner(PlannerOptions options = {});
  /// Solves into `plan` (its storage is reused when the sizes match).
  void solve(const DynamicsSignature& signature, const PlannerLimits& limits, Plan& plan);
  Plan solve(const DynamicsSignature& signature, const PlannerLimits& limits);
  /// The passes of solve (header comment), public for tests: each needs the
  /// previous one on the same signature and limits.
  bool sampleBoxes(const DynamicsSignature& signature, const PlannerLimits& limits, Plan& plan);
  bool controllableSets(const DynamicsSignature& signature, const PlannerLimits& limits, Plan& plan);
  void greedyForward(const DynamicsSignature& signature, const PlannerLimits& limits, Plan& plan);
  /// After the forward passes (greedyForward, and bentForward where its plan
  /// is kept), where greedyForward's look-ahead chose x_0 below the top of
  /// K_0: x_0 raised to the highest value in K_0 from which interval 0 (with
  /// its bend) still meets the plan's x_1 (x_1 and everything after it kept,
  /// so the first interval's time falls and nothing else changes). x_0 has
  /// no interval before it; the look-ahead's cost (its intervals with the
  /// greedy continuation) cannot see that stage 1's own look-ahead may keep
  /// x_1 below its highest, which leaves x_0 room. True if x_0 rose.
  bool raiseFirstState(const DynamicsSignature& signature, const PlannerLimits& limits);
  /// The bend pass (header comment, "Bend correction"), after greedyForward
  /// or an earlier bend pass: each interval's bend from states() (false if
  /// there is none to make, N < 4 or x straight everywhere).
  bool estimateBends(const DynamicsSignature& signature);
  /// The bend pass's sets: setLower() / setUpper() must be controllableSets'
  /// (without bends). From kUpstream (2) stages before each sample where
  /// states() ride the top of its set down to the first sample where that
  /// top is the sample's box (from there on the next set cannot raise it),
  /// K_k again with interval k's bend from the bent K_{k+1}, united with the
  /// set without bends where they meet (else that one): every state of these
  /// sets has a successor in the next one, with its bend or, from the unbent
  /// set, without. every_stage: all stages (tests: what the windows skip).
  void bentSets(const DynamicsSignature& signature, const PlannerLimits& limits, bool every_stage = false);
  /// The bend pass's forward pass: greedyForward's steps with each interval's
  /// bend inside bentSets' sets, from K_0's top (or the earlier x_0 where
  /// greedyForward looked ahead below it); where a bent step finds nothing in
  /// K_{k+1}, the unbent one, and that interval's bend is 0 (Plan::
  /// unbent_intervals). No look-ahead: where greedyForward's chose a state
  /// below the highest, the reachable state nearest to that choice. Also
  /// the bent plan's duration (bentDuration: detail::exactDuration's value,
  /// summed as the steps go).
  void bentForward(const DynamicsSignature& signature, const PlannerLimits& limits, Plan& plan);
  /// Each interval's bend (Plan::bend; empty before estimateBends).
  const Eigen::VectorXd& bends() const { return bend_; }
  /// bentForward's plan's duration [s] (exactDuration of states() with bends()).
  double bentDuration() const { return bent_duration_; }
  const Eigen::VectorXd& setLower() const { return x_lo_; }   ///< K_k lower ends
  const Eigen::VectorXd& setUpper() const { return x_hi_; }   ///< K_k upper ends
  const Eigen::VectorXd& states() const { return x_; }        ///< x_k of the forward pass
  /// Sizes the workspace for `signature` (solve does it itself).
  void prepare(const DynamicsSignature& signature);

 private:
  double chooseState(const DynamicsSignature& sig, const PlannerLimits& lim, int i, double lo,
                     double hi, double prev, int& lookahead);
  static void fail(Plan& plan, const DynamicsSignature& sig, PlanStatus status, int k, int joint,
                   const std::string& why);
  void solveOnGrid(const DynamicsSignature& sig, const PlannerLimits& lim, Plan& plan);
  void solveRateLimited(const DynamicsSignature& sig, const PlannerLimits& lim, Plan& plan);
  void solveRateRounds(const DynamicsSignature& sig, const PlannerLimits& lim, Plan& plan);
  // Plan::speed_bound_* and slow_bound_active of states x (x_speed_cap_ of the last sampleBoxes).
  void markSpeedBounds(const Eigen::VectorXd& x, const PlannerLimits& lim, Plan& plan) const;
  Plan rate_candidate_;  // the interior point's plan (PlannerOptions::rate_nlp_iterations_max)
  PlannerOptions options_;
  // PlannerOptions::subdivision > 1: the interpolated problem
  DynamicsSignature fine_sig_;
  PlannerLimits fine_lim_;
  // PlannerOptions::current_rate_max: the tightened problem, x caps
  PlannerLimits rate_lim_;
  Eigen::VectorXd rate_cap_;
  // PlannerOptions::bend_passes: per interval bend and middle x (empty = none)
  Eigen::VectorXd bend_, bend_xm_, bend_root_, bend_prev_, bend_chord_, x_first_;
  double bent_duration_ = 0.0;  // bentForward's T
  // the first pass's K_k (controllableSets without bends), kept for bend passes after the first
  Eigen::VectorXd x_lo_unbent_, x_hi_unbent_;
  detail::IntervalBend bendAt(int k) const {
    return bend_.size() == 0 ? detail::IntervalBend{} : detail::IntervalBend{bend_(k), bend_xm_(k), bend_root_(k)};
  }
  // per sample: K_k, box, speed cap (lambda_min / velocity), forward states
  Eigen::VectorXd x_lo_, x_hi_, x_cap_, x_floor_, x_speed_cap_, x_;
  // per interval and joint (k n + j): reachCoefficients, written by
  // controllableSets, read by greedyForward and chooseState
  std::vector<detail::ReachJoint> reach_rows_;
  // per sample: detail::singularSample (sampleBoxes), read by greedyForward
  std::vector<char> singular_;
  // per sample: greedyForward's look-ahead chose x_k below the highest state
  std::vector<char> below_;
  // chooseState's last reach step from the state it chose (interval k from
  // x_k = from to to; k = -1: none), the next stage's first where its top is
  // that step's start
  struct ReachStep {
    int k = -1;
    double from = 0, to = 0;
  };
  ReachStep next_step_;
  // per stage: bentSets recomputes K_k with the bend
  std::vector<char> window_;
  // per joint: bentForward's limits of the current interval with its bend
  std::vector<detail::ReachLimits> bent_limits_;
  const detail::ReachJoint* reachRow(const DynamicsSignature& sig, int k) const {
    return reach_rows_.data() + static_cast<std::ptrdiff_t>(k) * sig.joints();
  }
  detail::StageWorkspace ws_;
};

/// Solver (b), the default.
Plan planTimeOptimal(const DynamicsSignature& signature, const PlannerLimits& limits,
                     const PlannerOptions& options = {});

/// Solver (a), the paper's grid search (reference; slower, O(N M log M) for M
/// lambda cells).
Plan planGridReference(const DynamicsSignature& signature, const PlannerLimits& limits,
                       const GridSearchOptions& options = {});

}  // namespace undertow
