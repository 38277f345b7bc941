#pragma once
// Time scales r(t): base time t (the path parameter, [s]) -> time s = r(t) of
// another motion along the same path (docs/maths.md, section 1):
//     q(r(t)) = q1(t),   r(0) = 0,   r in C^2,   lambda(t) = r'(t) > 0,
//     a = 1/lambda (speed ratio, a > 1 is faster than the base),
//     b = r''(t) = lambda'(t).
// The motion on r lasts T = r(T1) [s].
//
// Kinds:
//   uniform(k)            r = k t (the paper's r1 = t, r2 = 3t, r3 = 1.5t)
//   polynomial({c0..cn})  r = c0 + c1 t + ... + cn t^n with c0 = 0 required
//                         (the paper's r4 = t + t^2/5 is polynomial({0, 1, 0.2});
//                         its printed r4 = (5t^2 + 10)/5 has c0 = 2 and is refused)
//   fromLambdaSamples     lambda given on a base grid, see below.
//   fromSquaredSpeedSamples  x = 1/lambda^2 given on a base grid and LINEAR in t
//                         between samples: the planner's own model of a plan
//                         (planner.hpp), so the executed motion is the planned one.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "undertow/math/dynamics_signature.hpp"

namespace undertow {

class TimeScale {
 public:
  enum class Kind { Uniform, Polynomial, Sampled, SquaredSpeed };

  /// The identity scale r = t (same as uniform(1)).
  TimeScale() = default;

  /// r = k t. Throws std::invalid_argument unless k is finite and > 0.
  static TimeScale uniform(double k);
  /// r = sum_i coeffs[i] t^i. Throws std::invalid_argument if coeffs is
  /// empty, has a non-finite entry, coeffs[0] != 0 (r(0) != 0) or
  /// coeffs[1] <= 0 (lambda(0) <= 0). Positivity of lambda on a whole
  /// interval is checked by validateOn(T1) (needs the interval).
  static TimeScale polynomial(std::vector<double> coeffs);
  /// lambda given at the grid's samples t_k; lambda between samples is the
  /// NATURAL CUBIC SPLINE through them (lambda in C^2, so r in C^3), and
  /// r(t) = integral_0^t lambda is the exact integral of that spline (r(0) = 0
  /// by construction). Defined on [0, grid.duration()]; evaluation outside
  /// throws std::out_of_range.
  /// Throws std::invalid_argument (naming the sample index and time) if the
  /// size differs from grid.samples, a value is not finite, or lambda <= 0
  /// anywhere on [0, T1] (samples AND the spline between them).
  static TimeScale fromLambdaSamples(const BaseGrid& grid, const Eigen::VectorXd& lambda);
  /// As above, but with lambda' given at the samples too: lambda between
  /// samples is the cubic Hermite interpolant of (lambda, dlambda) (C^1, so
  /// r is C^2, the condition of the note), r its exact integral. Use this
  /// when the caller knows lambda' (e.g. a planner's piecewise slopes).
  static TimeScale fromLambdaSamples(const BaseGrid& grid, const Eigen::VectorXd& lambda,
                                     const Eigen::VectorXd& dlambda);

