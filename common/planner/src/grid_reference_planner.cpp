#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "undertow/planner/planner.hpp"

namespace undertow {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

Eigen::MatrixXd resampleColumns(const Eigen::MatrixXd& m, double dt_from, int samples_to,
                                double dt_to) {
  Eigen::MatrixXd out(m.rows(), samples_to);
  const int last = static_cast<int>(m.cols()) - 1;
  for (int k = 0; k < samples_to; ++k) {
    const double pos = std::min(static_cast<double>(last), k * dt_to / dt_from);
    int i = static_cast<int>(std::floor(pos));
    if (i >= last) i = last - 1;
    const double tau = pos - i;
    out.col(k) = (1.0 - tau) * m.col(i) + tau * m.col(i + 1);
  }
  return out;
}

// Range "chmin" updates, then point queries (segment tree of tags).
class RangeMin {
 public:
  explicit RangeMin(int size) {
    p_ = 1;
    while (p_ < size) p_ <<= 1;
    val_.assign(static_cast<std::size_t>(2 * p_), kInf);
    idx_.assign(static_cast<std::size_t>(2 * p_), -1);
  }
  void reset() {
    std::fill(val_.begin(), val_.end(), kInf);
    std::fill(idx_.begin(), idx_.end(), -1);
  }
  void update(int l, int r, double v, int id) {  // inclusive range
    for (l += p_, r += p_ + 1; l < r; l >>= 1, r >>= 1) {
      if (l & 1) apply(l++, v, id);
      if (r & 1) apply(--r, v, id);
    }
  }
  double query(int i, int& id) const {
    double best = kInf;
    id = -1;
    for (int p = i + p_; p >= 1; p >>= 1) {
      const std::size_t u = static_cast<std::size_t>(p);
      if (val_[u] < best) {
        best = val_[u];
        id = idx_[u];
      }
    }
    return best;
  }

 private:
  void apply(int node, double v, int id) {
    const std::size_t u = static_cast<std::size_t>(node);
    if (v < val_[u]) {
      val_[u] = v;
      idx_[u] = id;
    }
  }
  int p_ = 1;
  std::vector<double> val_;
  std::vector<int> idx_;
};

}  // namespace

