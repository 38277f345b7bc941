#include "rate_limited_nlp.hpp"

#include <IpIpoptApplication.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

namespace undertow::detail {

namespace {

using Ipopt::Index;
using Ipopt::Number;

// One (variable, coefficient) term of a linearised current.
struct Term {
  int col = 0;
  double d = 0.0;
};

class RateNlp : public Ipopt::TNLP {
 public:
  RateNlp(const DynamicsSignature& sig, const PlannerLimits& lim, double R, const Eigen::VectorXd& x_floor,
          const Eigen::VectorXd& x_cap, const Eigen::VectorXd& x_start)
      : sig_(sig), lim_(lim), R_(R), floor_(x_floor), cap_(x_cap), start_(x_start), n_(sig.joints()),
        N_(sig.grid.samples), dt_(sig.grid.dt) {
    buildStructure();
    hess_count_ = N_ > 0 ? hessIndex(N_ - 1, std::min(kBand, N_ - 1)) + 1 : 0;
  }

  Eigen::VectorXd result;
  Ipopt::SolverReturn status = Ipopt::INTERNAL_ERROR;

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac_g, Index& nnz_h_lag, IndexStyleEnum& style) override {
    n = N_;
    m = static_cast<Index>(rows_.size());
    nnz_jac_g = static_cast<Index>(jac_rows_.size());
    nnz_h_lag = static_cast<Index>(hess_count_);
    style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index, Number* x_l, Number* x_u, Index, Number* g_l, Number* g_u) override {
    for (int k = 0; k < N_; ++k) {
      x_l[k] = floor_(k);
      x_u[k] = std::isinf(cap_(k)) ? 2e19 : cap_(k);
    }
    for (std::size_t r = 0; r < rows_.size(); ++r) {
      g_l[r] = rows_[r].lo;
      g_u[r] = rows_[r].hi;
    }
    return true;
  }

  bool get_starting_point(Index, bool init_x, Number* x, bool, Number*, Number*, Index, bool, Number*) override {
    if (!init_x) return false;
    for (int k = 0; k < N_; ++k) x[k] = std::clamp(start_(k), floor_(k), std::isinf(cap_(k)) ? 1e300 : cap_(k));
    return true;
  }

  bool eval_f(Index, const Number* x, bool, Number& f) override {
    double T = 0.0;
    for (int k = 0; k + 1 < N_; ++k) T += 2.0 * dt_ / (root(x[k]) + root(x[k + 1]));
    f = T;
    return true;
  }

  bool eval_grad_f(Index, const Number* x, bool, Number* g) override {
    for (int k = 0; k < N_; ++k) g[k] = 0.0;
    for (int k = 0; k + 1 < N_; ++k) {
      const double a = root(x[k]), b = root(x[k + 1]), S = a + b;
      const double c = -dt_ / (S * S);
      g[k] += c / a;
      g[k + 1] += c / b;
    }
    return true;
  }

  bool eval_g(Index, const Number* x, bool, Index, Number* g) override {
    for (std::size_t r = 0; r < rows_.size(); ++r) g[r] = value(rows_[r], x, nullptr);
    return true;
  }

  bool eval_jac_g(Index, const Number* x, bool, Index, Index, Index* iRow, Index* jCol, Number* values) override {
    if (values == nullptr) {
      for (std::size_t e = 0; e < jac_rows_.size(); ++e) {
        iRow[e] = jac_rows_[e];
        jCol[e] = jac_cols_[e];
      }
      return true;
    }
    std::size_t e = 0;
    for (const Row& row : rows_) {
      double grad[8] = {};
      value(row, x, grad);
      for (int t = 0; t < row.width; ++t) values[e++] = grad[t];
    }
    return true;
  }

