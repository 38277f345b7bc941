#include "undertow/plant/tip_path_check.hpp"

#include <sstream>

#include <Eigen/Geometry>

namespace undertow::plant {

TipPathCheck checkTipFollowsPath(const UnderwaterArmPlant& plant, const Eigen::MatrixXd& q, const Eigen::MatrixXd& p,
                                 double dt, double tolerance_m) {
  return checkTipFollowsPath(plant, q, p, {}, dt, tolerance_m);
}

TipPathCheck checkTipFollowsPath(const UnderwaterArmPlant& plant, const Eigen::MatrixXd& q, const Eigen::MatrixXd& p,
                                 const std::vector<Eigen::Matrix3d>& orientations, double dt, double tolerance_m,
                                 double tolerance_rad) {
  const bool with_r = !orientations.empty();
  if (q.rows() != plant.joints() || p.rows() != 3 || q.cols() != p.cols() || q.cols() == 0 ||
      (with_r && static_cast<Eigen::Index>(orientations.size()) != q.cols())) {
    std::ostringstream os;
    os << "checkTipFollowsPath: the plant (MJCF '" << plant.parameters().mjcf_path << "') has " << plant.joints()
       << " joints; the campaign path has " << q.rows() << " joint rows, " << q.cols() << " samples, " << p.cols()
       << " points and " << orientations.size() << " orientations";
    throw std::invalid_argument(os.str());
  }
  TipPathCheck out;
  out.orientation_checked = with_r;
  Eigen::Vector3d worst_tip = Eigen::Vector3d::Zero();
  Eigen::AngleAxisd worst_turn(0.0, Eigen::Vector3d::UnitX());
  for (Eigen::Index k = 0; k < q.cols(); ++k) {
    const Eigen::Isometry3d tip = plant.tipPoseAt(q.col(k));
    const double d = (tip.translation() - p.col(k)).norm();
    if (d > out.max_deviation_m || k == 0) {
      out.max_deviation_m = d;
      out.worst_sample = static_cast<int>(k);
      worst_tip = tip.translation();
    }
    if (!with_r) continue;
    const Eigen::AngleAxisd turn(Eigen::Matrix3d(orientations[static_cast<std::size_t>(k)] * tip.linear().transpose()));
    if (turn.angle() > out.max_orientation_deviation_rad || k == 0) {
      out.max_orientation_deviation_rad = turn.angle();
      out.worst_orientation_sample = static_cast<int>(k);
      worst_turn = turn;
    }
  }
  const auto& params = plant.parameters();
  if (!(out.max_deviation_m <= tolerance_m)) {
    const Eigen::Vector3d want = p.col(out.worst_sample);
    std::ostringstream os;
    os.precision(6);
    os << "arm model mismatch: the simulated tip (MJCF '" << params.mjcf_path << "', base_position_m ["
       << params.base_position.x() << ", " << params.base_position.y() << ", " << params.base_position.z()
       << "]) leaves the campaign path by " << out.max_deviation_m << " m (> " << tolerance_m << " m) at sample "
       << out.worst_sample << " (t = " << dt * out.worst_sample << " s): tip (" << worst_tip.x() << ", "
       << worst_tip.y() << ", " << worst_tip.z() << ") m, path (" << want.x() << ", " << want.y() << ", " << want.z()
       << ") m. The campaign's arm kinematics and the plant's model describe different arms.";
    throw ArmModelMismatch(os.str(), out.worst_sample, out.max_deviation_m);
  }
  if (with_r && !(out.max_orientation_deviation_rad <= tolerance_rad)) {
    const Eigen::Vector3d& u = worst_turn.axis();
    std::ostringstream os;
    os.precision(6);
    os << "arm model mismatch: the simulated tip's orientation (MJCF '" << params.mjcf_path << "', tip_site '"
       << params.tip_site << "') differs from the campaign path's by " << out.max_orientation_deviation_rad
       << " rad (> " << tolerance_rad << " rad) at sample " << out.worst_orientation_sample
       << " (t = " << dt * out.worst_orientation_sample << " s): a turn about the world axis (" << u.x() << ", "
       << u.y() << ", " << u.z() << ") brings the tip onto the path (its position is on the path to "
       << out.max_deviation_m
       << " m). The campaign's arm kinematics and the plant's model describe different arms (a joint axis or the "
          "tip site's orientation).";
    throw ArmModelMismatch(os.str(), out.worst_orientation_sample, out.max_orientation_deviation_rad, true);
  }
  return out;
}

}  // namespace undertow::plant
