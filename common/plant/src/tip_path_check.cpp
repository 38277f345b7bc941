#include "undertow/plant/tip_path_check.hpp"

#include <sstream>

namespace undertow::plant {

TipPathCheck checkTipFollowsPath(const UnderwaterArmPlant& plant, const Eigen::MatrixXd& q, const Eigen::MatrixXd& p,
                                 double dt, double tolerance_m) {
  if (q.rows() != plant.joints() || p.rows() != 3 || q.cols() != p.cols() || q.cols() == 0) {
    std::ostringstream os;
    os << "checkTipFollowsPath: the plant (MJCF '" << plant.parameters().mjcf_path << "') has " << plant.joints()
       << " joints; the campaign path has " << q.rows() << " joint rows, " << q.cols() << " samples and " << p.cols()
       << " points";
    throw std::invalid_argument(os.str());
  }
  TipPathCheck out;
  Eigen::Vector3d worst_tip = Eigen::Vector3d::Zero();
  for (Eigen::Index k = 0; k < q.cols(); ++k) {
    const Eigen::Vector3d tip = plant.tipPositionAt(q.col(k));
    const double d = (tip - p.col(k)).norm();
    if (d > out.max_deviation_m || k == 0) {
      out.max_deviation_m = d;
      out.worst_sample = static_cast<int>(k);
      worst_tip = tip;
    }
  }
  if (!(out.max_deviation_m <= tolerance_m)) {
    const auto& params = plant.parameters();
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
  return out;
}

}  // namespace undertow::plant