  bool eval_h(Index, const Number* x, bool, Number obj_factor, Index, const Number* lambda, bool, Index,
              Index* iRow, Index* jCol, Number* values) override {
    if (values == nullptr) {
      for (int i = 0; i < N_; ++i) {
        for (int d = 0; d <= std::min(kBand, i); ++d) {
          iRow[hessIndex(i, d)] = i;
          jCol[hessIndex(i, d)] = i - d;
        }
      }
      return true;
    }
    for (std::size_t e = 0; e < hess_count_; ++e) values[e] = 0.0;
    auto add = [&](int a, int b, double v) {
      if (a < b) std::swap(a, b);
      values[hessIndex(a, a - b)] += v;
    };
    for (int k = 0; k + 1 < N_; ++k) {
      const double s = x[k], y = x[k + 1], ws = root(s), wy = root(y), S = ws + wy;
      const double S3 = 1.0 / (S * S * S), S2 = 1.0 / (S * S);
      add(k, k, obj_factor * dt_ * (S3 / s + 0.5 * S2 / (s * ws)));
      add(k + 1, k + 1, obj_factor * dt_ * (S3 / y + 0.5 * S2 / (y * wy)));
      add(k + 1, k, obj_factor * dt_ * S3 / (ws * wy));
    }
    for (std::size_t r = 0; r < rows_.size(); ++r) {
      const Row& row = rows_[r];
      const double l = lambda[r];
      if (l == 0.0) continue;
      const int k = row.k, j = row.j;
      const double s = x[k], y = x[k + 1], ws = root(s), wy = root(y);
      switch (row.kind) {
        case 0:
          add(k, k, -l * 0.25 * sig_.f2(j, k) / (s * ws));
          break;
        case 1:
          add(k + 1, k + 1, -l * 0.25 * sig_.f2(j, k + 1) / (y * wy));
          break;
        case 2: {
          const double f2s = sig_.f2(j, k) + sig_.f2(j, k + 1), wm = root(0.5 * (s + y));
          const double v = -l * 0.5 * f2s / (16.0 * wm * wm * wm);
          add(k, k, v);
          add(k + 1, k + 1, v);
          add(k + 1, k, v);
          break;
        }
        default: {
          Term a[3], b[3];
          int na = 0, nb = 0;
          const double ua = sampleCurrent(j, k, x, a, na), ub = sampleCurrent(j, k + 1, x, b, nb);
          const double D = ub - ua, S = ws + wy, c = l / (2.0 * dt_ * R_);
          // D's gradient over the row's columns, S's gradient (at k, k + 1).
          double Dg[4] = {}, Sg[4] = {};
          for (int t = 0; t < row.width; ++t) {
            const int col = row.cols[t];
            for (int q = 0; q < nb; ++q) if (b[q].col == col) Dg[t] += b[q].d;
            for (int q = 0; q < na; ++q) if (a[q].col == col) Dg[t] -= a[q].d;
            if (col == k) Sg[t] = 0.5 / ws;
            if (col == k + 1) Sg[t] = 0.5 / wy;
          }
          for (int t = 0; t < row.width; ++t) {
            for (int q = 0; q <= t; ++q) {
              const double v = Dg[t] * Sg[q] + Dg[q] * Sg[t];
              if (v != 0.0) add(row.cols[t], row.cols[q], c * v);
            }
          }
          // Second derivatives of D (the sqrt terms of u_k, u_{k+1}) times S,
          // and of S times D.
          add(k, k, c * (0.25 * sig_.f2(j, k) / (s * ws) * S - 0.25 / (s * ws) * D));
          add(k + 1, k + 1, c * (-0.25 * sig_.f2(j, k + 1) / (y * wy) * S - 0.25 / (y * wy) * D));
          break;
        }
      }
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn s, Index, const Number* x, const Number*, const Number*, Index,
                         const Number*, const Number*, Number, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    status = s;
    result.resize(N_);
    for (int k = 0; k < N_; ++k) result(k) = x[k];
  }

 private:
  // kind 0/1/2: start end / far end / middle condition of interval k, joint j
  // (planner.hpp); kind 3: the rate between the sample currents of k and k + 1.
  struct Row {
    int kind = 0, k = 0, j = 0;
    double lo = 0.0, hi = 0.0;
    int cols[4] = {0, 0, 0, 0};
    int width = 0;
  };

  static double root(double v) { return std::sqrt(std::max(v, 1e-300)); }
  static constexpr int kBand = 3;  // the rate row couples x_{k-1} .. x_{k+2}
  std::size_t hessIndex(int i, int d) const {
    // rows 0..2 hold 1, 2, 3 entries, then 4 each
    const int before = i <= kBand ? i * (i + 1) / 2 : (kBand + 1) * (kBand + 2) / 2 + (i - kBand - 1) * (kBand + 1);
    return static_cast<std::size_t>(before + d);
  }

  // The sample current u_k of joint j (Plan::u's rule: x' the mean of the
  // two slopes, one-sided at the ends) and its terms.
  double sampleCurrent(int j, int k, const Number* x, Term* terms, int& count) const {
    const double f1 = sig_.f1(j, k), f2 = sig_.f2(j, k), f3 = sig_.f3(j, k), f4 = sig_.f4(j, k);
    const double w = root(x[k]);
    int lo = k - 1, hi = k + 1;
    double c = 0.25 / dt_;
    if (k == 0) {
      lo = 0;
      c = 0.5 / dt_;
    } else if (k == N_ - 1) {
      hi = N_ - 1;
      c = 0.5 / dt_;
    }
    const double u = f4 * c * (x[hi] - x[lo]) + f3 * x[k] + f2 * w + f1;
    count = 0;
    auto add = [&](int col, double d) {
      for (int t = 0; t < count; ++t) {
        if (terms[t].col == col) {
          terms[t].d += d;
          return;
        }
      }
      terms[count++] = {col, d};
    };
    add(lo, -f4 * c);
    add(hi, f4 * c);
    add(k, f3 + 0.5 * f2 / w);
    return u;
  }

  double value(const Row& row, const Number* x, double* grad) const {
    const int k = row.k, j = row.j;
    const double inv2dt = 0.5 / dt_;
    auto put = [&](int col, double d) {
      if (grad == nullptr) return;
      for (int t = 0; t < row.width; ++t) {
        if (row.cols[t] == col) {
          grad[t] += d;
          return;
        }
      }
    };
    const double s = x[k], y = x[k + 1], ws = root(s), wy = root(y), hdx = 0.5 * (y - s) / dt_;
    switch (row.kind) {
      case 0: {
        put(k, -sig_.f4(j, k) * inv2dt + sig_.f3(j, k) + 0.5 * sig_.f2(j, k) / ws);
        put(k + 1, sig_.f4(j, k) * inv2dt);
        return sig_.f4(j, k) * hdx + sig_.f3(j, k) * s + sig_.f2(j, k) * ws + sig_.f1(j, k);
      }
      case 1: {
        put(k, -sig_.f4(j, k + 1) * inv2dt);
        put(k + 1, sig_.f4(j, k + 1) * inv2dt + sig_.f3(j, k + 1) + 0.5 * sig_.f2(j, k + 1) / wy);
        return sig_.f4(j, k + 1) * hdx + sig_.f3(j, k + 1) * y + sig_.f2(j, k + 1) * wy + sig_.f1(j, k + 1);
      }
      case 2: {
        const double f4s = sig_.f4(j, k) + sig_.f4(j, k + 1), f2s = sig_.f2(j, k) + sig_.f2(j, k + 1);
        const double wm = root(0.5 * (s + y));
        put(k, 0.5 * (-f4s * inv2dt + sig_.f3(j, k + 1) + 0.25 * f2s / wm));
        put(k + 1, 0.5 * (f4s * inv2dt + sig_.f3(j, k) + 0.25 * f2s / wm));
        return 0.5 * (f4s * hdx + sig_.f3(j, k) * y + sig_.f3(j, k + 1) * s + f2s * wm + sig_.f1(j, k) +
                      sig_.f1(j, k + 1));
      }
      default: {
        Term a[3], b[3];
        int na = 0, nb = 0;
        const double ua = sampleCurrent(j, k, x, a, na), ub = sampleCurrent(j, k + 1, x, b, nb);
        const double D = ub - ua, S = ws + wy, scale = 1.0 / (2.0 * dt_ * R_);
        for (int t = 0; t < nb; ++t) put(b[t].col, b[t].d * S * scale);
        for (int t = 0; t < na; ++t) put(a[t].col, -a[t].d * S * scale);
        put(k, D * scale * 0.5 / ws);
        put(k + 1, D * scale * 0.5 / wy);
        return D * S * scale;
      }
    }
  }

  void buildStructure() {
    constexpr double kInset = 1e-9;  // of the band: strictly inside after Ipopt's tolerance
    for (int k = 0; k + 1 < N_; ++k) {
      for (int j = 0; j < n_; ++j) {
        const double A1 = uMinAt(lim_, j, k), B1 = uMaxAt(lim_, j, k);
        const double A2 = uMinAt(lim_, j, k + 1), B2 = uMaxAt(lim_, j, k + 1);
        const double e1 = kInset * (B1 - A1), e2 = kInset * (B2 - A2);
        for (int kind = 0; kind < 4; ++kind) {
          Row r;
          r.kind = kind;
          r.k = k;
          r.j = j;
          if (kind == 0) {
            r.lo = A1 + e1;
            r.hi = B1 - e1;
          } else if (kind == 1) {
            r.lo = A2 + e2;
            r.hi = B2 - e2;
          } else if (kind == 2) {
            r.lo = 0.5 * (A1 + A2) + e1;
            r.hi = 0.5 * (B1 + B2) - e1;
          } else {
            r.lo = -(1.0 - 1e-4);
            r.hi = 1.0 - 1e-4;
          }
          const int first = kind == 3 ? std::max(k - 1, 0) : k;
          const int last = kind == 3 ? std::min(k + 2, N_ - 1) : k + 1;
          for (int c = first; c <= last; ++c) r.cols[r.width++] = c;
          for (int t = 0; t < r.width; ++t) {
            jac_rows_.push_back(static_cast<Index>(rows_.size()));
            jac_cols_.push_back(r.cols[t]);
          }
          rows_.push_back(r);
        }
      }
    }
  }

  const DynamicsSignature& sig_;
  const PlannerLimits& lim_;
  double R_;
  const Eigen::VectorXd &floor_, &cap_, &start_;
  int n_, N_;
  double dt_;
  std::vector<Row> rows_;
  std::vector<Index> jac_rows_, jac_cols_;
  std::size_t hess_count_ = 0;
};

// A primal-dual interior point for a TNLP whose Hessian and constraint rows
// couple only variables within a few places of each other (the rate NLP: 3).
// It eliminates the slacks and multipliers, so each iteration factors one
// symmetric banded N x N matrix (banded Cholesky, diagonal shift when it is
// not positive definite) instead of Ipopt's (N + 2 m)-row KKT system through
// MUMPS. The iterates stay strictly inside every bound and constraint band,
// so the merit function is the barrier function itself (Armijo backtracking),
// with Fiacco-McCormick monotone barrier updates as in Ipopt's monotone mode
// (kappa_mu 0.2, theta_mu 1.5, kappa_eps 10, tau >= 0.99, kappa_Sigma 1e10).
// A start outside a band is first moved inside (restore). It stops at
// Ipopt's scaled optimality error tol, or at Ipopt's acceptable level (1e-6)
// held 15 iterations or with two short steps in a row at the smallest barrier
// parameter (there the bands' curvature keeps a strictly feasible step short
// and the error stalls near 4e-9: T within 1e-6 relative of Ipopt's).
class BandedInteriorPoint {
 public:
  struct Result {
    bool ok = false;
    int iterations = 0;
    std::string message;
  };

