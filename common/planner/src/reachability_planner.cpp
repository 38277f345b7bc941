#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <type_traits>
#include <utility>
#include <vector>

#include "compiler_support.hpp"

#if UNDERTOW_SSE2
#include <emmintrin.h>
#endif

#include "undertow/math/bent_interval.hpp"
#include "undertow/planner/planner.hpp"

#include "rate_limited_nlp.hpp"

namespace undertow {

namespace detail {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kRounds = 12;        // most chord rounds of controllableStage with viscous terms
constexpr double kChordTol = 1e-10; // relative: the chord point has converged
constexpr double kShrink = 1e-12;  // relative lowering of the top of K_k in w (rounding)

// Columns k and k + 1 of the signature (joints x samples, column-major) and
// the effective limits there (uMinAt / uMaxAt): i = 0 for t_k, 1 for t_{k+1}.
struct IntervalColumns {
  const double *f1, *f2, *f3, *f4, *p_min, *p_max, *u_min, *u_max;
  int n;
  IntervalColumns(const DynamicsSignature& sig, const PlannerLimits& lim, int k) : n(sig.joints()) {
    const std::ptrdiff_t at = static_cast<std::ptrdiff_t>(k) * n;
    f1 = sig.f1.data() + at;
    f2 = sig.f2.data() + at;
    f3 = sig.f3.data() + at;
    f4 = sig.f4.data() + at;
    p_min = lim.u_min_path.size() == 0 ? nullptr : lim.u_min_path.data() + at;
    p_max = lim.u_max_path.size() == 0 ? nullptr : lim.u_max_path.data() + at;
    u_min = lim.u_min.data();
    u_max = lim.u_max.data();
  }
  double lo(int j, int i) const { return p_min ? std::max(u_min[j], p_min[j + i * n]) : u_min[j]; }
  double hi(int j, int i) const { return p_max ? std::min(u_max[j], p_max[j + i * n]) : u_max[j]; }
};

// The roots ra <= rb of al w^2 + be w + ga (al != 0, disc = be^2 - 4 al ga > 0),
// without cancellation.
inline void orderedRoots(double al, double be, double ga, double disc, double& ra, double& rb) {
  const double sq = std::sqrt(disc);
  const double q = -0.5 * (be >= 0.0 ? be + sq : be - sq);
  ra = q / al;
  rb = ga / q;
  if (ra > rb) std::swap(ra, rb);
}

void pushInterval(IntervalPair& s, double a, double b, double lo, double hi) {
  a = std::max(a, lo);
  b = std::min(b, hi);
  if (!(a <= b)) return;
  if (s.n == 0) {
    s.a0 = a;
    s.b0 = b;
  } else {
    s.a1 = a;
    s.b1 = b;
  }
  ++s.n;
}

// Highest connected component [a, b] of the intersection within [lo, hi].
bool highestComponent(const IntervalPair* sets, int count, double lo, double hi, double& a,
                      double& b) {
  double cur = hi;
  if (!(lo <= cur)) return false;
  for (int pass = 0; pass <= 2 * count + 1; ++pass) {
    bool moved = false;
    for (int m = 0; m < count; ++m) {
      const IntervalPair& s = sets[m];
      if (s.n == 0) return false;
      if (s.n == 2 && cur >= s.a1) {
        if (cur > s.b1) {
          cur = s.b1;
          moved = true;
        }
      } else if (cur >= s.a0) {
        if (cur > s.b0) {
          cur = s.b0;
          moved = true;
        }
      } else {
        return false;
      }
    }
    if (!moved) break;
  }
  if (cur < lo) return false;
  double start = lo;
  for (int m = 0; m < count; ++m) {
    const IntervalPair& s = sets[m];
    start = std::max(start, (s.n == 2 && cur >= s.a1) ? s.a1 : s.a0);
  }
  a = start;
  b = cur;
  return a <= b;
}

// controllableStage's bounds (StageWorkspace::bound_*): bound 0 = [L, H] (hi
// infinite with H), then the start ends, from index nq on the chord bounds
// (q = 0), after the last one a neutral bound (p = q = 0, [-inf, inf]) that
// pads the sweep to whole pairs.
struct Bounds {
  double *p, *q, *lo, *hi;
  int* source;
  explicit Bounds(StageWorkspace& ws)
      : p(ws.bound_p.data()), q(ws.bound_q.data()), lo(ws.bound_lo.data()), hi(ws.bound_hi.data()),
        source(ws.bound_source.data()) {}
  void set(int m, double p_m, double q_m, double lo_m, double hi_m, int source_m) const {
    p[m] = p_m;
    q[m] = q_m;
    lo[m] = lo_m;
    hi[m] = hi_m;
    source[m] = source_m;
  }
};

// min over upper bounds - max over lower bounds at w, and the indices of the
// extreme ones; with kTwo also the gap alone at w0 in g0, in the same sweep.
// (On the chord bounds (p w) w: the value of (p w + q) w but for the sign of
// a zero.)
template <bool kTwo>
inline double gapSweep(const Bounds& bd, int nq, int nc, double w0, double w, double& g0, int& im, int& ip) {
  double lo0 = -kInf, hi0 = kInf, lo = -kInf, hi = kInf;
  im = ip = -1;
  auto visit = [&](int m, double t0, double t) {
    if constexpr (kTwo) {
      lo0 = std::max(lo0, t0 + bd.lo[m]);
      hi0 = std::min(hi0, t0 + bd.hi[m]);
    }
    const double vl = t + bd.lo[m], vu = t + bd.hi[m];
    if (vl > lo) {
      lo = vl;
      im = m;
    }
    if (vu < hi) {
      hi = vu;
      ip = m;
    }
  };
  for (int m = 0; m < nq; ++m) {
    visit(m, kTwo ? (bd.p[m] * w0 + bd.q[m]) * w0 : 0.0, (bd.p[m] * w + bd.q[m]) * w);
  }
  for (int m = nq; m < nc; ++m) visit(m, kTwo ? bd.p[m] * w0 * w0 : 0.0, bd.p[m] * w * w);
  if constexpr (kTwo) g0 = hi0 - lo0;
  return hi - lo;
}

inline double gapAt(const Bounds& bd, int nq, int nc, double w, int& im, int& ip) {
  double unused = 0.0;
  return gapSweep<false>(bd, nq, nc, 0.0, w, unused, im, ip);
}

// The gaps alone at w0 (g0) and w (returned), two bounds at a time (the
// neutral bound pads an odd count). The extremes are order-free: the same
// values as gapSweep's (a zero's sign aside, which no test of a gap sees).
inline double gapPair(const Bounds& bd, int nc, double w0, double w, double& g0) {
#if UNDERTOW_SSE2
  const __m128d W0 = _mm_set1_pd(w0), W = _mm_set1_pd(w);
  __m128d lo0 = _mm_set1_pd(-kInf), hi0 = _mm_set1_pd(kInf), lo = lo0, hi = hi0;
  for (int m = 0; m < nc; m += 2) {
    const __m128d P = _mm_loadu_pd(bd.p + m), Q = _mm_loadu_pd(bd.q + m);
    const __m128d Lo = _mm_loadu_pd(bd.lo + m), Hi = _mm_loadu_pd(bd.hi + m);
    const __m128d t0 = _mm_mul_pd(_mm_add_pd(_mm_mul_pd(P, W0), Q), W0);
    const __m128d t = _mm_mul_pd(_mm_add_pd(_mm_mul_pd(P, W), Q), W);
    lo0 = _mm_max_pd(lo0, _mm_add_pd(t0, Lo));
    hi0 = _mm_min_pd(hi0, _mm_add_pd(t0, Hi));
    lo = _mm_max_pd(lo, _mm_add_pd(t, Lo));
    hi = _mm_min_pd(hi, _mm_add_pd(t, Hi));
  }
  const __m128d d0 = _mm_sub_pd(_mm_min_pd(hi0, _mm_unpackhi_pd(hi0, hi0)), _mm_max_pd(lo0, _mm_unpackhi_pd(lo0, lo0)));
  const __m128d d = _mm_sub_pd(_mm_min_pd(hi, _mm_unpackhi_pd(hi, hi)), _mm_max_pd(lo, _mm_unpackhi_pd(lo, lo)));
  g0 = _mm_cvtsd_f64(d0);
  return _mm_cvtsd_f64(d);
#else
  double lo0 = -kInf, hi0 = kInf, lo = -kInf, hi = kInf;
  for (int m = 0; m < nc; ++m) {
    const double t0 = (bd.p[m] * w0 + bd.q[m]) * w0, t = (bd.p[m] * w + bd.q[m]) * w;
    lo0 = std::max(lo0, t0 + bd.lo[m]);
    hi0 = std::min(hi0, t0 + bd.hi[m]);
    lo = std::max(lo, t + bd.lo[m]);
    hi = std::min(hi, t + bd.hi[m]);
  }
  g0 = hi0 - lo0;
  return hi - lo;
#endif
}

}  // namespace

IntervalPair quadraticSet(double al, double be, double ga, double lo, double hi);

namespace {

// The top of quadraticSet(al, be, ga, lo, hi)'s first interval where that
// interval starts at lo and ends below hi (the same arithmetic; a crossing
// from lo); false otherwise.
bool firstCrossing(double al, double be, double ga, double lo, double hi, double& b0) {
  if (al == 0.0) {
    if (!(be < 0.0)) return false;  // all of [lo, hi], nothing, or up to hi
    const double r = -ga / be;
    if (!(lo <= r && r < hi)) return false;
    b0 = r;
    return true;
  }
  if (!std::isinf(hi)) {
    const double vlo = (al * lo + be) * lo + ga, vhi = (al * hi + be) * hi + ga;
    if (vlo >= 0.0 && vhi >= 0.0 && (al < 0.0 || 2.0 * al * lo + be >= 0.0 || 2.0 * al * hi + be <= 0.0)) {
      return false;
    }
  }
  const double disc = be * be - 4.0 * al * ga;
  if (!(disc > 0.0)) return false;
  double ra = 0.0, rb = 0.0;
  orderedRoots(al, be, ga, disc, ra, rb);
  const double r = al > 0.0 ? ra : rb;
  if (!(lo <= r && r < hi) || (al < 0.0 && !(ra <= lo))) return false;
  b0 = r;
  return true;
}

// The lowest component of the Helly conditions by an active-set walk: start
// at the lowest w the single-w sets allow (must satisfy all pairs); the
// predicted pair's first crossing is the top where all pairs hold just below
// it; else shrink the top to the first crossing of the most violated pair
// until the top itself satisfies all pairs. False: undecided (the caller
// builds all pair sets instead).
bool activeSetComponent(const Bounds& bd, const IntervalPair* sets, int nq, int nc, bool has_upper,
                        int single_sets, double wlo, double whi, double w_hint, double w_warm, int pred_lower,
                        int pred_upper, double& a, double& b, int& pair_lower, int& pair_upper, double& sa_out) {
  pair_lower = pair_upper = -1;
  double sa = wlo, sb = whi;
  if (single_sets > 0 && !lowestComponent(sets, single_sets, wlo, whi, sa, sb)) return false;
  sa_out = sa;
  int im = -1, ip = -1;
  if (!has_upper) return false;
  // The predicted pair's first crossing above sa, certified by the gap at sa
  // and just below it (one sweep for both).
  if (pred_lower >= 0 && pred_upper >= 0) {
    const int l = pred_lower, u = pred_upper;
    double top = 0.0;
    if (firstCrossing(bd.p[u] - bd.p[l], bd.q[u] - bd.q[l], bd.hi[u] - bd.lo[l], sa, sb, top)) {
      const double used = std::max(sa, top * (1.0 - kShrink));
      double g0 = 0.0;
      const double g_used = gapPair(bd, nc, sa, used, g0);
      if (!(g0 >= 0.0)) return false;
      if (g_used >= 0.0) {
        a = sa;
        b = top;
        pair_lower = pred_lower;
        pair_upper = pred_upper;
        return true;
      }
    }
  }
  // A violated point above sa (just above the previous round's top w_warm,
  // else from the hint, growing), or all of [sa, sb]; sa and w_warm in one sweep.
  const bool warm = w_warm > sa && w_warm < sb;
  double g_sa = 0.0;
  const double g_warm = warm ? gapSweep<true>(bd, nq, nc, sa, w_warm, g_sa, im, ip) : 0.0;
  if (!warm) g_sa = gapAt(bd, nq, nc, sa, im, ip);
  if (!(g_sa >= 0.0)) return false;
  double top = sb;
  if (warm && g_warm < 0.0) {
    top = w_warm;
  } else if (!std::isinf(top) && gapAt(bd, nq, nc, top, im, ip) >= 0.0) {
    a = sa;
    b = top;
    return true;
  } else if (std::isinf(top)) {
    top = std::max(w_hint, 1.01 * sa + 1e-9);
    int grow = 0;
    while (gapAt(bd, nq, nc, top, im, ip) >= 0.0) {
      if (++grow > 60) return false;
      top *= 1.5;
    }
  }
  for (int it = 0; it < 12; ++it) {
    const IntervalPair f = quadraticSet(bd.p[ip] - bd.p[im], bd.q[ip] - bd.q[im], bd.hi[ip] - bd.lo[im], sa, top);
    if (f.n == 0 || f.a0 > sa) return false;
    top = f.b0;
    pair_lower = im;
    pair_upper = ip;
    if (std::isinf(top)) return false;
    const double used = std::max(sa, top * (1.0 - kShrink));
    if (gapAt(bd, nq, nc, used, im, ip) >= 0.0) {
      a = sa;
      b = top;
      return true;
    }
  }
  return false;
}

// The index of the bound of `source` among the first `count`: `at` if it is
// there (where the last walk found it), else the first (-1: none).
int boundIndex(const Bounds& bd, int count, int source, int at) {
  if (at < count && bd.source[at] == source) return at;
  for (int m = 0; m < count; ++m) {
    if (bd.source[m] == source) return m;
  }
  return -1;
}

// The bound of `source` (YBound::source) in the role lower (or upper) with
// the chord points omega (far end) and nu (midpoint), as controllableStage's
// rounds build it; the chord-free ones are looked up among the first `fixed`
// bounds. False if it is not a bound (a vanishing coefficient, or H infinite).
bool stageBound(const StageWorkspace& ws, int source, bool lower, int fixed, double root_L,
                double root_m, double omega, double nu, YBound& out) {
  if (source < 0 || source % 3 == 0) {
    for (int m = 0; m < fixed; ++m) {
      const std::size_t i = static_cast<std::size_t>(m);
      if (ws.bound_source[i] == source) {
        if (!lower && m == 0 && std::isinf(ws.bound_hi[i])) return false;
        out = {ws.bound_p[i], ws.bound_q[i], lower ? ws.bound_lo[i] : ws.bound_hi[i], source};
        return true;
      }
    }
    return false;
  }
  const std::size_t j = static_cast<std::size_t>(source / 3);
  const ReachJoint& r = ws.stage_rows[j];
  double alpha = 0.0, p = 0.0, beta = 0.0, A = 0.0, B = 0.0;
  if (source % 3 == 1) {
    const double sigma2 = 1.0 / (root_L + omega), iota2 = root_L * omega * sigma2;
    alpha = r.al + r.be * sigma2;
    beta = r.f1b + r.be * iota2;
    if (alpha == 0.0) return false;
    p = r.c2 / alpha;
    A = r.A2;
    B = r.B2;
  } else {
    const double sigma3 = 1.0 / (root_m + nu), iota3 = root_m * nu * sigma3;
    const double cm = 0.5 * (r.c1 + r.c2);
    alpha = cm + 0.5 * r.f3a + 0.5 * r.bm * sigma3;
    const double gamma3 = -cm + 0.5 * ws.stage_f3b[j] + 0.5 * r.bm * sigma3;
    beta = r.f1m + r.bm * iota3;
    if (alpha == 0.0) return false;
    p = -gamma3 / alpha;
    A = r.Am;
    B = r.Bm;
  }
  const double ia = 1.0 / alpha;
  const bool use_A = (alpha > 0.0) == lower;
  out = {p, 0.0, ((use_A ? A : B) - beta) * ia, source};
  return true;
}

// The chord map of one active structure: the top b and the far-end /
// midpoint chord points (omega', nu') it gives for chord points (o, n).
struct ChordMap {
  const StageWorkspace& ws;
  const StageWorkspace::Structure& st;
  int nc0;
  double root_L, root_m, L, H, sa, whi, b_fixed;
  bool operator()(double o, double n, double& o2, double& n2) const {
    double b = b_fixed;
    if (st.pair) {
      YBound lb, ub;
      if (!stageBound(ws, st.lower, true, nc0, root_L, root_m, o, n, lb) ||
          !stageBound(ws, st.upper, false, nc0, root_L, root_m, o, n, ub)) {
        return false;
      }
      const IntervalPair f = quadraticSet(ub.p - lb.p, ub.q - lb.q, ub.r - lb.r, sa, whi);
      if (f.n == 0 || f.a0 > sa || std::isinf(f.b0)) return false;
      b = f.b0;
    }
    double ystar = H;
    if (!st.clip_H) {
      YBound yb;
      if (!stageBound(ws, st.ymax, true, nc0, root_L, root_m, o, n, yb)) return false;
      ystar = std::max(L, (yb.p * b + yb.q) * b + yb.r);
      if (!std::isinf(H)) ystar = std::min(ystar, H);
    }
    o2 = std::sqrt(std::max(ystar, 1e-300));
    n2 = std::sqrt(std::max(0.5 * (b * b + ystar), 1e-300));
    return std::isfinite(o2) && std::isfinite(n2);
  }
};

// The exact condition of `source` in the role lower / upper at the top
// (w = sqrt(x_k), o = sqrt(x_{k+1})), E = 0 on its boundary, and its
// gradient; the side (u_min or u_max) as the chord bound with chord points
// (o, n) has it. resolve: false if the source is not a condition of a joint
// or L / H (what does not change with (w, o) is chosen there); eval: false
// where it vanishes at (w, o).
struct ExactCondition {
  int kind = 0;  // 0: L / H, 1: start end, 2: far end, 3: middle point
  bool lower = true;
  const ReachJoint* r = nullptr;
  double f3b = 0.0, cm = 0.0, U = 0.0, root_L = 0.0;
  bool resolve(const StageWorkspace& ws, int source, bool lower_, double root_L_, double root_m, double L,
               double H, double n) {
    lower = lower_;
    root_L = root_L_;
    if (source < 0) {
      kind = 0;
      U = lower ? L : H;
      return lower || !std::isinf(H);
    }
    const std::size_t j = static_cast<std::size_t>(source / 3);
    r = ws.stage_rows + j;
    f3b = ws.stage_f3b[j];
    cm = 0.5 * (r->c1 + r->c2);
    kind = 1 + source % 3;
    if (kind == 1) {
      if (r->c1 == 0.0) return false;
      U = (r->c1 > 0.0) == lower ? r->A1 : r->B1;
    } else if (kind == 3) {
      const double alpha = cm + 0.5 * r->f3a + 0.5 * r->bm / (root_m + n);
      if (alpha == 0.0) return false;
      U = (alpha > 0.0) == lower ? r->Am : r->Bm;
    }
    return true;
  }
  bool eval(double w, double o, double& E, double& dw, double& dO) const {
    switch (kind) {
      case 0:
        return evalKind<0>(w, o, E, dw, dO);
      case 1:
        return evalKind<1>(w, o, E, dw, dO);
      case 2:
        return evalKind<2>(w, o, E, dw, dO);
      default:
        return evalKind<3>(w, o, E, dw, dO);
    }
  }
  template <int kKind>
  bool evalKind(double w, double o, double& E, double& dw, double& dO) const {
    const double x = w * w, y = o * o;
    switch (kKind) {
      case 0:
        E = y - U;
        dw = 0.0;
        dO = 2.0 * o;
        return true;
      case 1:
        E = r->c1 * (y - x) + r->f3a * x + r->f2a * w + r->f1a - U;
        dw = -2.0 * r->c1 * w + 2.0 * r->f3a * w + r->f2a;
        dO = 2.0 * r->c1 * o;
        return true;
      case 2: {
        const double alpha = r->al + r->be / (root_L + o);
        if (alpha == 0.0) return false;
        const double U2 = (alpha > 0.0) == lower ? r->A2 : r->B2;
        E = r->c2 * (y - x) + f3b * y + r->be * o + r->f1b - U2;
        dw = -2.0 * r->c2 * w;
        dO = 2.0 * r->al * o + r->be;
        return true;
      }
      default: {
        const double nu = std::sqrt(0.5 * (x + y));
        if (!(nu > 0.0)) return false;
        const double h = 0.5 * r->bm / nu;
        E = cm * (y - x) + 0.5 * (r->f3a * y + f3b * x) + r->bm * nu + r->f1m - U;
        dw = (-2.0 * cm + f3b + h) * w;
        dO = (2.0 * cm + r->f3a + h) * o;
        return true;
      }
    }
  }
};

template <int kLower, int kUpper>
bool pairNewton(const ExactCondition& lo, const ExactCondition& up, double w, double o, double& omega, double& nu,
                double& w_top);

// The top of a pair structure exactly: Newton on its two conditions in
// (w, o) from the previous stage's top; omega = o, nu = sqrt((w^2 + o^2)/2)
// are then the converged chord points. False if it does not converge.
bool pairTop(const StageWorkspace& ws, const StageWorkspace::Structure& st, double root_L,
             double root_m, double L, double H, double w0, double o0, double& omega, double& nu,
             double& w_top) {
  double w = w0, o = o0;
  if (!(w > 0.0) || !(o > 0.0)) return false;
  ExactCondition lo, up;
  if (!lo.resolve(ws, st.lower, true, root_L, root_m, L, H, nu) ||
      !up.resolve(ws, st.upper, false, root_L, root_m, L, H, nu)) {
    return false;
  }
  // The frequent kinds with their evaluations fixed at compile time.
  switch (lo.kind * 4 + up.kind) {
    case 2 * 4 + 0:
      return pairNewton<2, 0>(lo, up, w, o, omega, nu, w_top);
    case 2 * 4 + 1:
      return pairNewton<2, 1>(lo, up, w, o, omega, nu, w_top);
    case 1 * 4 + 1:
      return pairNewton<1, 1>(lo, up, w, o, omega, nu, w_top);
    default:
      return pairNewton<-1, -1>(lo, up, w, o, omega, nu, w_top);
  }
}

// pairTop's Newton steps; kinds < 0: evaluated by ExactCondition::eval.
template <int kLower, int kUpper>
bool pairNewton(const ExactCondition& lo, const ExactCondition& up, double w, double o, double& omega, double& nu,
                double& w_top) {
  for (int it = 0; it < 10; ++it) {
    double E1 = 0, a1 = 0, b1 = 0, E2 = 0, a2 = 0, b2 = 0;
    const bool ok1 = kLower < 0 ? lo.eval(w, o, E1, a1, b1) : lo.evalKind<kLower < 0 ? 0 : kLower>(w, o, E1, a1, b1);
    if (!ok1) return false;
    const bool ok2 = kUpper < 0 ? up.eval(w, o, E2, a2, b2) : up.evalKind<kUpper < 0 ? 0 : kUpper>(w, o, E2, a2, b2);
    if (!ok2) return false;
    const double det = a1 * b2 - b1 * a2;
    if (!(std::abs(det) > 0.0) || !std::isfinite(det)) return false;
    const double dw = (E1 * b2 - b1 * E2) / det, dO = (a1 * E2 - E1 * a2) / det;
    w -= dw;
    o -= dO;
    if (!(w > 0.0) || !(o > 0.0) || !std::isfinite(w) || !std::isfinite(o)) return false;
    if (std::abs(dw) <= 1e-14 * w && std::abs(dO) <= 1e-14 * o) {
      omega = o;
      nu = std::sqrt(0.5 * (w * w + o * o));
      w_top = w;
      return true;
    }
  }
  return false;
}

// Fixed point (omega, nu) = map(omega, nu) by Broyden steps from the given
// point (Jacobian of map - identity from the previous stage's, else finite
// differences), to a relative kMiniTol. False (omega, nu unchanged) if it
// does not converge.
bool chordFixedPoint(const ChordMap& map, StageWorkspace::Structure& st, double& omega, double& nu) {
  constexpr double kMiniTol = 1e-13;
  double o = omega, n = nu, fo = 0.0, fn = 0.0;
  if (!map(o, n, fo, fn)) return false;
  double g1 = fo - o, g2 = fn - n;
  double* J = st.jac;
  auto finite_diff = [&]() {
    const double h1 = 1e-7 * o, h2 = 1e-7 * n;
    double a1 = 0.0, a2 = 0.0, c1 = 0.0, c2 = 0.0;
    if (!map(o + h1, n, a1, a2) || !map(o, n + h2, c1, c2)) return false;
    J[0] = (a1 - o - h1 - g1) / h1;
    J[2] = (a2 - n - g2) / h1;
    J[1] = (c1 - o - g1) / h2;
    J[3] = (c2 - n - h2 - g2) / h2;
    st.jac_valid = true;
    return true;
  };
  if (!st.jac_valid && !finite_diff()) return false;
  for (int it = 0; it < 12; ++it) {
    if (std::abs(g1) <= kMiniTol * o && std::abs(g2) <= kMiniTol * n) {
      omega = o;
      nu = n;
      return true;
    }
    double det = J[0] * J[3] - J[1] * J[2];
    if (!(std::abs(det) > 1e-300) || !std::isfinite(det)) {
      if (!finite_diff()) return false;
      det = J[0] * J[3] - J[1] * J[2];
      if (!(std::abs(det) > 1e-300)) return false;
    }
    const double d1 = -(J[3] * g1 - J[1] * g2) / det, d2 = -(J[0] * g2 - J[2] * g1) / det;
    const double o1 = o + d1, n1 = n + d2;
    if (!(o1 > 0.0) || !(n1 > 0.0) || !std::isfinite(o1) || !std::isfinite(n1)) return false;
    double fo1 = 0.0, fn1 = 0.0;
    if (!map(o1, n1, fo1, fn1)) return false;
    const double h1 = fo1 - o1 - g1, h2 = fn1 - n1 - g2;  // change of the residual
    const double ss = d1 * d1 + d2 * d2;
    if (ss > 0.0) {
      const double r1 = h1 - (J[0] * d1 + J[1] * d2), r2 = h2 - (J[2] * d1 + J[3] * d2);
      J[0] += r1 * d1 / ss;
      J[1] += r1 * d2 / ss;
      J[2] += r2 * d1 / ss;
      J[3] += r2 * d2 / ss;
    }
    o = o1;
    n = n1;
    g1 = fo1 - o1;
    g2 = fn1 - n1;
  }
  st.jac_valid = false;
  return false;
}

}  // namespace

IntervalPair quadraticSet(double al, double be, double ga, double lo, double hi) {
  IntervalPair s;
  if (al == 0.0) {
    if (be == 0.0) {
      if (ga >= 0.0) pushInterval(s, lo, hi, lo, hi);
      return s;
    }
    const double r = -ga / be;
    if (be > 0.0) {
      pushInterval(s, r, hi, lo, hi);
    } else {
      pushInterval(s, lo, r, lo, hi);
    }
    return s;
  }
  // Whole [lo, hi] without roots (most calls): both ends satisfy it and the
  // quadratic has no interior minimum there.
  if (!std::isinf(hi)) {
    const double vlo = (al * lo + be) * lo + ga, vhi = (al * hi + be) * hi + ga;
    if (vlo >= 0.0 && vhi >= 0.0 && (al < 0.0 || 2.0 * al * lo + be >= 0.0 || 2.0 * al * hi + be <= 0.0)) {
      pushInterval(s, lo, hi, lo, hi);
      return s;
    }
  }
  const double disc = be * be - 4.0 * al * ga;
  if (!(disc > 0.0)) {
    if (al > 0.0) pushInterval(s, lo, hi, lo, hi);
    return s;
  }
  double ra = 0.0, rb = 0.0;
  orderedRoots(al, be, ga, disc, ra, rb);
  if (al > 0.0) {
    pushInterval(s, lo, ra, lo, hi);
    pushInterval(s, rb, hi, lo, hi);
  } else {
    pushInterval(s, ra, rb, lo, hi);
  }
  return s;
}

namespace {

// The top of the highest interval of quadraticSet(al, be, ga, lo, hi) (the
// same arithmetic); false if the set is empty.
bool quadraticTop(double al, double be, double ga, double lo, double hi, double& top) {
  // quadraticSet's cases, keeping only the top of the highest interval.
  if (al == 0.0) {
    if (be == 0.0) {
      top = hi;
      return ga >= 0.0 && lo <= hi;
    }
    const double r = -ga / be;
    if (be > 0.0) {
      top = hi;
      return std::max(r, lo) <= hi;
    }
    top = std::min(r, hi);
    return lo <= top;
  }
  // (hi first: the walk asks where the condition fails at hi.)
  if (!std::isinf(hi) && (al * hi + be) * hi + ga >= 0.0 && (al * lo + be) * lo + ga >= 0.0 &&
      (al < 0.0 || 2.0 * al * lo + be >= 0.0 || 2.0 * al * hi + be <= 0.0)) {
    top = hi;
    return lo <= hi;
  }
  const double disc = be * be - 4.0 * al * ga;
  if (!(disc > 0.0)) {
    top = hi;
    return al > 0.0 && lo <= hi;
  }
  double ra = 0.0, rb = 0.0;
  orderedRoots(al, be, ga, disc, ra, rb);
  if (al > 0.0) {
    if (std::max(rb, lo) <= hi) {
      top = hi;
      return true;
    }
    top = std::min(ra, hi);
    return lo <= top;
  }
  top = std::min(rb, hi);
  return std::max(ra, lo) <= top;
}
}  // namespace

bool lowestComponent(const IntervalPair* sets, int count, double lo, double hi, double& a,
                     double& b) {
  double cur = lo;
  if (!(cur <= hi)) return false;
  for (int pass = 0; pass <= 2 * count + 1; ++pass) {
    bool moved = false;
    for (int m = 0; m < count; ++m) {
      const IntervalPair& s = sets[m];
      if (s.n == 0) return false;
      if (cur <= s.b0) {
        if (cur < s.a0) {
          cur = s.a0;
          moved = true;
        }
      } else if (s.n == 2 && cur <= s.b1) {
        if (cur < s.a1) {
          cur = s.a1;
          moved = true;
        }
      } else {
        return false;
      }
    }
    if (!moved) break;
  }
  double end = hi;
  for (int m = 0; m < count; ++m) {
    const IntervalPair& s = sets[m];
    end = std::min(end, cur <= s.b0 ? s.b0 : s.b1);
  }
  a = cur;
  b = end;
  return a <= b;
}


void StageWorkspace::reserve(int joints) {
  const std::size_t count = static_cast<std::size_t>(3 * joints + 1);
  reach.resize(static_cast<std::size_t>(joints));
  stage_reach.resize(static_cast<std::size_t>(joints));
  for (std::vector<double>* v : {&bound_p, &bound_q, &bound_lo, &bound_hi}) v->resize(count + 1);
  bound_source.resize(count + 1);
  sets.resize(count * count + static_cast<std::size_t>(6 * joints));
}

namespace {

// The bend's viscous share per unit f2 at the middle point (IntervalBend::root_shift).
inline double rootShift(const IntervalBend& b) {
  return b.xm > 0.0 ? (std::isnan(b.root_shift) ? std::sqrt(std::max(b.xm + 0.25 * b.beta, 0.0)) - std::sqrt(b.xm)
                                                : b.root_shift)
                    : 0.0;
}

// bendLimits' moves: the start end's limits, then the far end's and the
// middle point's (root = rootShift(b)).
inline void shiftStart(double c1, const IntervalBend& b, double& A1, double& B1) {
  A1 -= c1 * b.beta;
  B1 -= c1 * b.beta;
}
inline void shiftEnd(double c1, double c2, double f3a, double f3b, double f2m, const IntervalBend& b, double root,
                     double& A2, double& B2, double& Am, double& Bm) {
  A2 += c2 * b.beta;
  B2 += c2 * b.beta;
  const double d1 = 0.5 * b.beta * ((c2 - c1) + f3a);
  const double d2 = 0.5 * b.beta * ((c2 - c1) + f3b);
  const double df2 = b.xm > 0.0 ? f2m * root : 0.0;
  Am -= std::min(d1, d2) + df2;
  Bm -= std::max(d1, d2) + df2;
}

// bendLimits from the interval's c_k, c_{k+1}, f3 at both ends and the mean f2.
inline void shiftLimits(double c1, double c2, double f3a, double f3b, double f2m, const IntervalBend& b, double& A1,
                        double& B1, double& A2, double& B2, double& Am, double& Bm) {
  shiftStart(c1, b, A1, B1);
  shiftEnd(c1, c2, f3a, f3b, f2m, b, rootShift(b), A2, B2, Am, Bm);
}

}  // namespace

void bendLimits(const DynamicsSignature& sig, int k, int j, const IntervalBend& b, double& A1,
                double& B1, double& A2, double& B2, double& Am, double& Bm) {
  if (b.beta == 0.0) return;
  const double inv2dt = 0.5 / sig.grid.dt;
  shiftLimits(sig.f4(j, k) * inv2dt, sig.f4(j, k + 1) * inv2dt, sig.f3(j, k), sig.f3(j, k + 1),
              0.5 * (sig.f2(j, k) + sig.f2(j, k + 1)), b, A1, B1, A2, B2, Am, Bm);
}

ReachLimits bentReachLimits(const ReachJoint& c, const DynamicsSignature& sig, int k, int j, const IntervalBend& b) {
  ReachLimits l{c.A1, c.B1, c.A2, c.B2, c.Am, c.Bm};
  if (b.beta != 0.0) shiftLimits(c.c1, c.c2, c.f3a, sig.f3(j, k + 1), c.bm, b, l.A1, l.B1, l.A2, l.B2, l.Am, l.Bm);
  return l;
}

double intervalMargin(const DynamicsSignature& sig, const PlannerLimits& lim, int k, double s,
                      double y, int joint, const IntervalBend& bend) {
  const double half_dx = 0.5 * (y - s) / sig.grid.dt;
  const double ws = std::sqrt(s), wy = std::sqrt(y);
  double worst = kInf;
  for (int j = 0; j < sig.joints(); ++j) {
    if (joint >= 0 && j != joint) continue;
    double A1 = uMinAt(lim, j, k), B1 = uMaxAt(lim, j, k), A2 = uMinAt(lim, j, k + 1),
           B2 = uMaxAt(lim, j, k + 1);
    double am = 0.5 * (A1 + A2), bm = 0.5 * (B1 + B2);
    if (bend.beta != 0.0) bendLimits(sig, k, j, bend, A1, B1, A2, B2, am, bm);
    const double u0 = sig.f4(j, k) * half_dx + sig.f3(j, k) * s + sig.f2(j, k) * ws + sig.f1(j, k);
    const double u1 = sig.f4(j, k + 1) * half_dx + sig.f3(j, k + 1) * y + sig.f2(j, k + 1) * wy +
                      sig.f1(j, k + 1);
    const double xm = 0.5 * (s + y);
    const double um = 0.5 * ((sig.f4(j, k) + sig.f4(j, k + 1)) * half_dx + sig.f3(j, k) * y +
                             sig.f3(j, k + 1) * s +
                             (sig.f2(j, k) + sig.f2(j, k + 1)) * std::sqrt(xm) + sig.f1(j, k) +
                             sig.f1(j, k + 1));
    worst = std::min({worst, u0 - A1, B1 - u0, u1 - A2, B2 - u1, um - am, bm - um});
  }
  return worst;
}

namespace {

// The row's start-end range of x_{k+1} (ReachJoint::p1 .. y1hi) from its
// c1, f3a, f2a, f1a, A1, B1.
inline void setStartRange(ReachJoint& r) {
  r.p1 = r.q1 = 0.0;
  r.y1lo = -kInf;
  r.y1hi = kInf;
  if (r.c1 == 0.0) return;
  const double ic = 1.0 / r.c1;
  const double rA = (r.A1 - r.f1a) * ic, rB = (r.B1 - r.f1a) * ic;
  const bool pos = r.c1 > 0.0;
  r.p1 = 1.0 - r.f3a * ic;
  r.q1 = -r.f2a * ic;
  r.y1lo = pos ? rA : rB;
  r.y1hi = pos ? rB : rA;
}

// Joint j's start-end bound on x_{k+1} (controllableStage's bound nc0), or
// its two sets in w where c1 vanishes (sets count0, count0 + 1), from its row
// r; the bound is also the row's (ReachJoint::p1 .. y1hi).
inline void startEnd(const Bounds& bd, StageWorkspace& ws, int j, ReachJoint& r, double wlo, double whi, int& nc0,
                     int& count0) {
  const double c1 = r.c1, f3a = r.f3a, f2a = r.f2a, f1a = r.f1a, A1 = r.A1, B1 = r.B1;
  setStartRange(r);
  if (c1 != 0.0) {
    bd.set(nc0++, r.p1, r.q1, r.y1lo, r.y1hi, 3 * j);
  } else {
    ws.sets[static_cast<std::size_t>(count0++)] = quadraticSet(f3a, f2a, f1a - A1, wlo, whi);
    ws.sets[static_cast<std::size_t>(count0++)] = quadraticSet(-f3a, -f2a, B1 - f1a, wlo, whi);
  }
}

}  // namespace

bool controllableStage(const DynamicsSignature& sig, const PlannerLimits& lim, int k, double L,
                       double H, double s_lo, double s_hi, StageWorkspace& ws, double& lo,
                       double& hi, int only_joint, bool* island, const IntervalBend& bend,
                       ReachJoint* reach_out, const ReachJoint* reach_in) {
  const int n = sig.joints();
  const double inv2dt = 0.5 / sig.grid.dt;
  const double wlo = std::sqrt(s_lo), whi = std::sqrt(s_hi);
  const IntervalColumns col(sig, lim, k);
  const double *F1 = col.f1, *F2 = col.f2, *F3 = col.f3, *F4 = col.f4;
  // Chords of sqrt(y) (far end) from y = L to omega^2 and of sqrt((x_k + y)/2)
  // (midpoint) from the bottom to nu^2: exact at the bottom and, after the
  // later rounds, at the optimum's y (planner.hpp).
  // First chord points: the top of K_{k+1}, scaled as the previous stage's
  // converged ones were (ws.chord_hint_*, neighbouring stages are alike).
  const double root_H = std::sqrt(std::max(std::isinf(H) ? std::max(L, 1.0) : H, 1e-300));
  const bool hinted = !std::isinf(H) && ws.chord_hint_omega > 0.0;
  // Linear extrapolation from the two previous stages where both exist.
  const bool two = hinted && ws.chord_hint_omega_prev > 0.0;
  const double ratio_omega = two ? 2.0 * ws.chord_hint_omega - ws.chord_hint_omega_prev : ws.chord_hint_omega;
  const double ratio_nu = two ? 2.0 * ws.chord_hint_nu - ws.chord_hint_nu_prev : ws.chord_hint_nu;
  double omega = hinted ? std::max(root_H * ratio_omega, std::sqrt(L)) : root_H;
  double nu = hinted && ratio_nu > 0.0 ? root_H * ratio_nu : root_H;
  const double root_L = std::sqrt(L), root_m = std::sqrt(0.5 * (s_lo + L));
  double a = 0.0, b = 0.0;
  int count = 0;
  bool used_full = false;
  double omega_prev = omega, omega_prev_img = omega, b_prev = kInf;
  // Round-invariant parts: the bounds on x_{k+1} from K_{k+1} and from the
  // start ends (no sqrt of x_{k+1}), the sets where a coefficient vanishes,
  // and the per-joint coefficients of the far end and the middle point.
  const Bounds bd(ws);
  bd.set(0, 0.0, 0.0, L, H, -1);
  int nc0 = 1, count0 = 0;
  const int j_begin = only_joint < 0 ? 0 : only_joint, j_end = only_joint < 0 ? n : only_joint + 1;
  // |f2| at both ends, largest (viscous iff > 0), over all joints.
  double f2_abs = 0.0;
  if (only_joint >= 0) {
    for (int j = 0; j < n; ++j) f2_abs = std::max(f2_abs, std::max(std::abs(F2[j]), std::abs(F2[j + n])));
  }
  // The joints' ReachJoint rows (reachCoefficients' values) hold most of
  // the stage's coefficients: from the columns, or the given unbent rows
  // with their limits moved by the bend.
  ReachJoint* rows = reach_out != nullptr && only_joint < 0 ? reach_out : ws.stage_reach.data();
  if (reach_in != nullptr && only_joint < 0) {
    const bool bent = bend.beta != 0.0;
    const double root = bent ? rootShift(bend) : 0.0;
    for (int j = 0; j < n; ++j) {
      ReachJoint& r = rows[j];
      r = reach_in[j];
      const double f3b = F3[j + n];
      if (bent) {
        shiftStart(r.c1, bend, r.A1, r.B1);
        shiftEnd(r.c1, r.c2, r.f3a, f3b, r.bm, bend, root, r.A2, r.B2, r.Am, r.Bm);
      }
      f2_abs = std::max(f2_abs, std::max(std::abs(r.f2a), std::abs(r.be)));
      startEnd(bd, ws, j, r, wlo, whi, nc0, count0);
    }
  } else {
    // The columns' rows, with and without the bend's limit moves (the start
    // end's values first: fewer live at once).
    auto column_rows = [&](auto bent) {
      const double root = decltype(bent)::value ? rootShift(bend) : 0.0;
      for (int j = j_begin; j < j_end; ++j) {
        ReachJoint& r = rows[j];
        const double c1 = F4[j] * inv2dt;
        const double f3a = F3[j], f2a = F2[j], f1a = F1[j];
        const double A1u = col.p_min != nullptr ? std::max(col.u_min[j], col.p_min[j]) : col.u_min[j];
        const double B1u = col.p_max != nullptr ? std::min(col.u_max[j], col.p_max[j]) : col.u_max[j];
        double A1 = A1u, B1 = B1u;
        if constexpr (decltype(bent)::value) shiftStart(c1, bend, A1, B1);
        r.c1 = c1;
        r.f3a = f3a;
        r.f2a = f2a;
        r.f1a = f1a;
        r.A1 = A1;
        r.B1 = B1;
        startEnd(bd, ws, j, r, wlo, whi, nc0, count0);
        const double f2b = F2[j + n], f3b = F3[j + n], f1b = F1[j + n], c2 = F4[j + n] * inv2dt;
        f2_abs = std::max(f2_abs, std::max(std::abs(f2a), std::abs(f2b)));
        double A2 = col.p_min != nullptr ? std::max(col.u_min[j], col.p_min[j + n]) : col.u_min[j];
        double B2 = col.p_max != nullptr ? std::min(col.u_max[j], col.p_max[j + n]) : col.u_max[j];
        double Am = 0.5 * (A1u + A2), Bm = 0.5 * (B1u + B2);
        const double bm = 0.5 * (f2a + f2b);
        if constexpr (decltype(bent)::value) shiftEnd(c1, c2, f3a, f3b, bm, bend, root, A2, B2, Am, Bm);
        r.c2 = c2;
        r.al = c2 + f3b;
        r.be = f2b;
        r.f1b = f1b;
        r.A2 = A2;
        r.B2 = B2;
        const double cm = 0.5 * (F4[j] + F4[j + n]) * inv2dt;
        r.cm = cm;
        r.am = 2.0 * cm + f3a;
        r.bm = bm;
        r.f1m = 0.5 * (f1a + f1b);
        r.f3d = 0.5 * (f3b - f3a);
        r.Am = Am;
        r.Bm = Bm;
      }
    };
    if (UNDERTOW_RARELY(bend.beta != 0.0)) {
      column_rows(std::true_type{});
    } else {
      column_rows(std::false_type{});
    }
  }
  ws.stage_rows = rows;
  ws.stage_f3b = F3 + n;
  const bool viscous = f2_abs > 0.0;  // some f2 != 0 (all joints, also with only_joint)
  // Chord points from the previous stage's active structure, solved for this
  // stage's coefficients; the first round then only confirms them.
  StageWorkspace::Structure& st = ws.structure;
  const bool predict = viscous && only_joint < 0;
  double w_pred = 0.0;  // the predicted top (0: none)
  if (predict && st.valid) {
    // Newton starts from the previous top, extrapolated linearly where the
    // two previous stages converged in turn (one iteration fewer).
    const bool extrapolate =
        st.k_last == k + 1 && st.k_older == k + 2 && st.w_last == st.w && st.omega_last == st.omega;
    if (!(st.pair && st.ymax == st.lower &&
          ((extrapolate && pairTop(ws, st, root_L, root_m, L, H, 2.0 * st.w - st.w_older,
                                   2.0 * st.omega - st.omega_older, omega, nu, w_pred)) ||
           pairTop(ws, st, root_L, root_m, L, H, st.w, st.omega, omega, nu, w_pred)))) {
      double sa0 = wlo, sb0 = whi;
      if (count0 == 0 || lowestComponent(ws.sets.data(), count0, wlo, whi, sa0, sb0)) {
        const ChordMap map{ws, st, nc0, root_L, root_m, L, H, sa0, whi, sb0};
        chordFixedPoint(map, st, omega, nu);
      }
    }
  }
  for (int round = 0; round < kRounds; ++round) {
    int nc = nc0;
    count = count0;
    auto add = [&](double alpha, double p, double rA, double rB, int source) {
      const bool pos = alpha > 0.0;
      bd.set(nc++, p, 0.0, pos ? rA : rB, pos ? rB : rA, source);
    };
    const double sigma2 = 1.0 / (root_L + omega), iota2 = root_L * omega * sigma2;
    const double sigma3 = 1.0 / (root_m + nu), iota3 = root_m * nu * sigma3;
    for (int j = j_begin; j < j_end; ++j) {
      const ReachJoint& r = rows[j];
      const double alpha = r.al + r.be * sigma2;
      const double beta = r.f1b + r.be * iota2;
      if (alpha != 0.0) {
        const double ia = 1.0 / alpha;
        add(alpha, r.c2 * ia, (r.A2 - beta) * ia, (r.B2 - beta) * ia, 3 * j + 1);
      } else {
        ws.sets[static_cast<std::size_t>(count++)] = quadraticSet(-r.c2, 0.0, beta - r.A2, wlo, whi);
        ws.sets[static_cast<std::size_t>(count++)] = quadraticSet(r.c2, 0.0, r.B2 - beta, wlo, whi);
      }
      // Middle control point: u = cm (y - s) + (f3_k y + f3_{k+1} s)/2 +
      // f2m sqrt((s + y)/2) + f1m.
      const double cm = 0.5 * (r.c1 + r.c2);
      const double alpha3 = cm + 0.5 * r.f3a + 0.5 * r.bm * sigma3;
      const double gamma3 = -cm + 0.5 * F3[j + n] + 0.5 * r.bm * sigma3;
      const double beta3 = r.f1m + r.bm * iota3;
      if (alpha3 != 0.0) {
        const double ia = 1.0 / alpha3;
        add(alpha3, -gamma3 * ia, (r.Am - beta3) * ia, (r.Bm - beta3) * ia, 3 * j + 2);
      } else {
        ws.sets[static_cast<std::size_t>(count++)] = quadraticSet(gamma3, 0.0, beta3 - r.Am, wlo, whi);
        ws.sets[static_cast<std::size_t>(count++)] = quadraticSet(-gamma3, 0.0, r.Bm - beta3, wlo, whi);
      }
    }
    // Fast path: from the lowest feasible w, follow the active (lower, upper)
    // pair to the first crossing; the full construction below if in doubt.
    // A point just above the previous round's top starts the walk.
    const double w_warm = round > 0 && !used_full && !std::isinf(b) ? b * (1.0 + 1e-7)
                          : round == 0 && w_pred > 0.0            ? w_pred * (1.0 + 1e-7)
                                                                  : 0.0;
    int pair_lower = -1, pair_upper = -1;
    double sa = wlo;
    // The last walk's pair (neighbouring stages and rounds are alike).
    const bool pred = st.walk_lower_at >= 0 && only_joint < 0;
    const int pred_lower = pred ? boundIndex(bd, nc, st.walk_lower, st.walk_lower_at) : -1;
    const int pred_upper = pred_lower >= 0 ? boundIndex(bd, nc, st.walk_upper, st.walk_upper_at) : -1;
    const bool has_upper = nc > 1 || !std::isinf(H);
    bd.set(nc, 0.0, 0.0, -kInf, kInf, -2);  // the sweep's pad
    used_full = !activeSetComponent(bd, ws.sets.data(), nc0, nc, has_upper, count, wlo, whi, 1.1 * omega, w_warm,
                                    pred_lower, pred_upper, a, b, pair_lower, pair_upper, sa);
    if (!used_full && pair_lower >= 0 && only_joint < 0) {
      st.walk_lower = bd.source[pair_lower];
      st.walk_upper = bd.source[pair_upper];
      st.walk_lower_at = pair_lower;
      st.walk_upper_at = pair_upper;
    }
    if (used_full) {
      // 1-D Helly: the y intervals have a common point in [L, H] iff every
      // lower bound is below every upper bound.
      for (int m = 0; m < nc; ++m) {
        for (int u = std::isinf(H) ? 1 : 0; u < nc; ++u) {
          if (u == m) continue;
          ws.sets[static_cast<std::size_t>(count++)] =
              quadraticSet(bd.p[u] - bd.p[m], bd.q[u] - bd.q[m], bd.hi[u] - bd.lo[m], wlo, whi);
        }
      }
      if (!lowestComponent(ws.sets.data(), count, wlo, whi, a, b)) return false;
    }
    if (!viscous || std::isinf(b)) break;
    double ystar = L;
    int ymax = 0;
    for (int m = 0; m < nc; ++m) {
      const double v = (bd.p[m] * b + bd.q[m]) * b + bd.lo[m];
      if (v > ystar) {
        ystar = v;
        ymax = m;
      }
    }
    const bool clip_H = !std::isinf(H) && ystar > H;
    if (clip_H) ystar = H;
    // This round's active structure (valid if the walk decided it).
    if (predict) {
      const bool same = st.valid && st.pair == (pair_lower >= 0) && st.clip_H == clip_H &&
                        st.ymax == bd.source[ymax] &&
                        (!st.pair || (st.lower == bd.source[pair_lower] && st.upper == bd.source[pair_upper]));
      if (!same) st.jac_valid = false;
      st.valid = !used_full;
      st.pair = pair_lower >= 0;
      st.lower = st.pair ? bd.source[pair_lower] : -1;
      st.upper = st.pair ? bd.source[pair_upper] : -1;
      st.ymax = bd.source[ymax];
      st.clip_H = clip_H;
      st.w = b;
      st.omega = std::sqrt(std::max(ystar, 0.0));
    }
    const double omega_new = std::sqrt(std::max(ystar, 1e-300));
    const double nu_new = std::sqrt(std::max(0.5 * (b * b + ystar), 1e-300));
    // Converged: the chords are exact at this top's x_{k+1}.
    if (std::abs(omega_new - omega) <= kChordTol * omega && std::abs(nu_new - nu) <= kChordTol * nu) {
      if (!std::isinf(H)) {
        ws.chord_hint_omega_prev = ws.chord_hint_omega;
        ws.chord_hint_nu_prev = ws.chord_hint_nu;
        ws.chord_hint_omega = omega / root_H;
        ws.chord_hint_nu = nu / root_H;
      }
      if (predict && st.valid) {
        st.k_older = st.k_last;
        st.w_older = st.w_last;
        st.omega_older = st.omega_last;
        st.k_last = k;
        st.w_last = st.w;
        st.omega_last = st.omega;
      }
      break;
    }
    // Next chord points: secant steps on the fixed point (plain iteration
    // converges only linearly), the plain step where the secant is unusable.
    // The first round steps with the slope of the map the previous stage's
    // secant measured (neighbouring stages are alike).
    auto secant = [&](double cur, double img, double prev, double prev_img, double& slope) {
      const double g = img - cur, gp = prev_img - prev;
      if (round == 0) {
        const double next = cur + g / (1.0 - slope);
        return next > 0.0 && std::isfinite(next) ? next : img;
      }
      if (!(std::abs(g - gp) > 0.0)) return img;
      slope = std::clamp((img - prev_img) / (cur - prev), -0.9, 0.9);
      const double next = cur - g * (cur - prev) / (g - gp);
      return next > 0.0 && std::isfinite(next) ? next : img;
    };
    // The structure this round found, solved for its fixed point; the secant
    // step if that fails.
    if (predict && st.valid) {
      const ChordMap map{ws, st, nc0, root_L, root_m, L, H, sa, whi, b};
      double o = omega, n_ = nu;
      if ((st.pair && st.ymax == st.lower && pairTop(ws, st, root_L, root_m, L, H, st.w, st.omega, o, n_, w_pred)) ||
          chordFixedPoint(map, st, o, n_)) {
        b_prev = b;
        omega_prev = omega;
        omega_prev_img = omega_new;
        omega = o;
        nu = n_;
        continue;
      }
    }
    const double omega_next = secant(omega, omega_new, omega_prev, omega_prev_img, ws.chord_slope_omega);
    // The next round's top moves with omega: predicted linearly from the
    // last two rounds for the midpoint's chord point.
    double b_next = b;
    if (round > 0 && std::abs(omega - omega_prev) > 0.0 && !std::isinf(b_prev)) {
      b_next = b + (b - b_prev) * (omega_next - omega) / (omega - omega_prev);
      if (!(b_next > 0.0) || !std::isfinite(b_next)) b_next = b;
    }
    b_prev = b;
    omega_prev = omega;
    omega_prev_img = omega_new;
    omega = omega_next;
    nu = std::sqrt(std::max(0.5 * (b_next * b_next + omega * omega), 1e-300));
  }
  if (island != nullptr) {
    *island = false;
    if (used_full && b < whi) {
      double a2 = 0.0, b2 = 0.0;
      *island = lowestComponent(ws.sets.data(), count, b * (1.0 + 1e-9) + 1e-300, whi, a2, b2);
    }
  }
  lo = a * a;
  hi = std::isinf(b) ? b : std::max(a, b * (1.0 - kShrink)) * std::max(a, b * (1.0 - kShrink));
  return true;
}

void reachCoefficients(const DynamicsSignature& sig, const PlannerLimits& lim, int k,
                       ReachJoint* out, const IntervalBend& bend) {
  const double inv2dt = 0.5 / sig.grid.dt;
  const int n = sig.joints();
  const IntervalColumns col(sig, lim, k);
  const double *F1 = col.f1, *F2 = col.f2, *F3 = col.f3, *F4 = col.f4;
  for (int j = 0; j < n; ++j) {
    ReachJoint& c = out[j];
    c.c1 = F4[j] * inv2dt;
    c.f3a = F3[j];
    c.f2a = F2[j];
    c.f1a = F1[j];
    c.A1 = col.lo(j, 0);
    c.B1 = col.hi(j, 0);
    c.c2 = F4[j + n] * inv2dt;
    c.al = c.c2 + F3[j + n];
    c.be = F2[j + n];
    c.f1b = F1[j + n];
    c.A2 = col.lo(j, 1);
    c.B2 = col.hi(j, 1);
    c.cm = 0.5 * (F4[j] + F4[j + n]) * inv2dt;
    c.am = 2.0 * c.cm + F3[j];
    c.bm = 0.5 * (F2[j] + F2[j + n]);
    c.f1m = 0.5 * (F1[j] + F1[j + n]);
    c.f3d = 0.5 * (F3[j + n] - F3[j]);
    c.Am = 0.5 * (c.A1 + c.A2);
    c.Bm = 0.5 * (c.B1 + c.B2);
    if (bend.beta != 0.0) bendLimits(sig, k, j, bend, c.A1, c.B1, c.A2, c.B2, c.Am, c.Bm);
    setStartRange(c);
  }
}

bool reachHighest(const DynamicsSignature& sig, const PlannerLimits& lim, int k, double s,
                  double L, double H, StageWorkspace& ws, double& y, double* y_low,
                  const IntervalBend& bend) {
  if (ws.reach.size() < static_cast<std::size_t>(sig.joints())) ws.reach.resize(static_cast<std::size_t>(sig.joints()));
  reachCoefficients(sig, lim, k, ws.reach.data(), bend);
  return reachHighestFrom(ws.reach.data(), sig, lim, k, s, L, H, ws, y, y_low, bend);
}

namespace {

// Where a forward step takes interval k's limits from: the rows (OwnLimits),
// given ones (GivenLimits), or bentReachLimits's as the check at the top
// needs them (BentLimits, shiftLimits' parts); all(): the source for
// reachHighestRest (every joint's at once).
template <class Row>
struct RowLimits {
  const Row* r;
  void end(int j, double& A2, double& B2, double& Am, double& Bm) const {
    const Row& c = r[j];
    A2 = c.A2;
    B2 = c.B2;
    Am = c.Am;
    Bm = c.Bm;
  }
  const RowLimits& all() const { return *this; }
  double startShift() const { return 0.0; }  // of the start end's range of x_{k+1}
};
using OwnLimits = RowLimits<ReachJoint>;
using GivenLimits = RowLimits<ReachLimits>;
struct BentLimits {
  const ReachJoint* rc;
  const DynamicsSignature& sig;
  int k;
  const IntervalBend& b;
  ReachLimits* out;  // all(): every joint's
  const double* f3b = sig.f3.data() + static_cast<std::ptrdiff_t>(k + 1) * sig.joints();
  double root = rootShift(b);
  void end(int j, double& A2, double& B2, double& Am, double& Bm) const {
    const ReachJoint& c = rc[j];
    OwnLimits{rc}.end(j, A2, B2, Am, Bm);
    shiftEnd(c.c1, c.c2, c.f3a, f3b[j], c.bm, b, root, A2, B2, Am, Bm);
  }
  double startShift() const { return -b.beta; }  // shiftStart: both limits by -c1 beta
  GivenLimits all() const {
    for (int j = 0; j < sig.joints(); ++j) out[j] = bentReachLimits(rc[j], sig, k, j, b);
    return GivenLimits{out};
  }
};


// reachHighestWith past its check at the top: the lazy walk from joint j0
// (the joints before it hold at the top; j0 < 0: no walk), then the sets;
// the limits from `src` (OwnLimits or GivenLimits).
template <class Source>
[[gnu::noinline]] bool reachHighestRest(const ReachJoint* rc, const DynamicsSignature& sig, const PlannerLimits& lim,
                                        int k, double s, double L, double H, StageWorkspace& ws, double& y,
                                        double* y_low, const IntervalBend& bend, const Source& src,
                                        double ylo, double yhi, int j0) {
  const int n = sig.joints();
  auto limitsOf = [&](int j) {  // the far end's and the middle point's (the start end's: ylo, yhi)
    ReachLimits l;
    src.end(j, l.A2, l.B2, l.Am, l.Bm);
    return l;
  };
  const double olo = std::sqrt(std::max(ylo, 0.0)), ohi = std::sqrt(std::max(yhi, 0.0));
  // Lazily: from the top, lower omega to the highest point of each condition
  // it violates until all hold (the sets are built only for those).
  if (j0 >= 0) {
    double cur = ohi, nc = std::sqrt(0.5 * (s + cur * cur));
    double nlo = -1.0;  // sqrt((s + max(ylo, 0))/2), when first needed
    int bound_by = -1;  // the condition of the last move: 2 j (far end) or 2 j + 1 (middle point)
    // Joint j's far-end / middle-point condition at cur: 1 if it lowered
    // cur to its highest point below, 0 if it holds, -1 if it has none.
    auto endStep = [&](int j) {
      const ReachJoint& c = rc[j];
      const ReachLimits l = limitsOf(j);
      const double al = c.al, be = c.be, A2 = l.A2, B2 = l.B2;
      const double ga = c.f1b - c.c2 * s;
      const double v = (al * cur + be) * cur + ga;
      if (!(v < A2 || v > B2)) return 0;
      double top = 0.0;
      const bool any = v < A2 ? quadraticTop(al, be, ga - A2, olo, cur, top)
                              : quadraticTop(-al, -be, B2 - ga, olo, cur, top);
      if (!any) return -1;
      if (!(top < cur)) return 0;
      cur = top;
      nc = std::sqrt(0.5 * (s + cur * cur));
      bound_by = 2 * j;
      return 1;
    };
    auto midStep = [&](int j) {
      const ReachJoint& c = rc[j];
      const ReachLimits l = limitsOf(j);
      const double am = c.am, bm = c.bm, Am = l.Am, Bm = l.Bm;
      const double gm = c.f1m - 2.0 * c.cm * s + c.f3d * s;
      const double vm = (am * nc + bm) * nc + gm;
      if (!(vm < Am || vm > Bm)) return 0;
      if (nlo < 0.0) nlo = std::sqrt(0.5 * (s + std::max(ylo, 0.0)));
      double t = 0.0;
      const bool any = vm < Am ? quadraticTop(am, bm, gm - Am, nlo, nc, t)
                               : quadraticTop(-am, -bm, Bm - gm, nlo, nc, t);
      if (!any) return -1;
      const double top = std::clamp(std::sqrt(std::max(2.0 * t * t - s, 0.0)), olo, ohi);
      if (!(top < cur)) return 0;
      cur = top;
      nc = std::sqrt(0.5 * (s + cur * cur));
      bound_by = 2 * j + 1;
      return 1;
    };
    // Checks in a row that moved nothing (the joints before j0 at the top):
    // after 2 n of them the rest of the walk would move nothing either.
    const int checks = 2 * n;
    int still = 2 * j0;
    bool empty = false;
    // The condition that ended the last walk of this interval first (the
    // look-ahead's steps from neighbouring states end alike); if it moves
    // the top, every condition is checked again from there.
    StageWorkspace::WalkHint& hint = ws.walk_hint[k & 1];
    if (hint.k == k && hint.condition >= 0 && hint.condition < checks) {
      const int moved = hint.condition & 1 ? midStep(hint.condition >> 1) : endStep(hint.condition >> 1);
      empty = moved < 0;
      if (moved > 0) {
        j0 = 0;
        still = 0;
      }
    }
    // Both conditions of a joint spelled out: one loop over the 2 n
    // conditions, or a shared counting lambda, cost +50 instructions per
    // point at N = 100 (callgrind, BM_ReachabilityNoViscous).
    for (int pass = 0; pass <= 4 * n + 1 && !empty && still < checks; ++pass) {
      bool moved = false;
      for (int j = pass == 0 ? j0 : 0; j < n; ++j) {
        int step = endStep(j);
        if (step < 0) {
          empty = true;
          break;
        }
        moved = moved || step > 0;
        still = step > 0 ? 0 : still + 1;
        if (still == checks) break;
        step = midStep(j);
        if (step < 0) {
          empty = true;
          break;
        }
        moved = moved || step > 0;
        still = step > 0 ? 0 : still + 1;
        if (still == checks) break;
      }
      if (!moved) break;
    }
    if (bound_by >= 0) hint = {k, bound_by};
    if (!empty && cur >= olo) {
      y = cur * cur;
      return true;
    }
  }
  int count = 0;
  if (ylo <= yhi) {
    for (int j = 0; j < n; ++j) {
      const ReachJoint& c = rc[j];
      const ReachLimits l = limitsOf(j);
      const double al = c.al, be = c.be;
      const double ga = c.f1b - c.c2 * s;
      // A set that is all of the range constrains nothing: not stored.
      auto keep = [&](const IntervalPair& e, double lo, double hi) { return !(e.n == 1 && e.a0 == lo && e.b0 == hi); };
      for (const IntervalPair& e : {quadraticSet(al, be, ga - l.A2, olo, ohi),
                                    quadraticSet(-al, -be, l.B2 - ga, olo, ohi)}) {
        if (keep(e, olo, ohi)) ws.sets[static_cast<std::size_t>(count++)] = e;
      }
      // Midpoint in nu = sqrt((s + y)/2), mapped to omega = sqrt(2 nu^2 - s).
      const double am = c.am, bm = c.bm;
      const double gm = c.f1m - 2.0 * c.cm * s + c.f3d * s;
      const double Am = l.Am, Bm = l.Bm;
      const double nlo = std::sqrt(0.5 * (s + std::max(ylo, 0.0))), nhi = std::sqrt(0.5 * (s + std::max(yhi, 0.0)));
      for (const IntervalPair& e : {quadraticSet(am, bm, gm - Am, nlo, nhi), quadraticSet(-am, -bm, Bm - gm, nlo, nhi)}) {
        if (!keep(e, nlo, nhi)) continue;
        IntervalPair o;
        o.n = e.n;
        auto back = [&](double v) { return std::clamp(std::sqrt(std::max(2.0 * v * v - s, 0.0)), olo, ohi); };
        o.a0 = back(e.a0);
        o.b0 = back(e.b0);
        o.a1 = back(e.a1);
        o.b1 = back(e.b1);
        ws.sets[static_cast<std::size_t>(count++)] = o;
      }
    }
    double a = 0.0, b = 0.0;
    if (highestComponent(ws.sets.data(), count, olo, ohi, a, b)) {
      // An unbounded top (no condition bounds x_{k+1}): hold the speed.
      y = std::isinf(b) ? std::max(a * a, s) : b * b;
      if (y_low != nullptr) *y_low = std::min(a * a, y);
      return true;
    }
  }
  // Empty by rounding at a pinch (the top of K_k, where the admissible x_{k+1}
  // shrink to one point): the candidate with the smallest violation.
  const double Hc = std::isinf(H) ? std::max(L, s) : H;
  double best = -kInf;
  y = std::clamp(ylo, L, Hc);
  auto consider = [&](double c) {
    c = std::clamp(c, L, Hc);
    const double m = intervalMargin(sig, lim, k, s, c, -1, bend);
    if (m > best) {
      best = m;
      y = c;
    }
  };
  consider(ylo);
  consider(yhi);
  const double oL = std::sqrt(L), oH = std::sqrt(Hc);
  for (int j = 0; j < n; ++j) {
    const ReachJoint& c = rc[j];
    const ReachLimits l = limitsOf(j);
    const double al = c.al, be = c.be;
    const double ga = c.f1b - c.c2 * s;
    for (const IntervalPair& e : {quadraticSet(al, be, ga - l.A2, oL, oH),
                                  quadraticSet(-al, -be, l.B2 - ga, oL, oH)}) {
      if (e.n > 0) {
        consider(e.a0 * e.a0);
        consider(e.b0 * e.b0);
      }
      if (e.n > 1) {
        consider(e.a1 * e.a1);
        consider(e.b1 * e.b1);
      }
    }
  }
  if (y_low != nullptr) *y_low = y;
  return false;
}

// reachHighestFrom with `lims`: the start end's range (the rows' bound form,
// no division; a bend shifts it by -beta), then every condition at its top
// (most steps end there).
template <class Limits>
inline bool reachHighestWith(const Limits& lims, const ReachJoint* rc, const DynamicsSignature& sig,
                             const PlannerLimits& lim, int k, double s, double w, double L, double H,
                             StageWorkspace& ws, double& y, double& wy, double* y_low, const IntervalBend& bend) {
  const int n = sig.joints();
  double ylo = L, yhi = H;
  const double shift = lims.startShift();
  for (int j = 0; j < n; ++j) {
    const ReachJoint& c = rc[j];
    const double t = (c.p1 * w + c.q1) * w + shift;
    ylo = std::max(ylo, t + c.y1lo);
    yhi = std::min(yhi, t + c.y1hi);
  }
  int j0 = -1;
  if (ylo <= yhi && y_low == nullptr) {
    const double cur = std::sqrt(std::max(yhi, 0.0));
    if (!std::isinf(cur)) {
      const double nc = std::sqrt(0.5 * (s + cur * cur));
      for (j0 = 0; j0 < n; ++j0) {
        const ReachJoint& c = rc[j0];
        double A2 = 0.0, B2 = 0.0, Am = 0.0, Bm = 0.0;
        lims.end(j0, A2, B2, Am, Bm);
        const double v = (c.al * cur + c.be) * cur + (c.f1b - c.c2 * s);
        const double vm = (c.am * nc + c.bm) * nc + (c.f1m - 2.0 * c.cm * s + c.f3d * s);
        if (v < A2 || v > B2 || vm < Am || vm > Bm) break;
      }
      if (j0 == n) {
        y = cur * cur;
        wy = cur;  // sqrt(cur * cur) == cur in IEEE arithmetic
        return true;
      }
    }
  }
  const bool reached = reachHighestRest(rc, sig, lim, k, s, L, H, ws, y, y_low, bend, lims.all(), ylo, yhi, j0);
  wy = std::sqrt(y);
  return reached;
}

}  // namespace

bool reachHighestFrom(const ReachJoint* rc, const DynamicsSignature& sig, const PlannerLimits& lim,
                      int k, double s, double L, double H, StageWorkspace& ws, double& y,
                      double* y_low, const IntervalBend& bend) {
  double wy = 0.0;
  return reachHighestWith(OwnLimits{rc}, rc, sig, lim, k, s, std::sqrt(s), L, H, ws, y, wy, y_low, bend);
}

bool reachHighestFromRoot(const ReachJoint* rc, const DynamicsSignature& sig, const PlannerLimits& lim, int k,
                          double s, double w, double L, double H, StageWorkspace& ws, double& y, double& wy,
                          double* y_low, const IntervalBend& bend) {
  return reachHighestWith(OwnLimits{rc}, rc, sig, lim, k, s, w, L, H, ws, y, wy, y_low, bend);
}

namespace {

// bentForward's step: reachHighestFrom with the limits moved by the bend
// (bentReachLimits; every joint's written to `bent` only if the check at the
// top does not end the step).
bool reachHighestBent(const ReachJoint* rc, const DynamicsSignature& sig, const PlannerLimits& lim, int k,
                      double s, double w, double L, double H, StageWorkspace& ws, double& y, double& wy,
                      double* y_low, const IntervalBend& bend, ReachLimits* bent) {
  if (bend.beta == 0.0) return reachHighestWith(OwnLimits{rc}, rc, sig, lim, k, s, w, L, H, ws, y, wy, y_low, bend);
  return reachHighestWith(BentLimits{rc, sig, k, bend, bent}, rc, sig, lim, k, s, w, L, H, ws, y, wy, y_low, bend);
}

// singularSample on a sample's columns F3, F4 of n joints, two_dt = 2 dt.
bool singularColumns(const double* F3, const double* F4, int n, double two_dt) {
  for (int j = 0; j < n; ++j) {
    if (std::abs(F4[j]) < two_dt * std::abs(F3[j])) return true;
  }
  return false;
}

}  // namespace

bool singularSample(const DynamicsSignature& sig, int k) {
  const int n = sig.joints();
  const std::ptrdiff_t at = static_cast<std::ptrdiff_t>(k) * n;
  return singularColumns(sig.f3.data() + at, sig.f4.data() + at, n, 2.0 * sig.grid.dt);
}

bool singularStage(const DynamicsSignature& sig, int k) { return singularSample(sig, k) || singularSample(sig, k + 1); }

namespace {

// The bent share of an interval (its duration in units of dt less the
// straight 2 / S, S = sqrt x0 + sqrt x1), added to sum: straight = 2 / S,
// the share straight * bentShareFactor(b / S^2) (undertow/math/bent_interval.hpp).
inline void addBentShare(double& sum, double straight, double b) {
  if (b == 0.0) return;
  sum += straight * bentShareFactor(0.25 * b * straight * straight);
}

}  // namespace

double exactDuration(const Eigen::VectorXd& x, double dt, const Eigen::VectorXd* bend) {
  const int N = static_cast<int>(x.size());
  const double* xs = x.data();
  const double* bs = bend != nullptr && bend->size() + 1 == x.size() ? bend->data() : nullptr;
  double sum = 0.0;
  auto bentShare = [&](int k, double straight) {
    if (bs != nullptr) addBentShare(sum, straight, bs[k]);
  };
  int k = 0;
  double w1 = N > 0 ? std::sqrt(xs[0]) : 0.0;
#if UNDERTOW_SSE2
  // Two intervals at a time: sqrt(x) at t_{k+1}, t_{k+2} and both straight
  // shares in pairs, added in order.
  __m128d w_last = _mm_set1_pd(w1);  // high lane: sqrt(x_k)
  for (; k + 2 < N; k += 2) {
    const __m128d w = _mm_sqrt_pd(_mm_loadu_pd(xs + k + 1));
    const __m128d w_prev = _mm_shuffle_pd(w_last, w, 1);
    const __m128d share = _mm_div_pd(_mm_set1_pd(2.0), _mm_add_pd(w_prev, w));
    const double share0 = _mm_cvtsd_f64(share), share1 = _mm_cvtsd_f64(_mm_unpackhi_pd(share, share));
    sum += share0;
    bentShare(k, share0);
    sum += share1;
    bentShare(k + 1, share1);
    w_last = w;
  }
  w1 = _mm_cvtsd_f64(_mm_unpackhi_pd(w_last, w_last));
#endif
  for (; k + 1 < N; ++k) {
    const double w0 = w1;
    w1 = std::sqrt(xs[k + 1]);
    const double straight = 2.0 / (w0 + w1);
    sum += straight;
    bentShare(k, straight);
  }
  return sum * dt;
}

}  // namespace detail

