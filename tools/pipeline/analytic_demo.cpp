#include "analytic_demo.hpp"

#include <cmath>
#include <iomanip>

#include "undertow/math/cartesian_path.hpp"
#include "undertow/math/reference_arm_dynamics.hpp"
#include "undertow/planner/planner.hpp"

namespace undertow::tools {

int runAnalyticDemo(const AnalyticDemoOptions& options, std::ostream& out) {
  const ReferenceArmDynamics model;
  const PaperPath path;
  const JointPath base = sampleJointPath(path, model.arm(), paperGrid(options.dt, path.duration()));
  const DynamicsSignature signature = signatureFromModel(model, base);

  // Torque of the base motion itself (lambda = 1): f1 + f2 + f3.
  const Eigen::MatrixXd tau_base = signature.f1 + signature.f2 + signature.f3;
  const Eigen::VectorXd peak = tau_base.cwiseAbs().rowwise().maxCoeff();

  PlannerLimits limits;
  limits.u_max = peak * options.torque_limit_fraction;
  limits.u_min = -limits.u_max;

  const Plan fast = planTimeOptimal(signature, limits);
  const Plan grid = planGridReference(signature, limits);

  out << std::fixed << std::setprecision(4);
  out << "undertow core pipeline: paper path (16), analytic reference arm (Table I masses, water)\n";
  out << "  base grid: " << base.grid.samples << " samples, dt = " << base.grid.dt << " s\n";
  out << "  torque limits [N m]: ";
  for (int j = 0; j < limits.u_max.size(); ++j) out << (j ? ", " : "") << "+/-" << limits.u_max(j);
  out << "  (base motion peaks at " << std::setprecision(0) << 100.0 / options.torque_limit_fraction
      << "% of them)\n" << std::setprecision(4);
  out << "  T_base                            " << base.grid.duration() << " s\n";
  const auto row = [&](const char* name, const Plan& p) {
    out << "  " << std::left << std::setw(34) << name << std::right;
    if (p.status != PlanStatus::Optimal) {
      out << toString(p.status) << ": " << p.message << "\n";
      return;
    }
    out << p.duration_s << " s   solve " << std::setprecision(3) << p.solve_time_ms << " ms   worst margin "
        << std::setprecision(4) << p.worst_margin << " N m (fine grid " << p.worst_margin_fine
        << ")   binding joint " << p.binding_joint + 1 << "\n";
  };
  row("T_opt reachability (default)", fast);
  row("T_opt grid search (paper)", grid);
  out << "  ratio T_opt/T_base                " << fast.duration_s / base.grid.duration() << "\n";
  out << "  (margins: distance to the nearest limit at the plan's samples; 'fine grid' re-evaluates (11)\n"
         "   on an 8x finer grid with the plan's own interval model, x linear plus its bend, see planner.hpp)\n";
  return fast.status == PlanStatus::Optimal ? 0 : 1;
}

}  // namespace undertow::tools