  // x: the start on entry (strictly inside the bounds and bands, or it is
  // refused), the solution on exit when ok.
  Result solve(Ipopt::TNLP& nlp, std::vector<double>& x, int max_iterations, double tol) {
    Result res;
    Index n = 0, m = 0, nnz_j = 0, nnz_h = 0;
    Ipopt::TNLP::IndexStyleEnum style;
    nlp.get_nlp_info(n, m, nnz_j, nnz_h, style);
    n_ = n;
    m_ = m;
    xl_.assign(n, 0.0);
    xu_.assign(n, 0.0);
    gl_.assign(m, 0.0);
    gu_.assign(m, 0.0);
    nlp.get_bounds_info(n, xl_.data(), xu_.data(), m, gl_.data(), gu_.data());
    jr_.assign(nnz_j, 0);
    jc_.assign(nnz_j, 0);
    nlp.eval_jac_g(n, nullptr, false, m, nnz_j, jr_.data(), jc_.data(), nullptr);
    hr_.assign(nnz_h, 0);
    hc_.assign(nnz_h, 0);
    nlp.eval_h(n, nullptr, false, 0.0, m, nullptr, false, nnz_h, hr_.data(), hc_.data(), nullptr);
    p_ = 0;
    for (Index e = 0; e < nnz_h; ++e) p_ = std::max<int>(p_, std::abs(hr_[e] - hc_[e]));
    {
      std::vector<int> lo(m, n), hi(m, -1);
      for (Index e = 0; e < nnz_j; ++e) {
        lo[jr_[e]] = std::min<int>(lo[jr_[e]], jc_[e]);
        hi[jr_[e]] = std::max<int>(hi[jr_[e]], jc_[e]);
      }
      for (Index r = 0; r < m; ++r) p_ = std::max(p_, hi[r] - lo[r]);
    }
    if (p_ > 8) {
      res.message = "not banded";
      return res;
    }
    // Rows' entries grouped by row (CSR over the Jacobian's order).
    rstart_.assign(m + 1, 0);
    for (Index e = 0; e < nnz_j; ++e) ++rstart_[jr_[e] + 1];
    for (Index r = 0; r < m; ++r) rstart_[r + 1] += rstart_[r];
    rent_.assign(nnz_j, 0);
    {
      std::vector<int> fill(rstart_.begin(), rstart_.end() - 1);
      for (Index e = 0; e < nnz_j; ++e) rent_[fill[jr_[e]]++] = e;
    }
    auto finite = [](double v) { return std::abs(v) < 1e19; };
    for (Index k = 0; k < n; ++k) {
      if (finite(xl_[k]) && !(x[k] > xl_[k])) x[k] = xl_[k] + 1e-8 * std::max(1.0, std::abs(xl_[k]));
      if (finite(xu_[k]) && !(x[k] < xu_[k])) {
        res.message = "start not inside the bounds";
        return res;
      }
    }
    std::vector<double> g(m), jv(nnz_j), hv(nnz_h), gf(n), lam(m), band(static_cast<std::size_t>(n) * (p_ + 1)),
        chol(band.size()), rhs(n), dx(n), dg(m), xt(n), gt(m);
    nlp.eval_g(n, x.data(), true, m, g.data());
    bool inside = true;
    for (Index r = 0; r < m && inside; ++r) {
      inside = !((finite(gl_[r]) && !(g[r] > gl_[r])) || (finite(gu_[r]) && !(g[r] < gu_[r])));
    }
    if (!inside) {
      const int used = restore(nlp, x, g, jv, band, chol, rhs, xt, gt);
      res.iterations += std::abs(used);
      if (used < 0) {
        res.message = "no start inside the constraint bands";
        return res;
      }
    }
    double mu = 0.1;
    const double mu_min = 0.1 * tol;
    // Multipliers: z = mu / slack (on the central path).
    std::vector<double> zl(m, 0.0), zu(m, 0.0), zxl(n, 0.0), zxu(n, 0.0);
    // Their Newton steps (only the sides with a finite bound are read).
    std::vector<double> dzl(m, 0.0), dzu(m, 0.0), dzxl(n, 0.0), dzxu(n, 0.0);
    for (Index r = 0; r < m; ++r) {
      if (finite(gl_[r])) zl[r] = mu / (g[r] - gl_[r]);
      if (finite(gu_[r])) zu[r] = mu / (gu_[r] - g[r]);
    }
    for (Index k = 0; k < n; ++k) {
      if (finite(xl_[k])) zxl[k] = mu / (x[k] - xl_[k]);
      if (finite(xu_[k])) zxu[k] = mu / (xu_[k] - x[k]);
    }
    auto barrier = [&](const std::vector<double>& xx, const std::vector<double>& gg, double mu_, double& phi) {
      double f = 0.0;
      nlp.eval_f(n, xx.data(), true, f);
      double b = 0.0;
      bool inside_all = true;
      auto term = [&](double s) {  // one slack's barrier term (false outside)
        inside_all = inside_all && s > 0.0;
        b -= std::log(s);
      };
      for (Index r = 0; r < m && inside_all; ++r) {
        if (finite(gl_[r])) term(gg[r] - gl_[r]);
        if (finite(gu_[r])) term(gu_[r] - gg[r]);
      }
      for (Index k = 0; k < n && inside_all; ++k) {
        if (finite(xl_[k])) term(xx[k] - xl_[k]);
        if (finite(xu_[k])) term(xu_[k] - xx[k]);
      }
      if (!inside_all) return false;
      phi = f + mu_ * b;
      return std::isfinite(phi);
    };
    double delta_last = 0.0;
    int acceptable = 0, short_steps = 0;
    const int w = p_ + 1;
    for (int it = res.iterations;; ++it) {
      nlp.eval_grad_f(n, x.data(), false, gf.data());
      nlp.eval_jac_g(n, x.data(), false, m, nnz_j, nullptr, nullptr, jv.data());
      // The optimality error (Ipopt's scaled form, s_max = 100).
      auto error = [&](double mu_) {
        std::vector<double>& rd = rhs;  // scratch
        double zsum = 0.0;
        int zcount = 0;
        for (Index k = 0; k < n; ++k) rd[k] = gf[k] - zxl[k] + zxu[k];
        for (Index r = 0; r < m; ++r) {
          for (int t = rstart_[r]; t < rstart_[r + 1]; ++t) rd[jc_[rent_[t]]] += (zu[r] - zl[r]) * jv[rent_[t]];
        }
        double ed = 0.0, ec = 0.0;
        for (Index k = 0; k < n; ++k) ed = std::max(ed, std::abs(rd[k]));
        for (Index r = 0; r < m; ++r) {
          if (finite(gl_[r])) ec = std::max(ec, std::abs(zl[r] * (g[r] - gl_[r]) - mu_)), zsum += zl[r], ++zcount;
          if (finite(gu_[r])) ec = std::max(ec, std::abs(zu[r] * (gu_[r] - g[r]) - mu_)), zsum += zu[r], ++zcount;
        }
        for (Index k = 0; k < n; ++k) {
          if (finite(xl_[k])) ec = std::max(ec, std::abs(zxl[k] * (x[k] - xl_[k]) - mu_)), zsum += zxl[k], ++zcount;
          if (finite(xu_[k])) ec = std::max(ec, std::abs(zxu[k] * (xu_[k] - x[k]) - mu_)), zsum += zxu[k], ++zcount;
        }
        const double s = std::max(100.0, zcount ? zsum / zcount : 0.0) / 100.0;
        return std::max(ed / s, ec / s);
      };
      const double e0 = error(0.0);
      if (e0 <= tol) {
        res.ok = true;
        res.iterations = it;
        res.message = "converged";
        return res;
      }
      // Ipopt's acceptable level: 1e-6 over 15 iterations in a row.
      acceptable = e0 <= kAcceptableTol ? acceptable + 1 : 0;
      if (acceptable >= 15) {
        res.ok = true;
        res.iterations = it;
        res.message = "converged to an acceptable level";
        return res;
      }
      while (mu > mu_min && error(mu) <= 10.0 * mu) {
        mu = std::max(mu_min, std::min(0.2 * mu, std::pow(mu, 1.5)));
      }
      if (it >= max_iterations) {
        res.iterations = it;
        res.message = "iteration limit";
        return res;
      }
      // The barrier gradient and the condensed primal-dual matrix.
      for (Index r = 0; r < m; ++r) lam[r] = zu[r] - zl[r];
      nlp.eval_h(n, x.data(), false, 1.0, m, lam.data(), true, nnz_h, nullptr, nullptr, hv.data());
      std::fill(band.begin(), band.end(), 0.0);
      for (Index e = 0; e < nnz_h; ++e) {
        const int a = std::max(hr_[e], hc_[e]), b = std::min(hr_[e], hc_[e]);
        band[static_cast<std::size_t>(a) * w + (a - b)] += hv[e];
      }
      for (Index k = 0; k < n; ++k) rhs[k] = -gf[k];
      for (Index r = 0; r < m; ++r) {
        double sigma = 0.0, bg = 0.0;
        if (finite(gl_[r])) {
          const double s = g[r] - gl_[r];
          sigma += zl[r] / s;
          bg += mu / s;
        }
        if (finite(gu_[r])) {
          const double s = gu_[r] - g[r];
          sigma += zu[r] / s;
          bg -= mu / s;
        }
        for (int t = rstart_[r]; t < rstart_[r + 1]; ++t) {
          const int ea = rent_[t], ca = jc_[ea];
          rhs[ca] += bg * jv[ea];
          for (int q = rstart_[r]; q < rstart_[r + 1]; ++q) {
            const int eb = rent_[q], cb = jc_[eb];
            if (cb > ca) continue;
            band[static_cast<std::size_t>(ca) * w + (ca - cb)] += sigma * jv[ea] * jv[eb];
          }
        }
      }
      for (Index k = 0; k < n; ++k) {
        if (finite(xl_[k])) {
          const double s = x[k] - xl_[k];
          band[static_cast<std::size_t>(k) * w] += zxl[k] / s;
          rhs[k] += mu / s;
        }
        if (finite(xu_[k])) {
          const double s = xu_[k] - x[k];
          band[static_cast<std::size_t>(k) * w] += zxu[k] / s;
          rhs[k] -= mu / s;
        }
      }
      // Factor, shifted until positive definite (Ipopt's inertia rule).
      double delta = 0.0;
      double dmax = 0.0;
      for (Index k = 0; k < n; ++k) dmax = std::max(dmax, std::abs(band[static_cast<std::size_t>(k) * w]));
      const double delta_first = delta_last > 0.0 ? std::max(1e-20 * dmax, delta_last / 3.0) : 1e-8 * std::max(dmax, 1e-300);
      for (int tries = 0;; ++tries) {
        if (factor(band, delta, chol)) break;
        if (tries > 60) {
          res.iterations = it;
          res.message = "no positive definite shift";
          return res;
        }
        delta = delta == 0.0 ? delta_first : delta * (delta_last > 0.0 ? 8.0 : 100.0);
      }
      if (delta > 0.0) delta_last = delta;
      dx = rhs;
      backsolve(chol, dx);
      // Steps of the constraints (linearised), the slacks' and the
      // multipliers' fraction to the boundary.
      const double tau = std::max(0.99, 1.0 - mu);
      double amax = 1.0, azmax = 1.0;
      for (Index r = 0; r < m; ++r) {
        double d = 0.0;
        for (int t = rstart_[r]; t < rstart_[r + 1]; ++t) d += jv[rent_[t]] * dx[jc_[rent_[t]]];
        dg[r] = d;
      }
      auto ftb = [&](double s, double ds, double& a) {
        if (ds < 0.0) a = std::min(a, -tau * s / ds);
      };
      // One side of a band or bound: its slack s moves by ds, its multiplier z
      // takes the Newton step dz; both stay off the boundary.
      auto side = [&](double s, double ds, double z, double& dz) {
        ftb(s, ds, amax);
        dz = mu / s - z - z / s * ds;
        ftb(z, dz, azmax);
      };
      for (Index r = 0; r < m; ++r) {
        if (finite(gl_[r])) side(g[r] - gl_[r], dg[r], zl[r], dzl[r]);
        if (finite(gu_[r])) side(gu_[r] - g[r], -dg[r], zu[r], dzu[r]);
      }
      for (Index k = 0; k < n; ++k) {
        if (finite(xl_[k])) side(x[k] - xl_[k], dx[k], zxl[k], dzxl[k]);
        if (finite(xu_[k])) side(xu_[k] - x[k], -dx[k], zxu[k], dzxu[k]);
      }
      // Backtracking on the barrier function, strictly inside.
      double phi = 0.0;
      if (!barrier(x, g, mu, phi)) {
        res.iterations = it;
        res.message = "left the interior";
        return res;
      }
      double slope = 0.0;
      for (Index k = 0; k < n; ++k) slope -= rhs[k] * dx[k];
      double alpha = amax;
      bool accepted = false;
      for (int ls = 0; ls < 40; ++ls, alpha *= 0.5) {
        for (Index k = 0; k < n; ++k) xt[k] = x[k] + alpha * dx[k];
        nlp.eval_g(n, xt.data(), true, m, gt.data());
        double phit = 0.0;
        if (barrier(xt, gt, mu, phit) && phit <= phi + 1e-8 * alpha * slope + 1e-15 * std::abs(phi)) {
          accepted = true;
          break;
        }
      }
      if (!accepted) {
        res.iterations = it;
        res.ok = e0 <= kAcceptableTol;
        res.message = res.ok ? "converged to an acceptable level (no further progress)" : "line search failed";
        return res;
      }
      x.swap(xt);
      g.swap(gt);
      // At the smallest barrier parameter and acceptable, short steps in a
      // row mean rounding (the bands' curvature) stops the progress: done.
      short_steps = (mu <= mu_min && e0 <= kAcceptableTol && alpha < 1e-2 * amax) ? short_steps + 1 : 0;
      if (short_steps >= kShortSteps) {
        res.ok = true;
        res.iterations = it + 1;
        res.message = "converged to an acceptable level (no further progress)";
        return res;
      }
      // Multipliers: fraction to the boundary, then kept within
      // kappa_Sigma of mu / slack.
      auto clampz = [&](double z, double s) { return std::clamp(z, mu / (1e10 * s), 1e10 * mu / s); };
      for (Index r = 0; r < m; ++r) {
        if (finite(gl_[r])) zl[r] = clampz(zl[r] + azmax * dzl[r], g[r] - gl_[r]);
        if (finite(gu_[r])) zu[r] = clampz(zu[r] + azmax * dzu[r], gu_[r] - g[r]);
      }
      for (Index k = 0; k < n; ++k) {
        if (finite(xl_[k])) zxl[k] = clampz(zxl[k] + azmax * dzxl[k], x[k] - xl_[k]);
        if (finite(xu_[k])) zxu[k] = clampz(zxu[k] + azmax * dzxu[k], xu_[k] - x[k]);
      }
    }
  }

