#pragma once
// Start-up check that the simulated arm is the arm the campaign plans for: the
// plant's tip (MuJoCo kinematics of the MJCF with the plant YAML's base
// position) at each base-grid configuration q_k of the campaign's base path
// must lie on the campaign's Cartesian path point p_k:
//     max_k |tip_mujoco(q_k) - p_k| <= tolerance   (default 1e-6 m).
// A model whose geometry differs from the campaign's kinematics (a flipped
// joint axis, a shifted base, another link length) would otherwise run "ok"
// with the tip off the path; this makes it a named error before the first trial.

#include <stdexcept>
#include <string>

#include <Eigen/Core>

#include "undertow/plant/underwater_arm_plant.hpp"

namespace undertow::plant {

/// The plant's tip leaves the campaign path by more than the tolerance.
class ArmModelMismatch : public std::runtime_error {
 public:
  ArmModelMismatch(const std::string& message, int sample, double deviation_m)
      : std::runtime_error(message), sample_(sample), deviation_m_(deviation_m) {}
  int sample() const { return sample_; }            ///< worst base-grid sample
  double deviationM() const { return deviation_m_; }  ///< its |tip - p| [m]

 private:
  int sample_;
  double deviation_m_;
};

struct TipPathCheck {
  double max_deviation_m = 0.0;  ///< max_k |tip(q_k) - p_k| [m]
  int worst_sample = 0;
};

/// q: joints x samples [rad] (campaign joint order = plant YAML joint order);
/// p: 3 x samples [m, world]; dt: base-grid step [s] (only for the message).
/// Throws ArmModelMismatch naming the MJCF, the plant YAML's base position, the
/// worst sample, its time, the plant tip and the path point; throws
/// std::invalid_argument for size mismatches (including a joint count that
/// differs from the plant's, itself a mismatch of the two descriptions).
TipPathCheck checkTipFollowsPath(const UnderwaterArmPlant& plant, const Eigen::MatrixXd& q, const Eigen::MatrixXd& p,
                                 double dt, double tolerance_m = 1e-6);

}  // namespace undertow::plant