namespace {

using detail::kInf;

void clearPlan(Plan& plan) {
  plan.lambda.resize(0);
  plan.dlambda.resize(0);
  plan.u.resize(0, 0);
  plan.worst_excess_fine.resize(0);
  plan.duration_s = std::numeric_limits<double>::quiet_NaN();
  plan.worst_margin = std::numeric_limits<double>::quiet_NaN();
  plan.worst_margin_fine = std::numeric_limits<double>::quiet_NaN();
  plan.binding_joint = -1;
  plan.binding_fraction = 0.0;
}

// A short message in a fixed buffer: string literals (copied whole), %g
// doubles and %d ints as snprintf writes them (std::to_chars' printf-style
// general format).
struct MessageText {
  char buf[512];
  std::size_t len = 0;
  template <std::size_t L>
  MessageText& operator<<(const char (&s)[L]) {
    const std::size_t count = std::min(L - 1, sizeof buf - 1 - len);
    std::memcpy(buf + len, s, count);
    len += count;
    return *this;
  }
  template <class T, class = std::enable_if_t<std::is_arithmetic_v<T>>>
  MessageText& operator<<(T v) {
    const std::to_chars_result r = std::is_floating_point_v<T>
                                       ? std::to_chars(buf + len, buf + sizeof buf - 1, static_cast<double>(v),
                                                       std::chars_format::general, 6)
                                       : std::to_chars(buf + len, buf + sizeof buf - 1, static_cast<long long>(v));
    if (r.ec == std::errc()) len = static_cast<std::size_t>(r.ptr - buf);
    return *this;
  }
};

std::string lambdaRange(const PlannerLimits& lim) {
  std::ostringstream os;
  os << "lambda in [" << lim.lambda_min << ", " << lim.lambda_max << "]";
  return os.str();
}

}  // namespace