 private:
  static constexpr double kAcceptableTol = 1e-6;
  static constexpr int kShortSteps = 2;
  static constexpr int kRestoreSteps = 100;
  // Moves x strictly inside the bands (a margin of 1e-4 of each half-width)
  // and bounds by Levenberg-Marquardt steps on the squared excess, projected
  // onto the bounds. Returns the steps taken, negated when it fails; g holds
  // the constraints at x on success.
  int restore(Ipopt::TNLP& nlp, std::vector<double>& x, std::vector<double>& g, std::vector<double>& jv,
              std::vector<double>& band, std::vector<double>& chol, std::vector<double>& rhs, std::vector<double>& xt,
              std::vector<double>& gt) const {
    const int w = p_ + 1;
    auto finite = [](double v) { return std::abs(v) < 1e19; };
    auto excess = [&](const std::vector<double>& gg, int r) {
      const double h = finite(gl_[r]) && finite(gu_[r]) ? 0.5 * (gu_[r] - gl_[r]) : 1.0, margin = 1e-4 * h;
      if (finite(gu_[r]) && gg[r] > gu_[r] - margin) return gg[r] - (gu_[r] - margin);
      if (finite(gl_[r]) && gg[r] < gl_[r] + margin) return gg[r] - (gl_[r] + margin);
      return 0.0;
    };
    auto cost = [&](const std::vector<double>& gg) {
      double c = 0.0;
      for (Index r = 0; r < m_; ++r) c += 0.5 * excess(gg, r) * excess(gg, r);
      return c;
    };
    auto project = [&](double v, int k) {
      if (finite(xl_[k])) v = std::max(v, xl_[k] + 1e-8 * std::max(1.0, std::abs(xl_[k])));
      if (finite(xu_[k])) v = std::min(v, xu_[k] - 1e-8 * std::max(1.0, std::abs(xu_[k])));
      return v;
    };
    double rho = -1.0;
    double c = cost(g);
    for (int it = 0; it < kRestoreSteps; ++it) {
      if (c == 0.0) return it;
      nlp.eval_jac_g(n_, x.data(), false, m_, static_cast<Index>(jv.size()), nullptr, nullptr, jv.data());
      std::fill(band.begin(), band.end(), 0.0);
      std::fill(rhs.begin(), rhs.end(), 0.0);
      for (Index r = 0; r < m_; ++r) {
        const double e = excess(g, r);
        if (e == 0.0) continue;
        for (int t = rstart_[r]; t < rstart_[r + 1]; ++t) {
          const int ea = rent_[t], ca = jc_[ea];
          rhs[ca] -= e * jv[ea];
          for (int q = rstart_[r]; q < rstart_[r + 1]; ++q) {
            const int eb = rent_[q], cb = jc_[eb];
            if (cb <= ca) band[static_cast<std::size_t>(ca) * w + (ca - cb)] += jv[ea] * jv[eb];
          }
        }
      }
      double dmax = 0.0;
      for (int k = 0; k < n_; ++k) dmax = std::max(dmax, band[static_cast<std::size_t>(k) * w]);
      if (rho < 0.0) rho = 1e-6 * std::max(dmax, 1e-300);
      bool stepped = false;
      for (int tries = 0; tries < 30 && !stepped; ++tries, rho *= 10.0) {
        // The variables at a bound that the step would push through are held
        // (their rows and columns taken out), a few rounds.
        std::vector<double>& d = xt;  // the step, then the trial point
        std::vector<double> held_band = band, held_rhs = rhs;
        bool ok = false;
        for (int round = 0; round < 8; ++round) {
          if (!factor(held_band, rho, chol)) break;
          d = held_rhs;
          backsolve(chol, d);
          ok = true;
          bool more = false;
          for (int k = 0; k < n_; ++k) {
            if (project(x[k] + d[k], k) == x[k] + d[k] || project(x[k], k) != x[k] || held_rhs[k] == 0.0) continue;
            if (std::abs(project(x[k] + d[k], k) - x[k]) > 1e-12 * std::max(1.0, std::abs(x[k]))) continue;
            more = true;
            held_rhs[k] = 0.0;
            for (int q = std::max(0, k - p_); q <= std::min(n_ - 1, k + p_); ++q) {
              if (q != k) held_band[static_cast<std::size_t>(std::max(q, k)) * w + std::abs(q - k)] = 0.0;
            }
          }
          if (!more) break;
        }
        if (!ok) continue;
        for (int k = 0; k < n_; ++k) d[k] = project(x[k] + d[k], k);
        nlp.eval_g(n_, d.data(), true, m_, gt.data());
        const double ct = cost(gt);
        if (ct < c) {
          x.swap(xt);
          g.swap(gt);
          c = ct;
          stepped = true;
          rho = std::max(rho / 100.0, 1e-12 * dmax);
        }
      }
      if (!stepped) return -it - 1;
    }
    return c == 0.0 ? kRestoreSteps : -kRestoreSteps;
  }

