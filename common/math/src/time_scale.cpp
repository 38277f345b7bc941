#include "undertow/math/time_scale.hpp"

#include "undertow/math/bent_interval.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace undertow {

namespace {
[[noreturn]] void fail(const std::string& what) { throw std::invalid_argument(what); }

// Minimum of c0 + c1 u + c2 u^2 + c3 u^3 over [0, h] and where it is attained.
std::pair<double, double> cubicMinimum(const Eigen::Ref<const Eigen::Vector4d>& c, double h) {
  auto eval = [&](double u) { return c[0] + u * (c[1] + u * (c[2] + u * c[3])); };
  double best_u = 0.0, best = eval(0.0);
  auto consider = [&](double u) {
    if (u > 0.0 && u < h) {
      const double v = eval(u);
      if (v < best) { best = v; best_u = u; }
    }
  };
  const double end = eval(h);
  if (end < best) { best = end; best_u = h; }
  // roots of c1 + 2 c2 u + 3 c3 u^2
  const double qa = 3.0 * c[3], qb = 2.0 * c[2], qc = c[1];
  if (std::abs(qa) > 1e-300) {
    const double disc = qb * qb - 4.0 * qa * qc;
    if (disc >= 0.0) {
      const double sq = std::sqrt(disc);
      consider((-qb + sq) / (2.0 * qa));
      consider((-qb - sq) / (2.0 * qa));
    }
  } else if (std::abs(qb) > 1e-300) {
    consider(-qc / qb);
  }
  return {best, best_u};
}
}  // namespace

TimeScale TimeScale::uniform(double k) {
  if (!(std::isfinite(k) && k > 0.0)) {
    std::ostringstream os;
    os << "TimeScale::uniform: k = " << k << " must be finite and > 0 (lambda = k)";
    fail(os.str());
  }
  TimeScale s;
  s.kind_ = Kind::Uniform;
  s.k_ = k;
  return s;
}

TimeScale TimeScale::polynomial(std::vector<double> coeffs) {
  if (coeffs.size() < 2) fail("TimeScale::polynomial: needs coefficients {c0 = 0, c1 > 0, ...}");
  for (std::size_t i = 0; i < coeffs.size(); ++i) {
    if (!std::isfinite(coeffs[i])) fail("TimeScale::polynomial: coefficient c" + std::to_string(i) + " is not finite");
  }
  if (coeffs[0] != 0.0) {
    std::ostringstream os;
    os << "TimeScale::polynomial: r(0) = c0 = " << coeffs[0] << " must be 0 (motion time starts at 0)";
    fail(os.str());
  }
  if (!(coeffs[1] > 0.0)) {
    std::ostringstream os;
    os << "TimeScale::polynomial: lambda(0) = c1 = " << coeffs[1] << " must be > 0";
    fail(os.str());
  }
  TimeScale s;
  s.kind_ = Kind::Polynomial;
  s.coeffs_ = std::move(coeffs);
  return s;
}

TimeScale TimeScale::fromCubicPieces(const BaseGrid& grid, Eigen::MatrixXd pieces) {
  TimeScale s;
  s.kind_ = Kind::Sampled;
  s.grid_ = grid;
  s.pieces_ = std::move(pieces);
  const double h = grid.dt;
  s.r_nodes_.resize(grid.samples);
  s.r_nodes_[0] = 0.0;
  for (int k = 0; k + 1 < grid.samples; ++k) {
    const auto c = s.pieces_.col(k);
    s.r_nodes_[k + 1] = s.r_nodes_[k] + h * (c[0] + h * (c[1] / 2.0 + h * (c[2] / 3.0 + h * c[3] / 4.0)));
    const auto [mn, u] = cubicMinimum(c, h);
    if (!(mn > 0.0) || !std::isfinite(mn)) {
      std::ostringstream os;
      os << "TimeScale::fromLambdaSamples: lambda = " << mn << " <= 0 at t = " << grid.time(k) + u
         << " s (between samples " << k << " and " << k + 1 << "): a time scale needs lambda > 0";
      fail(os.str());
    }
  }
  return s;
}

