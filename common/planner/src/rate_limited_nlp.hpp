#pragma once
// The current-rate-limited plan as a nonlinear program (private to the
// planner; ReachabilityPlanner::solve calls it with current_rate_max finite;
// planner.hpp says what it solves).

#include <Eigen/Core>

#include <string>

#include "undertow/planner/planner.hpp"

namespace undertow::detail {

struct RateNlpResult {
  bool ok = false;     ///< converged (solved or solved to an acceptable level)
  int iterations = 0;  ///< interior-point iterations
  std::string message;
  Eigen::VectorXd x;   ///< x_k = 1/lambda_k^2 of the result (grid samples), empty if none
};

/// Minimises T = sum_k 2 dt / (sqrt(x_k) + sqrt(x_{k+1})) over x in [x_floor,
/// x_cap] subject to interval k's three first-order-hold conditions per joint
/// (start end, far end, middle point: planner.hpp, without bends) and
/// |u_j(t_{k+1}) - u_j(t_k)| <= R dtau_k between the sample currents of
/// Plan::u (x' the mean of the two slopes, one-sided at the ends), from
/// x_start (any positive point; the rate-free plan): first by a primal-dual
/// interior point on the banded system (every row couples at most four
/// neighbouring samples, so each iteration factors one banded N x N matrix;
/// it starts from x_start moved strictly inside, towards 1.001 x_floor, and
/// stops at Ipopt's tolerance 1e-9 or its acceptable level 1e-6), then, if
/// that fails (or without banded_first), by Ipopt (MUMPS) from x_start.
/// iterations counts both.
RateNlpResult solveRateLimitedNlp(const DynamicsSignature& signature, const PlannerLimits& limits, double R,
                                  const Eigen::VectorXd& x_floor, const Eigen::VectorXd& x_cap,
                                  const Eigen::VectorXd& x_start, int max_iterations, bool banded_first = true);

}  // namespace undertow::detail