namespace {
constexpr double kRateTol = 1e-3;  // relative slack of the current-rate limit (planner.hpp)
}  // namespace

ReachabilityPlanner::ReachabilityPlanner(PlannerOptions options) : options_(options) {}

Plan ReachabilityPlanner::solve(const DynamicsSignature& signature, const PlannerLimits& limits) {
  Plan plan;
  solve(signature, limits, plan);
  return plan;
}

bool ReachabilityPlanner::sampleBoxes(const DynamicsSignature& sig, const PlannerLimits& lim,
                                      Plan& plan) {
  const int n = sig.joints();
  const int N = sig.grid.samples;
  const double floor_all = 1.0 / (lim.lambda_max * lim.lambda_max);
  const double cap_all = lim.lambda_min > 0.0 ? 1.0 / (lim.lambda_min * lim.lambda_min) : kInf;
  {
    // detail::singularSample with the columns' pointers read once (the flags'
    // stores may alias the signature).
    const double *F3 = sig.f3.data(), *F4 = sig.f4.data();
    const double two_dt = 2.0 * sig.grid.dt;
    char* flags = singular_.data();
    for (int k = 0; k < N; ++k, F3 += n, F4 += n) flags[k] = detail::singularColumns(F3, F4, n, two_dt);
  }
  const double* min_samples = lim.lambda_min_samples.size() != 0 ? lim.lambda_min_samples.data() : nullptr;
  const double* v_max = lim.joint_velocity_max ? lim.joint_velocity_max->data() : nullptr;
  const double* v_base = v_max != nullptr ? lim.base_joint_velocity.data() : nullptr;
  double *speed_cap = x_speed_cap_.data(), *floors = x_floor_.data(), *caps = x_cap_.data();
  // Sample k's box (false: empty, plan failed).
  auto box = [&](int k) {
    double cap = cap_all, flo = floor_all;
    if (min_samples != nullptr) cap = std::min(cap, 1.0 / (min_samples[k] * min_samples[k]));
    int cap_joint = -1;
    if (v_max != nullptr) {
      for (int j = 0; j < n; ++j) {
        const double v = std::abs(v_base[static_cast<std::ptrdiff_t>(k) * n + j]);
        if (v > 0.0) {
          const double r = v_max[j] / v;
          if (r * r < cap) {
            cap = r * r;
            cap_joint = j;
          }
        }
      }
    }
    speed_cap[k] = cap;
    const char* which = "the speed cap";
    if (k == 0 || k == N - 1) {
      const double bmin = k == 0 ? lim.x_start_min : lim.x_end_min;
      const double bmax = k == 0 ? lim.x_start_max : lim.x_end_max;
      flo = std::max(flo, bmin);
      if (bmax < cap) {
        cap = bmax;
        cap_joint = -1;
        which = k == 0 ? "x_start" : "x_end";
      }
    }
    floors[k] = flo;
    caps[k] = cap;
    if (!(flo <= cap)) {
      std::ostringstream os;
      if (cap_joint >= 0) {
        os << "the velocity limit of joint " << cap_joint << " needs lambda >= " << 1.0 / std::sqrt(cap)
           << " > lambda_max = " << lim.lambda_max;
      } else {
        os << which << " bounds x = 1/lambda^2 to at most " << cap << " but lambda_max / "
           << (k == 0 ? "x_start_min" : "x_end_min") << " need x >= " << flo;
      }
      fail(plan, sig, PlanStatus::Infeasible, k, cap_joint, os.str());
      return false;
    }
    return true;
  };
  if (min_samples == nullptr && v_max == nullptr && N > 2) {
    // The interior samples' boxes are all sample 1's.
    if (!box(0) || !box(1)) return false;
    std::fill(speed_cap + 2, speed_cap + N - 1, speed_cap[1]);
    std::fill(floors + 2, floors + N - 1, floors[1]);
    std::fill(caps + 2, caps + N - 1, caps[1]);
    return box(N - 1);
  }
  for (int k = 0; k < N; ++k) {
    if (!box(k)) return false;
  }
  return true;
}