namespace {
void checkSamples(const BaseGrid& grid, const Eigen::VectorXd& v, const char* name) {
  if (grid.samples < 2 || !(grid.dt > 0.0) || !std::isfinite(grid.dt)) {
    fail("TimeScale::fromLambdaSamples: grid needs samples >= 2 and a finite dt > 0");
  }
  if (v.size() != grid.samples) {
    std::ostringstream os;
    os << "TimeScale::fromLambdaSamples: " << name << " has " << v.size() << " samples, grid has " << grid.samples;
    fail(os.str());
  }
  for (int k = 0; k < v.size(); ++k) {
    if (!std::isfinite(v[k])) {
      std::ostringstream os;
      os << "TimeScale::fromLambdaSamples: " << name << "[" << k << "] (t = " << grid.time(k) << " s) is not finite";
      fail(os.str());
    }
  }
}
void checkPositive(const BaseGrid& grid, const Eigen::VectorXd& lambda) {
  for (int k = 0; k < lambda.size(); ++k) {
    if (!(lambda[k] > 0.0)) {
      std::ostringstream os;
      os << "TimeScale::fromLambdaSamples: lambda[" << k << "] = " << lambda[k] << " <= 0 at t = " << grid.time(k)
         << " s: a time scale needs lambda > 0";
      fail(os.str());
    }
  }
}
}  // namespace

TimeScale TimeScale::fromLambdaSamples(const BaseGrid& grid, const Eigen::VectorXd& lambda) {
  checkSamples(grid, lambda, "lambda");
  checkPositive(grid, lambda);
  const int n = grid.samples;
  const double h = grid.dt;
  // Natural cubic spline: second derivatives m, m_0 = m_{n-1} = 0,
  // m_{k-1} + 4 m_k + m_{k+1} = 6 (y_{k+1} - 2 y_k + y_{k-1}) / h^2 (Thomas algorithm).
  Eigen::VectorXd m = Eigen::VectorXd::Zero(n);
  if (n > 2) {
    Eigen::VectorXd cp(n), dp(n);
    cp[0] = 0.0;
    dp[0] = 0.0;
    for (int k = 1; k < n - 1; ++k) {
      const double rhs = 6.0 * (lambda[k + 1] - 2.0 * lambda[k] + lambda[k - 1]) / (h * h);
      const double denom = 4.0 - cp[k - 1];
      cp[k] = 1.0 / denom;
      dp[k] = (rhs - dp[k - 1]) / denom;
    }
    for (int k = n - 2; k >= 1; --k) m[k] = dp[k] - cp[k] * m[k + 1];
  }
  Eigen::MatrixXd pieces(4, n - 1);
  for (int k = 0; k + 1 < n; ++k) {
    pieces(0, k) = lambda[k];
    pieces(1, k) = (lambda[k + 1] - lambda[k]) / h - h * (2.0 * m[k] + m[k + 1]) / 6.0;
    pieces(2, k) = m[k] / 2.0;
    pieces(3, k) = (m[k + 1] - m[k]) / (6.0 * h);
  }
  return fromCubicPieces(grid, std::move(pieces));
}

TimeScale TimeScale::fromLambdaSamples(const BaseGrid& grid, const Eigen::VectorXd& lambda,
                                       const Eigen::VectorXd& dlambda) {
  checkSamples(grid, lambda, "lambda");
  checkSamples(grid, dlambda, "dlambda");
  checkPositive(grid, lambda);
  const int n = grid.samples;
  const double h = grid.dt;
  Eigen::MatrixXd pieces(4, n - 1);
  for (int k = 0; k + 1 < n; ++k) {
    const double y0 = lambda[k], y1 = lambda[k + 1], d0 = dlambda[k], d1 = dlambda[k + 1];
    pieces(0, k) = y0;
    pieces(1, k) = d0;
    pieces(2, k) = (3.0 * (y1 - y0) / h - 2.0 * d0 - d1) / h;
    pieces(3, k) = (2.0 * (y0 - y1) / h + d0 + d1) / (h * h);
  }
  return fromCubicPieces(grid, std::move(pieces));
}

