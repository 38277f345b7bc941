#pragma once
// The truth a campaign on the analytic reference arm (gateway.backend:
// analytic) is checked against: the arm's own closed-form inverse dynamics
// (analytic_backend.hpp), its smooth Coulomb term handed over for the T*
// plan's speed (applyTruth). Header only: a caller links
// undertow::analytic_backend (as the backend it runs does).

#include <Eigen/Core>

#include "undertow/campaign/campaign.hpp"
#include "undertow/gateway/analytic_backend.hpp"

namespace undertow::campaign {

inline TruthModel analyticTruthModel(const gateway::AnalyticBackendOptions& arm) {
  TruthModel truth;
  truth.signature = [arm](const JointPath& base) {
    return TruthSignature{gateway::analyticArmSignature(arm, base),
                          {arm.arm.coulomb.cwiseQuotient(arm.current_to_torque),
                           Eigen::VectorXd::Constant(arm.current_to_torque.size(), arm.coulomb_smoothing_rad_s)}};
  };
  truth.current = [arm](const MotionReference& ref) { return gateway::analyticArmCurrent(arm, ref.q, ref.qd, ref.qdd); };
  return truth;
}

}  // namespace undertow::campaign