bool ReachabilityPlanner::controllableSets(const DynamicsSignature& sig, const PlannerLimits& lim,
                                           Plan& plan) {
  const int N = sig.grid.samples;
  x_lo_(N - 1) = x_floor_(N - 1);
  x_hi_(N - 1) = x_cap_(N - 1);
  ws_.chord_hint_omega = ws_.chord_hint_nu = ws_.chord_hint_omega_prev = ws_.chord_hint_nu_prev = 0.0;
  ws_.chord_slope_omega = 0.0;
  ws_.structure = {};
  for (int k = N - 2; k >= 0; --k) {
    bool island = false;
    double lo = 0.0, hi = 0.0;
    if (!detail::controllableStage(sig, lim, k, x_lo_(k + 1), x_hi_(k + 1), x_floor_(k), x_cap_(k),
                                   ws_, lo, hi, -1, &island, bendAt(k),
                                   reach_rows_.data() + static_cast<std::ptrdiff_t>(k) * sig.joints())) {
      int joint = -1;
      for (int j = 0; j < sig.joints() && joint < 0; ++j) {
        if (!detail::controllableStage(sig, lim, k, x_lo_(k + 1), x_hi_(k + 1), x_floor_(k),
                                       x_cap_(k), ws_, lo, hi, j, nullptr, bendAt(k))) {
          joint = j;
        }
      }
      std::ostringstream os;
      if (joint >= 0) {
        os << "joint " << joint << " cannot stay within [" << detail::uMinAt(lim, joint, k) << ", "
           << detail::uMaxAt(lim, joint, k) << "] for any " << lambdaRange(lim)
           << " that can still reach the end";
      } else {
        os << "the joints cannot all stay within their limits for any " << lambdaRange(lim);
      }
      fail(plan, sig, PlanStatus::Infeasible, k, joint, os.str());
      return false;
    }
    if (island) ++plan.skipped_island_stages;
    x_lo_(k) = lo;
    x_hi_(k) = hi;
  }
  if (std::isinf(x_hi_(0))) {
    fail(plan, sig, PlanStatus::Unbounded, 0, -1,
         "nothing bounds the speed (set lambda_min or velocity limits)");
    return false;
  }
  return true;
}