TimeScale TimeScale::fromSquaredSpeedSamples(const BaseGrid& grid, const Eigen::VectorXd& x) {
  if (grid.samples < 2 || !(grid.dt > 0.0) || !std::isfinite(grid.dt)) {
    fail("TimeScale::fromSquaredSpeedSamples: grid needs samples >= 2 and a finite dt > 0");
  }
  if (x.size() != grid.samples) {
    std::ostringstream os;
    os << "TimeScale::fromSquaredSpeedSamples: x has " << x.size() << " samples, grid has " << grid.samples;
    fail(os.str());
  }
  for (int k = 0; k < x.size(); ++k) {
    if (!(x[k] > 0.0) || !std::isfinite(x[k])) {
      std::ostringstream os;
      os << "TimeScale::fromSquaredSpeedSamples: x[" << k << "] = " << x[k] << " at t = " << grid.time(k)
         << " s: needs a finite x > 0 (lambda = 1/sqrt(x))";
      fail(os.str());
    }
  }
  TimeScale s;
  s.kind_ = Kind::SquaredSpeed;
  s.grid_ = grid;
  s.x_ = x;
  s.r_nodes_.resize(grid.samples);
  s.r_nodes_[0] = 0.0;
  for (int k = 0; k + 1 < grid.samples; ++k) {
    s.r_nodes_[k + 1] = s.r_nodes_[k] + 2.0 * grid.dt / (std::sqrt(x[k + 1]) + std::sqrt(x[k]));
  }
  return s;
}

TimeScale TimeScale::fromSquaredSpeedSamples(const BaseGrid& grid, const Eigen::VectorXd& x,
                                             const Eigen::VectorXd& bend) {
  TimeScale s = fromSquaredSpeedSamples(grid, x);
  if (bend.size() == 0) return s;
  if (bend.size() != grid.samples - 1) {
    std::ostringstream os;
    os << "TimeScale::fromSquaredSpeedSamples: bend has " << bend.size() << " entries, expected "
       << grid.samples - 1 << " (one per interval)";
    fail(os.str());
  }
  for (int k = 0; k < bend.size(); ++k) {
    // x(tau) >= min(x_k, x_k+1) + min(bend, 0) / 4 on the interval.
    if (!std::isfinite(bend[k]) || !(std::min(x[k], x[k + 1]) + 0.25 * std::min(bend[k], 0.0) > 0.0)) {
      std::ostringstream os;
      os << "TimeScale::fromSquaredSpeedSamples: bend[" << k << "] = " << bend[k] << " at t = " << grid.time(k)
         << " s: needs a finite bend that keeps x > 0 on the interval";
      fail(os.str());
    }
  }
  s.bend_ = bend;
  for (int k = 0; k + 1 < grid.samples; ++k) {
    s.r_nodes_[k + 1] = s.r_nodes_[k] + 2.0 * grid.dt / (std::sqrt(x[k + 1]) + std::sqrt(x[k])) +
                        s.bendShare(k, grid.dt);
  }
  return s;
}

double TimeScale::bendShare(int k, double u) const {
  const double b = bendAt(k);
  if (b == 0.0 || u <= 0.0) return 0.0;
  // [t_k, t_k + u] is a bent interval from x_k to the bent x there, with bend
  // b sigma^2 (bent_interval.hpp); less the straight part to the straight x.
  const double sigma = u / grid_.dt;
  const double w0 = std::sqrt(x_[k]);
  const double xl = x_[k] + (x_[k + 1] - x_[k]) * sigma, xb = xl + b * sigma * (1.0 - sigma);
  const double rl = std::sqrt(xl), rb = std::sqrt(xb);
  const double S = w0 + rb, S_l = w0 + rl;
  const double bent = (2.0 / S) * bentShareFactor(b * sigma * sigma / (S * S));
  // 2 / S - 2 / S_l without cancellation: sqrt(xb) - sqrt(xl) = (xb - xl) / (rb + rl).
  const double moved = -2.0 * (b * sigma * (1.0 - sigma) / (rb + rl)) / (S * S_l);
  return (bent + moved) * u;
}

std::string TimeScale::describe() const {
  std::ostringstream os;
  switch (kind_) {
    case Kind::Uniform: os << "uniform(k=" << k_ << ")"; break;
    case Kind::Polynomial:
      os << "polynomial(";
      for (std::size_t i = 0; i < coeffs_.size(); ++i) os << (i ? ", " : "") << coeffs_[i];
      os << ")";
      break;
    case Kind::Sampled: os << "sampled(" << grid_.samples << " samples, dt=" << grid_.dt << ")"; break;
    case Kind::SquaredSpeed:
      os << "squared_speed(" << grid_.samples << " samples, dt=" << grid_.dt << ")";
      break;
  }
  return os.str();
}

std::vector<double> TimeScale::polynomialCoefficients() const {
  if (kind_ == Kind::Uniform) return {0.0, k_};
  if (kind_ == Kind::Polynomial) return coeffs_;
  throw std::logic_error("TimeScale::polynomialCoefficients: " + describe() + " is not a polynomial");
}

