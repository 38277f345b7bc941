#include "undertow/math/cartesian_path.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <Eigen/Dense>

namespace undertow {

namespace {
constexpr double kPi = 3.14159265358979323846;

using Blend = QuinticBlend;
}  // namespace

QuinticBlend quinticBlend(double tau) {
  const double t2 = tau * tau, t3 = t2 * tau, t4 = t3 * tau, t5 = t4 * tau;
  return {6 * t5 - 15 * t4 + 10 * t3, 30 * t4 - 60 * t3 + 30 * t2, 120 * t3 - 180 * t2 + 60 * tau,
          360 * t2 - 360 * tau + 60};
}

void CartesianPath::checkTime(double t, const char* who) const {
  if (!(t >= -1e-12 && t <= duration() + 1e-12)) {
    std::ostringstream os;
    os << who << ": t = " << t << " s outside the path's [0, " << duration() << "] s";
    throw std::out_of_range(os.str());
  }
}

PaperPath::PaperPath(double T1) : T1_(T1) {
  if (!(std::isfinite(T1) && T1 > 0.0)) throw std::invalid_argument("PaperPath: T1 must be finite and > 0");
}

// y(t) = -0.25 + 0.5 sin theta,  theta = (pi/2) sigma(t/T1).
Eigen::Vector3d PaperPath::position(double t) const {
  checkTime(t, "PaperPath::position");
  const double th = 0.5 * kPi * quinticBlend(t / T1_).s;
  return {0.35, -0.25 + 0.5 * std::sin(th), 0.75};
}
Eigen::Vector3d PaperPath::velocity(double t) const {
  checkTime(t, "PaperPath::velocity");
  const Blend b = quinticBlend(t / T1_);
  const double th = 0.5 * kPi * b.s, th1 = 0.5 * kPi * b.d1 / T1_;
  return {0.0, 0.5 * std::cos(th) * th1, 0.0};
}
Eigen::Vector3d PaperPath::acceleration(double t) const {
  checkTime(t, "PaperPath::acceleration");
  const Blend b = quinticBlend(t / T1_);
  const double th = 0.5 * kPi * b.s, th1 = 0.5 * kPi * b.d1 / T1_, th2 = 0.5 * kPi * b.d2 / (T1_ * T1_);
  return {0.0, 0.5 * (std::cos(th) * th2 - std::sin(th) * th1 * th1), 0.0};
}
Eigen::Vector3d PaperPath::jerk(double t) const {
  checkTime(t, "PaperPath::jerk");
  const Blend b = quinticBlend(t / T1_);
  const double th = 0.5 * kPi * b.s, th1 = 0.5 * kPi * b.d1 / T1_, th2 = 0.5 * kPi * b.d2 / (T1_ * T1_),
               th3 = 0.5 * kPi * b.d3 / (T1_ * T1_ * T1_);
  const double c = std::cos(th), s = std::sin(th);
  return {0.0, 0.5 * (c * th3 - 3.0 * s * th1 * th2 - c * th1 * th1 * th1), 0.0};
}

PolylinePath::PolylinePath(std::vector<Eigen::Vector3d> waypoints, double duration)
    : waypoints_(std::move(waypoints)), duration_(duration) {
  if (waypoints_.size() < 2) throw std::invalid_argument("PolylinePath: needs at least 2 waypoints");
  if (!(std::isfinite(duration) && duration > 0.0)) {
    throw std::invalid_argument("PolylinePath: duration must be finite and > 0");
  }
  double total = 0.0;
  std::vector<double> lengths;
  for (std::size_t i = 0; i + 1 < waypoints_.size(); ++i) {
    if (!waypoints_[i].allFinite() || !waypoints_[i + 1].allFinite()) {
      throw std::invalid_argument("PolylinePath: waypoint " + std::to_string(i) + " is not finite");
    }
    const double len = (waypoints_[i + 1] - waypoints_[i]).norm();
    if (!(len > 1e-12)) {
      throw std::invalid_argument("PolylinePath: segment " + std::to_string(i) + " has zero length");
    }
    lengths.push_back(len);
    total += len;
  }
  times_.push_back(0.0);
  for (double len : lengths) times_.push_back(times_.back() + duration_ * len / total);
  times_.back() = duration_;
}

PolylinePath::Local PolylinePath::locate(double t) const {
  int seg = 0;
  const int last = static_cast<int>(times_.size()) - 2;
  while (seg < last && t >= times_[static_cast<std::size_t>(seg) + 1]) ++seg;
  const double t0 = times_[static_cast<std::size_t>(seg)];
  const double len = times_[static_cast<std::size_t>(seg) + 1] - t0;
  const double tau = std::max(0.0, std::min(1.0, (t - t0) / len));
  return {seg, tau, len};
}

Eigen::Vector3d PolylinePath::position(double t) const {
  checkTime(t, "PolylinePath::position");
  const Local l = locate(t);
  const auto& a = waypoints_[static_cast<std::size_t>(l.segment)];
  const auto& b = waypoints_[static_cast<std::size_t>(l.segment) + 1];
  return a + (b - a) * quinticBlend(l.tau).s;
}
Eigen::Vector3d PolylinePath::velocity(double t) const {
  checkTime(t, "PolylinePath::velocity");
  const Local l = locate(t);
  const auto d = waypoints_[static_cast<std::size_t>(l.segment) + 1] - waypoints_[static_cast<std::size_t>(l.segment)];
  return d * (quinticBlend(l.tau).d1 / l.seg_duration);
}
Eigen::Vector3d PolylinePath::acceleration(double t) const {
  checkTime(t, "PolylinePath::acceleration");
  const Local l = locate(t);
  const auto d = waypoints_[static_cast<std::size_t>(l.segment) + 1] - waypoints_[static_cast<std::size_t>(l.segment)];
  return d * (quinticBlend(l.tau).d2 / (l.seg_duration * l.seg_duration));
}
Eigen::Vector3d PolylinePath::jerk(double t) const {
  checkTime(t, "PolylinePath::jerk");
  const Local l = locate(t);
  const auto d = waypoints_[static_cast<std::size_t>(l.segment) + 1] - waypoints_[static_cast<std::size_t>(l.segment)];
  return d * (quinticBlend(l.tau).d3 / (l.seg_duration * l.seg_duration * l.seg_duration));
}

JointPath sampleJointPath(const CartesianPath& path, const YawPitchPitchArm& arm, BaseGrid grid) {
  if (grid.samples < 2 || !(grid.dt > 0.0) || !std::isfinite(grid.dt)) {
    throw std::invalid_argument("sampleJointPath: grid needs samples >= 2 and a finite dt > 0");
  }
  if (std::abs(grid.duration() - path.duration()) > 1e-9) {
    std::ostringstream os;
    os << "sampleJointPath: grid spans " << grid.duration() << " s but the path lasts " << path.duration() << " s";
    throw std::invalid_argument(os.str());
  }
  JointPath jp;
  jp.grid = grid;
  jp.q.resize(3, grid.samples);
  jp.qd.resize(3, grid.samples);
  jp.qdd.resize(3, grid.samples);
  for (int k = 0; k < grid.samples; ++k) {
    const double t = std::min(grid.time(k), path.duration());
    Eigen::Vector3d q;
    try {
      q = arm.inverse(path.position(t));
    } catch (const std::domain_error& e) {
      std::ostringstream os;
      os << "sampleJointPath: at t = " << t << " s: " << e.what();
      throw std::domain_error(os.str());
    }
    if (arm.manipulability(q) < 1e-6) {
      std::ostringstream os;
      os << "sampleJointPath: arm is near-singular at t = " << t << " s (manipulability "
         << arm.manipulability(q) << ")";
      throw std::domain_error(os.str());
    }
    const Eigen::PartialPivLU<Eigen::Matrix3d> lu(arm.jacobian(q));
    const Eigen::Vector3d qd = lu.solve(path.velocity(t));
    const Eigen::Vector3d qdd = lu.solve(path.acceleration(t) - arm.jacobianDotTimesVelocity(q, qd));
    jp.q.col(k) = q;
    jp.qd.col(k) = qd;
    jp.qdd.col(k) = qdd;
  }
  return jp;
}

BaseGrid paperGrid(double dt, double T1) {
  if (!(dt > 0.0 && std::isfinite(dt) && T1 > 0.0 && std::isfinite(T1))) {
    throw std::invalid_argument("paperGrid: dt and T1 must be finite and > 0");
  }
  const double n = T1 / dt;
  const double rounded = std::round(n);
  if (std::abs(n - rounded) > 1e-9 * std::max(1.0, n)) {
    std::ostringstream os;
    os << "paperGrid: T1 = " << T1 << " s is not a whole number of dt = " << dt << " s steps";
    throw std::invalid_argument(os.str());
  }
  BaseGrid g;
  g.dt = dt;
  g.samples = static_cast<int>(rounded) + 1;
  return g;
}

JointPath sampleJointWaypointPath(const std::vector<Eigen::VectorXd>& waypoints, double duration, BaseGrid grid) {
  if (waypoints.size() < 2) throw std::invalid_argument("sampleJointWaypointPath: needs at least 2 waypoints");
  if (!(std::isfinite(duration) && duration > 0.0)) {
    throw std::invalid_argument("sampleJointWaypointPath: duration must be finite and > 0");
  }
  if (std::abs(grid.duration() - duration) > 1e-9) {
    throw std::invalid_argument("sampleJointWaypointPath: the grid does not span the duration");
  }
  const Eigen::Index n = waypoints.front().size();
  std::vector<double> times{0.0}, reach;
  double total = 0.0;
  for (std::size_t i = 0; i < waypoints.size(); ++i) {
    if (waypoints[i].size() != n || n < 1 || !waypoints[i].allFinite()) {
      throw std::invalid_argument("sampleJointWaypointPath: waypoint " + std::to_string(i) + " is not " +
                                  std::to_string(n) + " finite joint angles");
    }
    if (i == 0) continue;
    const double d = (waypoints[i] - waypoints[i - 1]).cwiseAbs().maxCoeff();
    if (!(d > 1e-12)) {
      throw std::invalid_argument("sampleJointWaypointPath: segment " + std::to_string(i - 1) + " moves no joint");
    }
    reach.push_back(d);
    total += d;
  }
  for (double d : reach) times.push_back(times.back() + duration * d / total);
  times.back() = duration;
  JointPath out;
  out.grid = grid;
  out.q.resize(n, grid.samples);
  out.qd.resize(n, grid.samples);
  out.qdd.resize(n, grid.samples);
  std::size_t seg = 0;
  for (int k = 0; k < grid.samples; ++k) {
    const double t = std::min(grid.time(k), duration);
    while (seg + 2 < times.size() && t >= times[seg + 1]) ++seg;
    const double T = times[seg + 1] - times[seg];
    const double tau = std::clamp((t - times[seg]) / T, 0.0, 1.0);
    const Eigen::VectorXd d = waypoints[seg + 1] - waypoints[seg];
    const QuinticBlend b = quinticBlend(tau);
    out.q.col(k) = waypoints[seg] + d * b.s;
    out.qd.col(k) = d * (b.d1 / T);
    out.qdd.col(k) = d * (b.d2 / (T * T));
  }
  return out;
}

}  // namespace undertow
