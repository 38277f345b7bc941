// toppra_compare: wall time per grid point of toppra's C++ library (TOPP-RA,
// Seidel LP solver) against undertow's ReachabilityPlanner on the planner
// benchmark's problem (tests/support/quintic_problem.hpp, bench_planner's
// makeProblem) with f2 = 0 for both (toppra has no sqrt(x) term), in one
// process, the solvers alternating. Built only with -DUNDERTOW_TOPPRA_DIR
// (tools/toppra_compare/README.md).
//
// toppra's parametrisation: path parameter s = base time t, x = sdot^2 (the
// planner's x = 1/lambda^2), sddot = x'/2, so undertow's
//     u = f4 (x'/2) + f3 x + f1
// is toppra's canonical linear constraint a u + b x + c = v, F v <= g with
// a = f4, b = f3, c = f1 (per grid point), F = [I; -I], g = [u_max; -u_min].
// Collocation imposes it at the grid points; Interpolation (toppra's C++
// default) also at the next point with x + 2 delta u, i.e. at both ends of
// every interval with that interval's slope (undertow's first-order hold
// without its middle control point).
//
// A toppra solve is what a user pays per new problem: the path, the
// constraint and the TOPPRA object constructed for that N, its parameters
// computed (Solver::initialize), the controllable sets and the forward pass,
// the x sequence copied out. Start and end path velocity 0 (undertow's ends
// are free: its x_0 is set by the limits, so its T is O(dt) shorter).
// toppra's initial bound on x is raised from its default 100 (which binds
// here next to the rest ends) to 1e5 (--x-cap). For reference, the same
// problem re-solved by a reused TOPPRA object ("re": parameters not
// recomputed; not what a new problem costs), and undertow on bench_planner's
// own problem ("f2": the viscous term kept; its T is bench_planner's T_opt).
//
// Usage: undertow_toppra_compare [--batches B (9)] [--x-cap X (1e5)]
// Prints per N and method: T [s] (sum 2 dt / (sqrt(x_k) + sqrt(x_k+1)) of
// the x sequence; for undertow Plan::duration_s), toppra's own duration
// (parametrizer::ConstAccel), the worst excess over the limits on the 8x check
// grid (x linear per interval, f linear between samples: undertow's
// evaluatePlan model; for undertow Plan::worst_excess_fine), x_0, max x, and
// the median (min, max) over batches of the batch wall time per solve and
// grid point [us] (batches of 200 / 50 / 20 solves at N = 100 / 720 / 2000,
// the eight methods' batches alternating, their order rotated per batch); then
// the ratios undertow / toppra of the medians (also undertow's f2 rows over
// toppra's f2 = 0 ones).
#include <toppra/algorithm/toppra.hpp>
#include <toppra/constraint.hpp>
#include <toppra/geometric_path.hpp>
#include <toppra/parametrizer/const_accel.hpp>
#include <toppra/solver/seidel.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <functional>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "undertow/planner/planner.hpp"

#include "../../tests/support/quintic_problem.hpp"

namespace {

using namespace undertow;

// The signature as toppra's linear second-order constraint (header comment).
// Holds references: the caller keeps the signature and limits alive.
class SignatureConstraint : public toppra::LinearConstraint {
 public:
  SignatureConstraint(const DynamicsSignature& sig, const PlannerLimits& lim, toppra::DiscretizationType type)
      : toppra::LinearConstraint(2 * sig.joints(), sig.joints(), /*constantF=*/true, /*uBound=*/false,
                                 /*xBound=*/false),
        sig_(sig),
        lim_(lim) {
    discretizationType(type);
  }

 private:
  void computeParams_impl(const toppra::GeometricPath&, const toppra::Vector& gridpoints, toppra::Vectors& a,
                          toppra::Vectors& b, toppra::Vectors& c, toppra::Matrices& F, toppra::Vectors& g,
                          toppra::Bounds&, toppra::Bounds&) override {
    const Eigen::Index J = nbVariables();
    if (gridpoints.size() != sig_.grid.samples) throw std::invalid_argument("gridpoints != signature samples");
    F[0].topRows(J).setIdentity();
    F[0].bottomRows(J) = -Eigen::MatrixXd::Identity(J, J);
    g[0].head(J) = lim_.u_max;
    g[0].tail(J) = -lim_.u_min;
    for (Eigen::Index i = 0; i < gridpoints.size(); ++i) {
      a[static_cast<std::size_t>(i)] = sig_.f4.col(i);
      b[static_cast<std::size_t>(i)] = sig_.f3.col(i);
      c[static_cast<std::size_t>(i)] = sig_.f1.col(i);
    }
  }

