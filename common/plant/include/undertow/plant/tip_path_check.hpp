#pragma once
// Start-up check that the simulated arm is the arm the campaign plans for: the
// plant's tip (MuJoCo kinematics of the MJCF with the plant YAML's base
// position) at each base-grid configuration q_k of the campaign's base path
// must lie on the campaign's Cartesian path point p_k,
//     max_k |tip_mujoco(q_k) - p_k| <= tolerance_m      (default 1e-6 m),
// and, for a position + orientation path (pose_line), carry its orientation R_k:
//     max_k |log(R_k R_tip(q_k)^T)| <= tolerance_rad    (default 1e-6 rad),
// the rotation angle between the tip site's frame (MuJoCo site_xmat) and the
// path's. A model whose geometry differs from the campaign's kinematics (a
// flipped joint axis, a shifted base, another link length, a tip site turned
// another way) would otherwise run "ok" with the tip off the path; this makes
// it a named error before the first trial. Some errors only show in the
// orientation: a flipped roll axis of a wrist whose tip lies on that axis turns
// the tool the other way about the same point.

#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "undertow/plant/underwater_arm_plant.hpp"

namespace undertow::plant {

/// The plant's tip leaves the campaign path (position or orientation) by more
/// than the tolerance.
class ArmModelMismatch : public std::runtime_error {
 public:
  ArmModelMismatch(const std::string& message, int sample, double deviation, bool orientation = false)
      : std::runtime_error(message), sample_(sample), deviation_(deviation), orientation_(orientation) {}
  int sample() const { return sample_; }  ///< worst base-grid sample
  /// True when the orientation failed (the position was within its tolerance).
  bool orientation() const { return orientation_; }
  double deviationM() const { return orientation_ ? 0.0 : deviation_; }    ///< its |tip - p| [m] (position)
  double deviationRad() const { return orientation_ ? deviation_ : 0.0; }  ///< its rotation angle [rad] (orientation)

 private:
  int sample_;
  double deviation_;
  bool orientation_;
};

struct TipPathCheck {
  double max_deviation_m = 0.0;  ///< max_k |tip(q_k) - p_k| [m]
  int worst_sample = 0;
  bool orientation_checked = false;            ///< orientations were given (a pose path)
  double max_orientation_deviation_rad = 0.0;  ///< max_k |log(R_k R_tip^T)| [rad]; 0 unless checked
  int worst_orientation_sample = 0;
};

/// q: joints x samples [rad] (campaign joint order = plant YAML joint order);
/// p: 3 x samples [m, world]; dt: base-grid step [s] (only for the message).
/// Throws ArmModelMismatch naming the MJCF, the plant YAML's base position, the
/// worst sample, its time, the plant tip and the path point; throws
/// std::invalid_argument for size mismatches (including a joint count that
/// differs from the plant's, itself a mismatch of the two descriptions).
TipPathCheck checkTipFollowsPath(const UnderwaterArmPlant& plant, const Eigen::MatrixXd& q, const Eigen::MatrixXd& p,
                                 double dt, double tolerance_m = 1e-6);

/// The same with the path's orientations R_k (world frame, one per sample;
/// empty = a position path, nothing more is checked). The position is checked
/// first; an orientation mismatch throws ArmModelMismatch (orientation() true)
/// naming the MJCF, its tip site (plant YAML `tip_site`), the worst sample, its
/// time, the angle and the world axis of the rotation that would turn the
/// simulated tip onto the path.
TipPathCheck checkTipFollowsPath(const UnderwaterArmPlant& plant, const Eigen::MatrixXd& q, const Eigen::MatrixXd& p,
                                 const std::vector<Eigen::Matrix3d>& orientations, double dt,
                                 double tolerance_m = 1e-6, double tolerance_rad = 1e-6);

}  // namespace undertow::plant