namespace detail {

double minimizeKinked(FunctionRef f, double lo, double hi, double f_hi, int scan, double tol,
                      double gap, double& f_best, int* evaluations) {
  constexpr int kCap = 64, kMaxEvals = 48;
  constexpr double kGold = 0.3819660112501051;  // 2 - golden ratio
  double P[kCap], F[kCap];  // the points so far, sorted by P; F[ib] is the first smallest
  int n = 0, evals = 0, ib = 0;
  auto insert = [&](double w, double c) {
    const double best = n > 0 ? F[ib] : kInf;
    int i = n++;
    for (; i > 0 && P[i - 1] > w; --i) {
      P[i] = P[i - 1];
      F[i] = F[i - 1];
    }
    P[i] = w;
    F[i] = c;
    if (n > 1 && i <= ib) ++ib;
    if (c < best || (c == best && i < ib)) ib = i;
  };
  auto evaluate = [&](double w) {
    bool exact = true;
    insert(w, f(w, kInf, exact));
    ++evals;
  };
  // The scan from the top (a low cutoff early); a point that only bounds its
  // value above the best so far cannot be the best, and the steps below read
  // the best's two neighbours on either side only: those are made exact and
  // the other bounds are dropped.
  scan = std::clamp(scan, 1, kCap / 2);
  if (hi - lo > tol) {
    bool exact[kCap];
    P[scan] = hi;
    F[scan] = f_hi;
    exact[scan] = true;
    double best = f_hi;
    for (int m = scan - 1; m >= 0; --m) {
      P[m] = lo + (hi - lo) * m / scan;
      F[m] = f(P[m], best, exact[m]);
      ++evals;
      if (F[m] < best) best = F[m];
    }
    n = scan + 1;
    ib = 0;
    for (int i = 1; i < n; ++i) {
      if (F[i] < F[ib]) ib = i;
    }
    for (int i = std::max(ib - 2, 0); i <= std::min(ib + 2, scan); ++i) {
      if (!exact[i]) {
        F[i] = f(P[i], kInf, exact[i]);
        ++evals;
      }
    }
    int kept = 0;
    for (int i = 0; i < n; ++i) {
      if (!exact[i]) continue;
      if (i == ib) ib = kept;
      P[kept] = P[i];
      F[kept] = F[i];
      ++kept;
    }
    n = kept;
  } else {
    evaluate(lo);
    insert(hi, f_hi);
  }
  auto slope = [&](int i, int j) { return (F[j] - F[i]) / (P[j] - P[i]); };
  auto secant = [&](int i, int j, double w) { return F[i] + slope(i, j) * (w - P[i]); };
  // Lower bound of a convex f on [P[i], P[i+1]]: the larger of the secants of
  // the neighbouring pairs extended into it (where a side has one); the
  // bound and where it is attained.
  auto segmentBound = [&](int i, double& at) {
    const bool left = i >= 1, right = i + 2 < n;
    const double sl = left ? slope(i - 1, i) : 0.0, sr = right ? slope(i + 1, i + 2) : 0.0;
    auto model = [&](double w) {
      double v = -kInf;
      if (left) v = std::max(v, F[i - 1] + sl * (w - P[i - 1]));
      if (right) v = std::max(v, F[i + 1] + sr * (w - P[i + 1]));
      return v;
    };
    double bound = model(P[i]);
    at = P[i];
    auto consider = [&](double w) {
      const double v = model(w);
      if (v < bound) {
        bound = v;
        at = w;
      }
    };
    consider(P[i + 1]);
    if (left && right) {
      const double x = (F[i + 1] - F[i] + sl * P[i] - sr * P[i + 1]) / (sl - sr);
      if (x > P[i] && x < P[i + 1]) consider(x);
    }
    return bound;
  };
  double width_1 = kInf, width_2 = kInf;  // the bracket one and two steps ago
  bool probe_moved = false;               // the last step was a probe that became the best
  while (evals < kMaxEvals && n < kCap) {
    const double m = P[ib];
    const double a = ib > 0 ? P[ib - 1] : m, b = ib + 1 < n ? P[ib + 1] : m;
    const double width = b - a;
    if (width <= tol) break;
    double at_l = m, at_r = m;
    const double lb_l = ib > 0 ? segmentBound(ib - 1, at_l) : kInf;
    const double lb_r = ib + 1 < n ? segmentBound(ib, at_r) : kInf;
    if (F[ib] - std::min(lb_l, lb_r) <= gap * std::abs(F[ib])) break;
    // Two models of f near the best point m: a kink (the crossing of the
    // secants through the two nearest points on either side) and a smooth
    // minimum (the vertex of the parabola through the three best points).
    // The step follows the one that predicts f(m) better from the points
    // around it without m (the V; the parabola through m's neighbours and the
    // nearer next one).
    const double none = std::numeric_limits<double>::quiet_NaN();
    double kink = none, err_v = kInf, vertex = none, err_p = kInf;
    if (ib >= 2 && ib + 2 < n) {
      const double sl = slope(ib - 2, ib - 1), sr = slope(ib + 1, ib + 2);
      const double k = (F[ib + 1] - F[ib - 1] + sl * P[ib - 1] - sr * P[ib + 1]) / (sl - sr);
      if (sl < 0.0 && sr > 0.0 && std::isfinite(sl) && std::isfinite(sr) && k > a && k < b) {
        kink = k;
        err_v = std::abs(std::max(secant(ib - 2, ib - 1, m), secant(ib + 1, ib + 2, m)) - F[ib]);
      }
    }
    // Parabola through points u0 < u1 < u2: value at w, vertex (NaN unless convex).
    auto parabola = [&](int u0, int u1, int u2, double w, double& v) {
      const double d01 = slope(u0, u1), c2 = (slope(u1, u2) - d01) / (P[u2] - P[u0]);
      v = c2 > 0.0 && std::isfinite(c2) ? 0.5 * (P[u0] + P[u1]) - d01 / (2.0 * c2) : none;
      return F[u0] + d01 * (w - P[u0]) + c2 * (w - P[u0]) * (w - P[u1]);
    };
    if (ib >= 1 && ib + 1 < n && (ib >= 2 || ib + 2 < n)) {
      const bool use_left = ib >= 2 && (ib + 2 >= n || m - P[ib - 2] <= P[ib + 2] - m);
      double unused = 0.0;
      const double q = use_left ? parabola(ib - 2, ib - 1, ib + 1, m, unused) : parabola(ib - 1, ib + 1, ib + 2, m, unused);
      if (std::isfinite(q)) err_p = std::abs(q - F[ib]);
      int i2 = -1, i3 = -1;  // the second and third best points among m's two neighbours each side
      for (int i = std::max(ib - 2, 0); i < std::min(ib + 3, n); ++i) {
        if (i == ib) continue;
        if (i2 < 0 || F[i] < F[i2]) {
          i3 = i2;
          i2 = i;
        } else if (i3 < 0 || F[i] < F[i3]) {
          i3 = i;
        }
      }
      if (std::isfinite(F[i3])) {
        const int u0 = std::min({ib, i2, i3}), u2 = std::max({ib, i2, i3});
        double v = none;
        parabola(u0, ib + i2 + i3 - u0 - u2, u2, m, v);
        if (v > a && v < b) vertex = v;
      }
    }
    double p = !std::isnan(kink) && (err_v <= err_p || std::isnan(vertex)) ? kink : vertex;
    if (std::isnan(p)) p = lb_l <= lb_r ? at_l : at_r;  // the lower bound's own minimum
    const double side = b - m >= m - a ? 1.0 : -1.0;    // towards the larger side
    const bool progress = !(width > 0.5 * width_2);
    const bool crowded = std::abs(p - m) < 0.25 * tol || p - a < 0.25 * tol || b - p < 0.25 * tol;
    if (crowded && !probe_moved) {
      p = m + side * 0.45 * tol;  // converged model: close the bracket's far side
    } else if (crowded || !progress) {
      p = m + side * kGold * std::max(b - m, m - a);
    }
    const bool probe = std::abs(p - m) < 0.5 * tol;
    bool exact = true;
    const double f_p = f(p, kInf, exact);
    probe_moved = probe && f_p < F[ib];
    insert(p, f_p);
    ++evals;
    width_2 = width_1;
    width_1 = width;
  }
  if (evaluations != nullptr) *evaluations = evals;
  f_best = F[ib];
  return P[ib];
}

}  // namespace detail

