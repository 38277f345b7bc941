#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "undertow/planner/planner.hpp"

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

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

// True when the sum of a[0 .. size) is finite, which every entry then is (an
// inf or NaN makes any sum inf or NaN); false also when a finite sum
// overflows.
bool sumFinite(const double* a, Eigen::Index size) {
  double sum = 0.0;
  Eigen::Index i = 0;
#if defined(__SSE2__)
  // Eight at a time into four aligned pairs (the first entry alone when a is
  // not 16-byte aligned).
  if (size > 0 && (reinterpret_cast<std::uintptr_t>(a) & 15) != 0) sum = a[i++];
  __m128d s0 = _mm_setzero_pd(), s1 = s0, s2 = s0, s3 = s0;
  for (; i + 8 <= size; i += 8) {
    s0 = _mm_add_pd(s0, _mm_load_pd(a + i));
    s1 = _mm_add_pd(s1, _mm_load_pd(a + i + 2));
    s2 = _mm_add_pd(s2, _mm_load_pd(a + i + 4));
    s3 = _mm_add_pd(s3, _mm_load_pd(a + i + 6));
  }
  const __m128d s = _mm_add_pd(_mm_add_pd(s0, s1), _mm_add_pd(s2, s3));
  sum += _mm_cvtsd_f64(s) + _mm_cvtsd_f64(_mm_unpackhi_pd(s, s));
#endif
  for (; i < size; ++i) sum += a[i];
  return std::isfinite(sum);
}