int TimeScale::interval(double t, const char* who) const {
  const double end = grid_.duration();
  if (!(t >= -1e-9 && t <= end + 1e-9)) {
    std::ostringstream os;
    os << "TimeScale::" << who << ": t = " << t << " s outside the sampled scale's [0, " << end << "] s";
    throw std::out_of_range(os.str());
  }
  const int k = static_cast<int>(std::floor(t / grid_.dt));
  return std::max(0, std::min(grid_.samples - 2, k));
}

double TimeScale::r(double t) const {
  switch (kind_) {
    case Kind::Uniform: return k_ * t;
    case Kind::Polynomial: {
      double v = 0.0;
      for (std::size_t i = coeffs_.size(); i-- > 0;) v = v * t + coeffs_[i];
      return v;
    }
    case Kind::SquaredSpeed: {
      const int k = interval(t, "r");
      const double u = t - grid_.time(k);
      const double xl = x_[k] + (x_[k + 1] - x_[k]) * (u / grid_.dt);
      return r_nodes_[k] + 2.0 * u / (std::sqrt(xl) + std::sqrt(x_[k])) + bendShare(k, u);
    }
    case Kind::Sampled: {
      const int k = interval(t, "r");
      const double u = t - grid_.time(k);
      const auto c = pieces_.col(k);
      return r_nodes_[k] + u * (c[0] + u * (c[1] / 2.0 + u * (c[2] / 3.0 + u * c[3] / 4.0)));
    }
  }
  return 0.0;
}

double TimeScale::lambda(double t) const {
  switch (kind_) {
    case Kind::Uniform: return k_;
    case Kind::Polynomial: {
      double v = 0.0;
      for (std::size_t i = coeffs_.size(); i-- > 1;) v = v * t + static_cast<double>(i) * coeffs_[i];
      return v;
    }
    case Kind::SquaredSpeed: {
      const int k = interval(t, "lambda");
      return 1.0 / std::sqrt(squaredSpeedAt(k, t - grid_.time(k)));
    }
    case Kind::Sampled: {
      const int k = interval(t, "lambda");
      const double u = t - grid_.time(k);
      const auto c = pieces_.col(k);
      return c[0] + u * (c[1] + u * (c[2] + u * c[3]));
    }
  }
  return 0.0;
}

double TimeScale::dlambda(double t) const {
  switch (kind_) {
    case Kind::Uniform: return 0.0;
    case Kind::Polynomial: {
      double v = 0.0;
      for (std::size_t i = coeffs_.size(); i-- > 2;) {
        v = v * t + static_cast<double>(i) * static_cast<double>(i - 1) * coeffs_[i];
      }
      return v;
    }
    case Kind::SquaredSpeed: {
      const int k = interval(t, "dlambda");
      const double u = t - grid_.time(k);
      const double x = squaredSpeedAt(k, u);
      const double dx = (x_[k + 1] - x_[k] + bendAt(k) * (1.0 - 2.0 * u / grid_.dt)) / grid_.dt;
      return -0.5 * dx / (x * std::sqrt(x));
    }
    case Kind::Sampled: {
      const int k = interval(t, "dlambda");
      const double u = t - grid_.time(k);
      const auto c = pieces_.col(k);
      return c[1] + u * (2.0 * c[2] + u * 3.0 * c[3]);
    }
  }
  return 0.0;
}

void TimeScale::validateOn(double T1) const {
  if (!(std::isfinite(T1) && T1 > 0.0)) {
    std::ostringstream os;
    os << "TimeScale " << describe() << ": T1 = " << T1 << " s must be finite and > 0";
    fail(os.str());
  }
  if ((kind_ == Kind::Sampled || kind_ == Kind::SquaredSpeed) && T1 > grid_.duration() + 1e-9) {
    std::ostringstream os;
    os << "TimeScale " << describe() << ": T1 = " << T1 << " s beyond the sampled domain [0, " << grid_.duration()
       << "] s";
    fail(os.str());
  }
  if (kind_ != Kind::Polynomial) return;  // uniform: k > 0; sampled, squared speed: checked at construction
  // lambda > 0 on [0, T1]: check both ends and every root of lambda' (found
  // by sign changes of lambda' on a fine scan, refined by bisection).
  auto check = [&](double t) {
    const double l = lambda(t);
    if (!(l > 0.0) || !std::isfinite(l)) {
      std::ostringstream os;
      os << "TimeScale " << describe() << ": lambda = " << l << " <= 0 at t = " << t
         << " s on [0, " << T1 << "] s: a time scale needs lambda > 0";
      fail(os.str());
    }
  };
  check(0.0);
  check(T1);
  const int scan = 4096;
  double t_prev = 0.0, d_prev = dlambda(0.0);
  for (int i = 1; i <= scan; ++i) {
    const double t = T1 * i / scan;
    const double d = dlambda(t);
    if ((d_prev < 0.0 && d >= 0.0)) {  // a minimum of lambda in (t_prev, t]
      double lo = t_prev, hi = t;
      for (int it = 0; it < 100; ++it) {
        const double mid = 0.5 * (lo + hi);
        (dlambda(mid) < 0.0 ? lo : hi) = mid;
      }
      check(0.5 * (lo + hi));
    }
    t_prev = t;
    d_prev = d;
  }
}

