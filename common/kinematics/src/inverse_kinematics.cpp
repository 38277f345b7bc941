#include "undertow/kinematics/inverse_kinematics.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

#include <Eigen/Dense>
#include <Eigen/SVD>

namespace undertow::kinematics {

ChainIk::ChainIk(SerialChain chain, IkOptions options)
    : chain_(std::move(chain)), options_(std::move(options)), lower_(chain_.lowerLimits()), upper_(chain_.upperLimits()) {
  const int n = chain_.joints();
  const IkOptions& o = options_;
  if (!(o.damping >= 0.0) || !(o.tolerance > 0.0) || !(o.null_tolerance > 0.0) || o.max_iterations < 1 ||
      !(o.max_step > 0.0) || !(o.posture_gain > 0.0 && o.posture_gain <= 1.0) || !(o.orientation_scale > 0.0)) {
    throw std::invalid_argument(
        "ChainIk: options need damping >= 0, tolerance > 0, null_tolerance > 0, max_iterations >= 1, "
        "max_step > 0, posture_gain in (0, 1], orientation_scale > 0");
  }
  if (taskDimensions() > n) {
    throw std::invalid_argument("ChainIk: a " + std::to_string(taskDimensions()) + "-dimensional task needs at least " +
                                std::to_string(taskDimensions()) + " joints, chain '" + chain_.name() + "' has " +
                                std::to_string(n));
  }
  if (o.posture.size() == 0) {
    posture_ = Eigen::VectorXd::Zero(n);
    for (int i = 0; i < n; ++i) {
      if (std::isfinite(lower_[i]) && std::isfinite(upper_[i])) posture_[i] = 0.5 * (lower_[i] + upper_[i]);
    }
  } else if (o.posture.size() != n || !o.posture.allFinite()) {
    throw std::invalid_argument("ChainIk: posture needs " + std::to_string(n) + " finite entries");
  } else {
    posture_ = o.posture;
  }
}

IkResult ChainIk::solve(const Eigen::Vector3d& target, const Eigen::VectorXd& q_initial) const {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.translation() = target;
  return solve(t, q_initial);
}

IkResult ChainIk::solve(const Eigen::Isometry3d& target, const Eigen::VectorXd& q_initial) const {
  const int n = chain_.joints();
  const int m = taskDimensions();
  if (q_initial.size() != n || !q_initial.allFinite() || !target.matrix().allFinite()) {
    throw std::invalid_argument("ChainIk::solve: needs a finite target and " + std::to_string(n) + " finite joint values");
  }
  const bool pose = options_.task == IkTask::Pose;
  const double s = options_.orientation_scale;
  const double mu2 = options_.damping * options_.damping;
  IkResult r;
  r.q = q_initial.cwiseMax(lower_).cwiseMin(upper_);
  auto error = [&](const Eigen::VectorXd& q, Eigen::VectorXd& e) {
    const Eigen::Isometry3d t = chain_.tipPose(q);
    e.resize(m);
    e.head<3>() = target.translation() - t.translation();
    if (pose) e.tail<3>() = s * orientationError(target.linear(), t.linear());
    r.position_error = e.head<3>().norm();
    r.orientation_error = pose ? e.tail<3>().norm() / s : 0.0;
  };
  Eigen::VectorXd e;
  error(r.q, e);
  for (r.iterations = 0; r.iterations < options_.max_iterations; ++r.iterations) {
    SerialChain::Matrix6X j6 = chain_.jacobian(r.q);
    Eigen::MatrixXd j = j6.topRows(m);
    if (pose) j.bottomRows(3) *= s;
    std::vector<bool> locked(static_cast<std::size_t>(n), false);
    Eigen::VectorXd dq, null_step;
    for (int pass = 0; pass <= n; ++pass) {
      Eigen::MatrixXd jf = j;
      for (int i = 0; i < n; ++i) {
        if (locked[static_cast<std::size_t>(i)]) jf.col(i).setZero();
      }
      Eigen::MatrixXd a = jf * jf.transpose();
      a.diagonal().array() += mu2;
      dq = jf.transpose() * a.ldlt().solve(e);
      Eigen::JacobiSVD<Eigen::MatrixXd> svd(jf, Eigen::ComputeFullV);
      const auto& sv = svd.singularValues();
      Eigen::Index rank = 0;
      while (rank < sv.size() && sv[rank] > 1e-9 * std::max(1.0, sv[0])) ++rank;
      const Eigen::MatrixXd vr = svd.matrixV().leftCols(rank);
      Eigen::MatrixXd nproj = Eigen::MatrixXd::Identity(n, n) - vr * vr.transpose();
      for (int i = 0; i < n; ++i) {
        if (locked[static_cast<std::size_t>(i)]) {
          nproj.row(i).setZero();
          nproj.col(i).setZero();
        }
      }
      null_step = nproj * (options_.posture_gain * (posture_ - r.q));
      dq += null_step;
      bool changed = false;
      for (int i = 0; i < n; ++i) {
        const auto k = static_cast<std::size_t>(i);
        if (locked[k]) continue;
        if ((r.q[i] + dq[i] < lower_[i] && dq[i] < 0.0) || (r.q[i] + dq[i] > upper_[i] && dq[i] > 0.0)) {
          if (r.q[i] <= lower_[i] || r.q[i] >= upper_[i]) {
            locked[k] = true;
            changed = true;
          }
        }
      }
      if (!changed) break;
    }
    if (e.norm() <= options_.tolerance && null_step.norm() <= options_.null_tolerance) break;
    const double norm = dq.norm();
    if (norm > options_.max_step) dq *= options_.max_step / norm;
    r.q = (r.q + dq).cwiseMax(lower_).cwiseMin(upper_);
    error(r.q, e);
  }
  r.converged = e.norm() <= options_.tolerance;
  return r;
}

TrackedPath trackPath(const ChainIk& ik, const std::vector<Eigen::Isometry3d>& targets, const Eigen::VectorXd& q_start,
                      double max_joint_step) {
  TrackedPath out;
  const int n = ik.chain().joints();
  out.q.resize(n, static_cast<Eigen::Index>(targets.size()));
  Eigen::VectorXd q = q_start;
  for (std::size_t k = 0; k < targets.size(); ++k) {
    const IkResult r = ik.solve(targets[k], q);
    const Eigen::Vector3d p = targets[k].translation();
    auto fail = [&](const std::string& why) {
      std::ostringstream os;
      os << "trackPath: chain '" << ik.chain().name() << "' sample " << k << " target (" << p.x() << ", " << p.y()
         << ", " << p.z() << ") m: " << why;
      throw std::domain_error(os.str());
    };
    if (!r.converged) {
      fail("IK did not converge (position error " + std::to_string(r.position_error) + " m, orientation error " +
           std::to_string(r.orientation_error) + " rad after " + std::to_string(r.iterations) + " iterations)");
    }
    const double step = k == 0 ? 0.0 : (r.q - q).cwiseAbs().maxCoeff();
    if (step > max_joint_step) {
      fail("a joint moves " + std::to_string(step) + " rad from the previous sample (more than " +
           std::to_string(max_joint_step) + " rad: branch switch or singularity)");
    }
    out.max_joint_step = std::max(out.max_joint_step, step);
    out.max_position_error = std::max(out.max_position_error, r.position_error);
    out.max_orientation_error = std::max(out.max_orientation_error, r.orientation_error);
    out.q.col(static_cast<Eigen::Index>(k)) = r.q;
    q = r.q;
  }
  return out;
}

}  // namespace undertow::kinematics