void checkMatrix(const Eigen::MatrixXd& m, const char* name, int joints, int samples) {
  if (m.rows() != joints || m.cols() != samples) {
    std::ostringstream os;
    os << name << " is " << m.rows() << " x " << m.cols() << ", expected " << joints << " x "
       << samples << " (joints x samples)";
    fail(os.str());
  }
  if (sumFinite(m.data(), m.size())) return;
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

namespace {

// Per joint: the extremes of u at the samples and with the one-sided
// currents (constant limits: the same margins, rounding is monotone), the
// last right-hand current, the limits and them moved in by the bounds' slack,
// the samples riding a limit.
struct JointTrack {
  double u_lo, u_hi, a_lo, a_hi, q_prev, lo, hi, lo_s, hi_s;
  int near;
};

// evaluatePlan in one pass over the samples, interval k - 1 checked at
// sample k; kPath: per-sample limits, kViscous: f2 not all 0, kInner: the
// check grid has interior points (validation_refinement > 1).
template <bool kPath, bool kViscous, bool kInner>
void evaluateImpl(const DynamicsSignature& sig, const PlannerLimits& limits, int validation_refinement,
                  double binding_tolerance, Plan& plan, JointTrack* track) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const int n = sig.joints();
  const int N = sig.grid.samples;
  const double dt = sig.grid.dt, inv_dt = 1.0 / dt;
  const int R = kInner ? validation_refinement : 1;
  double* excess = plan.worst_excess_fine.data();
  // Raw column-major views (the stores to plan.u cannot alias them).
  const double* f1 = sig.f1.data();
  const double* f2 = sig.f2.data();
  const double* f3 = sig.f3.data();
  const double* f4 = sig.f4.data();
  const double* lambda = plan.lambda.data();
  const double* dlambda = plan.dlambda.data();
  double* u_out = plan.u.data();
  const double* u_min = limits.u_min.data();
  const double* u_max = limits.u_max.data();
  const double* lo_path = limits.u_min_path.size() != 0 ? limits.u_min_path.data() : nullptr;
  const double* hi_path = limits.u_max_path.size() != 0 ? limits.u_max_path.data() : nullptr;
  auto loAt = [&](int j, int k) { return kPath && lo_path ? std::max(u_min[j], lo_path[j + k * n]) : u_min[j]; };
  auto hiAt = [&](int j, int k) { return kPath && hi_path ? std::min(u_max[j], hi_path[j + k * n]) : u_max[j]; };
  auto xAt = [&](int k) { return 1.0 / (lambda[k] * lambda[k]); };
  const double* bend = plan.bend.size() == N - 1 && N > 1 ? plan.bend.data() : nullptr;
  // Slack of the bounds against the points' rounding.
  auto slackOf = [](double lo0, double lo1, double hi0, double hi1) {
    return 1e-9 * (1.0 + std::abs(lo0) + std::abs(lo1) + std::abs(hi0) + std::abs(hi1));
  };
  for (int j = 0; j < n; ++j) {
    JointTrack& t = track[j];
    t.u_lo = t.a_lo = kInf;
    t.u_hi = t.a_hi = -kInf;
    t.q_prev = 0.0;
    t.lo = u_min[j];
    t.hi = u_max[j];
    const double slack = slackOf(t.lo, t.lo, t.hi, t.hi);
    t.lo_s = t.lo + slack;
    t.hi_s = t.hi - slack;
    t.near = 0;
  }
  double worst = kInf, worst_fine = kInf, worst_inner = kInf;
  // The lowest margin so far bounds the final worst margin above.
  double lowest = kInf;
  // The interior check points tau = m / R, 0 < m < R: per-point constants
  // (tau, 1 - tau, 1 - 2 tau), x and sqrt(x) of the interval, and the margins
  // of one joint (reduced after the loop, which vectorises).
  const double inv_R = 1.0 / R;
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
  // The interior is tau = 1/2 + s, |s| <= h.
  const double end_weight = (1.0 - inv_R) * (1.0 - inv_R) * (1.0 - inv_R) + inv_R * inv_R * inv_R;
  const double h = 0.5 - inv_R, h2 = h * h, h3 = h2 * h, h2_3 = h2 * (1.0 / 3.0), h_3 = h * (1.0 / 3.0);
  // The one-sided currents at t_k are the check grid's interval ends: with
  // R > 1 they enter the fine figures (+inf: they do not).
  const double ends_off = R > 1 ? 0.0 : kInf;
  double x_prev = 0.0, x = N > 0 ? xAt(0) : 0.0, w_prev = 0.0;
  for (int k = 0; k < N; ++k) {
    const double l = lambda[k];
    const double inv = 1.0 / l;
    const double acc = -dlambda[k] * x * inv;  // -lambda'/lambda^3 = x'/2
    const double x_next = k + 1 < N ? xAt(k + 1) : 0.0;
    // The one-sided x'/2 of the intervals meeting at t_k (a missing side
    // repeats the other; acc alone without intervals).
    double half_left = k > 0 ? 0.5 * (x - x_prev - (bend ? bend[k - 1] : 0.0)) / dt : 0.0;
    double half_right = k + 1 < N ? 0.5 * (x_next - x + (bend ? bend[k] : 0.0)) / dt : 0.0;
    if (k == 0) half_left = N > 1 ? half_right : acc;
    if (k + 1 == N) half_right = N > 1 ? half_left : acc;
    // Interval k - 1: x(tau) = linear + b tau (1 - tau); sqrt(x) there is
    // within e_abs of its chord: concave (b >= 0; the unbent x's where b <
    // 0), above it by at most twice its middle's height; b < 0 adds the
    // bend's b tau (1 - tau) / (sqrt(x) + sqrt(x_linear)) >= b / 4 max
    // lambda. Not finite: no bound.
    const bool inner = kInner && k > 0;
    const double x0 = x_prev, x1 = x, w0 = w_prev, w1 = inv;
    const double b = inner && bend ? bend[k - 1] : 0.0;
    const double db = b * inv_dt, dx = x1 - x0, dw = w1 - w0;
    double e_abs = 0.0;
    if (kViscous && inner) {
      const double wm = std::sqrt(0.5 * (x0 + x1) + (b > 0.0 ? 0.25 * b : 0.0));
      const double e_hi = std::max(2.0 * (wm - 0.5 * (w0 + w1)), 0.0);
      const double e_lo = b < 0.0 ? 0.25 * b * std::max(lambda[k - 1], l) : 0.0;
      e_abs = std::max(e_hi, -e_lo);
      if (!(e_abs < kInf)) e_abs = kInf;  // NaN too: no bound
    }
    bool filled = false;
    // Interval k - 1's interior points of joint j where the first bound does
    // not clear the threshold: the span's Bernstein hull, else the points.
    auto interior = [&](int j, double q0, double s1, double s2, double q2, double s_lo, double s_hi,
                        double lo0, double lo1, double hi0, double hi1, double threshold) {
      // P(1/2 + s) = d0 + d1 s + d2 s^2 + d3 s^3 (Bernstein p0 = q0, p1 =
      // s1 / 3, p2 = s2 / 3, p3 = q2), its Bernstein coefficients on the span
      // E -+ O, M -+ N.
      const double ends = q0 + q2, rise = q2 - q0, mid = s1 + s2, tilt = s2 - s1;
      const double d0 = 0.125 * (ends + mid), d1 = 0.75 * rise + 0.25 * tilt;
      const double d2 = 1.5 * ends - 0.5 * mid, d3 = rise - tilt;
      const double E = d0 + h2 * d2, O = h * d1 + h3 * d3;
      const double M = d0 - h2_3 * d2, Nn = h_3 * d1 - h3 * d3;
      double low, high;
      if (kPath) {
        const double lm = 0.5 * (lo0 + lo1), ls = lo1 - lo0, hm = 0.5 * (hi0 + hi1), hs = hi1 - hi0;
        low = std::min(E - lm - std::abs(O - h * ls), M - lm - std::abs(Nn - h * (1.0 / 3.0) * ls));
        high = std::min(hm - E - std::abs(h * hs - O), hm - M - std::abs(h * (1.0 / 3.0) * hs - Nn));
      } else {
        const double ao = std::abs(O), an = std::abs(Nn);
        low = std::min(E - ao, M - an) - lo0;
        high = hi0 - std::max(E + ao, M + an);
      }
      if (std::min(low + s_lo, high - s_hi) > threshold) return;
      if (!filled) {
        for (int m = 1; m < R; ++m) {
          xs[m] = rests[m] * x0 + taus[m] * x1 + b * taus[m] * rests[m];
          ws[m] = std::sqrt(xs[m]);
        }
        filled = true;
      }
      const int c = j + (k - 1) * n, d = c + n;
      const double a1 = f1[c], b1 = f1[d], a2 = f2[c], b2 = f2[d], a3 = f3[c], b3 = f3[d];
      const double fc = f4[c], fd = f4[d];
      const double half_dx = 0.5 * (x1 - x0) / dt, hb = 0.5 * b / dt;
      const double a4 = fc * half_dx, b4 = fd * half_dx;
      for (int m = 1; m < R; ++m) {
        const double tau = taus[m], rest = rests[m], xm = xs[m], w = ws[m];
        const double g = hb * slopes[m];
        const double u = rest * (a1 + a2 * w + a3 * xm + a4 + fc * g) + tau * (b1 + b2 * w + b3 * xm + b4 + fd * g);
        const double ml = u - (rest * lo0 + tau * lo1), mh = (rest * hi0 + tau * hi1) - u;
        mg[m] = mh < ml ? mh : ml;
      }
      double mn = kInf;
      for (int m = 1; m < R; ++m) mn = mg[m] < mn ? mg[m] : mn;
      if (mn < worst_inner) worst_inner = mn;
      if (mn < lowest) lowest = mn;
      if (-mn > excess[j]) excess[j] = -mn;
    };
    const double t0 = std::max(lowest, 0.0);
    for (int j = 0; j < n; ++j) {
      JointTrack& t = track[j];
      const int c = j + k * n;
      const double base = f1[c] + f2[c] * inv + f3[c] * x;
      const double u = base + f4[c] * acc;
      u_out[c] = u;
      const double ul = base + f4[c] * half_left, ur = base + f4[c] * half_right;
      double ride;
      if (kPath) {
        const double lo = loAt(j, k), hi = hiAt(j, k);
        const double m = std::min(u - lo, hi - u);
        const double ends = std::min(std::min(ul - lo, hi - ul), std::min(ur - lo, hi - ur));
        worst = m < worst ? m : worst;
        const double fine = ends + ends_off;
        worst_fine = fine < worst_fine ? fine : worst_fine;
        const double e = -m > excess[j] ? -m : excess[j];
        excess[j] = -fine > e ? -fine : e;
        ride = std::min(m, ends);
      } else {
        const double e_min = ul < ur ? ul : ur, e_max = ul > ur ? ul : ur;
        const double a_min = u < e_min ? u : e_min, a_max = u > e_max ? u : e_max;
        t.u_lo = u < t.u_lo ? u : t.u_lo;
        t.u_hi = u > t.u_hi ? u : t.u_hi;
        if (kInner) {
          t.a_lo = a_min < t.a_lo ? a_min : t.a_lo;
          t.a_hi = a_max > t.a_hi ? a_max : t.a_hi;
        }
        ride = std::min(a_min - t.lo, t.hi - a_max);
      }
      // Riding: either one-sided current (the intervals' ends) near a limit.
      t.near += ride < binding_tolerance ? 1 : 0;
      if (!kInner) continue;
      lowest = ride < lowest ? ride : lowest;
      if (inner) {
        // Interval k - 1's cubic part, u(0) = q0, u(1) = q2, and 3 p1, 3 p2
        // (q1: twice the quadratic's middle coefficient); f2 times sqrt(x)
        // minus its chord in [s_lo, s_hi].
        const int p = c - n;
        const double fc = f4[p], fd = f4[c], a3 = f3[p], b3 = f3[c];
        const double q0 = t.q_prev, q2 = ul;
        double q1 = q0 + q2 + (fd - fc) * db + (a3 - b3) * dx;
        double s_lo = 0.0, s_hi = 0.0;
        if (kViscous) {
          const double a2 = f2[p], b2 = f2[c];
          q1 += (a2 - b2) * dw;
          // |f2 e| <= max |f2| max |e|.
          s_hi = std::max(std::abs(a2), std::abs(b2)) * e_abs;
          s_lo = -s_hi;
        }
        const double s1 = q0 + q1 + b * a3, s2 = q1 + q2 + b * b3;
        if (kPath) {
          const double lo0 = loAt(j, k - 1), lo1 = loAt(j, k), hi0 = hiAt(j, k - 1), hi1 = hiAt(j, k);
          const double threshold = t0 + slackOf(lo0, lo1, hi0, hi1);
          const double p1 = s1 * (1.0 / 3.0), p2 = s2 * (1.0 / 3.0);
          const double dlo = (lo1 - lo0) * (1.0 / 3.0), dhi = (hi1 - hi0) * (1.0 / 3.0);
          const double low = std::min(std::min(q0 - lo0, p1 - (lo0 + dlo)), std::min(p2 - (lo1 - dlo), q2 - lo1));
          const double high = std::min(std::min(hi0 - q0, (hi0 + dhi) - p1), std::min((hi1 - dhi) - p2, hi1 - q2));
          if (!(std::min(low + s_lo, high - s_hi) > threshold)) {
            interior(j, q0, s1, s2, q2, s_lo, s_hi, lo0, lo1, hi0, hi1, threshold);
          }
        } else {
          // On the span P is within the inner coefficients' range widened
          // by at most the ends' weights' sum (1 - al)^3 + al^3 times the
          // ends' excess over it; that inside the limits moved in by t0 and
          // the slack.
          const double p1 = s1 * (1.0 / 3.0), p2 = s2 * (1.0 / 3.0);
          const double p_hi = std::max(p1, p2), p_lo = std::min(p1, p2);
          const double top = p_hi + end_weight * std::max(std::max(q0, q2) - p_hi, 0.0);
          const double bottom = p_lo - end_weight * std::max(p_lo - std::min(q0, q2), 0.0);
          const double ok = std::min(bottom + s_lo - (t.lo_s + t0), (t.hi_s - t0) - (top + s_hi));
          if (!(ok > 0.0)) {
            interior(j, q0, s1, s2, q2, s_lo, s_hi, t.lo, t.lo, t.hi, t.hi, t0 + (t.lo_s - t.lo));
          }
        }
      }
      t.q_prev = ur;
    }
    x_prev = x;
    x = x_next;
    w_prev = inv;
  }
  if (!kPath) {
    for (int j = 0; j < n; ++j) {
      const JointTrack& t = track[j];
      const double m = std::min(t.u_lo - t.lo, t.hi - t.u_hi);
      const double fine = std::min(t.a_lo - t.lo, t.hi - t.a_hi) + ends_off;
      worst = m < worst ? m : worst;
      worst_fine = fine < worst_fine ? fine : worst_fine;
      const double e = -m > excess[j] ? -m : excess[j];
      excess[j] = -fine > e ? -fine : e;
    }
  }
  worst_fine = worst < worst_fine ? worst : worst_fine;
  worst_fine = worst_inner < worst_fine ? worst_inner : worst_fine;
  plan.worst_margin = worst;
  plan.worst_margin_fine = worst_fine;
}

}  // namespace