  const DynamicsSignature& sig_;
  const PlannerLimits& lim_;
};

// The path parameter's range [0, T1]; the constraint reads the signature, so
// the path is never evaluated.
class BaseTimeAxis : public toppra::GeometricPath {
 public:
  BaseTimeAxis(int dof, double T1) : toppra::GeometricPath(dof), T1_(T1) {}
  toppra::Vector eval_single(toppra::value_type, int) const override { return toppra::Vector::Zero(dof()); }
  toppra::Bound pathInterval() const override { return toppra::Bound(0.0, T1_); }

 private:
  double T1_;
};

// toppra's settings: its initial bound on x (toppra's default [0, 100] binds
// on this problem next to the rest ends, where the optimum's x is in the
// thousands), the start and end path velocities.
struct ToppraSetup {
  double x_cap = 1e5;
  double vel_start = 0.0, vel_end = 0.0;
};

// One full toppra solve into x; false (message in err) on failure.
bool solveToppra(const DynamicsSignature& sig, const PlannerLimits& lim, toppra::DiscretizationType type,
                 const ToppraSetup& setup, Eigen::VectorXd& x, std::string* err = nullptr) {
  const int N = sig.grid.samples;
  auto path = std::make_shared<BaseTimeAxis>(sig.joints(), sig.grid.duration());
  toppra::LinearConstraintPtrs constraints{std::make_shared<SignatureConstraint>(sig, lim, type)};
  toppra::algorithm::TOPPRA algo(constraints, path);  // its solver: toppra's default, Seidel here
  algo.setN(N - 1);
  algo.setInitialXBounds(toppra::Bound(0.0, setup.x_cap));
  const toppra::ReturnCode rc = algo.computePathParametrization(setup.vel_start, setup.vel_end);
  if (rc != toppra::ReturnCode::OK) {
    if (err) *err = "toppra return code " + std::to_string(static_cast<int>(rc)) + ": " + algo.getErrorMessage();
    return false;
  }
  x = algo.getParameterizationData().parametrization;
  return true;
}

// Worst excess over the limits of states x (x linear in t on each interval,
// f1, f3, f4 linear between samples, `refine` + 1 points per interval: the
// model of undertow's 8x check grid without bends). Not evaluatePlan: toppra's
// x is 0 at the rest ends, where lambda = 1/sqrt(x) is not finite.
double worstExcess(const DynamicsSignature& sig, const PlannerLimits& lim, const Eigen::VectorXd& x, int refine) {
  const double dt = sig.grid.dt;
  double worst = 0.0;
  for (Eigen::Index k = 0; k + 1 < x.size(); ++k) {
    const double slope = (x(k + 1) - x(k)) / dt;
    for (int m = 0; m <= refine; ++m) {
      const double tau = static_cast<double>(m) / refine;
      const double xs = (1 - tau) * x(k) + tau * x(k + 1);
      for (Eigen::Index j = 0; j < sig.f1.rows(); ++j) {
        auto lerp = [&](const Eigen::MatrixXd& f) { return (1 - tau) * f(j, k) + tau * f(j, k + 1); };
        const double u = lerp(sig.f4) * 0.5 * slope + lerp(sig.f3) * xs + lerp(sig.f1);
        worst = std::max({worst, u - lim.u_max(j), lim.u_min(j) - u});
      }
    }
  }
  return worst;
}

double toppraOwnDuration(const DynamicsSignature& sig, const Eigen::VectorXd& x) {
  auto path = std::make_shared<BaseTimeAxis>(sig.joints(), sig.grid.duration());
  const toppra::Vector grid = toppra::Vector::LinSpaced(sig.grid.samples, 0.0, sig.grid.duration());
  const toppra::parametrizer::ConstAccel param(path, grid, x);
  return param.pathInterval()[1];
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

std::string loadavg() {
  std::ifstream f("/proc/loadavg");
  std::string a, b, c;
  f >> a >> b >> c;
  return a + " " + b + " " + c;
}

template <class F>
double batchUsPerPoint(F&& solveOnce, int reps, int N) {
  const auto t0 = std::chrono::steady_clock::now();
  for (int r = 0; r < reps; ++r) solveOnce();
  const double us = std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count();
  return us / reps / N;
}

// One method's figures at one N.
struct Method {
  explicit Method(std::string n) : name(std::move(n)) {}
  std::string name;
  std::vector<double> us;  // per batch: wall time per solve and grid point [us]
  double T = 0.0, T_own = std::numeric_limits<double>::quiet_NaN(), excess = 0.0, x_max = 0.0, x0 = 0.0;
};

}  // namespace

int main(int argc, char** argv) {
  int batches = 9;
  ToppraSetup setup;
  for (int a = 1; a < argc; ++a) {
    const std::string arg = argv[a];
    if (arg == "--x-cap" && a + 1 < argc) {
      setup.x_cap = std::atof(argv[++a]);
    } else if (arg == "--batches" && a + 1 < argc) {
      batches = std::max(1, std::atoi(argv[++a]));
    } else {
      std::fprintf(stderr,
                   "usage: %s [--batches B (9)] [--x-cap X (1e5)]\n"
                   "  --x-cap: toppra's initial bound on x (toppra's own default, 100, binds here;\n"
                   "           1e6 fails in its Seidel solver at N = 2000)\n",
                   argv[0]);
      return 2;
    }
  }
  std::printf("toppra_compare: %d batches per N, toppra x cap %g, toppra end velocities 0; load %s\n", batches,
              setup.x_cap, loadavg().c_str());
  struct Case {
    int N, reps;
  };
  const Case cases[] = {{100, 200}, {720, 50}, {2000, 20}};
  std::vector<std::string> ratio_lines;
  for (const Case& cs : cases) {
    const int N = cs.N;
    test::PlanningProblem prob = test::quinticPlanningProblem(N);
    prob.signature.f2.setZero();  // both solvers: toppra has no sqrt(x) term
    const DynamicsSignature& sig = prob.signature;
    const PlannerLimits& lim = prob.limits;
    const double dt = sig.grid.dt;

    // undertow: the reused planners of bench_planner's runReachability, one
    // warm-up solve; also on bench_planner's own problem (f2 kept), for
    // reference against its figures.
    test::PlanningProblem bench = test::quinticPlanningProblem(N);
    PlannerOptions plain_opt;
    plain_opt.bend_passes = 0;
    ReachabilityPlanner plain(plain_opt), bend, plain_f2(plain_opt), bend_f2;
    Plan plan_plain, plan_bend, plan_plain_f2, plan_bend_f2;
    Method m_plain{"undertow plain"}, m_bend{"undertow bend"}, m_plain_f2{"undertow plain f2"},
        m_bend_f2{"undertow bend f2"};
    for (auto [m, planner, plan, pp] : {std::make_tuple(&m_plain, &plain, &plan_plain, &prob),
                                         std::make_tuple(&m_bend, &bend, &plan_bend, &prob),
                                         std::make_tuple(&m_plain_f2, &plain_f2, &plan_plain_f2, &bench),
                                         std::make_tuple(&m_bend_f2, &bend_f2, &plan_bend_f2, &bench)}) {
      planner->solve(pp->signature, pp->limits, *plan);
      if (plan->status != PlanStatus::Optimal) {
        std::fprintf(stderr, "N = %d %s: %s\n", N, m->name.c_str(), plan->message.c_str());
        return 1;
      }
      m->T = plan->duration_s;
      m->excess = plan->worst_excess_fine.maxCoeff();
      m->x_max = planner->states().maxCoeff();
      m->x0 = planner->states()(0);
    }
    const double plain_own_excess = worstExcess(sig, lim, plain.states(), 8);

    const ToppraSetup& ts = setup;
    // toppra: one solve per discretisation for its figures (and as warm-up).
    Method m_col{"toppra colloc"}, m_int{"toppra interp"}, m_col_re{"toppra colloc re"},
        m_int_re{"toppra interp re"};
    for (auto [m, type] : {std::make_pair(&m_col, toppra::Collocation), std::make_pair(&m_int, toppra::Interpolation)}) {
      Eigen::VectorXd x;
      std::string err;
      if (!solveToppra(sig, lim, type, ts, x, &err)) {
        std::fprintf(stderr, "N = %d %s: %s\n", N, m->name.c_str(), err.c_str());
        return 1;
      }
      m->T = detail::exactDuration(x, dt);
      m->T_own = toppraOwnDuration(sig, x);
      m->x_max = x.maxCoeff();
      m->x0 = x(0);
      m->excess = worstExcess(sig, lim, x, 8);
      if (m->x_max >= 0.999 * ts.x_cap) std::printf("  note: N = %d %s: x reaches the x cap\n", N, m->name.c_str());
    }
    // toppra re-solving the same problem (the TOPPRA object reused: its
    // parameters are not computed again); not a new problem, for reference.
    auto reusable = [&](toppra::DiscretizationType type) {
      auto path = std::make_shared<BaseTimeAxis>(sig.joints(), sig.grid.duration());
      toppra::LinearConstraintPtrs cons{std::make_shared<SignatureConstraint>(sig, lim, type)};
      auto algo = std::make_unique<toppra::algorithm::TOPPRA>(cons, path);
      algo->setN(N - 1);
      algo->setInitialXBounds(toppra::Bound(0.0, ts.x_cap));
      algo->computePathParametrization(ts.vel_start, ts.vel_end);
      return algo;
    };
    auto algo_col = reusable(toppra::Collocation), algo_int = reusable(toppra::Interpolation);
    for (auto [re, m] : {std::make_pair(&m_col_re, &m_col), std::make_pair(&m_int_re, &m_int)}) {
      re->T_own = m->T_own;
      re->excess = m->excess;
      re->x0 = m->x0;
      re->x_max = m->x_max;
    }
    m_col_re.T = detail::exactDuration(algo_col->getParameterizationData().parametrization, dt);
    m_int_re.T = detail::exactDuration(algo_int->getParameterizationData().parametrization, dt);

    volatile double sink = 0.0;
    Eigen::VectorXd x;
    std::vector<std::pair<Method*, std::function<void()>>> runs = {
        {&m_col, [&] { solveToppra(sig, lim, toppra::Collocation, ts, x); sink = sink + x(N / 2); }},
        {&m_plain, [&] { plain.solve(sig, lim, plan_plain); sink = sink + plan_plain.duration_s; }},
        {&m_int, [&] { solveToppra(sig, lim, toppra::Interpolation, ts, x); sink = sink + x(N / 2); }},
        {&m_bend, [&] { bend.solve(sig, lim, plan_bend); sink = sink + plan_bend.duration_s; }},
        {&m_plain_f2, [&] {
           plain_f2.solve(bench.signature, bench.limits, plan_plain_f2);
           sink = sink + plan_plain_f2.duration_s;
         }},
        {&m_bend_f2, [&] {
           bend_f2.solve(bench.signature, bench.limits, plan_bend_f2);
           sink = sink + plan_bend_f2.duration_s;
         }},
        {&m_col_re, [&] {
           algo_col->computePathParametrization(ts.vel_start, ts.vel_end);
           sink = sink + algo_col->getParameterizationData().parametrization(N / 2);
         }},
        {&m_int_re, [&] {
           algo_int->computePathParametrization(ts.vel_start, ts.vel_end);
           sink = sink + algo_int->getParameterizationData().parametrization(N / 2);
         }},
    };
    const std::size_t R = runs.size();
    for (int b = 0; b < batches; ++b) {  // alternating, the order rotated per batch
      for (std::size_t j = 0; j < R; ++j) {
        auto& [m, f] = runs[(static_cast<std::size_t>(b) + j) % R];
        m->us.push_back(batchUsPerPoint(f, cs.reps, N));
      }
    }

    std::printf("\nN = %d (%d solves per batch; plain's excess on the check model without bends %.2e)\n", N,
                cs.reps, plain_own_excess);
    std::printf("  %-17s %10s %10s %10s %10s %10s %9s %8s %8s\n", "method", "T [s]", "T toppra", "excess", "x_0",
                "x max", "us/point", "min", "max");
    for (const Method* m : {&m_col, &m_int, &m_plain, &m_bend, &m_col_re, &m_int_re, &m_plain_f2, &m_bend_f2}) {
      std::printf("  %-17s %10.7f %10.7f %10.2e %10.3f %10.3f %9.4f %8.4f %8.4f\n", m->name.c_str(), m->T, m->T_own,
                  m->excess, m->x0, m->x_max, median(m->us), *std::min_element(m->us.begin(), m->us.end()),
                  *std::max_element(m->us.begin(), m->us.end()));
    }
    const double c = median(m_col.us), i = median(m_int.us);
    for (auto [tag, p, bd] : {std::make_tuple("     ", median(m_plain.us), median(m_bend.us)),
                              std::make_tuple("   f2", median(m_plain_f2.us), median(m_bend_f2.us))}) {
      char line[256];
      std::snprintf(line, sizeof line,
                    "  N = %4d %s  plain/colloc %.3f  plain/interp %.3f  bend/colloc %.3f  bend/interp %.3f", N, tag,
                    p / c, p / i, bd / c, bd / i);
      ratio_lines.emplace_back(line);
    }
  }
  std::printf("\nratios undertow / toppra, new problem each solve (medians of us per point; f2: undertow on\n"
              "bench_planner's problem with f2, toppra on f2 = 0)\n");
  for (const std::string& l : ratio_lines) std::printf("%s\n", l.c_str());
  std::printf("load at end %s\n", loadavg().c_str());
  return 0;
}
