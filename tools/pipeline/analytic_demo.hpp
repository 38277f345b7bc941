#pragma once
// `undertow_pipeline analytic`: the core maths on the analytic reference arm
// (docs/maths.md sections 1-5). Path (16) -> IK -> model signature -> both planners.

#include <ostream>

namespace undertow::tools {

struct AnalyticDemoOptions {
  double torque_limit_fraction = 1.0 / 0.7;  ///< limit = this x the base motion's peak |tau| per joint
  double dt = 0.0025;                        ///< base grid step [s] (the paper's)
};

/// Runs the demo and prints its table; returns a process exit code.
int runAnalyticDemo(const AnalyticDemoOptions& options, std::ostream& out);

}  // namespace undertow::tools