  /// x_k = 1/lambda_k^2 > 0 (squared speed ratio a^2) at the grid's samples,
  /// x linear in t on every interval (x' constant there). Then exactly
  ///     lambda = x^(-1/2),  lambda' = -x'/(2 x^(3/2)),
  ///     r(t) = r(t_k) + 2 (t - t_k) / (sqrt(x(t)) + sqrt(x_k)),
  /// and the inverse t(s) is closed form. lambda' jumps at the samples where
  /// x' changes (a bang-bang optimum); at a sample the interval to its right
  /// is used (the last one's left). Throws std::invalid_argument (naming the
  /// sample) for a size that differs from grid.samples, or x not finite > 0.
  static TimeScale fromSquaredSpeedSamples(const BaseGrid& grid, const Eigen::VectorXd& x);
  /// As above with a bend per interval (the planner's Plan::bend, samples - 1
  /// entries, or empty = none): x(t_k + tau dt) = (1 - tau) x_k + tau x_{k+1}
  /// + bend_k tau (1 - tau), lambda' = -x'/(2 x^(3/2)) with that x'; on a bent
  /// interval r is exact (undertow/math/bent_interval.hpp: [t_k, t] is itself
  /// a bent interval; the planner's duration is the same sum) and t(s) is
  /// found by Newton steps.
  /// Throws std::invalid_argument for a bend of another size, not finite, or
  /// one that makes x <= 0 inside an interval.
  static TimeScale fromSquaredSpeedSamples(const BaseGrid& grid, const Eigen::VectorXd& x,
                                           const Eigen::VectorXd& bend);

  Kind kind() const { return kind_; }
  /// Sampled and SquaredSpeed kinds: the base grid of the samples (else the
  /// default grid).
  const BaseGrid& grid() const { return grid_; }
  /// SquaredSpeed kind: the x samples (else empty).
  const Eigen::VectorXd& squaredSpeedSamples() const { return x_; }
  /// SquaredSpeed kind: the bends per interval (empty = none, x linear).
  const Eigen::VectorXd& squaredSpeedBend() const { return bend_; }
  /// Short text for messages, e.g. "uniform(k=3)".
  std::string describe() const;
  /// r as polynomial coefficients {c0 = 0, c1, ...}: {0, k} for a uniform
  /// scale. Throws std::logic_error for a sampled scale.
  std::vector<double> polynomialCoefficients() const;

  double r(double t) const;        ///< motion time s = r(t) [s]
  double lambda(double t) const;   ///< r'(t) [-]
  double dlambda(double t) const;  ///< r''(t) = lambda'(t) [1/s]

  /// Throws std::invalid_argument unless T1 > 0 is finite, inside the scale's
  /// domain, and lambda > 0 on all of [0, T1] (for a polynomial: checked at
  /// every interior minimum of lambda, found from the roots of lambda').
  void validateOn(double T1) const;
  /// T = r(T1) [s] after validateOn(T1).
  double motionDuration(double T1) const;
  /// Inverse map t = r^-1(s) (safeguarded Newton + bisection, |r(t) - s| <=
  /// 1e-12 max(1, s)). Throws std::out_of_range for s < 0 or (sampled scale)
  /// s beyond r(domain end). Assumes lambda > 0 up to t (see validateOn).
  double baseTime(double s) const;

 private:
  static TimeScale fromCubicPieces(const BaseGrid& grid, Eigen::MatrixXd pieces);
  int interval(double t, const char* who) const;
  double solveInInterval(double s, double lo, double hi) const;
  double squaredSpeedAt(int k, double u) const {
    const double tau = u / grid_.dt;
    return x_[k] + (x_[k + 1] - x_[k]) * tau + (bend_.size() == 0 ? 0.0 : bend_[k] * tau * (1.0 - tau));
  }
  double bendAt(int k) const { return bend_.size() == 0 ? 0.0 : bend_[k]; }
  // The bend's share of r over [t_k, t_k + u] (exact, bent_interval.hpp).
  double bendShare(int k, double u) const;

  Kind kind_ = Kind::Uniform;
  double k_ = 1.0;
  std::vector<double> coeffs_;  // polynomial r
  BaseGrid grid_;               // sampled: domain [0, grid_.duration()]
  Eigen::MatrixXd pieces_;      // sampled: 4 x (samples-1), lambda = c0 + c1 u + c2 u^2 + c3 u^3, u = t - t_k
  Eigen::VectorXd r_nodes_;     // sampled, squared speed: r(t_k)
  Eigen::VectorXd x_;           // squared speed: x(t_k)
  Eigen::VectorXd bend_;        // squared speed: bend per interval (empty = none)
};

}  // namespace undertow
