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

}  // namespace

RateNlpResult solveRateLimitedNlp(const DynamicsSignature& sig, const PlannerLimits& lim, double R,
                                  const Eigen::VectorXd& x_floor, const Eigen::VectorXd& x_cap,
                                  const Eigen::VectorXd& x_start, int max_iterations) {
  RateNlpResult out;
  Ipopt::SmartPtr<RateNlp> nlp = new RateNlp(sig, lim, R, x_floor, x_cap, x_start);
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
  out.iterations = Ipopt::IsValid(app->Statistics()) ? app->Statistics()->IterationCount() : 0;
  out.ok = (st == Ipopt::Solve_Succeeded || st == Ipopt::Solved_To_Acceptable_Level) && nlp->result.size() == sig.grid.samples;
  out.message = "Ipopt status " + std::to_string(static_cast<int>(st));
  if (nlp->result.size() == sig.grid.samples) out.x = nlp->result;
  return out;
}

}  // namespace undertow::detail
