#pragma once
// The paper path on the math library's analytic reference arm as a planning
// problem, shared by planner_test, campaign_test and bench_planner: the model
// signature at base step dt and per-joint limits of 0.8 x the peak of
// |f1 + f2 + f3| (the base motion's own current), at least the largest |f1|
// + 0.2 (pattern units, N m), symmetric. Needs undertow::planner and
// undertow::math.

#include "undertow/math/cartesian_path.hpp"
#include "undertow/math/reference_arm_dynamics.hpp"
#include "undertow/planner/planner.hpp"

namespace undertow::test {

struct PlanningProblem {
  DynamicsSignature signature;
  PlannerLimits limits;
};

inline PlanningProblem paperPlanningProblem(double dt) {
  const ReferenceArmDynamics model;
  const PaperPath path;
  PlanningProblem p;
  p.signature = signatureFromModel(model, sampleJointPath(path, model.arm(), paperGrid(dt, path.duration())));
  const DynamicsSignature& sig = p.signature;
  p.limits.u_max = (0.8 * (sig.f1 + sig.f2 + sig.f3).cwiseAbs().rowwise().maxCoeff())
                       .cwiseMax((sig.f1.cwiseAbs().rowwise().maxCoeff().array() + 0.2).matrix());
  p.limits.u_min = -p.limits.u_max;
  return p;
}

}  // namespace undertow::test
