#include "undertow/kinematics/chain_paths.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

#include <Eigen/Dense>
#include <Eigen/SVD>

namespace undertow::kinematics {
namespace {

void checkGrid(const BaseGrid& grid, double duration, const char* who) {
  if (grid.samples < 2 || !(grid.dt > 0.0) || !std::isfinite(grid.dt)) {
    throw std::invalid_argument(std::string(who) + ": grid needs samples >= 2 and a finite dt > 0");
  }
  if (std::abs(grid.duration() - duration) > 1e-9) {
    std::ostringstream os;
    os << who << ": grid spans " << grid.duration() << " s but the path lasts " << duration << " s";
    throw std::invalid_argument(os.str());
  }
}

struct PositionTarget {
  const CartesianPath& path;
  Eigen::Isometry3d operator()(double t) const {
    Eigen::Isometry3d x = Eigen::Isometry3d::Identity();
    x.translation() = path.position(t);
    return x;
  }
};
struct PositionRates {
  const CartesianPath& path;
  void operator()(double t, Eigen::VectorXd& v, Eigen::VectorXd& a) const {
    v = path.velocity(t);
    a = path.acceleration(t);
  }
};
struct PoseTarget {
  const PosePath& path;
  Eigen::Isometry3d operator()(double t) const { return path.pose(t); }
};
struct PoseRates {
  const PosePath& path;
  void operator()(double t, Eigen::VectorXd& v, Eigen::VectorXd& a) const {
    v = path.velocity(t);
    a = path.acceleration(t);
  }
};

// Redundant chains (n > m): qd, qdd from the Lagrange system of the header.
template <typename Fail>
void redundantRates(const SerialChain& chain, const ChainIk& ik, const Eigen::VectorXd& q, const Eigen::MatrixXd& j,
                    const Eigen::VectorXd& v, const Eigen::VectorXd& a, const Fail& fail, Eigen::VectorXd& qd,
                    Eigen::VectorXd& qdd) {
  const int n = chain.joints();
  const auto m = static_cast<int>(j.rows());
  const Eigen::VectorXd lower = chain.lowerLimits(), upper = chain.upperLimits();
  for (int i = 0; i < n; ++i) {
    if (!(q[i] > lower[i] && q[i] < upper[i])) {
      fail("joint " + std::to_string(i + 1) + " '" + chain.jointList()[static_cast<std::size_t>(i)].name +
           "' is at its limit (the posture solution needs the joints strictly inside their ranges)");
    }
  }
  const Eigen::VectorXd dev = q - ik.posture();
  const Eigen::VectorXd mu = (j * j.transpose()).ldlt().solve(j * dev);
  if ((dev - j.transpose() * mu).norm() > 1e-8 * std::max(1.0, dev.norm())) {
    fail("the posture criterion is not stationary on the self-motion manifold");
  }
  Eigen::MatrixXd k_mat = Eigen::MatrixXd::Zero(n + m, n + m);
  k_mat.topLeftCorner(m, n) = j;
  k_mat.bottomLeftCorner(n, n) = Eigen::MatrixXd::Identity(n, n) - jacobianTransposeDerivative(chain, q, mu, m);
  k_mat.bottomRightCorner(n, m) = -j.transpose();
  const Eigen::FullPivLU<Eigen::MatrixXd> lu(k_mat);
  if (!lu.isInvertible() || lu.rcond() < 1e-12) fail("the posture is not a strict minimum on the self-motion manifold");
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n + m);
  rhs.head(m) = v;
  const Eigen::VectorXd s1 = lu.solve(rhs);
  qd = s1.head(n);
  const Eigen::VectorXd mud = s1.tail(m);
  const double h = 1e-5;
  const Eigen::VectorXd dadq = (jacobianTransposeDerivative(chain, q + h * qd, mu, m) * qd -
                                jacobianTransposeDerivative(chain, q - h * qd, mu, m) * qd) / (2.0 * h);
  rhs.head(m) = a - chain.jacobianDotTimesVelocity(q, qd).topRows(m);
  rhs.tail(n) = dadq + 2.0 * jacobianTransposeDerivative(chain, q, mud, m) * qd;
  qdd = lu.solve(rhs).head(n);
}

// Shared by the position and pose variants: IK per sample (warm-started),
// then exact rates (J^-1 for a square task, the Lagrange system otherwise).
template <typename TargetFn, typename RateFn>
JointPath sampleAlongPath(const SerialChain& chain, BaseGrid grid, const Eigen::VectorXd& q_start,
                          const IkOptions& options, double duration, TargetFn target_at, RateFn rates_at) {
  const ChainIk ik(chain, options);
  const int n = chain.joints();
  const int m = ik.taskDimensions();
  JointPath jp;
  jp.grid = grid;
  jp.q.resize(n, grid.samples);
  jp.qd.resize(n, grid.samples);
  jp.qdd.resize(n, grid.samples);
  Eigen::VectorXd q = q_start;
  for (int k = 0; k < grid.samples; ++k) {
    const double t = std::min(grid.time(k), duration);
    auto fail = [&](const std::string& why) {
      std::ostringstream os;
      os << "sampleJointPath: chain '" << chain.name() << "' at t = " << t << " s: " << why;
      throw std::domain_error(os.str());
    };
    const IkResult r = ik.solve(target_at(t), q);
    if (!r.converged) {
      fail("IK did not converge (position error " + std::to_string(r.position_error) + " m, orientation error " +
           std::to_string(r.orientation_error) + " rad)");
    }
    if (k > 0 && (r.q - q).cwiseAbs().maxCoeff() > 0.2) fail("a joint jumps by more than 0.2 rad between samples");
    q = r.q;
    const Eigen::MatrixXd j = chain.jacobian(q).topRows(m);
    const Eigen::JacobiSVD<Eigen::MatrixXd> svd(j);
    const auto& sv = svd.singularValues();
    if (sv[sv.size() - 1] < 1e-6 * sv[0]) fail("the Jacobian is near-singular");
    Eigen::VectorXd v, a, qd, qdd;
    rates_at(t, v, a);
    if (n == m) {
      const Eigen::PartialPivLU<Eigen::MatrixXd> lu(j);
      qd = lu.solve(v);
      qdd = lu.solve(a - chain.jacobianDotTimesVelocity(q, qd).topRows(m));
    } else {
      redundantRates(chain, ik, q, j, v, a, fail, qd, qdd);
    }
    jp.q.col(k) = q;
    jp.qd.col(k) = qd;
    jp.qdd.col(k) = qdd;
  }
  return jp;
}

}  // namespace