void evaluatePlan(const DynamicsSignature& sig, const PlannerLimits& limits,
                  int validation_refinement, double binding_tolerance, Plan& plan) {
  const int n = sig.joints();
  const int N = sig.grid.samples;
  if (plan.u.rows() != n || plan.u.cols() != N) plan.u.resize(n, N);
  if (plan.worst_excess_fine.size() != n) plan.worst_excess_fine.resize(n);
  plan.worst_excess_fine.setZero();
  JointTrack track_small[16];
  std::vector<JointTrack> track_big;
  if (n > 16) track_big.resize(static_cast<std::size_t>(n));
  JointTrack* track = n > 16 ? track_big.data() : track_small;
  const bool path = limits.u_min_path.size() != 0 || limits.u_max_path.size() != 0;
  const bool viscous = sig.f2.lpNorm<Eigen::Infinity>() != 0.0;
  auto run = [&](auto path_t, auto viscous_t) {
    constexpr bool kPath = decltype(path_t)::value, kViscous = decltype(viscous_t)::value;
    if (validation_refinement > 1) {
      evaluateImpl<kPath, kViscous, true>(sig, limits, validation_refinement, binding_tolerance, plan, track);
    } else {
      evaluateImpl<kPath, kViscous, false>(sig, limits, validation_refinement, binding_tolerance, plan, track);
    }
  };
  using Yes = std::true_type;
  using No = std::false_type;
  if (path) {
    if (viscous) run(Yes{}, Yes{});
    else run(Yes{}, No{});
  } else {
    if (viscous) run(No{}, Yes{});
    else run(No{}, No{});
  }
  int best = 0;
  for (int j = 1; j < n; ++j) {
    if (track[j].near > track[best].near) best = j;
  }
  plan.binding_joint = best;
  plan.binding_fraction = static_cast<double>(track[best].near) / N;
}

}  // namespace undertow