Plan planGridReference(const DynamicsSignature& signature, const PlannerLimits& limits,
                       const GridSearchOptions& options) {
  const auto t_start = std::chrono::steady_clock::now();
  validatePlannerInput(signature, limits);
  if (!(options.dlambda > 0.0) || !std::isfinite(options.dlambda)) {
    throw std::invalid_argument("undertow::planner: GridSearchOptions::dlambda must be finite and > 0");
  }
  if (!std::isfinite(options.dt)) {
    throw std::invalid_argument("undertow::planner: GridSearchOptions::dt must be finite");
  }
  if (!(options.lambda_search_max > 0.0) || !std::isfinite(options.lambda_search_max)) {
    throw std::invalid_argument(
        "undertow::planner: GridSearchOptions::lambda_search_max must be finite and > 0");
  }

  // Search grid (optionally resampled signature and base velocities).
  DynamicsSignature sig_resampled;
  PlannerLimits lim_resampled;
  const DynamicsSignature* sig = &signature;
  const PlannerLimits* lim = &limits;
  if (options.dt > 0.0 && std::abs(options.dt - signature.grid.dt) > 1e-12 * signature.grid.dt) {
    const double T1 = signature.grid.duration();
    const int intervals = std::max(1, static_cast<int>(std::lround(T1 / options.dt)));
    BaseGrid g;
    g.samples = intervals + 1;
    g.dt = T1 / intervals;
    sig_resampled.grid = g;
    sig_resampled.f1 = resampleColumns(signature.f1, signature.grid.dt, g.samples, g.dt);
    sig_resampled.f2 = resampleColumns(signature.f2, signature.grid.dt, g.samples, g.dt);
    sig_resampled.f3 = resampleColumns(signature.f3, signature.grid.dt, g.samples, g.dt);
    sig_resampled.f4 = resampleColumns(signature.f4, signature.grid.dt, g.samples, g.dt);
    sig_resampled.condition_number = signature.condition_number;
    lim_resampled = limits;
    if (limits.base_joint_velocity.size() != 0) {
      lim_resampled.base_joint_velocity =
          resampleColumns(limits.base_joint_velocity, signature.grid.dt, g.samples, g.dt);
    }
    if (limits.u_min_path.size() != 0) {
      lim_resampled.u_min_path = resampleColumns(limits.u_min_path, signature.grid.dt, g.samples, g.dt);
    }
    if (limits.u_max_path.size() != 0) {
      lim_resampled.u_max_path = resampleColumns(limits.u_max_path, signature.grid.dt, g.samples, g.dt);
    }
    sig = &sig_resampled;
    lim = &lim_resampled;
  }
  const int n = sig->joints();
  const int N = sig->grid.samples;
  const double dt = sig->grid.dt;
  const double dl = options.dlambda;
  const double l_lo = std::max(dl, lim->lambda_min);
  const double l_hi = std::min(lim->lambda_max, options.lambda_search_max);
  if (!(l_hi >= l_lo)) {
    throw std::invalid_argument("undertow::planner: empty lambda search range [" +
                                std::to_string(l_lo) + ", " + std::to_string(l_hi) + "]");
  }
  const int M = static_cast<int>(std::floor((l_hi - l_lo) / dl + 1e-9)) + 1;
  auto cell = [&](int i) { return l_lo + i * dl; };

  Plan plan;
  plan.grid = sig->grid;
  auto finish = [&]() {
    plan.solve_time_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_start)
            .count();
  };
  auto fail_at = [&](int k, int joint, const std::string& why) {
    plan.status = PlanStatus::Infeasible;
    plan.duration_s = std::numeric_limits<double>::quiet_NaN();
    plan.worst_margin = plan.worst_margin_fine = std::numeric_limits<double>::quiet_NaN();
    plan.infeasible_joint = joint;
    plan.infeasible_time_s = sig->grid.time(k);
    std::ostringstream os;
    os << "Infeasible: " << why << " at base time t = " << sig->grid.time(k) << " s (sample " << k
       << ")";
    plan.message = os.str();
    finish();
    return plan;
  };

  // Lowest admissible cell per sample from the velocity limits.
  std::vector<int> first_cell(static_cast<std::size_t>(N), 0);
  std::vector<int> first_cell_joint(static_cast<std::size_t>(N), -1);
  if (lim->joint_velocity_max) {
    for (int k = 0; k < N; ++k) {
      double need = 0.0;
      for (int j = 0; j < n; ++j) {
        const double r = std::abs(lim->base_joint_velocity(j, k)) / (*lim->joint_velocity_max)(j);
        if (r > need) {
          need = r;
          first_cell_joint[static_cast<std::size_t>(k)] = j;
        }
      }
      const int c = need <= l_lo ? 0 : static_cast<int>(std::ceil((need - l_lo) / dl - 1e-9));
      first_cell[static_cast<std::size_t>(k)] = c;
      if (c >= M) {
        return fail_at(k, first_cell_joint[static_cast<std::size_t>(k)],
                       "the velocity limit needs lambda above the search range");
      }
    }
  }

  std::vector<double> cost(static_cast<std::size_t>(M), kInf), next(static_cast<std::size_t>(M));
  std::vector<std::int32_t> pred(static_cast<std::size_t>(N) * static_cast<std::size_t>(M), -1);
  for (int i = first_cell[0]; i < M; ++i) cost[static_cast<std::size_t>(i)] = 0.0;
  RangeMin tree(M);

  // Admissible lambda' interval at (t_k, lambda): paper (12)-(13); joint-only if only >= 0.
  auto slope_range = [&](int k, double l, double& lo, double& hi, int only) {
    lo = -kInf;
    hi = kInf;
    const double inv = 1.0 / l;
    for (int j = 0; j < n; ++j) {
      if (only >= 0 && j != only) continue;
      const double X2 = sig->f1(j, k) + sig->f2(j, k) * inv + sig->f3(j, k) * inv * inv;
      const double X1 = -sig->f4(j, k) * inv * inv * inv;
      const double umin = detail::uMinAt(*lim, j, k), umax = detail::uMaxAt(*lim, j, k);
      if (X1 == 0.0) {
        if (X2 < umin || X2 > umax) {
          lo = kInf;
          hi = -kInf;
          return;
        }
      } else if (X1 > 0.0) {
        lo = std::max(lo, (umin - X2) / X1);
        hi = std::min(hi, (umax - X2) / X1);
      } else {
        lo = std::max(lo, (umax - X2) / X1);
        hi = std::min(hi, (umin - X2) / X1);
      }
    }
  };
  auto cell_range = [&](double l, double slo, double shi, int k1, int& a, int& b) {
    const double fa = (l + slo * dt - l_lo) / dl - 1e-9;
    const double fb = (l + shi * dt - l_lo) / dl + 1e-9;
    a = fa <= 0.0 ? 0 : (fa >= M ? M : static_cast<int>(std::ceil(fa)));
    b = fb >= M - 1 ? M - 1 : (fb < 0.0 ? -1 : static_cast<int>(std::floor(fb)));
    a = std::max(a, first_cell[static_cast<std::size_t>(k1)]);
  };

  for (int k = 0; k + 1 < N; ++k) {
    tree.reset();
    bool any = false;
    for (int i = 0; i < M; ++i) {
      const double c = cost[static_cast<std::size_t>(i)];
      if (!(c < kInf)) continue;
      const double l = cell(i);
      double slo, shi;
      slope_range(k, l, slo, shi, -1);
      if (!(slo <= shi)) continue;
      int a, b;
      cell_range(l, slo, shi, k + 1, a, b);
      if (a > b) continue;
      tree.update(a, b, c + 0.5 * dt * l, i);
      any = true;
    }
    for (int i = 0; i < M; ++i) {
      int id;
      const double v = tree.query(i, id);
      next[static_cast<std::size_t>(i)] = v < kInf ? v + 0.5 * dt * cell(i) : kInf;
      pred[static_cast<std::size_t>(k + 1) * static_cast<std::size_t>(M) + static_cast<std::size_t>(i)] = id;
    }
    if (!any) {
      int joint = -1;
      for (int j = 0; j < n && joint < 0; ++j) {
        bool ok = false;
        for (int i = 0; i < M && !ok; ++i) {
          if (!(cost[static_cast<std::size_t>(i)] < kInf)) continue;
          double slo, shi;
          slope_range(k, cell(i), slo, shi, j);
          int a, b;
          if (slo <= shi) {
            cell_range(cell(i), slo, shi, k + 1, a, b);
            ok = a <= b;
          }
        }
        if (!ok) joint = j;
      }
      std::ostringstream os;
      if (joint >= 0) {
        os << "joint " << joint << " cannot stay within [" << lim->u_min(joint) << ", "
           << lim->u_max(joint) << "] for any searched lambda in [" << l_lo << ", " << l_hi << "]";
      } else {
        os << "the joints cannot all stay within their limits for any searched lambda";
      }
      return fail_at(k, joint, os.str());
    }
    cost.swap(next);
  }
  // End: (11) with lambda' = 0 at the last sample.
  int best = -1;
  double best_cost = kInf;
  for (int i = 0; i < M; ++i) {
    const double c = cost[static_cast<std::size_t>(i)];
    if (!(c < best_cost)) continue;
    double slo, shi;
    slope_range(N - 1, cell(i), slo, shi, -1);
    if (slo <= 0.0 && 0.0 <= shi) {
      best = i;
      best_cost = c;
    }
  }
  if (best < 0) return fail_at(N - 1, -1, "no searched lambda satisfies the limits at the end");

  plan.lambda.resize(N);
  plan.dlambda.resize(N);
  int i = best;
  for (int k = N - 1; k >= 0; --k) {
    plan.lambda(k) = cell(i);
    if (k > 0) i = pred[static_cast<std::size_t>(k) * static_cast<std::size_t>(M) + static_cast<std::size_t>(i)];
  }
  double sum = 0.0;
  plan.speed_bound_samples = 0;
  for (int k = 0; k < N; ++k) {
    const double l = plan.lambda(k);
    sum += (k == 0 || k == N - 1) ? 0.5 * l : l;
    plan.dlambda(k) = k + 1 < N ? (plan.lambda(k + 1) - l) / dt : 0.0;
    const int ci = static_cast<int>(std::lround((l - l_lo) / dl));
    const bool at_cap = (lim->lambda_min > 0.0 && ci == 0) ||
                        (first_cell[static_cast<std::size_t>(k)] > 0 &&
                         ci == first_cell[static_cast<std::size_t>(k)]);
    if (at_cap) ++plan.speed_bound_samples;
    if (ci == M - 1) plan.slow_bound_active = true;
  }
  plan.duration_s = sum * dt;
  plan.speed_bound_active = plan.speed_bound_samples > 0;
  plan.status = PlanStatus::Optimal;
  evaluatePlan(*sig, *lim, options.validation_refinement, options.binding_tolerance, plan);
  std::ostringstream os;
  os << "Optimal (grid search, d lambda = " << dl << ", dt = " << dt << ", " << M
     << " cells): T = " << plan.duration_s << " s, worst margin " << plan.worst_margin
     << " (fine grid " << plan.worst_margin_fine << ")";
  if (plan.slow_bound_active) os << "; top of the lambda range reached";
  plan.message = os.str();
  finish();
  return plan;
}

}  // namespace undertow
