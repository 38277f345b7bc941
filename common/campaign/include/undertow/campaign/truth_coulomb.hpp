#pragma once
// The one term of a simulated plant's inverse dynamics not of the form (S),
// as the truth model hands it to the campaign (comparison only).

#include <Eigen/Core>

namespace undertow::campaign {

/// The truth model's smooth Coulomb friction as a current, amplitude [A] and
/// smoothing [rad/s] per joint (plant::coulombCurrentTerm): a signature
/// carries it in f1 at the base motion's speed, Fc tanh(q1'/eps); along a
/// motion at a = 1/lambda the plant needs Fc tanh(a q1'/eps). Empty: none.
struct TruthCoulomb {
  Eigen::VectorXd amplitude_A;
  Eigen::VectorXd smoothing_rad_s;
};

}  // namespace undertow::campaign