double TimeScale::motionDuration(double T1) const {
  validateOn(T1);
  return r(T1);
}

double TimeScale::solveInInterval(double s, double lo, double hi) const {
  const double tol = 1e-12 * std::max(1.0, std::abs(s)) * 1e-2;
  double t = 0.5 * (lo + hi);
  for (int it = 0; it < 200; ++it) {
    const double f = r(t) - s;
    if (std::abs(f) <= tol) return t;
    if (f > 0.0) hi = t; else lo = t;
    const double l = lambda(t);
    double next = (l > 0.0) ? t - f / l : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    if (hi - lo <= 4e-16 * std::max(1.0, hi)) return next;
    t = next;
  }
  return t;
}

double TimeScale::baseTime(double s) const {
  if (!(s >= 0.0) || !std::isfinite(s)) {
    std::ostringstream os;
    os << "TimeScale::baseTime: s = " << s << " s must be finite and >= 0";
    throw std::out_of_range(os.str());
  }
  if (s == 0.0) return 0.0;
  switch (kind_) {
    case Kind::Uniform: return s / k_;
    case Kind::Polynomial: {
      double hi = s / coeffs_[1];
      if (!(hi > 0.0)) hi = 1.0;
      if (r(hi) >= s) return solveInInterval(s, 0.0, hi);
      // Walk from 0 in steps of 1/64 of that guess while r is increasing (a
      // scale may be increasing only on [0, T1]: growing the guess could jump
      // over the part where r reaches s).
      const double step = hi / 64.0;
      double lo = 0.0;
      hi = step;
      for (int grow = 0; r(hi) < s; ++grow) {
        if (!(lambda(hi) > 0.0) || grow > 1000000) {  // r stopped increasing before s is reached
          std::ostringstream os;
          os << "TimeScale::baseTime: " << describe() << " does not reach s = " << s
             << " s while increasing (lambda <= 0 before t = " << hi << " s)";
          throw std::out_of_range(os.str());
        }
        lo = hi;
        hi += step;
      }
      return solveInInterval(s, lo, hi);
    }
    case Kind::SquaredSpeed:
    case Kind::Sampled: {
      const double end = r_nodes_[grid_.samples - 1];
      if (s > end * (1.0 + 1e-12) + 1e-12) {
        std::ostringstream os;
        os << "TimeScale::baseTime: s = " << s << " s beyond r(T1) = " << end << " s of " << describe();
        throw std::out_of_range(os.str());
      }
      if (s >= end) return grid_.duration();
      const auto it = std::upper_bound(r_nodes_.data(), r_nodes_.data() + r_nodes_.size(), s);
      const int k = std::min(grid_.samples - 2, std::max(0, static_cast<int>(it - r_nodes_.data()) - 1));
      if (kind_ == Kind::SquaredSpeed && bendAt(k) == 0.0) {
        // r - r_k = 2u/(sqrt(x) + sqrt(x_k)) with x = x_k + slope u  =>  u = dr sqrt(x_k) + slope dr^2 / 4
        const double dr = s - r_nodes_[k];
        const double slope = (x_[k + 1] - x_[k]) / grid_.dt;
        return std::min(grid_.time(k) + dr * std::sqrt(x_[k]) + 0.25 * slope * dr * dr, grid_.time(k + 1));
      }
      return solveInInterval(s, grid_.time(k), grid_.time(std::min(k + 1, grid_.samples - 1)));
    }
  }
  return 0.0;
}

}  // namespace undertow
