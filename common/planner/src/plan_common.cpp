#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "undertow/planner/planner.hpp"

#include "compiler_support.hpp"

#if UNDERTOW_SSE2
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
#if UNDERTOW_SSE2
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

// True when every entry of a[0 .. size) is 0 (either sign).
bool allZero(const double* a, Eigen::Index size) {
  std::uint64_t bits = 0;
  Eigen::Index i = 0;
  auto add = [&](double v) {
    std::uint64_t b = 0;
    std::memcpy(&b, &v, sizeof b);
    bits |= b;
  };
#if UNDERTOW_SSE2
  // Four at a time, the bits or-ed in two aligned pairs (the first entry
  // alone when a is not 16-byte aligned).
  if (size > 0 && (reinterpret_cast<std::uintptr_t>(a) & 15) != 0) add(a[i++]);
  __m128d any = _mm_setzero_pd();
  for (; i + 4 <= size; i += 4) any = _mm_or_pd(any, _mm_or_pd(_mm_load_pd(a + i), _mm_load_pd(a + i + 2)));
  add(_mm_cvtsd_f64(any));
  add(_mm_cvtsd_f64(_mm_unpackhi_pd(any, any)));
#endif
  for (; i < size; ++i) add(a[i]);
  return (bits << 1) == 0;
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

// Two doubles, lane by lane: SSE2 where the target has it, else two scalars
// (the same operations either way). vmin(a, b) is a < b ? a : b and vmax(a,
// b) is a > b ? a : b, lane by lane (minsd / maxsd); std::min(a, b) is
// vmin(b, a) and std::max(a, b) vmax(b, a), NaN and signed zeros included.
#if UNDERTOW_SSE2
struct Pair {
  __m128d v;
};
inline Pair pairOf(double a) { return {_mm_set1_pd(a)}; }
inline Pair pairOf(double lo, double hi) { return {_mm_set_pd(hi, lo)}; }
inline Pair load(const double* p) { return {_mm_loadu_pd(p)}; }
inline Pair loadBoth(const double* p) { return {_mm_load1_pd(p)}; }
inline Pair loadTwo(const double* lo, const double* hi) { return {_mm_loadh_pd(_mm_load_sd(lo), hi)}; }
inline void storeLow(double* p, Pair a) { _mm_store_sd(p, a.v); }
inline void storeHigh(double* p, Pair a) { _mm_storeh_pd(p, a.v); }
inline double lane(Pair a, int i) { return i == 0 ? _mm_cvtsd_f64(a.v) : _mm_cvtsd_f64(_mm_unpackhi_pd(a.v, a.v)); }
// (a's high lane, b's low lane), (a's high lane in both).
inline Pair highLow(Pair a, Pair b) { return {_mm_shuffle_pd(a.v, b.v, 1)}; }
inline Pair highHigh(Pair a) { return {_mm_unpackhi_pd(a.v, a.v)}; }
inline Pair operator+(Pair a, Pair b) { return {_mm_add_pd(a.v, b.v)}; }
inline Pair operator-(Pair a, Pair b) { return {_mm_sub_pd(a.v, b.v)}; }
inline Pair operator*(Pair a, Pair b) { return {_mm_mul_pd(a.v, b.v)}; }
inline Pair operator/(Pair a, Pair b) { return {_mm_div_pd(a.v, b.v)}; }
inline Pair operator-(Pair a) { return {_mm_xor_pd(a.v, _mm_set1_pd(-0.0))}; }
inline Pair vsqrt(Pair a) { return {_mm_sqrt_pd(a.v)}; }
inline Pair vmin(Pair a, Pair b) { return {_mm_min_pd(a.v, b.v)}; }
inline Pair vmax(Pair a, Pair b) { return {_mm_max_pd(a.v, b.v)}; }
inline Pair vabs(Pair a) { return {_mm_andnot_pd(_mm_set1_pd(-0.0), a.v)}; }
// a where lane by lane x < y, else b.
inline Pair whereLess(Pair x, Pair y, Pair a, Pair b) {
  const __m128d m = _mm_cmplt_pd(x.v, y.v);
  return {_mm_or_pd(_mm_and_pd(m, a.v), _mm_andnot_pd(m, b.v))};
}
// Bit i set where lane i of a > b does not hold (NaN too).
inline int notGreater(Pair a, Pair b) { return _mm_movemask_pd(_mm_cmpngt_pd(a.v, b.v)); }
#else
struct Pair {
  double v[2];
};
inline Pair pairOf(double a) { return {{a, a}}; }
inline Pair pairOf(double lo, double hi) { return {{lo, hi}}; }
inline Pair load(const double* p) { return {{p[0], p[1]}}; }
inline Pair loadBoth(const double* p) { return pairOf(p[0]); }
inline Pair loadTwo(const double* lo, const double* hi) { return {{*lo, *hi}}; }
inline void storeLow(double* p, Pair a) { p[0] = a.v[0]; }
inline void storeHigh(double* p, Pair a) { p[0] = a.v[1]; }
inline double lane(Pair a, int i) { return a.v[i]; }
inline Pair highLow(Pair a, Pair b) { return {{a.v[1], b.v[0]}}; }
inline Pair highHigh(Pair a) { return {{a.v[1], a.v[1]}}; }
template <class Op>
inline Pair lanes(Pair a, Pair b, Op op) { return {{op(a.v[0], b.v[0]), op(a.v[1], b.v[1])}}; }
inline Pair operator+(Pair a, Pair b) { return lanes(a, b, [](double x, double y) { return x + y; }); }
inline Pair operator-(Pair a, Pair b) { return lanes(a, b, [](double x, double y) { return x - y; }); }
inline Pair operator*(Pair a, Pair b) { return lanes(a, b, [](double x, double y) { return x * y; }); }
inline Pair operator/(Pair a, Pair b) { return lanes(a, b, [](double x, double y) { return x / y; }); }
inline Pair operator-(Pair a) { return {{-a.v[0], -a.v[1]}}; }
inline Pair vsqrt(Pair a) { return {{std::sqrt(a.v[0]), std::sqrt(a.v[1])}}; }
inline Pair vmin(Pair a, Pair b) { return lanes(a, b, [](double x, double y) { return x < y ? x : y; }); }
inline Pair vmax(Pair a, Pair b) { return lanes(a, b, [](double x, double y) { return x > y ? x : y; }); }
inline Pair vabs(Pair a) { return {{std::abs(a.v[0]), std::abs(a.v[1])}}; }
inline Pair whereLess(Pair x, Pair y, Pair a, Pair b) {
  return {{x.v[0] < y.v[0] ? a.v[0] : b.v[0], x.v[1] < y.v[1] ? a.v[1] : b.v[1]}};
}
inline int notGreater(Pair a, Pair b) { return (a.v[0] > b.v[0] ? 0 : 1) | (a.v[1] > b.v[1] ? 0 : 2); }
#endif

// Per joint, over the samples of one lane each (two samples at a time, or
// one in both lanes): the extremes of u at the samples and with the one-sided
// currents (constant limits: the same margins, rounding is monotone), the
// last right-hand current (high lane), the samples riding a limit, the excess
// at the samples (per-sample limits); the limits and them moved in by the
// bounds' slack.
struct JointTrack {
  Pair u_lo, u_hi, a_lo, a_hi, q_prev, near, excess, lo, hi, lo_s, hi_s;
};

// The quantities of samples k, k + 1 (or k in both lanes) that every joint
// uses: 1 / lambda, x, x'/2 at the sample and of the intervals meeting there
// (left, right); of the interval ending there: its bend b, b / dt, dx,
// d(1 / lambda), the bound of f2's chord error and x at its start (x0).
struct SampleTerms {
  Pair inv, x, acc, left, right, b, db, dx, dw, e_abs, x0;
};

// evaluatePlan in one pass over the samples, two at a time (the first, the
// last and an odd one left over alone), interval k - 1 checked at sample k;
// kPath: per-sample limits, kViscous: f2 not all 0, kInner: the check grid
// has interior points (validation_refinement > 1). track: n joints.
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
  auto xAt = [&](int k) { return 1.0 / (lambda[k] * lambda[k]); };
  const double* bend = plan.bend.size() == N - 1 && N > 1 ? plan.bend.data() : nullptr;
  // Slack of the bounds against the points' rounding.
  auto slackOf = [](double lo0, double lo1, double hi0, double hi1) {
    return 1e-9 * (1.0 + std::abs(lo0) + std::abs(lo1) + std::abs(hi0) + std::abs(hi1));
  };
  for (int j = 0; j < n; ++j) {
    JointTrack& t = track[j];
    t.u_lo = t.a_lo = pairOf(kInf);
    t.u_hi = t.a_hi = pairOf(-kInf);
    t.q_prev = t.near = t.excess = pairOf(0.0);
    const double lo = u_min[j], hi = u_max[j];
    const double slack = slackOf(lo, lo, hi, hi);
    t.lo = pairOf(lo);
    t.hi = pairOf(hi);
    t.lo_s = pairOf(lo + slack);
    t.hi_s = pairOf(hi - slack);
  }
  double worst_inner = kInf;
  Pair worst = pairOf(kInf), worst_fine = worst;
  // The lowest margins so far (both lanes') bound the final worst margin
  // above.
  Pair lowest = worst;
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
  // The interval whose points xs, ws hold (-1: none).
  int filled = -1;
  // Interval k - 1's interior points of joint j where the first bound does
  // not clear the threshold: the span's Bernstein hull, else the points
  // (x0, x1, b: the interval's x and bend).
  auto interior = [&](int k, double x0, double x1, double b, int j, double q0, double s1, double s2, double q2,
                      double s_lo, double s_hi, double lo0, double lo1, double hi0, double hi1, double threshold) {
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
    if (filled != k) {
      for (int m = 1; m < R; ++m) {
        xs[m] = rests[m] * x0 + taus[m] * x1 + b * taus[m] * rests[m];
        ws[m] = std::sqrt(xs[m]);
      }
      filled = k;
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
    lowest = vmin(pairOf(mn), lowest);
    if (-mn > excess[j]) excess[j] = -mn;
  };
  // Every joint at samples k, k + 1 (kOne: k in both lanes; inner: interval
  // k - 1 is checked). Local copies of what the joints share: the Pair stores
  // may alias anything, the captures would be read again after each.
  auto joints = [&](int k, const SampleTerms& terms, bool inner, auto one_t) {
    constexpr bool kOne = decltype(one_t)::value;
    const SampleTerms s = terms;
    const int n_here = n;
    const double *F1s = f1, *F2s = f2, *F3s = f3, *F4s = f4, *lo_s_path = lo_path, *hi_s_path = hi_path;
    double* u_here = u_out;
    JointTrack* tracks = track;
    const Pair zero = pairOf(0.0), tolerance = pairOf(binding_tolerance), ends_off2 = pairOf(ends_off);
    const Pair third = pairOf(1.0 / 3.0), weight = pairOf(end_weight);
    Pair worst_here = worst, worst_fine_here = worst_fine, lowest_here = lowest;
    // The lowest margin so far, in both lanes.
    const Pair t0 = vmax(zero, vmin(lowest_here, highLow(lowest_here, lowest_here)));
    const Pair count = kOne ? pairOf(1.0, 0.0) : pairOf(1.0);
    for (int j = 0; j < n_here; ++j) {
      JointTrack& t = tracks[j];
      const int c = j + k * n_here;
      // a at samples k, k + 1 (kOne: k in both lanes), and at k - 1, k from
      // a at k - 1 and `at` (a at k, k + 1).
      auto in = [&](const double* a) { return kOne ? loadBoth(a + c) : loadTwo(a + c, a + c + n_here); };
      auto before = [&](const double* a, Pair at) {
        return kOne ? loadBoth(a + c - n_here) : highLow(loadBoth(a + c - n_here), at);
      };
      const Pair F1 = in(F1s), F2 = in(F2s), F3 = in(F3s), F4 = in(F4s);
      // The limits at k, k + 1 and at k - 1, k (constant: the joint's).
      Pair lo = t.lo, hi = t.hi, lo_before = t.lo, hi_before = t.hi;
      if (kPath && lo_s_path) {
        const Pair raw = in(lo_s_path);
        lo = vmax(raw, t.lo);
        if (inner) lo_before = vmax(before(lo_s_path, raw), t.lo);
      }
      if (kPath && hi_s_path) {
        const Pair raw = in(hi_s_path);
        hi = vmin(raw, t.hi);
        if (inner) hi_before = vmin(before(hi_s_path, raw), t.hi);
      }
      const Pair base = F1 + F2 * s.inv + F3 * s.x;
      const Pair u = base + F4 * s.acc;
      storeLow(u_here + c, u);
      if (!kOne) storeHigh(u_here + c + n_here, u);
      const Pair ul = base + F4 * s.left, ur = base + F4 * s.right;
      Pair ride;
      if (kPath) {
        const Pair m = vmin(hi - u, u - lo);
        const Pair ends = vmin(vmin(hi - ur, ur - lo), vmin(hi - ul, ul - lo));
        worst_here = vmin(m, worst_here);
        const Pair fine = ends + ends_off2;
        worst_fine_here = vmin(fine, worst_fine_here);
        t.excess = vmax(-fine, vmax(-m, t.excess));
        ride = vmin(ends, m);
      } else {
        const Pair e_min = vmin(ul, ur), e_max = vmax(ul, ur);
        const Pair a_min = vmin(u, e_min), a_max = vmax(u, e_max);
        t.u_lo = vmin(u, t.u_lo);
        t.u_hi = vmax(u, t.u_hi);
        if (kInner) {
          t.a_lo = vmin(a_min, t.a_lo);
          t.a_hi = vmax(a_max, t.a_hi);
        }
        ride = vmin(t.hi - a_max, a_min - t.lo);
      }
      // Riding: either one-sided current (the intervals' ends) near a limit
      // (counted once with one sample in both lanes).
      t.near = t.near + whereLess(ride, tolerance, count, zero);
      if (!kInner) continue;
      lowest_here = vmin(ride, lowest_here);
      if (inner) {
        // Interval k - 1's cubic part, u(0) = q0, u(1) = q2, and 3 p1, 3 p2
        // (q1: twice the quadratic's middle coefficient); f2 times sqrt(x)
        // minus its chord in [s_lo, s_hi].
        const Pair fc = before(F4s, F4), fd = F4, a3 = before(F3s, F3), b3 = F3;
        const Pair q0 = kOne ? highHigh(t.q_prev) : highLow(t.q_prev, ur), q2 = ul;
        Pair q1 = q0 + q2 + (fd - fc) * s.db + (a3 - b3) * s.dx;
        Pair s_lo = zero, s_hi = zero;
        if (kViscous) {
          const Pair a2 = before(F2s, F2);
          q1 = q1 + (a2 - F2) * s.dw;
          // |f2 e| <= max |f2| max |e|.
          s_hi = vmax(vabs(F2), vabs(a2)) * s.e_abs;
          s_lo = -s_hi;
        }
        const Pair s1 = q0 + q1 + s.b * a3, s2 = q1 + q2 + s.b * b3;
        // The lanes whose first bound does not clear the threshold.
        int check;
        Pair lo0, lo1, hi0, hi1, threshold;
        if (kPath) {
          lo0 = lo_before, lo1 = lo, hi0 = hi_before, hi1 = hi;
          threshold = t0 + pairOf(1e-9) * (pairOf(1.0) + vabs(lo0) + vabs(lo1) + vabs(hi0) + vabs(hi1));
          const Pair p1 = s1 * third, p2 = s2 * third;
          const Pair dlo = (lo1 - lo0) * third, dhi = (hi1 - hi0) * third;
          const Pair low = vmin(vmin(q2 - lo1, p2 - (lo1 - dlo)), vmin(p1 - (lo0 + dlo), q0 - lo0));
          const Pair high = vmin(vmin(hi1 - q2, (hi1 - dhi) - p2), vmin((hi0 + dhi) - p1, hi0 - q0));
          check = notGreater(vmin(high - s_hi, low + s_lo), threshold);
        } else {
          // On the span P is within the inner coefficients' range widened
          // by at most the ends' weights' sum (1 - al)^3 + al^3 times the
          // ends' excess over it; that inside the limits moved in by t0 and
          // the slack.
          lo0 = lo1 = t.lo;
          hi0 = hi1 = t.hi;
          threshold = t0 + (t.lo_s - t.lo);
          const Pair p1 = s1 * third, p2 = s2 * third;
          const Pair p_hi = vmax(p2, p1), p_lo = vmin(p2, p1);
          const Pair top = p_hi + weight * vmax(zero, vmax(q2, q0) - p_hi);
          const Pair bottom = p_lo - weight * vmax(zero, p_lo - vmin(q2, q0));
          const Pair ok = vmin((t.hi_s - t0) - (top + s_hi), bottom + s_lo - (t.lo_s + t0));
          check = notGreater(ok, zero);
        }
        if (kOne) check &= 1;
        if (UNDERTOW_RARELY(check != 0)) {
          for (int i = 0; check != 0; ++i, check >>= 1) {
            if ((check & 1) != 0) {
              interior(k + i, lane(s.x0, i), lane(s.x, i), lane(s.b, i), j, lane(q0, i), lane(s1, i), lane(s2, i),
                       lane(q2, i), lane(s_lo, i), lane(s_hi, i), lane(lo0, i), lane(lo1, i), lane(hi0, i),
                       lane(hi1, i), lane(threshold, i));
            }
          }
        }
      }
      t.q_prev = ur;
    }
    worst = worst_here;
    worst_fine = worst_fine_here;
    lowest = vmin(lowest_here, lowest);
  };
  // Sample k alone, x_prev / w_prev: x and 1 / lambda at k - 1.
  auto one = [&](int k, double x_prev, double w_prev) {
    const double l = lambda[k];
    const double inv = 1.0 / l;
    const double x = xAt(k);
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
    const SampleTerms s{pairOf(inv), pairOf(x),  pairOf(acc), pairOf(half_left), pairOf(half_right), pairOf(b),
                        pairOf(db),  pairOf(dx), pairOf(dw),  pairOf(e_abs),     pairOf(x0)};
    joints(k, s, inner, std::true_type{});
  };
  // Samples k, k + 1 with 0 < k, k + 2 < N: the same operations lane by lane.
  auto two = [&](int k) {
    const Pair zero = pairOf(0.0);
    const Pair l = load(lambda + k), l_prev = load(lambda + k - 1), l_next = load(lambda + k + 1);
    const Pair inv = pairOf(1.0) / l, w0 = pairOf(1.0) / l_prev;
    const Pair x = pairOf(1.0) / (l * l), x0 = pairOf(1.0) / (l_prev * l_prev);
    const Pair x_next = pairOf(1.0) / (l_next * l_next);
    const Pair acc = -load(dlambda + k) * x * inv;
    const Pair b = bend ? load(bend + k - 1) : zero, b_next = bend ? load(bend + k) : zero;
    const Pair half = pairOf(0.5), step = pairOf(dt);
    const Pair left = half * (x - x0 - b) / step, right = half * (x_next - x + b_next) / step;
    const Pair db = b * pairOf(inv_dt), dx = x - x0, dw = inv - w0;
    Pair e_abs = zero;
    if (kViscous && kInner) {
      const Pair quarter = pairOf(0.25);
      const Pair wm = vsqrt(half * (x0 + x) + whereLess(zero, b, quarter * b, zero));
      const Pair e_hi = vmax(zero, pairOf(2.0) * (wm - half * (w0 + inv)));
      const Pair e_lo = whereLess(b, zero, quarter * b * vmax(l, l_prev), zero);
      const Pair inf = pairOf(kInf);
      e_abs = vmax(-e_lo, e_hi);
      e_abs = whereLess(e_abs, inf, e_abs, inf);
    }
    const SampleTerms s{inv, x, acc, left, right, b, db, dx, dw, e_abs, x0};
    joints(k, s, kInner, std::false_type{});
  };
  if (N > 0) one(0, 0.0, 0.0);
  int k = 1;
  for (; k + 2 < N; k += 2) two(k);
  for (; k < N; ++k) one(k, xAt(k - 1), 1.0 / lambda[k - 1]);
  double worst_s = std::min(lane(worst, 0), lane(worst, 1));
  double worst_fine_s = std::min(lane(worst_fine, 0), lane(worst_fine, 1));
  for (int j = 0; j < n; ++j) {
    const JointTrack& t = track[j];
    if (kPath) {
      const double e = std::max(lane(t.excess, 0), lane(t.excess, 1));
      excess[j] = e > excess[j] ? e : excess[j];
    } else {
      const double lo = lane(t.lo, 0), hi = lane(t.hi, 0);
      const double u_lo = std::min(lane(t.u_lo, 0), lane(t.u_lo, 1)), u_hi = std::max(lane(t.u_hi, 0), lane(t.u_hi, 1));
      const double a_lo = std::min(lane(t.a_lo, 0), lane(t.a_lo, 1)), a_hi = std::max(lane(t.a_hi, 0), lane(t.a_hi, 1));
      const double m = std::min(u_lo - lo, hi - u_hi);
      const double fine = std::min(a_lo - lo, hi - a_hi) + ends_off;
      worst_s = m < worst_s ? m : worst_s;
      worst_fine_s = fine < worst_fine_s ? fine : worst_fine_s;
      const double e = -m > excess[j] ? -m : excess[j];
      excess[j] = -fine > e ? -fine : e;
    }
  }
  worst_fine_s = worst_s < worst_fine_s ? worst_s : worst_fine_s;
  worst_fine_s = worst_inner < worst_fine_s ? worst_inner : worst_fine_s;
  plan.worst_margin = worst_s;
  plan.worst_margin_fine = worst_fine_s;
}

}  // namespace

void evaluatePlan(const DynamicsSignature& sig, const PlannerLimits& limits,
                  int validation_refinement, double binding_tolerance, Plan& plan) {
  const int n = sig.joints();
  const int N = sig.grid.samples;
  if (plan.u.rows() != n || plan.u.cols() != N) plan.u.resize(n, N);
  if (plan.worst_excess_fine.size() != n) plan.worst_excess_fine.resize(n);
  plan.worst_excess_fine.setZero();
  constexpr int kSmall = 16;
  JointTrack track_small[kSmall];
  std::vector<JointTrack> track_big;
  if (n > kSmall) track_big.resize(static_cast<std::size_t>(n));
  JointTrack* track = n > kSmall ? track_big.data() : track_small;
  const bool path = limits.u_min_path.size() != 0 || limits.u_max_path.size() != 0;
  const bool viscous = !allZero(sig.f2.data(), sig.f2.size());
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
  auto near = [&](int j) { return lane(track[j].near, 0) + lane(track[j].near, 1); };
  int best = 0;
  for (int j = 1; j < n; ++j) {
    if (near(j) > near(best)) best = j;
  }
  plan.binding_joint = best;
  plan.binding_fraction = near(best) / N;
}

}  // namespace undertow
