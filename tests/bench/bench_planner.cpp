// Planner benchmarks: 3 joints (the math library's analytic underwater arm),
// N = 100, 720, 2000 grid points; fast reachability solver (reused
// workspace, validation included) and the paper's grid search reference.
// The counter "s_per_point" is wall time per grid point; the label carries
// T_opt and the worst excess over the limits on the 8x check grid.
// BM_ReachabilityNewLimits re-solves a stored signature with limits that
// change every iteration (the service's PlanRequest case).
// BM_ReachabilityNoViscous(Plain) solve the same problem with f2 = 0, the one
// tools/toppra_compare times against toppra.
// `bench_planner --figures` prints instead T on the paper path against its
// converged optimum (Richardson extrapolation of the plain first-order hold
// on 32x and 64x finer model signatures), with and without the bend pass,
// the worst excess on the 8x check and the median solve time;
// `bench_planner --rate-figures` the current-rate limit's T and time.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "undertow/math/cartesian_path.hpp"
#include "undertow/math/reference_arm_dynamics.hpp"
#include "undertow/planner/planner.hpp"

#include "../support/paper_problem.hpp"
#include "../support/quintic_problem.hpp"

namespace {

using namespace undertow;

struct Problem {
  DynamicsSignature sig;
  PlannerLimits lim;
};

// The quintic 3-joint move (tests/support/quintic_problem.hpp, shared with
// tools/toppra_compare).
Problem makeProblem(int N) {
  test::PlanningProblem q = test::quinticPlanningProblem(N);
  return {std::move(q.signature), std::move(q.limits)};
}

void perPoint(benchmark::State& state, int N) {
  state.counters["s_per_point"] = benchmark::Counter(
      static_cast<double>(N), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

// viscous = false: the same problem with f2 = 0, what tools/toppra_compare
// times against toppra (which has no sqrt(x) term).
void runReachability(benchmark::State& state, const PlannerOptions& options, bool viscous = true) {
  const int N = static_cast<int>(state.range(0));
  Problem p = makeProblem(N);
  if (!viscous) p.sig.f2.setZero();
  ReachabilityPlanner planner(options);
  Plan plan;
  planner.solve(p.sig, p.lim, plan);
  if (plan.status != PlanStatus::Optimal) {
    state.SkipWithError(plan.message.c_str());
    return;
  }
  for (auto _ : state) {
    planner.solve(p.sig, p.lim, plan);
    benchmark::DoNotOptimize(std::as_const(plan).duration_s);  // const: 1.7.1's non-const overload garbles doubles on GCC
  }
  state.SetLabel("T_opt=" + std::to_string(plan.duration_s) + " s excess=" +
                 std::to_string(plan.worst_excess_fine.maxCoeff()));
  perPoint(state, N);
}
PlannerOptions plainHold() {
  PlannerOptions o;
  o.bend_passes = 0;
  return o;
}
// The default (one bend pass) and the plain first-order hold (bend_passes 0).
void BM_Reachability(benchmark::State& state) { runReachability(state, {}); }
BENCHMARK(BM_Reachability)->Arg(100)->Arg(720)->Arg(2000)->Unit(benchmark::kMicrosecond);
void BM_ReachabilityPlain(benchmark::State& state) { runReachability(state, plainHold()); }
BENCHMARK(BM_ReachabilityPlain)->Arg(100)->Arg(720)->Arg(2000)->Unit(benchmark::kMicrosecond);
void BM_ReachabilityNoViscous(benchmark::State& state) { runReachability(state, {}, false); }
BENCHMARK(BM_ReachabilityNoViscous)->Arg(100)->Arg(720)->Arg(2000)->Unit(benchmark::kMicrosecond);
void BM_ReachabilityNoViscousPlain(benchmark::State& state) { runReachability(state, plainHold(), false); }
BENCHMARK(BM_ReachabilityNoViscousPlain)->Arg(100)->Arg(720)->Arg(2000)->Unit(benchmark::kMicrosecond);

void BM_ReachabilityNewLimits(benchmark::State& state) {
  const int N = static_cast<int>(state.range(0));
  const Problem p = makeProblem(N);
  PlannerLimits other = p.lim;
  other.u_max *= 0.8;
  other.u_min = -1.1 * other.u_max;
  ReachabilityPlanner planner;
  Plan plan;
  bool flip = false;
  for (auto _ : state) {
    planner.solve(p.sig, flip ? other : p.lim, plan);
    flip = !flip;
    if (plan.status != PlanStatus::Optimal) state.SkipWithError(plan.message.c_str());
    benchmark::DoNotOptimize(std::as_const(plan).duration_s);
  }
  perPoint(state, N);
}
BENCHMARK(BM_ReachabilityNewLimits)->Arg(100)->Arg(720)->Arg(2000)->Unit(benchmark::kMicrosecond);

void BM_ReachabilityNoFineValidation(benchmark::State& state) {
  const int N = static_cast<int>(state.range(0));
  const Problem p = makeProblem(N);
  PlannerOptions o;
  o.validation_refinement = 1;
  ReachabilityPlanner planner(o);
  Plan plan;
  for (auto _ : state) {
    planner.solve(p.sig, p.lim, plan);
    benchmark::DoNotOptimize(std::as_const(plan).duration_s);  // const: 1.7.1's non-const overload garbles doubles on GCC
  }
  perPoint(state, N);
}
BENCHMARK(BM_ReachabilityNoFineValidation)->Arg(100)->Arg(720)->Arg(2000)->Unit(benchmark::kMicrosecond);

// The paper's path (16) on the analytic arm, limits at 80% of the base
// motion's peak torque (at least the static load + 0.2 N m): T_opt at N and
// its distance to a 32x finer grid.
Problem paperProblem(int N) {
  const PaperPath path;
  test::PlanningProblem q = test::paperPlanningProblem(path.duration() / (N - 1));
  return {std::move(q.signature), std::move(q.limits)};
}

// T on the 32x grid (N = 23041) with the limits of N = 721.
double paperConverged() {
  static const double converged = [] {
    const Problem q = paperProblem(32 * 720 + 1);
    PlannerLimits lim = q.lim;
    lim.u_max = paperProblem(721).lim.u_max;  // the same limits as at N = 721
    lim.u_min = -lim.u_max;
    return planTimeOptimal(q.sig, lim).duration_s;
  }();
  return converged;
}

// Solves the paper problem of N samples with the limits of N = 721 and
// labels T against the 32x grid; time per signature point.
void runPaperPath(benchmark::State& state, int N, const PlannerOptions& options) {
  const Problem p = paperProblem(N);
  const double converged = paperConverged();
  PlannerLimits lim = p.lim;
  lim.u_max = paperProblem(721).lim.u_max;
  lim.u_min = -lim.u_max;
  ReachabilityPlanner planner(options);
  Plan plan;
  for (auto _ : state) {
    planner.solve(p.sig, lim, plan);
    benchmark::DoNotOptimize(std::as_const(plan).duration_s);
  }
  if (plan.status != PlanStatus::Optimal) {
    state.SkipWithError(plan.message.c_str());
    return;
  }
  state.SetLabel("T_opt=" + std::to_string(plan.duration_s) + " s, vs 32x grid " +
                 std::to_string(100.0 * (plan.duration_s / converged - 1.0)) + " %, excess=" +
                 std::to_string(plan.worst_excess_fine.maxCoeff()));
  perPoint(state, N);
}

void BM_PaperPath(benchmark::State& state) { runPaperPath(state, static_cast<int>(state.range(0)), {}); }
BENCHMARK(BM_PaperPath)->Arg(201)->Arg(721)->Arg(2001)->Unit(benchmark::kMicrosecond);

// The same at N = 721 with PlannerOptions::subdivision = m knots of x per
// interval (the signature linearly interpolated).
void BM_PaperPathSubdivided(benchmark::State& state) {
  PlannerOptions o;
  o.subdivision = static_cast<int>(state.range(0));
  runPaperPath(state, 721, o);
}
BENCHMARK(BM_PaperPathSubdivided)->Arg(1)->Arg(2)->Arg(4)->Arg(6)->Unit(benchmark::kMicrosecond);

void BM_GridReference(benchmark::State& state) {
  const int N = static_cast<int>(state.range(0));
  const Problem p = makeProblem(N);
  GridSearchOptions o;  // the paper's d lambda = 0.002, on the signature's own grid
  o.dt = 0.0;
  o.lambda_search_max = 2.0;
  Plan plan;
  for (auto _ : state) {
    plan = planGridReference(p.sig, p.lim, o);
    benchmark::DoNotOptimize(std::as_const(plan).duration_s);  // const: 1.7.1's non-const overload garbles doubles on GCC
  }
  state.SetLabel("T_opt=" + std::to_string(plan.duration_s) + " s");
  perPoint(state, N);
}
BENCHMARK(BM_GridReference)->Arg(100)->Arg(720)->Arg(2000)->Unit(benchmark::kMillisecond);

// Median wall time of `runs` solves [us].
double medianSolveUs(ReachabilityPlanner& planner, const Problem& p, const PlannerLimits& lim, Plan& plan, int runs) {
  std::vector<double> us;
  for (int i = 0; i < runs; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    planner.solve(p.sig, lim, plan);
    us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - t0).count());
  }
  std::nth_element(us.begin(), us.begin() + runs / 2, us.end());
  return us[static_cast<std::size_t>(runs / 2)];
}

int printFigures() {
  const PlannerLimits lim721 = paperProblem(721).lim;
  PlannerOptions plain;
  plain.bend_passes = 0;
  auto solveAt = [&](int N, const PlannerOptions& o) {
    Problem p = paperProblem(N);
    p.lim.u_max = lim721.u_max;
    p.lim.u_min = lim721.u_min;
    return planTimeOptimal(p.sig, p.lim, o).duration_s;
  };
  const double T32 = solveAt(32 * 720 + 1, plain), T64 = solveAt(64 * 720 + 1, plain);
  const double converged = 2.0 * T64 - T32;
  std::printf("paper path, limits of N = 721: converged T = %.7f s (2 T(64x) - T(32x), plain hold: %.7f / %.7f s)\n",
              converged, T32, T64);
  std::printf("%6s %-10s %12s %10s %12s %10s\n", "N", "method", "T [s]", "T/conv-1", "excess [A]", "us/point");
  for (int N : {201, 721, 2001}) {
    Problem p = paperProblem(N);
    p.lim.u_max = lim721.u_max;
    p.lim.u_min = lim721.u_min;
    for (int passes : {0, 1}) {
      PlannerOptions o;
      o.bend_passes = passes;
      ReachabilityPlanner planner(o);
      Plan plan;
      const double us = medianSolveUs(planner, p, p.lim, plan, 51);
      std::printf("%6d %-10s %12.7f %9.4f%% %12.2e %10.3f\n", N, passes ? "bend" : "plain", plan.duration_s,
                  100.0 * (plan.duration_s / converged - 1.0), plan.worst_excess_fine.maxCoeff(), us / N);
    }
  }
  Problem p = paperProblem(721);
  for (int m : {2, 4, 6}) {
    PlannerOptions o = plain;
    o.subdivision = m;
    ReachabilityPlanner planner(o);
    Plan plan;
    const double us = medianSolveUs(planner, p, p.lim, plan, 21);
    std::printf("%6d %-10s %12.7f %9.4f%% %12.2e %10.3f\n", 721, ("plain m=" + std::to_string(m)).c_str(),
                plan.duration_s, 100.0 * (plan.duration_s / converged - 1.0), plan.worst_excess_fine.maxCoeff(),
                us / 721);
  }
  return 0;
}

// The current-rate limit (PlannerOptions::current_rate_max): T against the
// closed form on the jerk-limited double integrator, and against the plan
// without the rate on the paper path, the rounds alone and with the interior
// point, median wall time of 3 solves.
int printRateFigures() {
  auto timed = [](const DynamicsSignature& sig, const PlannerLimits& lim, const PlannerOptions& o, Plan& plan) {
    std::vector<double> ms;
    for (int i = 0; i < 3; ++i) {
      const auto t0 = std::chrono::steady_clock::now();
      plan = planTimeOptimal(sig, lim, o);
      ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    }
    std::sort(ms.begin(), ms.end());
    return ms[1];
  };
  auto row = [&](const char* what, double R, const DynamicsSignature& sig, const PlannerLimits& lim, double ref) {
    for (int nlp : {0, 500}) {
      PlannerOptions o;
      o.current_rate_max = R;
      o.rate_nlp_iterations_max = nlp;
      Plan p;
      const double ms = timed(sig, lim, o, p);
      if (p.status == PlanStatus::Optimal) {
        std::printf("%-18s R = %7.2f %-14s T / ref = %8.5f  rounds %3d  iterations %3d  %8.1f ms\n", what, R,
                    nlp ? "interior point" : "rounds only", p.duration_s / ref, p.rate_iterations, p.rate_nlp_iterations, ms);
      } else {
        std::printf("%-18s R = %7.2f %-14s no plan (%s)  %8.1f ms\n", what, R, nlp ? "interior point" : "rounds only",
                    toString(p.status), ms);
      }
    }
  };
  {  // u = m q'' along a quintic rest-to-rest move of D, |u| <= U: ref = the closed form
    const int N = 1001;
    const double m = 0.8, D = 1.3, U = 0.5;
    DynamicsSignature sig;
    sig.grid.samples = N;
    sig.grid.dt = 1.0 / (N - 1);
    sig.f1.setZero(1, N);
    sig.f2.setZero(1, N);
    sig.f3.resize(1, N);
    sig.f4.resize(1, N);
    for (int k = 0; k < N; ++k) {
      const double tau = k / double(N - 1);
      sig.f4(0, k) = m * D * 30 * tau * tau * (1 - tau) * (1 - tau);
      sig.f3(0, k) = m * D * 60 * tau * (1 - tau) * (1 - 2 * tau);
    }
    PlannerLimits lim;
    lim.u_max = Eigen::VectorXd::Constant(1, U);
    lim.u_min = -lim.u_max;
    for (double R : {20.0, 5.0, 2.0, 0.5}) {
      const double tr = U / R, a = U / m;
      const double t1 = 0.5 * (-3.0 * tr + std::sqrt(tr * tr + 4.0 * D / a));
      row("double integrator", R, sig, lim, 2.0 * (2.0 * tr + t1));
    }
  }
  {  // the paper path, N = 361: ref = T without the rate
    const Problem q = paperProblem(361);
    const DynamicsSignature& sig = q.sig;
    const PlannerLimits& lim = q.lim;
    PlannerOptions plain;
    plain.bend_passes = 0;
    const double ref = planTimeOptimal(sig, lim, plain).duration_s;
    for (double R : {300.0, 100.0, 60.0, 30.0, 15.0}) row("paper path N=361", R, sig, lim, ref);
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--figures") == 0) return printFigures();
    if (std::strcmp(argv[i], "--rate-figures") == 0) return printRateFigures();
  }
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