Eigen::MatrixXd jacobianTransposeDerivative(const SerialChain& chain, const Eigen::VectorXd& q, const Eigen::VectorXd& mu,
                                            int task_rows) {
  if ((task_rows != 3 && task_rows != 6) || mu.size() != task_rows) {
    throw std::invalid_argument("jacobianTransposeDerivative: task_rows must be 3 or 6 and mu that long");
  }
  const ChainFrames f = chain.frames(q);
  const int n = chain.joints();
  const Eigen::Vector3d p = f.tip.translation();
  const Eigen::Vector3d mv = mu.head<3>();
  Eigen::MatrixXd out(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const auto lo = static_cast<std::size_t>(std::min(i, j)), hi = static_cast<std::size_t>(std::max(i, j));
      double value = mv.dot(f.axis[lo].cross(f.axis[hi].cross(p - f.origin[hi])));
      if (task_rows == 6 && j < i) {
        value += mu.tail<3>().dot(f.axis[static_cast<std::size_t>(j)].cross(f.axis[static_cast<std::size_t>(i)]));
      }
      out(i, j) = value;
    }
  }
  return out;
}


// ---------------------------------------------------------------- LinePosePath

LinePosePath::LinePosePath(const Eigen::Isometry3d& from, const Eigen::Isometry3d& to, double duration)
    : from_(from), duration_(duration) {
  if (!(std::isfinite(duration) && duration > 0.0) || !from.matrix().allFinite() || !to.matrix().allFinite()) {
    throw std::invalid_argument("LinePosePath: needs finite poses and a finite duration > 0");
  }
  dp_ = to.translation() - from.translation();
  const Eigen::AngleAxisd aa(from.linear().transpose() * to.linear());
  angle_ = aa.angle();
  if (angle_ > M_PI - 1e-9) throw std::invalid_argument("LinePosePath: a rotation of pi has no unique axis");
  axis_local_ = angle_ > 0.0 ? aa.axis() : Eigen::Vector3d::UnitZ();
  axis_world_ = from.linear() * axis_local_;
}

void LinePosePath::check(double t) const {
  if (!(t >= -1e-12 && t <= duration_ + 1e-12)) {
    std::ostringstream os;
    os << "LinePosePath: t = " << t << " s outside [0, " << duration_ << "] s";
    throw std::out_of_range(os.str());
  }
}

Eigen::Isometry3d LinePosePath::pose(double t) const {
  check(t);
  const double s = quinticBlend(t / duration_).s;
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.translation() = from_.translation() + s * dp_;
  p.linear() = from_.linear() * Eigen::AngleAxisd(s * angle_, axis_local_).toRotationMatrix();
  return p;
}

Eigen::Matrix<double, 6, 1> LinePosePath::velocity(double t) const {
  check(t);
  const double d1 = quinticBlend(t / duration_).d1 / duration_;
  Eigen::Matrix<double, 6, 1> v;
  v << d1 * dp_, d1 * angle_ * axis_world_;
  return v;
}

Eigen::Matrix<double, 6, 1> LinePosePath::acceleration(double t) const {
  check(t);
  const double d2 = quinticBlend(t / duration_).d2 / (duration_ * duration_);
  Eigen::Matrix<double, 6, 1> a;
  a << d2 * dp_, d2 * angle_ * axis_world_;
  return a;
}

