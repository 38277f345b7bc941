#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "undertow/planner/planner.hpp"

namespace undertow {

const char* toString(PlanStatus status) {
  switch (status) {
    case PlanStatus::Optimal:
      return "Optimal";
    case PlanStatus::Infeasible:
      return "Infeasible";
    case PlanStatus::Unbounded:
      return "Unbounded";
  }
  return "?";
}

namespace {

[[noreturn]] void fail(const std::string& what) {
  throw std::invalid_argument("undertow::planner: " + what);
}

void checkMatrix(const Eigen::MatrixXd& m, const char* name, int joints, int samples) {
  if (m.rows() != joints || m.cols() != samples) {
    std::ostringstream os;
    os << name << " is " << m.rows() << " x " << m.cols() << ", expected " << joints << " x "
       << samples << " (joints x samples)";
    fail(os.str());
  }
  // x * 0 is 0 for finite x, NaN otherwise: one vectorised pass.
  if ((m.array() * 0.0).sum() == 0.0) return;
  for (int k = 0; k < samples; ++k) {
    for (int j = 0; j < joints; ++j) {
      if (!std::isfinite(m(j, k))) {
        std::ostringstream os;
        os << name << "(" << j << ", " << k << ") is not finite (joint " << j << ", sample " << k
           << ")";
        fail(os.str());
      }
    }
  }
}

}  // namespace

void validatePlannerInput(const DynamicsSignature& signature, const PlannerLimits& limits) {
  const BaseGrid& grid = signature.grid;
  if (!(grid.dt > 0.0) || !std::isfinite(grid.dt)) {
    fail("signature.grid.dt must be finite and > 0, got " + std::to_string(grid.dt));
  }
  if (grid.samples < 2) {
    fail("signature.grid.samples must be >= 2, got " + std::to_string(grid.samples));
  }
  const int n = signature.joints();
  if (n < 1) fail("signature has no joints (f1 has 0 rows)");
  checkMatrix(signature.f1, "signature.f1", n, grid.samples);
  checkMatrix(signature.f2, "signature.f2", n, grid.samples);
  checkMatrix(signature.f3, "signature.f3", n, grid.samples);
  checkMatrix(signature.f4, "signature.f4", n, grid.samples);
  if (limits.u_min.size() != n || limits.u_max.size() != n) {
    std::ostringstream os;
    os << "limits.u_min / u_max have sizes " << limits.u_min.size() << " / "
       << limits.u_max.size() << ", expected " << n << " (one per joint)";
    fail(os.str());
  }
  for (int j = 0; j < n; ++j) {
    if (!std::isfinite(limits.u_min(j)) || !std::isfinite(limits.u_max(j)) ||
        !(limits.u_min(j) < limits.u_max(j))) {
      std::ostringstream os;
      os << "limits for joint " << j << " must be finite with u_min < u_max, got [" << limits.u_min(j)
         << ", " << limits.u_max(j) << "]";
      fail(os.str());
    }
  }
  if (!std::isfinite(limits.lambda_min) || limits.lambda_min < 0.0) {
    fail("limits.lambda_min must be finite and >= 0 (0 = no speed cap), got " +
         std::to_string(limits.lambda_min));
  }
  if (!std::isfinite(limits.lambda_max) || !(limits.lambda_max > limits.lambda_min) ||
      !(limits.lambda_max > 0.0)) {
    fail("limits.lambda_max must be finite and > lambda_min, got " +
         std::to_string(limits.lambda_max));
  }
  for (const auto& [m, name] : {std::pair<const Eigen::MatrixXd*, const char*>{&limits.u_min_path, "limits.u_min_path"},
                                {&limits.u_max_path, "limits.u_max_path"}}) {
    if (m->size() != 0) checkMatrix(*m, name, n, grid.samples);
  }
  // Without per-sample limits the per-joint check above is the same check.
  const bool path_limits = limits.u_min_path.size() != 0 || limits.u_max_path.size() != 0;
  for (int k = 0; path_limits && k < grid.samples; ++k) {
    for (int j = 0; j < n; ++j) {
      if (!(detail::uMinAt(limits, j, k) < detail::uMaxAt(limits, j, k))) {
        std::ostringstream os;
        os << "limits for joint " << j << " at sample " << k << " (u_min/u_max with u_min_path/"
           << "u_max_path) must have u_min < u_max, got [" << detail::uMinAt(limits, j, k) << ", "
           << detail::uMaxAt(limits, j, k) << "]";
        fail(os.str());
      }
    }
  }
  auto check_x = [&](double lo, double hi, const char* name) {
    if (!std::isfinite(lo) || lo < 0.0 || std::isnan(hi) || !(hi >= lo) || !(hi > 0.0)) {
      std::ostringstream os;
      os << "limits." << name << "_min / " << name << "_max (bounds on x = 1/lambda^2) must satisfy "
         << "0 <= min <= max, max > 0, min finite; got [" << lo << ", " << hi << "]";
      fail(os.str());
    }
  };
  check_x(limits.x_start_min, limits.x_start_max, "x_start");
  check_x(limits.x_end_min, limits.x_end_max, "x_end");
  if (limits.lambda_min_samples.size() != 0) {
    if (limits.lambda_min_samples.size() != grid.samples) {
      fail("limits.lambda_min_samples has " + std::to_string(limits.lambda_min_samples.size()) +
           " samples, the signature " + std::to_string(grid.samples));
    }
    for (int k = 0; k < grid.samples; ++k) {
      if (!std::isfinite(limits.lambda_min_samples(k)) || !(limits.lambda_min_samples(k) > 0.0)) {
        fail("limits.lambda_min_samples(" + std::to_string(k) + ") must be finite and > 0");
      }
    }
  }
  if (limits.joint_velocity_max) {
    const Eigen::VectorXd& v = *limits.joint_velocity_max;
    if (v.size() != n) {
      fail("limits.joint_velocity_max has size " + std::to_string(v.size()) + ", expected " +
           std::to_string(n));
    }
    for (int j = 0; j < n; ++j) {
      if (!std::isfinite(v(j)) || !(v(j) > 0.0)) {
        fail("limits.joint_velocity_max(" + std::to_string(j) + ") must be finite and > 0");
      }
    }
    checkMatrix(limits.base_joint_velocity, "limits.base_joint_velocity", n, grid.samples);
  } else if (limits.base_joint_velocity.size() != 0) {
    checkMatrix(limits.base_joint_velocity, "limits.base_joint_velocity", n, grid.samples);
  }
}

void evaluatePlan(const DynamicsSignature& sig, const PlannerLimits& limits,
                  int validation_refinement, double binding_tolerance, Plan& plan) {
  const int n = sig.joints();
  const int N = sig.grid.samples;
  const double dt = sig.grid.dt;
  if (plan.u.rows() != n || plan.u.cols() != N) plan.u.resize(n, N);
  if (plan.worst_excess_fine.size() != n) plan.worst_excess_fine.resize(n);
  plan.worst_excess_fine.setZero();
  double worst = std::numeric_limits<double>::infinity();
  int near_small[16] = {};
  std::vector<int> near_big;
  if (n > 16) near_big.assign(static_cast<std::size_t>(n), 0);
  int* near = n > 16 ? near_big.data() : near_small;
  // Raw column-major views (the stores to plan.u cannot alias them).
  const double* f1 = sig.f1.data();
  const double* f2 = sig.f2.data();
  const double* f3 = sig.f3.data();
  const double* f4 = sig.f4.data();
  const double* lambda = plan.lambda.data();
  const double* dlambda = plan.dlambda.data();
  double* u_out = plan.u.data();
  double* excess = plan.worst_excess_fine.data();
  const double* u_min = limits.u_min.data();
  const double* u_max = limits.u_max.data();
  const double* lo_path = limits.u_min_path.size() != 0 ? limits.u_min_path.data() : nullptr;
  const double* hi_path = limits.u_max_path.size() != 0 ? limits.u_max_path.data() : nullptr;
  auto loAt = [&](int j, int k) { return lo_path ? std::max(u_min[j], lo_path[j + k * n]) : u_min[j]; };
  auto hiAt = [&](int j, int k) { return hi_path ? std::min(u_max[j], hi_path[j + k * n]) : u_max[j]; };
  auto xAt = [&](int k) { return 1.0 / (lambda[k] * lambda[k]); };
  const double* bend = plan.bend.size() == N - 1 && N > 1 ? plan.bend.data() : nullptr;
  double x_prev = 0.0, x = N > 0 ? xAt(0) : 0.0;
  for (int k = 0; k < N; ++k) {
    const double l = lambda[k];
    const double inv = 1.0 / l;
    const double acc = -dlambda[k] * x * inv;  // -lambda'/lambda^3 = x'/2
    const double x_next = k + 1 < N ? xAt(k + 1) : 0.0;
    // The one-sided x'/2 of the intervals meeting at t_k.
    const double half_left = k > 0 ? 0.5 * (x - x_prev - (bend ? bend[k - 1] : 0.0)) / dt : 0.0;
    const double half_right = k + 1 < N ? 0.5 * (x_next - x + (bend ? bend[k] : 0.0)) / dt : 0.0;
    for (int j = 0; j < n; ++j) {
      const int c = j + k * n;
      const double base = f1[c] + f2[c] * inv + f3[c] * x;
      const double u = base + f4[c] * acc;
      u_out[c] = u;
      const double lo = loAt(j, k), hi = hiAt(j, k);
      const double m = std::min(u - lo, hi - u);
      if (m < worst) worst = m;
      if (-m > excess[j]) excess[j] = -m;
      // Riding: either one-sided current (the intervals' ends) near a limit.
      double ride = m;
      if (k > 0) {
        const double us = base + f4[c] * half_left;
        ride = std::min(ride, std::min(us - lo, hi - us));
      }
      if (k + 1 < N) {
        const double us = base + f4[c] * half_right;
        ride = std::min(ride, std::min(us - lo, hi - us));
      }
      if (ride < binding_tolerance) ++near[j];
    }
    x_prev = x;
    x = x_next;
  }
  double worst_fine = worst;
  const int R = validation_refinement < 1 ? 1 : validation_refinement;
  const double inv_R = 1.0 / R;
  // Per-point constants of the check grid (tau, 1 - tau, 1 - 2 tau) and the
  // per-point margins of one joint (reduced after the loop, which vectorises).
  constexpr int kStack = 64;
  double small[6][kStack + 1];
  std::vector<double> big;
  if (R > kStack) big.resize(static_cast<std::size_t>(6 * (R + 1)));
  auto row = [&](int i) { return R > kStack ? big.data() + i * (R + 1) : small[i]; };
  double* xs = row(0);
  double* ws = row(1);
  double* taus = row(2);
  double* rests = row(3);
  double* slopes = row(4);
  double* mg = row(5);
  for (int m = 0; m <= R; ++m) {
    taus[m] = m * inv_R;
    rests[m] = 1.0 - taus[m];
    slopes[m] = 1.0 - 2.0 * taus[m];
  }
  // Minimum of the quadratic with Bernstein coefficients q0, q1, q2 on
  // [t_lo, t_hi] within [0, 1].
  auto quadraticMin = [](double q0, double q1, double q2, double t_lo, double t_hi) {
    const double c1 = 2.0 * (q1 - q0), c2 = q0 - 2.0 * q1 + q2;
    auto at = [&](double t) { return q0 + (c1 + c2 * t) * t; };
    double v = std::min(at(t_lo), at(t_hi));
    if (c2 > 0.0) {
      const double t = -0.5 * c1 / c2;
      if (t > t_lo && t < t_hi) v = std::min(v, at(t));
    }
    return v;
  };
  double x1 = N > 0 ? xAt(0) : 0.0, w1 = std::sqrt(x1);
  for (int k = 0; k + 1 < N && R > 1; ++k) {
    const double x0 = x1, w0 = w1;
    x1 = xAt(k + 1);
    w1 = std::sqrt(x1);
    const double half_dx = 0.5 * (x1 - x0) / dt;
    // Bent interval: x(tau) = linear + b tau (1 - tau), x'/2 = half_dx + hb (1 - 2 tau).
    const double b = bend ? bend[k] : 0.0, hb = 0.5 * b / dt;
    const double w_lo = b < 0.0 ? std::sqrt(std::max(std::min(x0, x1) + 0.25 * b, 0.0)) : std::min(w0, w1);
    const double w_hi = b > 0.0 ? std::sqrt(std::max(x0, x1) + 0.25 * b) : std::max(w0, w1);
    // Unbent: sqrt(x) minus its chord lies in [0, concave] (the tangent at the
    // middle bounds it), NaN until a joint needs it.
    double concave = std::numeric_limits<double>::quiet_NaN();
    bool filled = false;
    for (int j = 0; j < n; ++j) {
      const int c = j + k * n, d = c + n;
      const double a1 = f1[c], b1 = f1[d], a2 = f2[c], b2 = f2[d];
      const double a3 = f3[c], b3 = f3[d];
      const double a4 = f4[c] * half_dx, b4 = f4[d] * half_dx;
      const double lo0 = loAt(j, k), lo1 = loAt(j, k + 1);
      const double hi0 = hiAt(j, k), hi1 = hiAt(j, k + 1);
      // A lower bound on the interval's margin: where it is above what the
      // check grid could change (the worst so far and 0, with a slack far
      // above rounding) the points are not evaluated.
      const double slack = 1e-9 * (1.0 + std::abs(lo0) + std::abs(lo1) + std::abs(hi0) + std::abs(hi1));
      const double threshold = std::max(worst_fine, 0.0) + slack;
      bool ends_only = false;
      if (b == 0.0) {
        // Unbent: u without the sqrt term is a quadratic in tau (Bernstein
        // coefficients from the linear f1, f4 part and f3 x), f2 sqrt(x) is
        // f2 times the chord of sqrt(x) (a quadratic) plus f2 times [0,
        // concave]. Its hull bounds the margin on the interval; its minimum on
        // [1/R, 1 - 1/R] bounds the interior points, which often cannot change
        // the figures where the ends can (a joint that rides its limit): then
        // only the ends are evaluated (the same expressions as below).
        if (std::isnan(concave)) {
          const double wm = std::sqrt(0.5 * (x0 + x1)), tilt = 0.25 * (x1 - x0) / wm;
          concave = std::max(std::max(wm - tilt - w0, wm + tilt - w1), 0.0);
        }
        const double l0 = a1 + a4, l2 = b1 + b4;
        const double u0 = l0 + a3 * x0 + a2 * w0, u2 = l2 + b3 * x1 + b2 * w1;
        const double u1 = 0.5 * (l0 + l2 + a3 * x1 + b3 * x0 + a2 * w1 + b2 * w0);
        const double dn = std::min(std::min(a2, b2), 0.0) * concave, up = std::max(std::max(a2, b2), 0.0) * concave;
        const double q0 = u0 - lo0, q1 = u1 - 0.5 * (lo0 + lo1), q2 = u2 - lo1;
        const double r0 = hi0 - u0, r1 = 0.5 * (hi0 + hi1) - u1, r2 = hi1 - u2;
        if (std::min(std::min(q0, std::min(q1, q2)) + dn, std::min(r0, std::min(r1, r2)) - up) > threshold) continue;
        const double t_lo = inv_R, t_hi = 1.0 - inv_R;
        ends_only = std::min(quadraticMin(q0, q1, q2, t_lo, t_hi) + dn, quadraticMin(r0, r1, r2, t_lo, t_hi) - up) > threshold;
      } else {
        // Bent: the part without the sqrt is a cubic, its hull (the inner
        // Bernstein coefficients are blends of the ends and c1 + d1, c1 + d2),
        // and corner bounds of the sqrt part.
        const double e0 = f4[c] * hb, e1 = f4[d] * hb;
        const double c0 = a1 + a4 + a3 * x0 + e0, c2 = b1 + b4 + b3 * x1 - e1;
        const double c1 = 0.5 * (a1 + a4 + a3 * x1 + b1 + b4 + b3 * x0);
        const double d1 = 0.5 * ((e1 - e0) + b * a3), d2 = 0.5 * ((e1 - e0) + b * b3);
        const double c1lo = c1 + std::min(d1, d2), c1hi = c1 + std::max(d1, d2);
        const double p1 = a2 * w_lo, p2 = a2 * w_hi, p3 = b2 * w_lo, p4 = b2 * w_hi;
        const double smin = std::min({p1, p2, p3, p4}), smax = std::max({p1, p2, p3, p4});
        const double bound = std::min({c0 - lo0, c1lo - 0.5 * (lo0 + lo1), c2 - lo1}) + smin;
        const double bound_hi = std::min({hi0 - c0, 0.5 * (hi0 + hi1) - c1hi, hi1 - c2}) - smax;
        if (std::min(bound, bound_hi) > threshold) continue;
      }
      double low = std::numeric_limits<double>::infinity();
      if (ends_only) {
        for (const int m : {0, R}) {
          const double tau = taus[m], rest = rests[m];
          const double xm = m == 0 ? x0 : x1, w = m == 0 ? w0 : w1;  // the ends: x_k, x_{k+1}
          const double u = rest * (a1 + a2 * w + a3 * xm + a4) + tau * (b1 + b2 * w + b3 * xm + b4);
          const double l = u - (rest * lo0 + tau * lo1), h = (rest * hi0 + tau * hi1) - u;
          const double mm = h < l ? h : l;
          low = mm < low ? mm : low;
        }
      } else {
        if (!filled) {
          for (int m = 0; m <= R; ++m) {
            xs[m] = rests[m] * x0 + taus[m] * x1 + b * taus[m] * rests[m];
            ws[m] = std::sqrt(xs[m]);
          }
          filled = true;
        }
        if (b == 0.0) {
          for (int m = 0; m <= R; ++m) {
            const double tau = taus[m], rest = rests[m], xm = xs[m], w = ws[m];
            const double u = rest * (a1 + a2 * w + a3 * xm + a4) + tau * (b1 + b2 * w + b3 * xm + b4);
            const double l = u - (rest * lo0 + tau * lo1), h = (rest * hi0 + tau * hi1) - u;
            mg[m] = h < l ? h : l;
          }
        } else {
          const double fc = f4[c], fd = f4[d];
          for (int m = 0; m <= R; ++m) {
            const double tau = taus[m], rest = rests[m], xm = xs[m], w = ws[m];
            const double g = hb * slopes[m];
            const double u = rest * (a1 + a2 * w + a3 * xm + a4 + fc * g) + tau * (b1 + b2 * w + b3 * xm + b4 + fd * g);
            const double l = u - (rest * lo0 + tau * lo1), h = (rest * hi0 + tau * hi1) - u;
            mg[m] = h < l ? h : l;
          }
        }
        for (int m = 0; m <= R; ++m) low = mg[m] < low ? mg[m] : low;
      }
      if (low < worst_fine) worst_fine = low;
      if (-low > excess[j]) excess[j] = -low;
    }
  }
  plan.worst_margin = worst;
  plan.worst_margin_fine = worst_fine;
  int best = 0;
  for (int j = 1; j < n; ++j) {
    if (near[j] > near[best]) best = j;
  }
  plan.binding_joint = best;
  plan.binding_fraction = static_cast<double>(near[best]) / N;
}

}  // namespace undertow
