#pragma once
// The planner benchmark's problem, shared by bench_planner and the toppra
// comparison (tools/toppra_compare): a quintic rest-to-rest move of the 3
// joints of the math library's analytic reference arm, q from (-0.9, 0.2, 0.6)
// by (0.6, 0.8, -0.5) rad over T1 = 1.8 s, sampled at N points (dt = T1 /
// (N - 1)), its model signature, and symmetric per-joint limits |f1|max + 2
// (pattern units). Needs undertow::planner and undertow::math.

#include <algorithm>

#include "undertow/math/reference_arm_dynamics.hpp"
#include "undertow/planner/planner.hpp"

#include "paper_problem.hpp"

namespace undertow::test {

inline PlanningProblem quinticPlanningProblem(int N) {
  BaseGrid g;
  g.samples = N;
  g.dt = 1.8 / (N - 1);
  JointPath path;
  path.grid = g;
  path.q.resize(3, N);
  path.qd.resize(3, N);
  path.qdd.resize(3, N);
  const Eigen::Vector3d q0(-0.9, 0.2, 0.6), dq(0.6, 0.8, -0.5);
  const double T = g.duration();
  for (int k = 0; k < N; ++k) {  // quintic rest-to-rest joint move
    const double tau = std::min(1.0, g.time(k) / T);
    const double s = tau * tau * tau * (10 - 15 * tau + 6 * tau * tau);
    const double sd = 30 * tau * tau * (1 - tau) * (1 - tau) / T;
    const double sdd = 60 * tau * (1 - tau) * (1 - 2 * tau) / (T * T);
    path.q.col(k) = q0 + dq * s;
    path.qd.col(k) = dq * sd;
    path.qdd.col(k) = dq * sdd;
  }
  PlanningProblem p;
  p.signature = signatureFromModel(ReferenceArmDynamics(), path);
  p.limits.u_max = (p.signature.f1.cwiseAbs().rowwise().maxCoeff().array() + 2.0).matrix();
  p.limits.u_min = -p.limits.u_max;
  return p;
}

}  // namespace undertow::test