namespace {

// chooseState's stopping rule (planner.hpp: the bracket in sqrt(x_k) relative
// to sqrt of the range's top, the gap to the convex lower bound relative to the cost).
constexpr double kLookAheadTol = 1e-5, kLookAheadGap = 1e-6;

}  // namespace

double ReachabilityPlanner::chooseState(const DynamicsSignature& sig, const PlannerLimits& lim,
                                        int i, double lo, double hi, double prev, int& lookahead) {
  const int N = sig.grid.samples;
  const double dt = sig.grid.dt;
  // Cost of intervals i-1 .. i+1 with x_i = v and the greedy continuation;
  // infinite where the step from v fails (K_i is exact at its top only, the
  // chords of the sqrt terms, so an interior v may have no exact successor).
  const detail::IntervalBend bend_a = bendAt(i), bend_b = i + 2 < N ? bendAt(i + 1) : detail::IntervalBend{};
  const detail::ReachJoint* reach_a = reachRow(sig, i);
  const detail::ReachJoint* reach_b = i + 2 < N ? reachRow(sig, i + 1) : nullptr;
  // With a finite cutoff it returns instead a lower bound above the cutoff
  // once it has one (y1 <= the top of K_{i+1}, y2 <= the top of K_{i+2}).
  const double top1 = std::sqrt(x_hi_(i + 1)), top2 = i + 2 < N ? std::sqrt(x_hi_(i + 2)) : 0.0;
  const double sqrt_prev = std::isnan(prev) ? 0.0 : std::sqrt(prev);
  const ReachStep reuse = next_step_;
  next_step_.k = -1;
  // The last exact evaluation's state and reach steps (x_{i+1}, x_{i+2}).
  double last_v = -1.0, last_y1 = 0.0, last_y2 = 0.0;
  auto cost = [&](double v, double cutoff, bool& exact) {
    const bool bound = cutoff < kInf;
    cutoff *= 1.0 + 1e-12;  // rounding of the bounds
    exact = true;
    double y1 = 0.0, y2 = 0.0;
    const double sv = std::sqrt(v);
    const double c0 = std::isnan(prev) ? 0.0 : 2.0 * dt / (sqrt_prev + sv);
    if (bound) {
      const double lb = c0 + 2.0 * dt / (sv + top1) + (i + 2 < N ? 2.0 * dt / (top1 + top2) : 0.0);
      if (lb > cutoff) {
        exact = false;
        return lb;
      }
    }
    if (v == reuse.from && i == reuse.k) {
      y1 = reuse.to;
    } else if (!detail::reachHighestFrom(reach_a, sig, lim, i, v, x_lo_(i + 1), x_hi_(i + 1), ws_, y1, nullptr,
                                         bend_a)) {
      return kInf;
    }
    const double s1 = std::sqrt(y1);
    double c = c0 + 2.0 * dt / (sv + s1);
    if (i + 2 < N) {
      if (bound) {
        const double lb = c + 2.0 * dt / (s1 + top2);
        if (lb > cutoff) {
          exact = false;
          return lb;
        }
      }
      if (!detail::reachHighestFrom(reach_b, sig, lim, i + 1, y1, x_lo_(i + 2), x_hi_(i + 2), ws_, y2,
                                    nullptr, bend_b)) {
        return kInf;
      }
      c += 2.0 * dt / (s1 + std::sqrt(y2));
    }
    last_v = v;
    last_y1 = y1;
    last_y2 = y2;
    return c;
  };
  // The state chosen: its second reach step for stage i + 1's first (its
  // exact evaluation is the last one where it is hi or lo).
  auto chosen = [&](double v) {
    if (v == last_v && i + 2 < N) next_step_ = {i + 1, last_y1, last_y2};
    return v;
  };
  if (!(lo < hi) || std::isinf(hi)) return hi;
  bool exact = true;
  const double c_hi = cost(hi, kInf, exact);
  if (std::isinf(c_hi)) return hi;
  const double y1_hi = last_y1, y2_hi = last_y2;
  auto chosenHi = [&] {
    if (i + 2 < N) next_step_ = {i + 1, y1_hi, y2_hi};
    return hi;
  };
  const double whi = std::sqrt(hi), wlo = std::sqrt(lo), tol = kLookAheadTol * whi;
  // A range within the search's tolerance: the better end.
  if (whi - wlo <= tol) {
    if (!(cost(lo, kInf, exact) <= c_hi)) return chosenHi();
    ++lookahead;
    return chosen(lo);
  }
  // Monotone here (a slightly smaller x_i is not better): keep the greedy choice.
  if (!(cost(hi * (1.0 - 1e-4), kInf, exact) < c_hi)) return chosenHi();
  // In w = sqrt(x_i): a scan (16 points at the first stage, else 12, fewer
  // where the range is narrow: spacing at most sqrt(hi) / 48, at least 6
  // points), then the kink or vertex around its best.
  const int scan = i == 0 ? 16 : std::clamp(static_cast<int>(std::ceil(48.0 * (whi - wlo) / whi)), 6, 12);
  auto cost_w = [&](double w, double cutoff, bool& exact_w) { return cost(w * w, cutoff, exact_w); };
  double c_best = 0.0;
  const double w = detail::minimizeKinked(cost_w, wlo, whi, c_hi, scan, tol, kLookAheadGap, c_best);
  ++lookahead;
  return w * w;
}

void ReachabilityPlanner::greedyForward(const DynamicsSignature& sig, const PlannerLimits& lim,
                                        Plan& plan) {
  const int N = sig.grid.samples;
  const double none = std::numeric_limits<double>::quiet_NaN();
  std::fill(below_.begin(), below_.end(), 0);
  next_step_.k = -1;
  x_(0) = x_hi_(0);
  auto singularStage = [&](int k) { return singular_[static_cast<std::size_t>(k)] || singular_[static_cast<std::size_t>(k) + 1]; };
  if (N > 2 && singularStage(0)) {
    x_(0) = chooseState(sig, lim, 0, x_lo_(0), x_hi_(0), none, plan.lookahead_stages);
    below_[0] = x_(0) < x_hi_(0);
  }
  // The steps carry w = sqrt(x_k) from the step before (the step's own root).
  double w = std::sqrt(x_(0));
  for (int k = 0; k + 1 < N; ++k) {
    double y = 0.0, wy = 0.0, y_low = 0.0;
    const bool singular = k + 2 < N && singularStage(k + 1);
    detail::reachHighestFromRoot(reachRow(sig, k), sig, lim, k, x_(k), w, x_lo_(k + 1), x_hi_(k + 1), ws_, y, wy,
                                 singular ? &y_low : nullptr, bendAt(k));
    if (singular) {
      const double highest = y;
      y = chooseState(sig, lim, k + 1, y_low, y, x_(k), plan.lookahead_stages);
      below_[static_cast<std::size_t>(k) + 1] = y < highest;
      if (y != highest) wy = std::sqrt(y);
    }
    x_(k + 1) = y;
    w = wy;
  }
}

bool ReachabilityPlanner::raiseFirstState(const DynamicsSignature& sig, const PlannerLimits& lim) {
  const int N = sig.grid.samples;
  if (N < 2 || !below_[0]) return false;
  const detail::IntervalBend bend = bendAt(0);
  auto margin = [&](double s) { return detail::intervalMargin(sig, lim, 0, s, x_(1), -1, bend); };
  const double s0 = x_(0), hi = x_hi_(0);
  if (!(hi > s0) || !(margin(s0 + 1e-9 * (hi - s0)) >= 0.0)) return false;
  // The highest s in [s0, hi] with margin >= 0: hi itself, else regula falsi
  // (Illinois) on the margin in the bracket [ok, bad], to 1e-12 hi.
  double ok = s0, bad = hi, m_ok = std::max(margin(s0), 0.0), m_bad = margin(hi);
  if (m_bad >= 0.0) {
    ok = hi;
  } else {
    int side = 0;
    for (int it = 0; it < 64 && bad - ok > 1e-12 * hi; ++it) {
      double s = ok + (bad - ok) * m_ok / (m_ok - m_bad);
      if (!(s > ok && s < bad) || it % 8 == 7) s = 0.5 * (ok + bad);  // bisection now and then
      const double m = margin(s);
      if (m >= 0.0) {
        ok = s;
        m_ok = m;
        if (side == 1) m_bad *= 0.5;
        side = 1;
      } else {
        bad = s;
        m_bad = m;
        if (side == -1) m_ok *= 0.5;
        side = -1;
      }
    }
  }
  if (!(ok > s0)) return false;
  x_(0) = ok;
  return true;
}

void ReachabilityPlanner::bentSets(const DynamicsSignature& sig, const PlannerLimits& lim, bool every_stage) {
  const int N = sig.grid.samples;
  constexpr int kUpstream = 2;  // stages before a ridden top (the bent forward steps may meet it earlier; 1 gave the same plans, 0 did not)
  // The stages from kUpstream before each sample where the first plan rides
  // the top of its set down to where that top is the sample's box (x_cap_:
  // from there on the next set does not matter).
  window_.assign(static_cast<std::size_t>(N), every_stage ? 1 : 0);
  for (int k = 0; k < N && !every_stage; ++k) {
    if (!(x_(k) >= x_hi_(k) * (1.0 - 1e-9))) continue;
    for (int i = std::max(0, k - kUpstream); i < k; ++i) window_[static_cast<std::size_t>(i)] = 1;
    int i = k;
    for (; i < N - 1; ++i) {
      window_[static_cast<std::size_t>(i)] = 1;
      if (x_hi_(i) >= x_cap_(i) * (1.0 - 1e-9)) break;
    }
    k = std::max(k, i - 1);
  }
  for (int k = N - 2; k >= 0; --k) {
    if (!window_[static_cast<std::size_t>(k)]) continue;
    if (!window_[static_cast<std::size_t>(k) + 1]) {  // a window's last stage: no hints from the stage after it
      ws_.chord_hint_omega = ws_.chord_hint_nu = ws_.chord_hint_omega_prev = ws_.chord_hint_nu_prev = 0.0;
      ws_.chord_slope_omega = 0.0;
      ws_.structure = {};
    }
    double lo = 0.0, hi = 0.0;
    if (!detail::controllableStage(sig, lim, k, x_lo_(k + 1), x_hi_(k + 1), x_floor_(k), x_cap_(k), ws_, lo, hi, -1,
                                   nullptr, bendAt(k), nullptr, reachRow(sig, k))) {
      continue;
    }
    // The union with the set without bends (from which the unbent step reaches
    // the unbent set of k + 1, inside this one): one interval where they meet.
    if (lo <= x_hi_(k) && x_lo_(k) <= hi) {
      x_lo_(k) = std::min(lo, x_lo_(k));
      x_hi_(k) = std::max(hi, x_hi_(k));
    }
  }
}