  // Cholesky of the band (lower, row i holds A(i, i - d) at d) plus delta I.
  bool factor(const std::vector<double>& a, double delta, std::vector<double>& l) const {
    const int w = p_ + 1;
    for (int i = 0; i < n_; ++i) {
      for (int j = std::max(0, i - p_); j <= i; ++j) {
        double s = a[static_cast<std::size_t>(i) * w + (i - j)] + (i == j ? delta : 0.0);
        for (int k = std::max(0, i - p_); k < j; ++k) {
          s -= l[static_cast<std::size_t>(i) * w + (i - k)] * l[static_cast<std::size_t>(j) * w + (j - k)];
        }
        if (i == j) {
          const double d = a[static_cast<std::size_t>(i) * w] + delta;
          if (!(s > 1e-14 * d) || !std::isfinite(s)) return false;
          l[static_cast<std::size_t>(i) * w] = std::sqrt(s);
        } else {
          l[static_cast<std::size_t>(i) * w + (i - j)] = s / l[static_cast<std::size_t>(j) * w];
        }
      }
    }
    return true;
  }

  void backsolve(const std::vector<double>& l, std::vector<double>& b) const {
    const int w = p_ + 1;
    for (int i = 0; i < n_; ++i) {
      double s = b[i];
      for (int k = std::max(0, i - p_); k < i; ++k) s -= l[static_cast<std::size_t>(i) * w + (i - k)] * b[k];
      b[i] = s / l[static_cast<std::size_t>(i) * w];
    }
    for (int i = n_ - 1; i >= 0; --i) {
      double s = b[i];
      for (int k = i + 1; k <= std::min(n_ - 1, i + p_); ++k) s -= l[static_cast<std::size_t>(k) * w + (k - i)] * b[k];
      b[i] = s / l[static_cast<std::size_t>(i) * w];
    }
  }

