#include "undertow/math/resampling.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace undertow {

namespace {
[[noreturn]] void invalid(const std::string& what) { throw std::invalid_argument(what); }

void checkPeriod(double period, const char* who) {
  if (!(std::isfinite(period) && period > 0.0)) {
    std::ostringstream os;
    os << who << ": period = " << period << " s must be finite and > 0";
    invalid(os.str());
  }
}
void checkGrid(const BaseGrid& grid, const char* who) {
  if (grid.samples < 2 || !(grid.dt > 0.0) || !std::isfinite(grid.dt)) {
    invalid(std::string(who) + ": base grid needs samples >= 2 and a finite dt > 0");
  }
}

// Base time for motion time s, clamped onto [0, T1] when r^-1(s) overshoots T1
// by round-off only.
double baseTimeClamped(const TimeScale& scale, double s, double T1) {
  const double t = scale.baseTime(s);
  return std::min(t, T1);
}
}  // namespace

int motionSampleCount(const TimeScale& scale, double T1, double period) {
  checkPeriod(period, "motionSampleCount");
  const double T = scale.motionDuration(T1);
  return static_cast<int>(std::floor(T / period + 1e-9)) + 1;
}

void interpolateUniform(const Eigen::MatrixXd& samples, double step, double x, Eigen::Ref<Eigen::VectorXd> out) {
  const int n = static_cast<int>(samples.cols());
  if (n < 2) invalid("interpolateUniform: needs at least 2 samples");
  if (out.size() != samples.rows()) invalid("interpolateUniform: output size differs from the signal's rows");
  const double pos = x / step;
  if (!(pos >= -1e-9 && pos <= n + 1e-9)) {
    std::ostringstream os;
    os << "interpolateUniform: time " << x << " s outside the signal's [0, " << (n - 1) * step << "] s (+ one step)";
    throw std::out_of_range(os.str());
  }
  const double nearest = std::round(pos);
  if (std::abs(pos - nearest) <= 1e-9 && nearest <= n - 1) {
    out = samples.col(static_cast<int>(nearest));
    return;
  }
  const int k = std::max(0, std::min(n - 2, static_cast<int>(std::floor(pos))));
  const double tau = pos - k;  // in [0, 1], up to 2 on the last piece
  // slopes per sample step: centred differences, one-sided second order at the ends
  auto slope = [&](Eigen::Index j, int i) {
    if (n == 2) return samples(j, 1) - samples(j, 0);
    if (i == 0) return -1.5 * samples(j, 0) + 2.0 * samples(j, 1) - 0.5 * samples(j, 2);
    if (i == n - 1) return 1.5 * samples(j, n - 1) - 2.0 * samples(j, n - 2) + 0.5 * samples(j, n - 3);
    return 0.5 * (samples(j, i + 1) - samples(j, i - 1));
  };
  const double t2 = tau * tau, t3 = t2 * tau;
  const double h00 = 2 * t3 - 3 * t2 + 1, h10 = t3 - 2 * t2 + tau, h01 = -2 * t3 + 3 * t2, h11 = t3 - t2;
  for (Eigen::Index j = 0; j < samples.rows(); ++j) {
    out[j] = h00 * samples(j, k) + h10 * slope(j, k) + h01 * samples(j, k + 1) + h11 * slope(j, k + 1);
  }
}

void interpolateJointPath(const JointPath& path, double t, Eigen::Ref<Eigen::VectorXd> q,
                          Eigen::Ref<Eigen::VectorXd> qd, Eigen::Ref<Eigen::VectorXd> qdd) {
  const BaseGrid& g = path.grid;
  const double T1 = g.duration();
  if (!(t >= -1e-9 && t <= T1 + 1e-9)) {
    std::ostringstream os;
    os << "interpolateJointPath: t = " << t << " s outside [0, " << T1 << "] s";
    throw std::out_of_range(os.str());
  }
  const double pos = t / g.dt;
  const double nearest = std::round(pos);
  if (std::abs(pos - nearest) <= 1e-12 * std::max(1.0, pos)) {
    const int k = std::max(0, std::min(g.samples - 1, static_cast<int>(nearest)));
    q = path.q.col(k);
    qd = path.qd.col(k);
    qdd = path.qdd.col(k);
    return;
  }
  const int k = std::max(0, std::min(g.samples - 2, static_cast<int>(std::floor(pos))));
  const double h = g.dt, tau = (t - g.time(k)) / h;
  for (int j = 0; j < path.joints(); ++j) {
    const double p0 = path.q(j, k), p1 = path.q(j, k + 1);
    const double v0 = path.qd(j, k) * h, v1 = path.qd(j, k + 1) * h;
    const double a0 = path.qdd(j, k) * h * h, a1 = path.qdd(j, k + 1) * h * h;
    const double dp = p1 - p0;
    const double c0 = p0, c1 = v0, c2 = 0.5 * a0;
    const double c3 = 10 * dp - 6 * v0 - 4 * v1 - 0.5 * (3 * a0 - a1);
    const double c4 = -15 * dp + 8 * v0 + 7 * v1 + 0.5 * (3 * a0 - 2 * a1);
    const double c5 = 6 * dp - 3 * v0 - 3 * v1 - 0.5 * (a0 - a1);
    q[j] = c0 + tau * (c1 + tau * (c2 + tau * (c3 + tau * (c4 + tau * c5))));
    qd[j] = (c1 + tau * (2 * c2 + tau * (3 * c3 + tau * (4 * c4 + tau * 5 * c5)))) / h;
    qdd[j] = (2 * c2 + tau * (6 * c3 + tau * (12 * c4 + tau * 20 * c5))) / (h * h);
  }
}