void ReachabilityPlanner::bentForward(const DynamicsSignature& sig, const PlannerLimits& lim, Plan& plan) {
  const int N = sig.grid.samples;
  const int n = sig.joints();
  bent_limits_.resize(static_cast<std::size_t>(n));
  detail::ReachLimits* bent = bent_limits_.data();
  x_first_ = x_;
  // x_0 and, at the singular stages where the first pass looked ahead to a
  // state below the highest, the nearest reachable state to its choice
  // (x_first_); elsewhere the highest bent step.
  x_(0) = below_[0] ? std::clamp(x_first_(0), x_lo_(0), x_hi_(0)) : x_hi_(0);
  double w = std::sqrt(x_(0));  // sqrt(x_k), carried from the step before
  // exactDuration's sum, interval by interval in its order (its work then
  // overlaps the chain of dependent steps).
  double duration = 0.0;
  for (int k = 0; k + 1 < N; ++k) {
    const bool follow = k + 2 < N && below_[static_cast<std::size_t>(k) + 1];
    const detail::IntervalBend b = bendAt(k);
    const detail::ReachJoint* row = reachRow(sig, k);
    // controllableSets' coefficients, the bend moving the limits
    // (reachCoefficients with the bend gives the same).
    double y = 0.0, wy = 0.0, y_low = 0.0;
    if (!detail::reachHighestBent(row, sig, lim, k, x_(k), w, x_lo_(k + 1), x_hi_(k + 1), ws_, y, wy,
                                  follow ? &y_low : nullptr, b, bent)) {
      // No bent step inside K_{k+1}: the sets' own model (no bend) has one.
      bend_(k) = 0.0;
      detail::reachHighestFromRoot(row, sig, lim, k, x_(k), w, x_lo_(k + 1), x_hi_(k + 1), ws_, y, wy,
                                   follow ? &y_low : nullptr);
      ++plan.unbent_intervals;
    }
    if (follow) {
      const double highest = y;
      y = std::clamp(x_first_(k + 1), y_low, y);
      if (y != highest) wy = std::sqrt(y);
    }
    x_(k + 1) = y;
    const double straight = 2.0 / (w + wy);
    duration += straight;
    detail::addBentShare(duration, straight, bend_(k));
    w = wy;
  }
  bent_duration_ = duration * sig.grid.dt;
}

void ReachabilityPlanner::prepare(const DynamicsSignature& sig) {
  const int N = sig.grid.samples;
  if (x_.size() != N) {
    x_lo_.resize(N);
    x_hi_.resize(N);
    x_cap_.resize(N);
    x_floor_.resize(N);
    x_speed_cap_.resize(N);
    x_.resize(N);
  }
  ws_.reserve(sig.joints());
  const std::size_t rows = static_cast<std::size_t>(std::max(N - 1, 0)) * static_cast<std::size_t>(sig.joints());
  if (reach_rows_.size() != rows) reach_rows_.resize(rows);
  if (singular_.size() != static_cast<std::size_t>(N)) singular_.resize(static_cast<std::size_t>(N));
  if (below_.size() != static_cast<std::size_t>(N)) below_.resize(static_cast<std::size_t>(N));
}

void ReachabilityPlanner::fail(Plan& plan, const DynamicsSignature& sig, PlanStatus status, int k,
                               int joint, const std::string& why) {
  clearPlan(plan);
  plan.status = status;
  plan.infeasible_joint = joint;
  plan.infeasible_time_s = sig.grid.time(k);
  std::ostringstream os;
  os << toString(status) << ": " << why << " at base time t = " << sig.grid.time(k) << " s (sample "
     << k << ")";
  plan.message = os.str();
}

namespace {

// Row-wise linear interpolation of a joints x samples matrix to m
// sub-intervals per interval (empty stays empty).
void subdivide(const Eigen::MatrixXd& in, int m, Eigen::MatrixXd& out) {
  if (in.size() == 0) {
    out.resize(0, 0);
    return;
  }
  const Eigen::Index N = in.cols();
  out.resize(in.rows(), (N - 1) * m + 1);
  for (Eigen::Index k = 0; k + 1 < N; ++k) {
    for (int i = 0; i < m; ++i) {
      const double tau = static_cast<double>(i) / m;
      out.col(k * m + i) = (1.0 - tau) * in.col(k) + tau * in.col(k + 1);
    }
  }
  out.col(out.cols() - 1) = in.col(N - 1);
}

}  // namespace

void ReachabilityPlanner::solve(const DynamicsSignature& sig, const PlannerLimits& lim,
                                Plan& plan) {
  const auto t_start = std::chrono::steady_clock::now();
  const int m = options_.subdivision;
  if (m < 1) {
    throw std::invalid_argument("undertow::planner: options.subdivision must be >= 1, got " +
                                std::to_string(m));
  }
  const double R = options_.current_rate_max;
  if (!(R > 0.0)) {
    throw std::invalid_argument("undertow::planner: options.current_rate_max must be > 0 (infinity = none), got " +
                                std::to_string(R));
  }
  if (options_.rate_iterations_max < 1) {
    throw std::invalid_argument("undertow::planner: options.rate_iterations_max must be >= 1, got " +
                                std::to_string(options_.rate_iterations_max));
  }
  if (options_.rate_nlp_iterations_max < 0) {
    throw std::invalid_argument("undertow::planner: options.rate_nlp_iterations_max must be >= 0 (0 = the rounds only), got " +
                                std::to_string(options_.rate_nlp_iterations_max));
  }
  const bool rate = !std::isinf(R);
  plan.rate_iterations = 0;
  plan.worst_rate = 0.0;
  if (m == 1) {
    if (rate) {
      solveRateLimited(sig, lim, plan);
    } else {
      solveOnGrid(sig, lim, plan);
    }
  } else {
    // lambda_min_samples may be on the finer grid already (a previous plan's,
    // refinement rounds); every other field is on the signature's.
    const int fine_samples = (sig.grid.samples - 1) * m + 1;
    const bool fine_caps = lim.lambda_min_samples.size() == fine_samples;
    if (fine_caps) {
      PlannerLimits coarse = lim;
      coarse.lambda_min_samples.resize(0);
      validatePlannerInput(sig, coarse);
    } else {
      validatePlannerInput(sig, lim);
    }
    fine_sig_.grid.dt = sig.grid.dt / m;
    fine_sig_.grid.samples = (sig.grid.samples - 1) * m + 1;
    fine_sig_.condition_number = sig.condition_number;
    subdivide(sig.f1, m, fine_sig_.f1);
    subdivide(sig.f2, m, fine_sig_.f2);
    subdivide(sig.f3, m, fine_sig_.f3);
    subdivide(sig.f4, m, fine_sig_.f4);
    fine_lim_.u_min = lim.u_min;
    fine_lim_.u_max = lim.u_max;
    subdivide(lim.u_min_path, m, fine_lim_.u_min_path);
    subdivide(lim.u_max_path, m, fine_lim_.u_max_path);
    fine_lim_.joint_velocity_max = lim.joint_velocity_max;
    subdivide(lim.base_joint_velocity, m, fine_lim_.base_joint_velocity);
    fine_lim_.lambda_min = lim.lambda_min;
    if (lim.lambda_min_samples.size() == 0 || fine_caps) {
      fine_lim_.lambda_min_samples = lim.lambda_min_samples;
    } else {
      Eigen::MatrixXd row = lim.lambda_min_samples.transpose(), fine_row;
      subdivide(row, m, fine_row);
      fine_lim_.lambda_min_samples = fine_row.row(0).transpose();
    }
    fine_lim_.lambda_max = lim.lambda_max;
    fine_lim_.x_start_min = lim.x_start_min;
    fine_lim_.x_start_max = lim.x_start_max;
    fine_lim_.x_end_min = lim.x_end_min;
    fine_lim_.x_end_max = lim.x_end_max;
    if (rate) {
      solveRateLimited(fine_sig_, fine_lim_, plan);
    } else {
      solveOnGrid(fine_sig_, fine_lim_, plan);
    }
  }
  plan.solve_time_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_start).count();
}

void ReachabilityPlanner::solveOnGrid(const DynamicsSignature& sig, const PlannerLimits& lim,
                                      Plan& plan) {
  validatePlannerInput(sig, lim);
  prepare(sig);

  plan.grid = sig.grid;
  plan.status = PlanStatus::Optimal;
  plan.message.clear();
  plan.infeasible_joint = -1;
  plan.infeasible_time_s = 0.0;
  plan.speed_bound_active = false;
  plan.speed_bound_samples = 0;
  plan.slow_bound_active = false;
  plan.skipped_island_stages = 0;
  plan.unbounded_samples = 0;
  plan.lookahead_stages = 0;
  plan.unbent_intervals = 0;
  plan.tightening_iterations = 0;

  bend_.resize(0);
  if (!sampleBoxes(sig, lim, plan) || !controllableSets(sig, lim, plan)) return;
  greedyForward(sig, lim, plan);
  // Bend passes: the same passes with each interval's bend estimated from the
  // previous plan; kept only where they give a feasible, faster plan.
  const bool bends = options_.bend_passes > 0 && std::isinf(options_.current_rate_max);
  // T of the current x_ and bend_ once a bend pass has computed it (NaN: not yet).
  double T_known = std::numeric_limits<double>::quiet_NaN();
  for (int pass = 0; bends && pass < options_.bend_passes; ++pass) {
    bend_prev_ = bend_;
    const double T_prev = std::isnan(T_known) ? detail::exactDuration(x_, sig.grid.dt, &bend_) : T_known;
    T_known = T_prev;
    const int lookahead = plan.lookahead_stages, unbent = plan.unbent_intervals;
    if (!estimateBends(sig)) break;
    plan.lookahead_stages = plan.unbent_intervals = 0;
    // Every pass's sets contain the first pass's (bentForward's fallback);
    // kept only where a later pass needs them again.
    if (pass == 0) {
      if (options_.bend_passes > 1) {
        x_lo_unbent_ = x_lo_;
        x_hi_unbent_ = x_hi_;
      }
    } else {
      x_lo_ = x_lo_unbent_;
      x_hi_ = x_hi_unbent_;
    }
    bentSets(sig, lim);
    bentForward(sig, lim, plan);
    const double T_new = bent_duration_;
    if (!(T_new < T_prev)) {
      bend_ = bend_prev_;
      x_ = x_first_;
      plan.lookahead_stages = lookahead;
      plan.unbent_intervals = unbent;
      break;
    }
    T_known = T_new;
  }
  const double x0_kept = x_(0);
  if (raiseFirstState(sig, lim) && !std::isnan(T_known)) {
    // Only interval 0 changed: its share of T replaced (the rest of the sum
    // as computed; equal to exactDuration's to rounding).
    const double b0 = bendAt(0).beta;
    auto share = [&](double x0) {
      double t = 2.0 / (std::sqrt(x0) + std::sqrt(x_(1)));
      detail::addBentShare(t, t, b0);
      return t;
    };
    T_known += (share(x_(0)) - share(x0_kept)) * sig.grid.dt;
  }
  plan.grid = sig.grid;
  plan.bend = bend_;
  planFromStates(sig, x_, plan, T_known);
  markSpeedBounds(x_, lim, plan);
  evaluatePlan(sig, lim, options_.validation_refinement, options_.binding_tolerance, plan);
  // %g (the stream's default format) by std::to_chars: printf's text
  // without its locale and multi-precision conversion per solve.
  MessageText m;
  m << "Optimal: T = " << plan.duration_s << " s over base T1 = " << sig.grid.duration() << " s, worst margin "
    << plan.worst_margin << " (fine grid " << plan.worst_margin_fine << "), joint " << plan.binding_joint
    << " at its limit on " << 100.0 * plan.binding_fraction << "% of the samples";
  if (plan.speed_bound_active) m << "; speed bound active at " << plan.speed_bound_samples << " samples";
  if (plan.slow_bound_active) m << "; lambda_max active";
  if (plan.skipped_island_stages > 0) {
    m << "; " << plan.skipped_island_stages << " stages had faster disconnected islands (not explored)";
  }
  plan.message.assign(m.buf, m.len);
}

void ReachabilityPlanner::markSpeedBounds(const Eigen::VectorXd& x, const PlannerLimits& lim, Plan& plan) const {
  const double x_floor = 1.0 / (lim.lambda_max * lim.lambda_max);
  plan.speed_bound_samples = 0;
  plan.slow_bound_active = false;
  for (Eigen::Index k = 0; k < x.size(); ++k) {
    if (!std::isinf(x_speed_cap_(k)) && x(k) >= x_speed_cap_(k) * (1.0 - 1e-9)) ++plan.speed_bound_samples;
    if (x(k) <= x_floor * (1.0 + 1e-9)) plan.slow_bound_active = true;
  }
  plan.speed_bound_active = plan.speed_bound_samples > 0;
}

namespace {

// max over joints and intervals of |u_j(t_{k+1}) - u_j(t_k)| / dtau_k, dtau_k
// the interval's exact duration (planner.hpp, current_rate_max).
double worstSampleRate(const Plan& p) {
  double worst = 0.0;
  for (Eigen::Index k = 0; k + 1 < p.lambda.size(); ++k) {
    const double dtau = 2.0 * p.grid.dt / (1.0 / p.lambda(k) + 1.0 / p.lambda(k + 1));
    worst = std::max(worst, (p.u.col(k + 1) - p.u.col(k)).cwiseAbs().maxCoeff() / dtau);
  }
  return worst;
}

}  // namespace