// ----------------------------------------------------------- JointWaypointPath

JointWaypointPath::JointWaypointPath(std::vector<Eigen::VectorXd> waypoints, double duration)
    : waypoints_(std::move(waypoints)), duration_(duration) {
  if (waypoints_.size() < 2) throw std::invalid_argument("JointWaypointPath: needs at least 2 waypoints");
  if (!(std::isfinite(duration) && duration > 0.0)) throw std::invalid_argument("JointWaypointPath: needs a finite duration > 0");
  const Eigen::Index n = waypoints_.front().size();
  std::vector<double> lengths;
  double total = 0.0;
  for (std::size_t i = 0; i < waypoints_.size(); ++i) {
    if (waypoints_[i].size() != n || n == 0 || !waypoints_[i].allFinite()) {
      throw std::invalid_argument("JointWaypointPath: waypoint " + std::to_string(i) + " needs " + std::to_string(n) +
                                  " finite joint values");
    }
    if (i == 0) continue;
    const double len = (waypoints_[i] - waypoints_[i - 1]).cwiseAbs().maxCoeff();
    if (!(len > 1e-12)) throw std::invalid_argument("JointWaypointPath: segment " + std::to_string(i - 1) + " does not move");
    lengths.push_back(len);
    total += len;
  }
  times_.push_back(0.0);
  for (double len : lengths) times_.push_back(times_.back() + duration_ * len / total);
  times_.back() = duration_;
}

JointWaypointPath::Local JointWaypointPath::locate(double t) const {
  if (!(t >= -1e-12 && t <= duration_ + 1e-12)) {
    std::ostringstream os;
    os << "JointWaypointPath: t = " << t << " s outside [0, " << duration_ << "] s";
    throw std::out_of_range(os.str());
  }
  std::size_t seg = 0;
  while (seg + 2 < times_.size() && t >= times_[seg + 1]) ++seg;
  const double len = times_[seg + 1] - times_[seg];
  return {seg, std::max(0.0, std::min(1.0, (t - times_[seg]) / len)), len};
}

Eigen::VectorXd JointWaypointPath::position(double t) const {
  const Local l = locate(t);
  return waypoints_[l.segment] + (waypoints_[l.segment + 1] - waypoints_[l.segment]) * quinticBlend(l.tau).s;
}

Eigen::VectorXd JointWaypointPath::velocity(double t) const {
  const Local l = locate(t);
  return (waypoints_[l.segment + 1] - waypoints_[l.segment]) * (quinticBlend(l.tau).d1 / l.length);
}

Eigen::VectorXd JointWaypointPath::acceleration(double t) const {
  const Local l = locate(t);
  return (waypoints_[l.segment + 1] - waypoints_[l.segment]) * (quinticBlend(l.tau).d2 / (l.length * l.length));
}

JointPath JointWaypointPath::sample(BaseGrid grid) const {
  checkGrid(grid, duration_, "JointWaypointPath::sample");
  JointPath jp;
  jp.grid = grid;
  jp.q.resize(joints(), grid.samples);
  jp.qd.resize(joints(), grid.samples);
  jp.qdd.resize(joints(), grid.samples);
  for (int k = 0; k < grid.samples; ++k) {
    const double t = std::min(grid.time(k), duration_);
    jp.q.col(k) = position(t);
    jp.qd.col(k) = velocity(t);
    jp.qdd.col(k) = acceleration(t);
  }
  return jp;
}

// ------------------------------------------------------------ sampleJointPath

JointPath sampleJointPath(const CartesianPath& path, const SerialChain& chain, BaseGrid grid,
                          const Eigen::VectorXd& q_start, const IkOptions& options) {
  if (chain.joints() < 3) {
    throw std::invalid_argument("sampleJointPath: a position path needs a chain of at least 3 joints; chain '" +
                                chain.name() + "' has " + std::to_string(chain.joints()));
  }
  checkGrid(grid, path.duration(), "sampleJointPath");
  IkOptions o = options;
  o.task = IkTask::Position;
  return sampleAlongPath(
      chain, grid, q_start, o, path.duration(), PositionTarget{path}, PositionRates{path});
}

JointPath sampleJointPath(const PosePath& path, const SerialChain& chain, BaseGrid grid, const Eigen::VectorXd& q_start,
                          IkOptions options) {
  if (chain.joints() < 6) {
    throw std::invalid_argument("sampleJointPath: a pose path needs a chain of at least 6 joints; chain '" +
                                chain.name() + "' has " + std::to_string(chain.joints()));
  }
  checkGrid(grid, path.duration(), "sampleJointPath");
  options.task = IkTask::Pose;
  return sampleAlongPath(
      chain, grid, q_start, options, path.duration(), PoseTarget{path}, PoseRates{path});
}

}  // namespace undertow::kinematics