MotionReference referenceInMotionTime(const JointPath& base, const TimeScale& scale, double period) {
  checkGrid(base.grid, "referenceInMotionTime");
  if (base.q.cols() != base.grid.samples || base.qd.cols() != base.grid.samples ||
      base.qdd.cols() != base.grid.samples || base.qd.rows() != base.q.rows() || base.qdd.rows() != base.q.rows()) {
    std::ostringstream os;
    os << "referenceInMotionTime: base path q, qd, qdd must all be joints x " << base.grid.samples
       << " (grid samples); got " << base.q.rows() << " x " << base.q.cols();
    invalid(os.str());
  }
  const double T1 = base.grid.duration();
  const int M = motionSampleCount(scale, T1, period);
  const int n = base.joints();
  MotionReference ref;
  ref.period = period;
  ref.q.resize(n, M);
  ref.qd.resize(n, M);
  ref.qdd.resize(n, M);
  Eigen::VectorXd q(n), qd(n), qdd(n);
  for (int m = 0; m < M; ++m) {
    const double t = baseTimeClamped(scale, m * period, T1);
    interpolateJointPath(base, t, q, qd, qdd);
    const double a = 1.0 / scale.lambda(t), b = scale.dlambda(t);
    ref.q.col(m) = q;
    ref.qd.col(m) = a * qd;
    ref.qdd.col(m) = a * a * qdd - a * a * a * b * qd;
  }
  return ref;
}

Eigen::MatrixXd resampleToBaseGrid(const Eigen::MatrixXd& u_motion, double period, const TimeScale& scale,
                                   const BaseGrid& grid) {
  checkPeriod(period, "resampleToBaseGrid");
  checkGrid(grid, "resampleToBaseGrid");
  const double T = scale.motionDuration(grid.duration());
  if (u_motion.cols() < 2) invalid("resampleToBaseGrid: pattern needs at least 2 samples");
  if (static_cast<double>(u_motion.cols() - 1) * period < T - period * (1.0 + 1e-9)) {
    std::ostringstream os;
    os << "resampleToBaseGrid: pattern covers " << static_cast<double>(u_motion.cols() - 1) * period << " s (" << u_motion.cols()
       << " samples at " << period << " s) but the motion on " << scale.describe() << " lasts " << T << " s";
    invalid(os.str());
  }
  Eigen::MatrixXd y(u_motion.rows(), grid.samples);
  for (int k = 0; k < grid.samples; ++k) {
    const double s = (k == grid.samples - 1) ? T : scale.r(grid.time(k));
    interpolateUniform(u_motion, period, s, y.col(k));
  }
  return y;
}

Eigen::MatrixXd resampleToMotionTime(const Eigen::MatrixXd& u_base, const TimeScale& scale, const BaseGrid& grid,
                                     double period) {
  checkGrid(grid, "resampleToMotionTime");
  if (u_base.cols() != grid.samples) {
    std::ostringstream os;
    os << "resampleToMotionTime: pattern has " << u_base.cols() << " samples, base grid has " << grid.samples;
    invalid(os.str());
  }
  const double T1 = grid.duration();
  const int M = motionSampleCount(scale, T1, period);
  Eigen::MatrixXd u(u_base.rows(), M);
  for (int m = 0; m < M; ++m) {
    const double t = baseTimeClamped(scale, m * period, T1);
    interpolateUniform(u_base, grid.dt, t, u.col(m));
  }
  return u;
}

Eigen::MatrixXd periodMeans(const Eigen::MatrixXd& fine, int sub_steps, Eigen::Index columns) {
  if (sub_steps < 1 || columns < 1 || fine.cols() < 1) {
    throw std::invalid_argument("periodMeans: sub_steps >= 1, columns >= 1 and a sampled signal");
  }
  const Eigen::Index last = fine.cols() - 1;
  Eigen::MatrixXd out(fine.rows(), columns);
  for (Eigen::Index k = 0; k < columns; ++k) {
    Eigen::VectorXd sum = Eigen::VectorXd::Zero(fine.rows());
    for (int i = 0; i <= sub_steps; ++i) {
      sum += (i == 0 || i == sub_steps ? 0.5 : 1.0) * fine.col(std::min<Eigen::Index>(k * sub_steps + i, last));
    }
    out.col(k) = sum / sub_steps;
  }
  return out;
}

}  // namespace undertow