void ReachabilityPlanner::solveRateLimited(const DynamicsSignature& sig, const PlannerLimits& lim,
                                           Plan& plan) {
  solveRateRounds(sig, lim, plan);
  plan.rate_nlp_iterations = 0;
  if (options_.rate_nlp_iterations_max <= 0) return;
  const double R = options_.current_rate_max;
  const int n = sig.joints();
  const int N = sig.grid.samples;
  // The start: the rounds' plan, else the plan without the rate.
  // The boxes of the original limits (the rounds' last solve had their own).
  Eigen::VectorXd start;
  if (plan.status == PlanStatus::Optimal) {
    start = plan.lambda.array().square().inverse().matrix();
    Plan boxes;
    if (!sampleBoxes(sig, lim, boxes)) return;
  } else {
    Plan free_plan;
    solveOnGrid(sig, lim, free_plan);
    if (free_plan.status != PlanStatus::Optimal) return;
    // Slowed uniformly to about the rate (a jump's rate falls as the cube of
    // the slowing): an inner start for the interior point.
    // (Its rate estimate takes dtau from the mean of lambda, not the exact
    // duration: only the start, and the factor 1.2 was measured with it.)
    double free_rate = 0.0;
    for (int k = 0; k + 1 < N; ++k) {
      const double dtau = sig.grid.dt * (free_plan.lambda(k) + free_plan.lambda(k + 1)) * 0.5;
      free_rate = std::max(free_rate, (free_plan.u.col(k + 1) - free_plan.u.col(k)).cwiseAbs().maxCoeff() / dtau);
    }
    const double slowing = std::max(1.0, 1.2 * std::cbrt(free_rate / R));
    const double x_floor = 1.0 / (lim.lambda_max * lim.lambda_max);
    start = (free_plan.lambda.array().square().inverse() / (slowing * slowing)).max(x_floor * (1.0 + 1e-6)).matrix();
  }
  detail::RateNlpResult res =
      detail::solveRateLimitedNlp(sig, lim, R, x_floor_, x_cap_, start, options_.rate_nlp_iterations_max,
                                  options_.rate_nlp_banded);
  plan.rate_nlp_iterations = res.iterations;
  if (!res.ok) {
    // Once more from the slowest motion (lambda_max everywhere: the static
    // currents, inside the limits and far below most rates).
    const Eigen::VectorXd slowest = (x_floor_.array() * (1.0 + 1e-3)).min(x_cap_.array()).matrix();
    res = detail::solveRateLimitedNlp(sig, lim, R, x_floor_, x_cap_, slowest, options_.rate_nlp_iterations_max,
                                      options_.rate_nlp_banded);
    plan.rate_nlp_iterations += res.iterations;
  }
  auto refused = [&](const std::string& why) {
    if (plan.status != PlanStatus::Optimal) {
      plan.message += "; the interior point found no plan either (" + why + ")";
    }
  };
  if (!res.ok || res.x.size() != N || !(res.x.array() > 0.0).all() || !res.x.allFinite()) {
    refused(res.message + " after " + std::to_string(res.iterations) + " iterations");
    return;
  }
  Plan& c = rate_candidate_;
  c.grid = sig.grid;
  c.bend.resize(0);
  planFromStates(sig, res.x, c);
  evaluatePlan(sig, lim, options_.validation_refinement, options_.binding_tolerance, c);
  double band = 0.0;
  for (int j = 0; j < n; ++j) band = std::max(band, lim.u_max(j) - lim.u_min(j));
  const double worst = worstSampleRate(c);
  // The check grid may show the small curvature of the sqrt term between
  // samples (planner.hpp); more than 1e-5 of the band is refused.
  const double excess = c.worst_excess_fine.maxCoeff();
  if (!(excess <= 1e-5 * band) || !(worst <= R * (1.0 + kRateTol))) {
    MessageText m;
    m << "its plan exceeds the limits by " << excess << " on the check grid or the rate by " << worst / R << " x";
    refused(std::string(m.buf, m.len));
    return;
  }
  if (plan.status == PlanStatus::Optimal && !(c.duration_s < plan.duration_s)) return;
  const int rounds = plan.rate_iterations, nlp = plan.rate_nlp_iterations;
  const bool rounds_failed = plan.status != PlanStatus::Optimal;
  std::swap(plan, c);
  plan.status = PlanStatus::Optimal;
  plan.infeasible_joint = -1;
  plan.infeasible_time_s = 0.0;
  plan.rate_iterations = rounds;
  plan.rate_nlp_iterations = nlp;
  plan.worst_rate = worst;
  plan.skipped_island_stages = plan.unbounded_samples = plan.lookahead_stages = plan.unbent_intervals = plan.tightening_iterations = 0;
  markSpeedBounds(res.x, lim, plan);
  MessageText m;
  m << "Optimal: T = " << plan.duration_s << " s over base T1 = " << sig.grid.duration()
    << " s with the current-rate limit R = " << R << " /s (interior point, " << nlp << " iterations, from ";
  if (rounds_failed) {
    m << "the plan without the rate";
  } else {
    m << "the rounds' plan";
  }
  m << "), worst margin " << plan.worst_margin
    << " (fine grid " << plan.worst_margin_fine << "), joint " << plan.binding_joint << " at its limit on "
    << 100.0 * plan.binding_fraction << "% of the samples";
  plan.message.assign(m.buf, m.len);
}

void ReachabilityPlanner::solveRateRounds(const DynamicsSignature& sig, const PlannerLimits& lim,
                                          Plan& plan) {
  validatePlannerInput(sig, lim);
  const int n = sig.joints();
  const int N = sig.grid.samples;
  const double R = options_.current_rate_max;
  rate_lim_ = lim;
  for (int k = 0; lim.u_min_path.size() == 0 && k < N; ++k) {
    if (k == 0) rate_lim_.u_min_path.resize(n, N);
    rate_lim_.u_min_path.col(k) = lim.u_min;
  }
  for (int k = 0; lim.u_max_path.size() == 0 && k < N; ++k) {
    if (k == 0) rate_lim_.u_max_path.resize(n, N);
    rate_lim_.u_max_path.col(k) = lim.u_max;
  }
  rate_cap_.setConstant(N, kInf);
  const double x_floor = 1.0 / (lim.lambda_max * lim.lambda_max) * (1.0 + 1e-9);
  auto describe = [&](int k, int j, double rate_kj) {
    std::ostringstream os;
    os << "the current-rate limit R = " << R << " /s: joint " << j << " changes at " << rate_kj
       << " /s between samples " << k << " and " << k + 1;
    return os.str();
  };
  // Where the narrowed limits make the problem infeasible, the last
  // narrowing is undone and from then on only the speed caps move.
  bool frozen = false;
  Eigen::MatrixXd saved_lo, saved_hi;
  std::vector<std::pair<int, double>> saved_violations;  // (k, rate / R)
  Eigen::VectorXd saved_x;
  auto applyCaps = [&]() {
    if (rate_lim_.lambda_min_samples.size() != N) {
      rate_lim_.lambda_min_samples.resize(N);
      for (int k = 0; k < N; ++k) {
        rate_lim_.lambda_min_samples(k) =
            lim.lambda_min_samples.size() == N ? lim.lambda_min_samples(k) : std::numeric_limits<double>::min();
      }
    }
    for (int k = 0; k < N; ++k) {
      if (!std::isinf(rate_cap_(k))) {
        rate_lim_.lambda_min_samples(k) = std::max(rate_lim_.lambda_min_samples(k), 1.0 / std::sqrt(rate_cap_(k)));
      }
    }
  };
  auto capAt = [&](int i, double xi, double ratio) {
    const double cap = std::max(x_floor, std::min(rate_cap_(i), xi / ratio));
    if (cap < rate_cap_(i) * (1.0 - 1e-12)) {
      rate_cap_(i) = cap;
      return true;
    }
    return false;
  };
  for (int it = 1; it <= options_.rate_iterations_max; ++it) {
    solveOnGrid(sig, rate_lim_, plan);
    plan.rate_iterations = it;
    if (plan.status != PlanStatus::Optimal) {
      if (!frozen && it > 1) {
        frozen = true;
        rate_lim_.u_min_path = saved_lo;
        rate_lim_.u_max_path = saved_hi;
        for (const auto& [k, ratio] : saved_violations) {
          capAt(k, saved_x(k), ratio);
          capAt(k + 1, saved_x(k + 1), ratio);
        }
        applyCaps();
        continue;
      }
      plan.message = "with the current-rate limit R = " + std::to_string(R) + " /s: " + plan.message;
      return;
    }
    saved_lo = rate_lim_.u_min_path;
    saved_hi = rate_lim_.u_max_path;
    saved_violations.clear();
    saved_x = plan.lambda.array().square().inverse().matrix();
    bool violated = false, moved = false;
    int worst_k = 0, worst_j = 0;
    double worst = 0.0;
    for (int k = 0; k + 1 < N; ++k) {
      const double x0 = 1.0 / (plan.lambda(k) * plan.lambda(k)), x1 = 1.0 / (plan.lambda(k + 1) * plan.lambda(k + 1));
      const double dtau = 2.0 * sig.grid.dt / (std::sqrt(x0) + std::sqrt(x1));
      double ratio = 0.0;
      bool moved_k = false;  // a limit of this interval moved
      for (int j = 0; j < n; ++j) {
        const double d = plan.u(j, k + 1) - plan.u(j, k);
        const double r = std::abs(d) / dtau;
        if (r > worst) {
          worst = r;
          worst_k = k;
          worst_j = j;
        }
        if (!(r > R * (1.0 + kRateTol))) continue;
        if (frozen) {
          ratio = std::max(ratio, r / R);
          continue;
        }
        ratio = std::max(ratio, r / R);
        // Both samples' limits half the excess (aiming just inside R) towards
        // each other, never past f1 -/+ 5 % of the original band.
        const double h = 0.5 * (std::abs(d) - R * (1.0 - 0.5 * kRateTol) * dtau);
        auto lowerMax = [&](int i, double target) {
          double& hi = rate_lim_.u_max_path(j, i);
          const double band = detail::uMaxAt(lim, j, i) - detail::uMinAt(lim, j, i);
          const double v = std::max(std::min(hi, target), sig.f1(j, i) + 0.01 * band);
          if (v < hi - 1e-12 * band) {
            hi = v;
            moved_k = true;
          }
        };
        auto raiseMin = [&](int i, double target) {
          double& lo = rate_lim_.u_min_path(j, i);
          const double band = detail::uMaxAt(lim, j, i) - detail::uMinAt(lim, j, i);
          const double v = std::min(std::max(lo, target), sig.f1(j, i) - 0.01 * band);
          if (v > lo + 1e-12 * band) {
            lo = v;
            moved_k = true;
          }
        };
        if (d > 0.0) {
          lowerMax(k + 1, plan.u(j, k + 1) - h);
          raiseMin(k, plan.u(j, k) + h);
        } else {
          raiseMin(k + 1, plan.u(j, k + 1) + h);
          lowerMax(k, plan.u(j, k) - h);
        }
      }
      if (ratio > 0.0) {
        violated = true;
        saved_violations.emplace_back(k, ratio);
        moved = moved || moved_k;
        if (!moved_k) {  // the limits cannot help here: slow down at both samples
          if (capAt(k, x0, ratio)) moved = true;
          if (capAt(k + 1, x1, ratio)) moved = true;
        }
      }
    }
    plan.worst_rate = worst;
    if (!violated) {
      // Margins and the check grid against the limits asked for.
      evaluatePlan(sig, lim, options_.validation_refinement, options_.binding_tolerance, plan);
      return;
    }
    if (!moved) {
      fail(plan, sig, PlanStatus::Infeasible, worst_k, worst_j,
           describe(worst_k, worst_j, worst) + " even at lambda_max = " + std::to_string(lim.lambda_max) +
               " with the limits at their narrowest (raise R or lambda_max)");
      plan.rate_iterations = it;
      plan.worst_rate = worst;
      return;
    }
    applyCaps();
    if (it == options_.rate_iterations_max) {
      fail(plan, sig, PlanStatus::Infeasible, worst_k, worst_j,
           describe(worst_k, worst_j, worst) + " after " + std::to_string(it) +
               " rounds (options.rate_iterations_max)");
      plan.rate_iterations = it;
      plan.worst_rate = worst;
      return;
    }
  }
}

void planFromStates(const DynamicsSignature& sig, const Eigen::VectorXd& x, Plan& plan, double duration_s) {
  const int N = sig.grid.samples;
  const double dt = sig.grid.dt;
  if (plan.lambda.size() != N) {
    plan.lambda.resize(N);
    plan.dlambda.resize(N);
  }
  const bool bent = plan.bend.size() == N - 1;
  const double* xs = x.data();
  double *lambda = plan.lambda.data(), *dlambda = plan.dlambda.data();
  for (int k = 0; k < N; ++k) lambda[k] = 1.0 / std::sqrt(xs[k]);
  auto slopes = [&](auto bendOf) {
    // x' at the far end of interval k - 1 and at the start of interval k.
    auto at = [&](int k, double left, double right) {
      const double l = lambda[k];
      dlambda[k] = -l * l * l * 0.25 * (left + right);
    };
    const double start = (xs[1] - xs[0] + bendOf(0)) / dt;
    at(0, start, start);
    for (int k = 1; k + 1 < N; ++k) {
      at(k, (xs[k] - xs[k - 1] - bendOf(k - 1)) / dt, (xs[k + 1] - xs[k] + bendOf(k)) / dt);
    }
    const double end = (xs[N - 1] - xs[N - 2] - bendOf(N - 2)) / dt;
    at(N - 1, end, end);
  };
  if (bent) {
    const double* b = plan.bend.data();
    slopes([b](int k) { return b[k]; });
  } else {
    slopes([](int) { return 0.0; });
  }
  plan.duration_s = std::isnan(duration_s) ? detail::exactDuration(x, dt, bent ? &plan.bend : nullptr) : duration_s;
}

bool ReachabilityPlanner::estimateBends(const DynamicsSignature& sig) {
  const int N = sig.grid.samples;
  if (N < 4) return false;
  const Eigen::VectorXd& x = x_;
  const bool straight = bend_.size() != N - 1;  // no bends yet: x' = (x_{k+1} - x_k) / dt at both ends
  if (straight) {
    bend_.resize(N - 1);
    bend_xm_.resize(N - 1);
  }
  if (bend_root_.size() != N - 1) bend_root_.resize(N - 1);
  const double dt = sig.grid.dt;
  // The previous plan's chord slopes: the mean of x'(t) at both ends of each interval.
  bend_chord_.resize(N - 1);
  double* chord = bend_chord_.data();
  double* bend = bend_.data();
  const double* xs = x.data();
  if (straight) {
    for (int k = 0; k + 1 < N; ++k) chord[k] = (xs[k + 1] - xs[k]) / dt;
  } else {
    for (int k = 0; k + 1 < N; ++k) {
      chord[k] = 0.5 * ((xs[k + 1] - xs[k] + bend[k]) / dt + (xs[k + 1] - xs[k] - bend[k]) / dt);
    }
  }
  bool any = false;
  double* xm_of = bend_xm_.data();
  double* root = bend_root_.data();
  // Interval k's bend from d, its change of x' (below).
  auto set = [&](int k, double d) {
    const double x0 = xs[k], x1 = xs[k + 1];
    const double xmin = std::min(x0, x1), xmax = std::max(x0, x1);
    double bk = 0.0;
    if (d != 0.0 && xmin >= 0.5 * xmax) {
      bk = std::clamp(-0.5 * d * dt, -0.25 * xmin, 0.25 * xmin);
      any = true;
    }
    bend[k] = bk;
    const double xm = 0.5 * (x0 + x1);
    xm_of[k] = xm;
    root[k] = bk != 0.0 ? detail::rootShift(detail::IntervalBend{bk, xm}) : 0.0;
  };
  // Change of x' across interval k from the neighbours' chord slopes: minmod
  // of the one-sided differences (at the ends: the next two), 0 at a switch;
  // kept in bend until set.
  double dl = chord[1] - chord[0];
  for (int c = 1; c + 2 < N; ++c) {
    const double dr = chord[c + 1] - chord[c];
    bend[c] = dl * dr > 0.0 ? (std::abs(dl) < std::abs(dr) ? dl : dr) : 0.0;
    dl = dr;
  }
  bend[0] = bend[1];
  bend[N - 2] = bend[N - 3];
  int k = 0;
#if UNDERTOW_SSE2
  // Two intervals at a time: set's operations lane by lane (std::min(a, b)
  // is minpd(b, a), std::clamp(v, lo, hi) v < lo ? lo : minpd(hi, v)).
  const __m128d zero = _mm_setzero_pd(), half = _mm_set1_pd(0.5), quarter = _mm_set1_pd(0.25);
  const __m128d step = _mm_set1_pd(-0.5), DT = _mm_set1_pd(dt), minus_quarter = _mm_set1_pd(-0.25);
  __m128d bent = zero;
  auto select = [](__m128d m, __m128d a, __m128d b) { return _mm_or_pd(_mm_and_pd(m, a), _mm_andnot_pd(m, b)); };
  for (; k + 2 <= N - 1; k += 2) {
    const __m128d x0 = _mm_loadu_pd(xs + k), x1 = _mm_loadu_pd(xs + k + 1), d = _mm_loadu_pd(bend + k);
    const __m128d xmin = _mm_min_pd(x1, x0), xmax = _mm_max_pd(x1, x0);
    const __m128d bends = _mm_and_pd(_mm_cmpneq_pd(d, zero), _mm_cmpge_pd(xmin, _mm_mul_pd(half, xmax)));
    const __m128d v = _mm_mul_pd(_mm_mul_pd(step, d), DT), lo = _mm_mul_pd(minus_quarter, xmin);
    const __m128d clamped = select(_mm_cmplt_pd(v, lo), lo, _mm_min_pd(_mm_mul_pd(quarter, xmin), v));
    const __m128d bk = _mm_and_pd(bends, clamped);
    bent = _mm_or_pd(bent, bends);
    _mm_storeu_pd(bend + k, bk);
    const __m128d xm = _mm_mul_pd(half, _mm_add_pd(x0, x1));
    _mm_storeu_pd(xm_of + k, xm);
    // detail::rootShift where bk != 0 and xm > 0, else 0.
    const __m128d shift = _mm_sub_pd(_mm_sqrt_pd(_mm_max_pd(zero, _mm_add_pd(xm, _mm_mul_pd(quarter, bk)))), _mm_sqrt_pd(xm));
    _mm_storeu_pd(root + k, _mm_and_pd(_mm_and_pd(_mm_cmpneq_pd(bk, zero), _mm_cmpgt_pd(xm, zero)), shift));
  }
  any = _mm_movemask_pd(bent) != 0;
#endif
  for (; k < N - 1; ++k) set(k, bend[k]);
  return any;
}

Plan planTimeOptimal(const DynamicsSignature& signature, const PlannerLimits& limits,
                     const PlannerOptions& options) {
  ReachabilityPlanner planner(options);
  return planner.solve(signature, limits);
}

}  // namespace undertow