  int n_ = 0, m_ = 0, p_ = 0;
  std::vector<double> xl_, xu_, gl_, gu_;
  std::vector<Index> jr_, jc_, hr_, hc_;
  std::vector<int> rstart_, rent_;
};

}  // namespace

RateNlpResult solveRateLimitedNlp(const DynamicsSignature& sig, const PlannerLimits& lim, double R,
                                  const Eigen::VectorXd& x_floor, const Eigen::VectorXd& x_cap,
                                  const Eigen::VectorXd& x_start, int max_iterations, bool banded_first) {
  RateNlpResult out;
  Ipopt::SmartPtr<RateNlp> nlp = new RateNlp(sig, lim, R, x_floor, x_cap, x_start);
  const int N = sig.grid.samples;
  if (banded_first) {
    // The banded interior point first, from the start moved strictly inside
    // (towards the slowest motion, 1.001 x_floor) when it is not; when no
    // point on that line is, from the start itself (the interior point's
    // restoration moves it inside). Blending first was measured better: from
    // the rounds' plan moved inside by restoration alone the interior point
    // failed on 5 of the 9 --rate-figures cases.
    std::vector<double> x0(N), xb(N), x(N), g;
    nlp->get_starting_point(N, true, x0.data(), false, nullptr, nullptr, 0, false, nullptr);
    Index nn = 0, mm = 0, nj = 0, nh = 0;
    Ipopt::TNLP::IndexStyleEnum style;
    nlp->get_nlp_info(nn, mm, nj, nh, style);
    std::vector<double> xl(N), xu(N), gl(mm), gu(mm);
    nlp->get_bounds_info(N, xl.data(), xu.data(), mm, gl.data(), gu.data());
    g.resize(mm);
    for (int k = 0; k < N; ++k) xb[k] = std::min(x_floor(k) * (1.0 + 1e-3), 0.5 * (x_floor(k) + x_cap(k)));
    auto inside = [&](const std::vector<double>& v) {
      nlp->eval_g(N, v.data(), true, mm, g.data());
      for (Index r = 0; r < mm; ++r) {
        const double h = 0.5 * (gu[r] - gl[r]);
        if (!(g[r] > gl[r] + 1e-6 * h && g[r] < gu[r] - 1e-6 * h)) return false;
      }
      for (int k = 0; k < N; ++k) {
        if (!(v[k] > xl[k])) return false;
      }
      return true;
    };
    bool found = false;
    double c = 1.0;
    for (int i = 0; i < 60 && !found; ++i) {
      for (int k = 0; k < N; ++k) x[k] = xb[k] + c * (x0[k] - xb[k]);
      found = inside(x);
      c = i < 10 ? 1.0 - 1e-6 * std::pow(4.0, i) : c * 0.7;
    }
    if (!found) x = x0;
    {
      BandedInteriorPoint bip;
      const BandedInteriorPoint::Result r = bip.solve(*nlp, x, max_iterations, 1e-9);
      out.iterations = r.iterations;
      if (r.ok) {
        out.ok = true;
        out.message = "banded interior point";
        out.x = Eigen::Map<const Eigen::VectorXd>(x.data(), N);
        return out;
      }
    }
  }
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = IpoptApplicationFactory();
  app->Options()->SetIntegerValue("print_level", 0);
  app->Options()->SetStringValue("sb", "yes");
  app->Options()->SetNumericValue("tol", 1e-9);
  app->Options()->SetNumericValue("constr_viol_tol", 1e-10);
  app->Options()->SetNumericValue("bound_relax_factor", 0.0);
  app->Options()->SetIntegerValue("max_iter", max_iterations);
  app->Options()->SetStringValue("mu_strategy", "adaptive");
  app->Options()->SetStringValue("honor_original_bounds", "yes");
  // MUMPS costs about 1.5 us per row of the KKT system (N + 2 m = 9001 rows
  // at N = 1001, one joint) whatever its structure: a tridiagonal system of
  // that size also takes 13-16 ms to factor. AMD orders this banded system
  // with less overhead than the default (METIS), and one back-solve without
  // the forced refinement step is accurate enough (Ipopt still refines when
  // the residual asks for it).
  app->Options()->SetIntegerValue("mumps_pivot_order", 0);
  app->Options()->SetIntegerValue("min_refinement_steps", 0);
  if (app->Initialize() != Ipopt::Solve_Succeeded) {
    out.message = "Ipopt did not initialise";
    return out;
  }
  const Ipopt::ApplicationReturnStatus st = app->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp)));
  out.iterations += Ipopt::IsValid(app->Statistics()) ? app->Statistics()->IterationCount() : 0;
  out.ok = (st == Ipopt::Solve_Succeeded || st == Ipopt::Solved_To_Acceptable_Level) && nlp->result.size() == sig.grid.samples;
  out.message = "Ipopt status " + std::to_string(static_cast<int>(st));
  if (nlp->result.size() == sig.grid.samples) out.x = nlp->result;
  return out;
}

}  // namespace undertow::detail
