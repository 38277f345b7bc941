// Planner tests against independent references: the analytic plant's inverse
// dynamics, an exhaustive search over discretised x, the paper's grid search,
// closed-form minimum times and exact scaling laws.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "../support/paper_problem.hpp"
#include "../support/quintic_problem.hpp"
#include "analytic_two_link.hpp"
#include "undertow/math/cartesian_path.hpp"
#include "undertow/math/reference_arm_dynamics.hpp"
#include "undertow/planner/current_limit_table.hpp"
#include "undertow/planner/planner.hpp"

namespace undertow {
namespace {
using namespace planner_test;

TwoLinkModel fullModel() {
  TwoLinkModel m;
  m.G1 = 0.35;
  m.G2 = 0.12;
  m.B = Eigen::Vector2d(0.15, 0.08);
  m.D = Eigen::Vector2d(0.05, 0.03);
  m.H = Eigen::Vector2d(0.05, 0.03);
  return m;
}

BaseGrid gridOf(int samples, double T1 = 1.8) {
  BaseGrid g;
  g.samples = samples;
  g.dt = T1 / (samples - 1);
  return g;
}

const Eigen::Vector2d kQ0(-0.4, 0.3);
const Eigen::Vector2d kDelta(1.6, 1.2);

JointMotion motionOf(const BaseGrid& g, Profile p) { return restToRest(g, kQ0, kDelta, p); }

PlannerLimits symmetric(double a, double b) {
  PlannerLimits l;
  l.u_min = Eigen::Vector2d(-a, -b);
  l.u_max = Eigen::Vector2d(a, b);
  return l;
}

// T of the plan's own model by quadrature: x linear per interval (exact rule)
// plus Plan::bend's b tau (1 - tau), 1/sqrt(x) by composite Simpson (64
// panels) where an interval is bent.
double modelDuration(const Plan& p) {
  double T = 0.0;
  const double dt = p.grid.dt;
  for (int k = 0; k + 1 < p.lambda.size(); ++k) {
    const double x0 = 1.0 / (p.lambda(k) * p.lambda(k)), x1 = 1.0 / (p.lambda(k + 1) * p.lambda(k + 1));
    const double b = p.bend.size() == 0 ? 0.0 : p.bend(k);
    if (b == 0.0) {
      T += 2.0 * dt / (std::sqrt(x0) + std::sqrt(x1));
      continue;
    }
    const int panels = 64;
    double sum = 0.0;
    for (int i = 0; i <= panels; ++i) {
      const double tau = static_cast<double>(i) / panels;
      const double w = i == 0 || i == panels ? 1.0 : (i % 2 == 1 ? 4.0 : 2.0);
      sum += w / std::sqrt((1 - tau) * x0 + tau * x1 + b * tau * (1 - tau));
    }
    T += dt * sum / (3.0 * panels);
  }
  return T;
}

// Current of joint j at fraction tau of interval k, x linear with the
// interval's slope plus Plan::bend's b tau (1 - tau), f1..f4 linear (the
// planner's model of the interval).
double intervalCurrent(const DynamicsSignature& s, const Plan& p, int j, int k, double tau) {
  const double x0 = 1.0 / (p.lambda(k) * p.lambda(k)), x1 = 1.0 / (p.lambda(k + 1) * p.lambda(k + 1));
  const double b = p.bend.size() == 0 ? 0.0 : p.bend(k);  // x = linear + b tau (1 - tau)
  const double x = (1 - tau) * x0 + tau * x1 + b * tau * (1 - tau);
  const double dx = x1 - x0 + b * (1 - 2 * tau);
  auto at = [&](const Eigen::MatrixXd& f) { return (1 - tau) * f(j, k) + tau * f(j, k + 1); };
  return at(s.f1) + at(s.f2) * std::sqrt(x) + at(s.f3) * x + at(s.f4) * 0.5 * dx / s.grid.dt;
}

// Worst margin over both ends of every interval (the imposed conditions).
double endMargin(const DynamicsSignature& s, const Plan& p, const PlannerLimits& l, int k) {
  double worst = std::numeric_limits<double>::infinity();
  for (int j = 0; j < s.joints(); ++j) {
    for (double tau : {0.0, 1.0}) {
      const double u = intervalCurrent(s, p, j, k, tau);
      worst = std::min({worst, u - l.u_min(j), l.u_max(j) - u});
    }
  }
  return worst;
}

double sampleMargin(const Plan& p, const PlannerLimits& l) {
  double worst = std::numeric_limits<double>::infinity();
  for (int k = 0; k < p.u.cols(); ++k) {
    for (int j = 0; j < p.u.rows(); ++j) {
      worst = std::min(worst, std::min(p.u(j, k) - l.u_min(j), l.u_max(j) - p.u(j, k)));
    }
  }
  return worst;
}

// ---------------------------------------------------------------- bad input

TEST(PlannerInput, BadSizesAndValuesGiveClearErrors) {
  const BaseGrid g = gridOf(101);
  const DynamicsSignature good = signatureOf(fullModel(), g, motionOf(g, Profile::Quintic));
  const PlannerLimits lim = symmetric(1.0, 0.5);
  auto expectMessage = [&](const DynamicsSignature& s, const PlannerLimits& l,
                           const std::string& needle) {
    try {
      planTimeOptimal(s, l);
      ADD_FAILURE() << "no exception, expected one mentioning '" << needle << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
    EXPECT_THROW(planGridReference(s, l), std::invalid_argument);
  };
  DynamicsSignature s = good;
  s.f2.resize(2, 100);
  expectMessage(s, lim, "signature.f2");
  s = good;
  s.f3(1, 37) = std::numeric_limits<double>::quiet_NaN();
  expectMessage(s, lim, "sample 37");
  s = good;
  s.grid.samples = 1;
  expectMessage(s, lim, "samples");
  PlannerLimits l = lim;
  l.u_min = Eigen::Vector3d(-1, -1, -1);
  expectMessage(good, l, "u_min");
  l = lim;
  l.u_max(1) = -0.6;
  expectMessage(good, l, "joint 1");
  l = lim;
  l.joint_velocity_max = Eigen::Vector2d(1.0, 1.0);  // no base_joint_velocity
  expectMessage(good, l, "base_joint_velocity");
  l = lim;
  l.lambda_max = 0.0;
  expectMessage(good, l, "lambda_max");
  l = lim;
  l.lambda_min = -1.0;
  expectMessage(good, l, "lambda_min");
  l = lim;
  l.u_max_path = Eigen::MatrixXd::Constant(2, 100, 1.0);  // 101 samples
  expectMessage(good, l, "u_max_path");
  l = lim;
  l.u_min_path = Eigen::MatrixXd::Constant(2, 101, -0.2);
  l.u_max_path = Eigen::MatrixXd::Constant(2, 101, 1.0);
  l.u_max_path(1, 40) = -0.3;  // below u_min_path there
  expectMessage(good, l, "sample 40");
  l = lim;
  l.x_start_min = 2.0;
  l.x_start_max = 1.0;
  expectMessage(good, l, "x_start");
  l = lim;
  l.x_end_max = 0.0;
  expectMessage(good, l, "x_end");
  l = lim;
  l.lambda_min_samples = Eigen::VectorXd::Constant(101, 0.5);
  l.lambda_min_samples(7) = 0.0;
  expectMessage(good, l, "lambda_min_samples(7)");
}

// ------------------------------------------- plan consistency and feasibility

TEST(ReachabilityPlanner, PlanInputMatchesInverseDynamicsAndStaysInsideLimits) {
  const TwoLinkModel model = fullModel();
  const BaseGrid g = gridOf(721);
  for (Profile prof : {Profile::Quintic, Profile::Cosine}) {
    const JointMotion mo = motionOf(g, prof);
    const DynamicsSignature sig = signatureOf(model, g, mo);
    for (const PlannerLimits& lim : {symmetric(1.0, 0.5), symmetric(0.7, 0.7), symmetric(2.0, 0.3)}) {
      const Plan p = planTimeOptimal(sig, lim);
      ASSERT_EQ(p.status, PlanStatus::Optimal) << p.message;
      ASSERT_EQ(p.lambda.size(), g.samples);
      EXPECT_GT(p.lambda.minCoeff(), 0.0);
      EXPECT_NEAR(p.duration_s, modelDuration(p), 1e-10);
      ASSERT_EQ(p.bend.size(), g.samples - 1);
      for (int k = 0; k + 1 < g.samples; ++k) EXPECT_GE(endMargin(sig, p, lim, k), -1e-9) << k;
      EXPECT_GE(sampleMargin(p, lim), -1e-9);
      EXPECT_NEAR(p.worst_margin, sampleMargin(p, lim), 1e-12);
      // Independent reference: the plant's inverse dynamics along the scaled
      // motion, dq/ds = q1'/lambda, d2q/ds2 = (q1'' - q1' lambda'/lambda)/lambda^2.
      double max_err = 0.0;
      for (int k = 0; k < g.samples; ++k) {
        const double l = p.lambda(k), dl = p.dlambda(k);
        const Eigen::Vector2d qd = mo.qd.col(k) / l;
        const Eigen::Vector2d qdd = (mo.qdd.col(k) - mo.qd.col(k) * dl / l) / (l * l);
        const Eigen::Vector2d u = model.inverseDynamics(mo.q.col(k), qd, qdd);
        max_err = std::max(max_err, (u - p.u.col(k)).cwiseAbs().maxCoeff() /
                                        (1.0 + u.cwiseAbs().maxCoeff()));
      }
      EXPECT_LT(max_err, 1e-9);
    }
  }
}

TEST(ReachabilityPlanner, OneJointRidesItsLimit) {
  const BaseGrid g = gridOf(721);
  const DynamicsSignature sig = signatureOf(fullModel(), g, motionOf(g, Profile::Cosine));
  for (const PlannerLimits& lim : {symmetric(1.0, 0.5), symmetric(0.7, 0.7), symmetric(2.0, 0.3)}) {
    const Plan p = planTimeOptimal(sig, lim);
    ASSERT_EQ(p.status, PlanStatus::Optimal) << p.message;
    int riding = 0;  // intervals with a joint at a limit at one of their ends
    for (int k = 0; k + 1 < g.samples; ++k) {
      if (endMargin(sig, p, lim, k) < 1e-3) ++riding;
    }
    EXPECT_GT(riding, 0.9 * (g.samples - 1)) << p.message;
    EXPECT_GT(p.binding_fraction, 0.6) << p.message;
  }
}

TEST(ReachabilityPlanner, ConvergesAsTheGridRefines) {
  const PlannerLimits lim = symmetric(1.0, 0.5);
  std::vector<double> T;
  for (int N : {181, 721, 2881}) {
    const BaseGrid g = gridOf(N);
    const Plan p = planTimeOptimal(signatureOf(fullModel(), g, motionOf(g, Profile::Cosine)), lim);
    ASSERT_EQ(p.status, PlanStatus::Optimal) << p.message;
    T.push_back(p.duration_s);
  }
  EXPECT_LT(std::abs(T[2] - T[1]), 0.5 * std::abs(T[1] - T[0]));
  EXPECT_LT(std::abs(T[2] - T[1]), 2e-3 * T[2]);
}

TEST(ReachabilityPlanner, EndBoundComesFromTheStaticTerms) {
  // Cosine profile: at t = 0, q1' = 0 (so f2 = f4 = 0) and q1'' != 0; the
  // bound on x_0 is the largest x with f1 + f3 x inside the limits.
  const BaseGrid g = gridOf(721);
  const DynamicsSignature sig = signatureOf(fullModel(), g, motionOf(g, Profile::Cosine));
  ASSERT_EQ(sig.f4.col(0).cwiseAbs().maxCoeff(), 0.0);
  const PlannerLimits lim = symmetric(1.0, 0.5);
  double x0 = std::numeric_limits<double>::infinity();
  for (int j = 0; j < 2; ++j) {
    const double f1 = sig.f1(j, 0), f3 = sig.f3(j, 0);
    const double room = f3 > 0 ? lim.u_max(j) - f1 : lim.u_min(j) - f1;
    x0 = std::min(x0, room / f3);
  }
  const Plan p = planTimeOptimal(sig, lim);
  ASSERT_EQ(p.status, PlanStatus::Optimal);
  EXPECT_NEAR(p.lambda(0), 1.0 / std::sqrt(x0), 1e-9);
}

// ---------------------------------------------------- brute force, tiny size

// Exhaustive search over x on a fine level set (DP over all level sequences,
// which visits every sequence's cost implicitly), the planner's
// first-order-hold discretisation written out independently: x linear per
// interval, the limits at both ends and at the middle control point with the
// interval's slope, cost
// 2 dt / (sqrt(x_k) + sqrt(x_{k+1})).
double bruteForceDuration(const DynamicsSignature& s, const PlannerLimits& l, double x_max,
                          int levels) {
  const int N = s.grid.samples, n = s.joints();
  const double dt = s.grid.dt;
  const double w_min = 1.0 / l.lambda_max;
  std::vector<double> ws(static_cast<std::size_t>(levels));
  for (int i = 0; i < levels; ++i) {
    ws[static_cast<std::size_t>(i)] = w_min + (std::sqrt(x_max) - w_min) * i / (levels - 1);
  }
  auto ok = [&](int k, double wa, double wb) {
    const double xa = wa * wa, xb = wb * wb, half = (xb - xa) / (2 * dt);
    for (int j = 0; j < n; ++j) {
      const double u0 = s.f4(j, k) * half + s.f3(j, k) * xa + s.f2(j, k) * wa + s.f1(j, k);
      const double u1 = s.f4(j, k + 1) * half + s.f3(j, k + 1) * xb + s.f2(j, k + 1) * wb + s.f1(j, k + 1);
      const double xm = 0.5 * (xa + xb);
      auto mid = [&](const Eigen::MatrixXd& f) { return 0.5 * (f(j, k) + f(j, k + 1)); };
      // Middle Bernstein control point of f3(tau) x(tau) (planner.hpp).
      const double um = mid(s.f4) * half + 0.5 * (s.f3(j, k) * xb + s.f3(j, k + 1) * xa) +
                        mid(s.f2) * std::sqrt(xm) + mid(s.f1);
      for (double u : {u0, u1, um}) {
        if (u < l.u_min(j) || u > l.u_max(j)) return false;
      }
    }
    return true;
  };
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> cost(static_cast<std::size_t>(levels), 0.0), next(static_cast<std::size_t>(levels));
  for (int k = N - 2; k >= 0; --k) {
    for (int i = 0; i < levels; ++i) {
      const double wa = ws[static_cast<std::size_t>(i)];
      double best = inf;
      for (int i2 = 0; i2 < levels; ++i2) {
        const double wb = ws[static_cast<std::size_t>(i2)];
        const double c = cost[static_cast<std::size_t>(i2)] + 2 * dt / (wa + wb);
        if (c < best && ok(k, wa, wb)) best = c;
      }
      next[static_cast<std::size_t>(i)] = best;
    }
    cost.swap(next);
  }
  return *std::min_element(cost.begin(), cost.end());
}

TEST(ReachabilityPlanner, MatchesExhaustiveSearchOnTinyProblems) {
  for (int variant = 0; variant < 3; ++variant) {
    const BaseGrid g = gridOf(6, 0.5);
    const DynamicsSignature sig =
        signatureOf(fullModel(), g,
                    variant == 0 ? motionOf(g, Profile::Cosine)
                                 : movingThrough(g, kQ0, kDelta * (variant == 1 ? 0.3 : 0.2)));
    PlannerLimits lim = variant == 2 ? symmetric(0.6, 0.4) : symmetric(1.0, 0.5);
    lim.lambda_max = 40.0;
    // The passes solve the first-order-hold problem (x linear per interval)
    // exactly: without bend passes that is the plan.
    PlannerOptions plain;
    plain.bend_passes = 0;
    const Plan p = planTimeOptimal(sig, lim, plain);
    ASSERT_EQ(p.status, PlanStatus::Optimal) << p.message;
    ASSERT_EQ(p.bend.size(), 0);
    ASSERT_EQ(p.skipped_island_stages, 0);
    const double x_max = 1.0 / std::pow(p.lambda.minCoeff(), 2) * 1.5;
    const double coarse = bruteForceDuration(sig, lim, x_max, 300);
    const double fine = bruteForceDuration(sig, lim, x_max, 1200);
    const std::string info = "variant " + std::to_string(variant) + " T=" +
                             std::to_string(p.duration_s) + " coarse " + std::to_string(coarse) +
                             " fine " + std::to_string(fine);
    EXPECT_GE(coarse, fine * (1 - 1e-12)) << info;
    // No discretised sequence beats the planner, and the search approaches
    // it as its levels refine.
    EXPECT_GE(fine, p.duration_s * (1 - 1e-9)) << info;
    EXPECT_LT(fine - p.duration_s, 0.5 * (coarse - p.duration_s) + 1e-9 * p.duration_s) << info;
  }
}

// The same exhaustive search with every kind of limit, written out
// independently of the planner: per-sample current limits (the tighter of
// u_min/u_max and u_*_path, averaged at the middle point), a per-sample box
// on x from lambda_max, lambda_min, lambda_min_samples and x_start/x_end.
// Levels: uniform in sqrt(x) plus the box ends. Returns the optimum, or
// infinity if no level sequence is feasible; `reach` (optional) gets, per
// sample, the lowest and highest level from which the end can be reached.
// With `check` (states x_k) it returns instead the duration of that sequence
// if it meets all these conditions, infinity if not.
double bruteForceGeneral(const DynamicsSignature& s, const PlannerLimits& l, double x_max,
                         int levels, Eigen::MatrixXd* reach = nullptr,
                         const Eigen::VectorXd* check = nullptr) {
  const int N = s.grid.samples, n = s.joints();
  const double dt = s.grid.dt, inf = std::numeric_limits<double>::infinity();
  Eigen::VectorXd lo(N), hi(N);
  Eigen::MatrixXd a(n, N), b(n, N);
  for (int k = 0; k < N; ++k) {
    double cap = l.lambda_min > 0 ? 1.0 / (l.lambda_min * l.lambda_min) : inf;
    if (l.lambda_min_samples.size() > 0) cap = std::min(cap, std::pow(l.lambda_min_samples(k), -2));
    double flo = 1.0 / (l.lambda_max * l.lambda_max);
    if (k == 0) flo = std::max(flo, l.x_start_min), cap = std::min(cap, l.x_start_max);
    if (k == N - 1) flo = std::max(flo, l.x_end_min), cap = std::min(cap, l.x_end_max);
    lo(k) = flo;
    hi(k) = cap;
    for (int j = 0; j < n; ++j) {
      a(j, k) = l.u_min_path.size() > 0 ? std::max(l.u_min(j), l.u_min_path(j, k)) : l.u_min(j);
      b(j, k) = l.u_max_path.size() > 0 ? std::min(l.u_max(j), l.u_max_path(j, k)) : l.u_max(j);
    }
  }
  std::vector<double> ws;
  for (int i = 0; i < levels; ++i) ws.push_back(std::sqrt(lo.minCoeff()) + (std::sqrt(x_max) - std::sqrt(lo.minCoeff())) * i / (levels - 1));
  for (int k = 0; k < N; ++k) {
    for (double v : {lo(k), hi(k)}) {
      if (v > 0 && v <= x_max) ws.push_back(std::sqrt(v));
    }
  }
  std::sort(ws.begin(), ws.end());
  const std::size_t L = ws.size();
  auto inBox = [&](int k, double w) { return w * w >= lo(k) * (1 - 1e-12) && w * w <= hi(k) * (1 + 1e-12); };
  auto ok = [&](int k, double wa, double wb) {
    const double xa = wa * wa, xb = wb * wb, half = (xb - xa) / (2 * dt), xm = 0.5 * (xa + xb);
    for (int j = 0; j < n; ++j) {
      auto mid = [&](const Eigen::MatrixXd& f) { return 0.5 * (f(j, k) + f(j, k + 1)); };
      const double u0 = s.f4(j, k) * half + s.f3(j, k) * xa + s.f2(j, k) * wa + s.f1(j, k);
      const double u1 = s.f4(j, k + 1) * half + s.f3(j, k + 1) * xb + s.f2(j, k + 1) * wb + s.f1(j, k + 1);
      const double um = mid(s.f4) * half + 0.5 * (s.f3(j, k) * xb + s.f3(j, k + 1) * xa) +
                        mid(s.f2) * std::sqrt(xm) + mid(s.f1);
      const double tol = 1e-12;
      if (u0 < a(j, k) - tol || u0 > b(j, k) + tol || u1 < a(j, k + 1) - tol || u1 > b(j, k + 1) + tol ||
          um < mid(a) - tol || um > mid(b) + tol) {
        return false;
      }
    }
    return true;
  };
  if (check != nullptr) {
    double T = 0.0;
    for (int k = 0; k < N; ++k) {
      const double wa = std::sqrt((*check)(k));
      if (!inBox(k, wa)) return inf;
      if (k + 1 == N) break;
      const double wb = std::sqrt((*check)(k + 1));
      if (!ok(k, wa, wb)) return inf;
      T += 2 * dt / (wa + wb);
    }
    return T;
  }
  std::vector<double> cost(L), next(L);
  for (std::size_t i = 0; i < L; ++i) cost[i] = inBox(N - 1, ws[i]) ? 0.0 : inf;
  if (reach != nullptr) reach->resize(2, N);
  auto record = [&](int k) {
    if (reach == nullptr) return;
    (*reach)(0, k) = inf;
    (*reach)(1, k) = -inf;
    for (std::size_t i = 0; i < L; ++i) {
      if (cost[i] < inf) {
        (*reach)(0, k) = std::min((*reach)(0, k), ws[i] * ws[i]);
        (*reach)(1, k) = std::max((*reach)(1, k), ws[i] * ws[i]);
      }
    }
  };
  record(N - 1);
  for (int k = N - 2; k >= 0; --k) {
    for (std::size_t i = 0; i < L; ++i) {
      double best = inf;
      if (inBox(k, ws[i])) {
        for (std::size_t i2 = 0; i2 < L; ++i2) {
          const double c = cost[i2] + 2 * dt / (ws[i] + ws[i2]);
          if (c < best && ok(k, ws[i], ws[i2])) best = c;
        }
      }
      next[i] = best;
    }
    cost.swap(next);
    record(k);
  }
  return *std::min_element(cost.begin(), cost.end());
}

// Every limit of PlannerLimits on a tiny problem: the planner's optimum is
// the exhaustive search's as its levels refine, and its plan meets that limit.
TEST(ReachabilityPlanner, EveryLimitMatchesExhaustiveSearch) {
  const BaseGrid g = gridOf(6, 0.5);
  const DynamicsSignature sig = signatureOf(fullModel(), g, movingThrough(g, kQ0, kDelta * 0.3));
  PlannerLimits base = symmetric(1.0, 0.5);
  base.lambda_max = 40.0;
  const Plan free = planTimeOptimal(sig, base);
  ASSERT_EQ(free.status, PlanStatus::Optimal) << free.message;
  const double x_free_max = 1.0 / std::pow(free.lambda.minCoeff(), 2);
  std::vector<std::pair<std::string, PlannerLimits>> cases;
  {
    PlannerLimits l = base;  // asymmetric: braking current scarcer than driving
    l.u_min = Eigen::Vector2d(-0.45, -0.2);
    l.u_max = Eigen::Vector2d(1.2, 0.6);
    cases.emplace_back("asymmetric", l);
  }
  {
    PlannerLimits l = base;  // per-sample limits, tighter in the middle of the path
    l.u_max_path.resize(2, g.samples);
    l.u_min_path.resize(2, g.samples);
    for (int k = 0; k < g.samples; ++k) {
      const double d = 1.0 - 0.4 * std::sin(M_PI * k / (g.samples - 1));
      l.u_max_path.col(k) = Eigen::Vector2d(0.9 * d, 0.6 * d);
      l.u_min_path.col(k) = Eigen::Vector2d(-0.8 * d, -0.45);
    }
    cases.emplace_back("per-sample", l);
  }
  {
    PlannerLimits l = base;  // a motion that continues another and is continued
    l.x_start_min = l.x_start_max = 0.3 * x_free_max;
    l.x_end_min = 0.1 * x_free_max;
    l.x_end_max = 0.2 * x_free_max;
    cases.emplace_back("x_start/x_end", l);
  }
  {
    PlannerLimits l = base;  // a speed cap, constant and per sample
    l.lambda_min = 1.0 / std::sqrt(0.6 * x_free_max);
    l.lambda_min_samples = Eigen::VectorXd::Constant(g.samples, 0.5 * l.lambda_min);
    l.lambda_min_samples(3) = 1.0 / std::sqrt(0.25 * x_free_max);
    cases.emplace_back("lambda_min", l);
  }
  PlannerOptions plain;  // the passes' own problem (x linear per interval)
  plain.bend_passes = 0;
  for (const auto& [name, lim] : cases) {
    const Plan p = planTimeOptimal(sig, lim, plain);
    ASSERT_EQ(p.status, PlanStatus::Optimal) << name << ": " << p.message;
    EXPECT_GT(p.duration_s, free.duration_s * (1 + 1e-3)) << name << ": the limit must bind";
    const double x_max = 1.5 * x_free_max;
    const double coarse = bruteForceGeneral(sig, lim, x_max, 300);
    const double fine = bruteForceGeneral(sig, lim, x_max, 1200);
    const std::string info = name + " T=" + std::to_string(p.duration_s) + " coarse " +
                             std::to_string(coarse) + " fine " + std::to_string(fine);
    // The plan meets the conditions written out here (so its T is a feasible
    // duration), no level sequence beats it, and the search approaches it.
    const Eigen::VectorXd x = p.lambda.array().square().inverse().matrix();
    EXPECT_NEAR(bruteForceGeneral(sig, lim, x_max, 2, nullptr, &x), p.duration_s, 1e-12) << info;
    EXPECT_GE(fine, p.duration_s * (1 - 1e-9)) << info;
    EXPECT_LT(fine - p.duration_s, 0.75 * (coarse - p.duration_s) + 1e-9 * p.duration_s) << info;
    EXPECT_LT(fine - p.duration_s, 5e-3 * p.duration_s) << info;
    // dt = 0.1 s here: the sqrt(x) term's O(dt^2) curvature is what is left.
    EXPECT_LE(p.worst_excess_fine.maxCoeff(), 1e-4) << info;
    for (int k = 0; k < g.samples; ++k) {
      const double xk = 1.0 / (p.lambda(k) * p.lambda(k));
      if (lim.lambda_min > 0) { EXPECT_GE(p.lambda(k), lim.lambda_min * (1 - 1e-9)) << info; }
      if (lim.lambda_min_samples.size() > 0) { EXPECT_GE(p.lambda(k), lim.lambda_min_samples(k) * (1 - 1e-9)) << info; }
      if (k == 0) { EXPECT_TRUE(xk >= lim.x_start_min * (1 - 1e-9) && xk <= lim.x_start_max * (1 + 1e-9)) << info; }
      if (k == g.samples - 1) { EXPECT_TRUE(xk >= lim.x_end_min * (1 - 1e-9) && xk <= lim.x_end_max * (1 + 1e-9)) << info; }
      for (int j = 0; j < 2; ++j) {
        EXPECT_LE(p.u(j, k), detail::uMaxAt(lim, j, k) + 1e-9) << info << " sample " << k;
        EXPECT_GE(p.u(j, k), detail::uMinAt(lim, j, k) - 1e-9) << info << " sample " << k;
      }
    }
  }
}

// The first plan's passes one by one: prepare, sampleBoxes, controllableSets,
// greedyForward (setLower / setUpper keep controllableSets' sets).
void runFirstPasses(ReachabilityPlanner& planner, const DynamicsSignature& sig, const PlannerLimits& lim, Plan& plan) {
  planner.prepare(sig);
  ASSERT_TRUE(planner.sampleBoxes(sig, lim, plan));
  ASSERT_TRUE(planner.controllableSets(sig, lim, plan)) << plan.message;
  planner.greedyForward(sig, lim, plan);
}

// The passes one by one (planner.hpp) on a tiny problem with limits of every
// kind: sampleBoxes gives the per-sample box written out by hand,
// controllableSets gives K_k whose ends are the lowest / highest x_k from which
// the exhaustive search reaches the end, greedyForward's states stay in K_k and
// give the exhaustive optimum.
TEST(ReachabilityPlanner, EachPassMatchesItsReference) {
  const BaseGrid g = gridOf(6, 0.5);
  const DynamicsSignature sig = signatureOf(fullModel(), g, movingThrough(g, kQ0, kDelta * 0.3));
  PlannerLimits lim = symmetric(1.0, 0.5);
  lim.u_min = Eigen::Vector2d(-0.7, -0.4);
  lim.lambda_max = 40.0;
  lim.lambda_min = 0.25;
  lim.x_end_max = 4.0;
  ReachabilityPlanner planner;
  Plan plan;
  ASSERT_NO_FATAL_FAILURE(runFirstPasses(planner, sig, lim, plan));
  const Eigen::VectorXd lo = planner.setLower(), hi = planner.setUpper();
  const Eigen::VectorXd x = planner.states();
  // The last set is the box: x in [1/lambda_max^2, min(1/lambda_min^2, x_end_max)].
  EXPECT_DOUBLE_EQ(lo(g.samples - 1), 1.0 / (40.0 * 40.0));
  EXPECT_DOUBLE_EQ(hi(g.samples - 1), 4.0);
  Eigen::MatrixXd reach;
  const int levels = 1500;
  const double x_max = 1.0 / (0.25 * 0.25);
  const double T_brute = bruteForceGeneral(sig, lim, x_max, levels, &reach);
  const double step = 2.0 * std::sqrt(x_max) * (std::sqrt(x_max) / (levels - 1));  // in x, at the top
  for (int k = 0; k < g.samples; ++k) {
    EXPECT_LE(hi(k), 1.0 / (0.25 * 0.25) * (1 + 1e-12)) << "sample " << k;
    EXPECT_NEAR(lo(k), reach(0, k), step) << "sample " << k;
    EXPECT_NEAR(hi(k), reach(1, k), step) << "sample " << k;
    EXPECT_GE(x(k), lo(k) * (1 - 1e-12)) << "sample " << k;
    EXPECT_LE(x(k), hi(k) * (1 + 1e-12)) << "sample " << k;
  }
  const double T = detail::exactDuration(x, g.dt);
  EXPECT_NEAR(bruteForceGeneral(sig, lim, x_max, 2, nullptr, &x), T, 1e-12);
  const double T_coarse = bruteForceGeneral(sig, lim, x_max, levels / 4);
  EXPECT_GE(T_brute, T * (1 - 1e-9));
  EXPECT_LT(T_brute - T, 0.75 * (T_coarse - T)) << T << " " << T_brute << " " << T_coarse;
  EXPECT_LT(T_brute, T * (1 + 1e-2));
}

// chooseState's search (detail::minimizeKinked) against a dense brute-force
// grid: a kink between curved sides, a smooth minimum, a minimum at the
// range's end, an infeasible (+inf) part and a second, deeper basin that
// the scan sees. The same search where f returns only a lower bound above
// the cutoff (as chooseState's cost may) finds the same point.
// The look-ahead's choice of x_0 (greedyForward at a singular first stage)
// against brute force: on the benchmark's quintic move at N = 100 (rest ends
// with zero acceleration, a deeper basin far below the top of K_0) its cost,
// the first two intervals with the greedy continuation, is within 1e-9 of the
// least of 4000 states spread over K_0 in sqrt(x). With a 12-point scan at
// that stage the search stayed in the shallower basin (T 2.8e-4 higher).
TEST(ReachabilityPlanner, FirstStateLookAheadFindsTheDeepestBasin) {
  const test::PlanningProblem problem = test::quinticPlanningProblem(100);
  const DynamicsSignature& sig = problem.signature;
  const PlannerLimits& lim = problem.limits;
  ReachabilityPlanner planner;
  Plan plan;
  ASSERT_NO_FATAL_FAILURE(runFirstPasses(planner, sig, lim, plan));
  ASSERT_TRUE(detail::singularStage(sig, 0));
  const Eigen::VectorXd lo = planner.setLower(), hi = planner.setUpper();
  const double dt = sig.grid.dt;
  detail::StageWorkspace ws;
  ws.reserve(sig.joints());
  auto cost = [&](double v) {
    double y1 = 0.0, y2 = 0.0;
    if (!detail::reachHighest(sig, lim, 0, v, lo(1), hi(1), ws, y1)) return std::numeric_limits<double>::infinity();
    if (!detail::reachHighest(sig, lim, 1, y1, lo(2), hi(2), ws, y2)) return std::numeric_limits<double>::infinity();
    return 2.0 * dt / (std::sqrt(v) + std::sqrt(y1)) + 2.0 * dt / (std::sqrt(y1) + std::sqrt(y2));
  };
  double brute = std::numeric_limits<double>::infinity(), at = 0.0;
  for (int m = 0; m <= 4000; ++m) {
    const double w = std::sqrt(lo(0)) + (std::sqrt(hi(0)) - std::sqrt(lo(0))) * m / 4000.0;
    if (cost(w * w) < brute) {
      brute = cost(w * w);
      at = w * w;
    }
  }
  const double x0 = planner.states()(0);
  EXPECT_LT(x0, hi(0) * 0.99) << "the basin is below the top of K_0";
  EXPECT_LE(cost(x0), brute * (1.0 + 1e-9)) << "chosen x_0 " << x0 << ", brute force " << at;
}

// x_0 after the look-ahead (raiseFirstState) on the paper path at N = 100,
// whose first three stages are singular: stage 1's own look-ahead keeps x_1
// below its highest, so x_0 has room the look-ahead's cost did not see. It
// rises to the highest state of K_0 that still meets x_1 (a dense scan of
// the interval's margin finds none higher), nothing after it moves, and the
// plan's T is within 2e-5 of the best plan with x_0 fixed anywhere in K_0
// (a 240-point scan: it was 7.4e-4 above before the raise). On the quintic
// move x_0 binds interval 0 already and stays.
TEST(ReachabilityPlanner, FirstStateRisesToTheHighestThatMeetsTheNextState) {
  const test::PlanningProblem p = test::paperPlanningProblem(PaperPath().duration() / 99);
  const DynamicsSignature& sig = p.signature;
  ReachabilityPlanner planner;
  Plan plan;
  ASSERT_NO_FATAL_FAILURE(runFirstPasses(planner, sig, p.limits, plan));
  const Eigen::VectorXd before = planner.states();
  const double top = planner.setUpper()(0);
  ASSERT_TRUE(planner.raiseFirstState(sig, p.limits));
  const Eigen::VectorXd after = planner.states();
  const double x0 = after(0);
  EXPECT_GT(x0, 2.0 * before(0));
  EXPECT_LE(x0, top);
  for (int k = 1; k < after.size(); ++k) ASSERT_EQ(after(k), before(k)) << k;
  EXPECT_GE(detail::intervalMargin(sig, p.limits, 0, x0, after(1)), -1e-12);
  for (int m = 1; m <= 2000; ++m) {
    const double s = x0 + (top - x0) * m / 2000.0;
    if (s > x0 * (1.0 + 1e-9)) {
      ASSERT_LT(detail::intervalMargin(sig, p.limits, 0, s, after(1)), 0.0) << s;
    }
  }
  PlannerOptions plain;
  plain.bend_passes = 0;
  const Plan raised = planTimeOptimal(sig, p.limits, plain);
  ASSERT_EQ(raised.status, PlanStatus::Optimal);
  double best = std::numeric_limits<double>::infinity();
  for (int m = 0; m <= 240; ++m) {
    PlannerLimits fixed = p.limits;
    fixed.x_start_min = fixed.x_start_max = top * (0.2 + 0.8 * m / 240.0);
    const Plan q = planTimeOptimal(sig, fixed, plain);
    if (q.status == PlanStatus::Optimal) best = std::min(best, q.duration_s);
  }
  EXPECT_LE(raised.duration_s, best * (1.0 + 2e-5)) << raised.duration_s << " " << best;

  const test::PlanningProblem q = test::quinticPlanningProblem(100);
  ReachabilityPlanner quintic;
  Plan quintic_plan;
  ASSERT_NO_FATAL_FAILURE(runFirstPasses(quintic, q.signature, q.limits, quintic_plan));
  EXPECT_FALSE(quintic.raiseFirstState(q.signature, q.limits));
}

TEST(ReachabilityPlanner, LookAheadSearchMatchesBruteForce) {
  const double kink = 0.3137, vertex = 0.61;
  auto v_shape = [&](double w) {
    const double d = w - kink;
    return std::max(1.0 - 2.0 * d + 0.3 * d * d, 1.0 + 0.5 * d + 0.8 * d * d);
  };
  auto smooth = [&](double w) {
    const double d = w - vertex;
    return 1.0 + d * d + 0.4 * d * d * d;
  };
  auto rising = [](double w) { return 2.0 + w + 0.2 * w * w; };
  auto partly_infeasible = [&](double w) {
    return w < 0.25 ? std::numeric_limits<double>::infinity() : v_shape(w);
  };
  auto two_basins = [&](double w) {
    return std::min(v_shape(w), 0.9 + 3.0 * std::abs(w - 0.83) + (w - 0.83) * (w - 0.83));
  };
  struct Case {
    const char* name;
    std::function<double(double)> f;
    double lo, hi;
  };
  const Case cases[] = {{"kink", v_shape, 0.0, 1.0},
                        {"smooth", smooth, 0.0, 1.0},
                        {"end", rising, 0.2, 1.0},
                        {"infeasible part", partly_infeasible, 0.0, 1.0},
                        {"two basins", two_basins, 0.0, 1.0}};
  for (const Case& c : cases) {
    double brute = std::numeric_limits<double>::infinity(), at = 0.0;
    for (int m = 0; m <= 200000; ++m) {
      const double w = c.lo + (c.hi - c.lo) * m / 200000.0;
      if (c.f(w) < brute) {
        brute = c.f(w);
        at = w;
      }
    }
    int calls = 0, bounds = 0;
    auto exact = [&](double w, double, bool& is_exact) {
      ++calls;
      is_exact = true;
      return c.f(w);
    };
    // Above the cutoff: halfway between it and f (a lower bound of f).
    auto bounded = [&](double w, double cutoff, bool& is_exact) {
      const double v = c.f(w);
      is_exact = !(v > cutoff) || std::isinf(v);
      bounds += is_exact ? 0 : 1;
      return is_exact ? v : 0.5 * (cutoff + v);
    };
    double f_best = 0.0, f_bounded = 0.0;
    int evals = 0;
    const double w = detail::minimizeKinked(exact, c.lo, c.hi, c.f(c.hi), 12, 1e-7, 1e-9, f_best, &evals);
    std::ostringstream info;
    info << c.name << ": w - w_grid " << w - at << ", f - f_grid " << f_best - brute << ", " << evals
         << " evaluations";
    EXPECT_EQ(evals, calls) << info.str();
    EXPECT_EQ(f_best, c.f(w)) << info.str();
    // As good as the grid up to the stopping rule (bracket 1e-7 wide, slopes
    // <= 2), and no better than the grid's own resolution allows.
    EXPECT_LE(f_best, brute + 2e-7) << info.str();
    EXPECT_GE(f_best, brute - 2.0 * 5e-6) << info.str();
    EXPECT_NEAR(w, at, 1e-4) << info.str();
    EXPECT_LE(evals, 30) << info.str();
    EXPECT_EQ(detail::minimizeKinked(bounded, c.lo, c.hi, c.f(c.hi), 12, 1e-7, 1e-9, f_bounded), w) << info.str();
    EXPECT_EQ(f_bounded, f_best) << info.str();
    if (std::string(c.name) != "end") {
      EXPECT_GT(bounds, 0) << info.str();
    }
  }
}

// ------------------------------------------------ per-sample limits from a table

TEST(CurrentLimitTable, ParsesSamplesAndRefusesBadTables) {
  const CurrentLimitTable t = parseCurrentLimitTable(
      "# from a thermal model\nt_s,u_max_0,u_max_1,u_min_0,u_min_1\n0, 1.0, 0.5, -1.0, -0.5\n\n1.0,0.6,0.5,-0.8,-0.1\n",
      2, "limits.csv");
  ASSERT_EQ(t.t_s.size(), 2);
  ASSERT_EQ(t.u_min.cols(), 2);
  BaseGrid g;
  g.samples = 5;
  g.dt = 0.25;
  Eigen::MatrixXd lo, hi;
  sampleCurrentLimits(t, g, lo, hi);
  ASSERT_EQ(hi.cols(), 5);
  EXPECT_DOUBLE_EQ(hi(0, 2), 0.8);  // linear in t between rows
  EXPECT_DOUBLE_EQ(lo(1, 3), -0.5 + 0.75 * 0.4);
  EXPECT_DOUBLE_EQ(hi(0, 4), 0.6);
  // Upper limits only: no lower per-sample limits.
  const CurrentLimitTable up = parseCurrentLimitTable("t_s,u_max_0\n-0.1,1\n2,0.5\n", 1, "up.csv");
  sampleCurrentLimits(up, g, lo, hi);
  EXPECT_EQ(lo.size(), 0);
  EXPECT_NEAR(hi(0, 4), 1.0 - 0.5 * 1.1 / 2.1, 1e-12);
  auto message = [](const std::string& text) {
    try {
      const CurrentLimitTable bad = parseCurrentLimitTable(text, 2, "bad.csv");
      BaseGrid h;
      h.samples = 3;
      h.dt = 0.5;
      Eigen::MatrixXd a, b;
      sampleCurrentLimits(bad, h, a, b);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message("t,u_max_0,u_max_1\n0,1,1\n1,1,1\n").find("bad.csv, line 1: header 't,u_max_0,u_max_1'"),
            std::string::npos);
  EXPECT_NE(message("t_s,u_max_0,u_max_1\n0,1,1\n1,1\n").find("line 3: 2 values, expected 3"), std::string::npos);
  EXPECT_NE(message("t_s,u_max_0,u_max_1\n0,1,1\n1,nan,1\n").find("line 3: column 2 is 'nan'"), std::string::npos);
  EXPECT_NE(message("t_s,u_max_0,u_max_1\n0,1,1\n0,1,1\n").find("line 3: t_s must increase"), std::string::npos);
  EXPECT_NE(message("t_s,u_max_0,u_max_1,u_min_0,u_min_1\n0,1,1,-1,1\n").find("line 2: joint 1 needs u_min_1 < u_max_1"),
            std::string::npos);
  EXPECT_NE(message("t_s,u_max_0,u_max_1\n0,1,1\n0.9,1,1\n").find("covers t_s in [0, 0.9] s, the base motion [0, 1] s"),
            std::string::npos);
  EXPECT_NE(message("t_s,u_max_0,u_max_1\n0,1,1\n").find("at least two rows"), std::string::npos);
  EXPECT_THROW(readCurrentLimitTable("/nonexistent/limits.csv", 2), std::runtime_error);
  // The sampled table is what the planner imposes (tighter of both).
  const BaseGrid pg = gridOf(241);
  const DynamicsSignature sig = signatureOf(fullModel(), pg, motionOf(pg, Profile::Cosine));
  PlannerLimits lim = symmetric(1.0, 0.5);
  sampleCurrentLimits(parseCurrentLimitTable("t_s,u_max_0,u_max_1\n0,1.0,0.5\n0.9,0.7,0.5\n1.8,1.0,0.5\n", 2, "dip.csv"),
                      pg, lim.u_min_path, lim.u_max_path);
  const Plan p = planTimeOptimal(sig, lim);
  ASSERT_EQ(p.status, PlanStatus::Optimal) << p.message;
  EXPECT_GT(p.duration_s, planTimeOptimal(sig, symmetric(1.0, 0.5)).duration_s);
  for (int k = 0; k < pg.samples; ++k) EXPECT_LE(p.u(0, k), lim.u_max_path(0, k) + 1e-9) << k;
  EXPECT_LE(p.worst_excess_fine.maxCoeff(), 1e-4);
}

// ----------------------------------------------------------- grid reference

TEST(GridReference, ConvergesToTheFastSolverWithItsLambdaStep) {
  // A path that moves through (no rest point), so lambda' stays bounded and
  // the first-order grid step converges; compare at refined d lambda.
  const BaseGrid g = gridOf(91);
  const DynamicsSignature sig = signatureOf(fullModel(), g, movingThrough(g, kQ0, kDelta));
  PlannerOptions plain;  // the first-order hold without bend passes
  plain.bend_passes = 0;
  for (const PlannerLimits& lim : {symmetric(1.0, 0.5), symmetric(0.8, 0.8), symmetric(1.5, 0.35)}) {
    const Plan fast = planTimeOptimal(sig, lim, plain);
    ASSERT_EQ(fast.status, PlanStatus::Optimal) << fast.message;
    std::vector<double> T;
    for (double dl : {0.002, 0.001, 0.0005, 0.00025}) {
      GridSearchOptions o;
      o.dlambda = dl;
      o.dt = g.dt;
      o.lambda_search_max = 2.0;
      const Plan ref = planGridReference(sig, lim, o);
      ASSERT_EQ(ref.status, PlanStatus::Optimal) << ref.message;
      EXPECT_FALSE(ref.slow_bound_active);
      EXPECT_GE(ref.worst_margin, -1e-9);
      T.push_back(ref.duration_s);
    }
    // It converges with d lambda (first order or faster) ...
    for (std::size_t i = 2; i < T.size(); ++i) {
      EXPECT_LT(std::abs(T[i] - T[i - 1]), 0.75 * std::abs(T[i - 1] - T[i - 2]) + 1e-12);
    }
    // ... to the optimum of its own problem (forward-difference lambda',
    // limits at the samples only, trapezoid duration, dt = 0.02 s here),
    // which differs from the first-order hold's by a few per cent at this
    // coarse step: a plausibility reference.
    EXPECT_LT(std::abs(T.back() - fast.duration_s), 0.08 * fast.duration_s) << "fast " << fast.duration_s;
  }
}

TEST(GridReference, IsInfeasibleBetweenItsSamples) {
  // The paper's grid search imposes (11) only at its samples with a
  // forward-difference lambda'; on the first-order-hold model of each
  // interval (x linear, its own slope, 8x check grid) its plan leaves the
  // limits, the fast solver's does not.
  const BaseGrid g = gridOf(361);
  const DynamicsSignature sig = signatureOf(fullModel(), g, motionOf(g, Profile::Cosine));
  const PlannerLimits lim = symmetric(1.0, 0.5);
  GridSearchOptions o;
  o.dt = 0.0;
  o.validation_refinement = 8;
  const Plan ref = planGridReference(sig, lim, o);
  ASSERT_EQ(ref.status, PlanStatus::Optimal) << ref.message;
  EXPECT_GE(ref.worst_margin, -1e-9);
  EXPECT_LT(ref.worst_margin_fine, -0.05) << ref.message;
  EXPECT_GT(ref.worst_excess_fine.maxCoeff(), 0.05);
  const Plan fast = planTimeOptimal(sig, lim);
  ASSERT_EQ(fast.status, PlanStatus::Optimal);
  EXPECT_LE(fast.worst_excess_fine.maxCoeff(), 1e-4) << fast.message;
}

// ------------------------------------------------------------- infeasibility

TEST(Planner, InfeasibleLimitsReportJointAndTime) {
  const BaseGrid g = gridOf(361);
  DynamicsSignature sig = signatureOf(fullModel(), g, motionOf(g, Profile::Cosine));
  // Joint 1 holds still (f2 = f3 = f4 = 0) under a static load that exceeds
  // its limit between t = 0.8 s and 1.0 s: no lambda helps there.
  for (int k = 0; k < g.samples; ++k) {
    const double t = g.time(k);
    sig.f1(1, k) = (t > 0.8 && t < 1.0) ? 0.7 : 0.2;
    sig.f2(1, k) = sig.f3(1, k) = sig.f4(1, k) = 0.0;
  }
  const PlannerLimits lim = symmetric(1.0, 0.5);
  for (int solver = 0; solver < 2; ++solver) {
    GridSearchOptions o;
    o.dt = 0.0;
    const Plan p = solver == 0 ? planTimeOptimal(sig, lim) : planGridReference(sig, lim, o);
    ASSERT_EQ(p.status, PlanStatus::Infeasible) << p.message;
    EXPECT_EQ(p.infeasible_joint, 1) << p.message;
    EXPECT_GT(p.infeasible_time_s, 0.8);
    EXPECT_LT(p.infeasible_time_s, 1.0);
    EXPECT_NE(p.message.find("joint 1"), std::string::npos) << p.message;
    EXPECT_TRUE(std::isnan(p.duration_s));
  }
  // A limit joint 0 cannot meet at any speed: gravity alone exceeds it.
  const DynamicsSignature sig2 = signatureOf(fullModel(), g, motionOf(g, Profile::Cosine));
  PlannerLimits tight = symmetric(1.0, 0.5);
  tight.u_max(0) = 0.1;
  const Plan p = planTimeOptimal(sig2, tight);
  ASSERT_EQ(p.status, PlanStatus::Infeasible);
  EXPECT_EQ(p.infeasible_joint, 0) << p.message;
}

// ------------------------------------------------------------ velocity limit

TEST(ReachabilityPlanner, VelocityLimitRaisesTimeAndIsRespected) {
  const BaseGrid g = gridOf(721);
  const JointMotion mo = motionOf(g, Profile::Cosine);
  const DynamicsSignature sig = signatureOf(fullModel(), g, mo);
  PlannerLimits lim = symmetric(1.0, 0.5);
  const Plan free = planTimeOptimal(sig, lim);
  ASSERT_EQ(free.status, PlanStatus::Optimal);
  EXPECT_FALSE(free.speed_bound_active);
  Eigen::Vector2d vpeak = Eigen::Vector2d::Zero();
  for (int k = 0; k < g.samples; ++k) {
    vpeak = vpeak.cwiseMax(mo.qd.col(k).cwiseAbs() / free.lambda(k));
  }
  lim.joint_velocity_max = 0.6 * vpeak;
  lim.base_joint_velocity = mo.qd;
  const Plan capped = planTimeOptimal(sig, lim);
  ASSERT_EQ(capped.status, PlanStatus::Optimal) << capped.message;
  EXPECT_TRUE(capped.speed_bound_active);
  EXPECT_GT(capped.speed_bound_samples, 10);
  EXPECT_GT(capped.duration_s, free.duration_s * 1.05);
  for (int k = 0; k < g.samples; ++k) {
    for (int j = 0; j < 2; ++j) {
      EXPECT_LE(std::abs(mo.qd(j, k)) / capped.lambda(k), (*lim.joint_velocity_max)(j) * (1 + 1e-9));
    }
  }
  EXPECT_GE(capped.worst_margin, -1e-9);
  // lambda_min is an explicit speed cap too.
  PlannerLimits lm = symmetric(1.0, 0.5);
  lm.lambda_min = 1.2 * free.lambda.minCoeff();
  const Plan lp = planTimeOptimal(sig, lm);
  ASSERT_EQ(lp.status, PlanStatus::Optimal);
  EXPECT_TRUE(lp.speed_bound_active);
  EXPECT_GE(lp.lambda.minCoeff(), lm.lambda_min * (1 - 1e-9));
}

// ------------------------------------------------------------------ scaling

TEST(ReachabilityPlanner, PureInertiaScalesWithSqrtOfLimit) {
  TwoLinkModel inertia;  // no gravity, no friction, no drag: f1 = f2 = 0
  const BaseGrid g = gridOf(721);
  const DynamicsSignature sig = signatureOf(inertia, g, motionOf(g, Profile::Cosine));
  ASSERT_EQ(sig.f1.cwiseAbs().maxCoeff(), 0.0);
  ASSERT_EQ(sig.f2.cwiseAbs().maxCoeff(), 0.0);
  const Plan a = planTimeOptimal(sig, symmetric(0.3, 0.2));
  const Plan b = planTimeOptimal(sig, symmetric(1.2, 0.8));
  ASSERT_EQ(a.status, PlanStatus::Optimal);
  ASSERT_EQ(b.status, PlanStatus::Optimal);
  EXPECT_NEAR(b.duration_s / a.duration_s, 0.5, 1e-9);
}

// 1 joint, u = m q'' (f3 = m q1'', f4 = m q1'), a rest-to-rest move over D.
DynamicsSignature doubleIntegrator(const BaseGrid& g, double m, double D, Profile prof) {
  const JointMotion mo = restToRest(g, Eigen::Vector2d(0, 0), Eigen::Vector2d(D, 0), prof);
  DynamicsSignature sig;
  sig.grid = g;
  sig.f1 = Eigen::MatrixXd::Zero(1, g.samples);
  sig.f2 = Eigen::MatrixXd::Zero(1, g.samples);
  sig.f3 = m * mo.qdd.topRows(1);
  sig.f4 = m * mo.qd.topRows(1);
  return sig;
}

PlannerLimits oneJointLimits(double U) {
  PlannerLimits lim;
  lim.u_min = Eigen::VectorXd::Constant(1, -U);
  lim.u_max = Eigen::VectorXd::Constant(1, U);
  return lim;
}

TEST(ReachabilityPlanner, DoubleIntegratorReachesTheBangBangMinimumTime) {
  // 1 joint, u = m q'' (f3 = m q1'', f4 = m q1'), |u| <= U, distance D:
  // the minimum time is 2 sqrt(m D / U), whatever the base timing.
  const double m = 0.8, D = 1.3, U = 0.5;
  for (Profile prof : {Profile::Quintic, Profile::Cosine}) {
    const DynamicsSignature sig = doubleIntegrator(gridOf(2001), m, D, prof);
    const PlannerLimits lim = oneJointLimits(U);
    const Plan p = planTimeOptimal(sig, lim);
    ASSERT_EQ(p.status, PlanStatus::Optimal) << p.message;
    EXPECT_NEAR(p.duration_s, 2 * std::sqrt(m * D / U), 0.01 * 2 * std::sqrt(m * D / U))
        << p.message;
  }
}

// ------------------------------------------------- noisy (learned) signature

TEST(ReachabilityPlanner, NoisySignatureGivesSmoothNearOptimalPlan) {
  // A learned signature carries noise, which makes f4 change sign near the
  // rest points; the plan must stay feasible, free of isolated slow spikes,
  // and close to the clean optimum.
  for (int N : {181, 721}) {
    const BaseGrid g = gridOf(N);
    const DynamicsSignature clean = signatureOf(fullModel(), g, motionOf(g, Profile::Cosine));
    const PlannerLimits lim = symmetric(1.0, 0.5);
    const Plan ref = planTimeOptimal(clean, lim);
    ASSERT_EQ(ref.status, PlanStatus::Optimal);
    for (double amp : {1e-4, 1e-3, 1e-2}) {
      DynamicsSignature sig = clean;
      std::mt19937 rng(7);
      std::normal_distribution<double> noise(0.0, amp);
      for (Eigen::MatrixXd* f : {&sig.f1, &sig.f2, &sig.f3, &sig.f4}) {
        for (int k = 0; k < N; ++k) {
          for (int j = 0; j < 2; ++j) (*f)(j, k) += noise(rng);
        }
      }
      const Plan p = planTimeOptimal(sig, lim);
      ASSERT_EQ(p.status, PlanStatus::Optimal) << p.message;
      EXPECT_GE(p.worst_margin, -1e-9);
      EXPECT_NEAR(p.duration_s, ref.duration_s, 0.03 * ref.duration_s)
          << "N " << N << " noise " << amp << ": " << p.message;
      // No isolated slow spike away from the rest points (known limitation:
      // one may remain within the first/last few samples, bounded by
      // lambda_max; the duration check above bounds its cost).
      const int edge = 3 + N / 50;
      for (int k = edge; k + edge < N; ++k) {
        EXPECT_LE(p.lambda(k), 2.0 * std::max(p.lambda(k - 1), p.lambda(k + 1)))
            << "spike at sample " << k << ", N " << N << " noise " << amp;
      }
      EXPECT_LE(p.lambda.maxCoeff(), lim.lambda_max * (1 + 1e-12));
    }
  }
}

// ------------------------------------------------- feasible between samples

TEST(ReachabilityPlanner, FirstOrderHoldIsFeasibleBetweenSamples) {
  // Cosine timing (the base path accelerates from rest) and quintic timing
  // (zero acceleration at the rest ends, where x grows without bound and
  // f3 -> 0, so the bend of f3 x inside an interval is O(1)): feasible on the
  // 8x check grid to 1e-4 everywhere, ends included (the middle condition is
  // the Bernstein control point of the bend, planner.hpp).
  const PlannerLimits lim = symmetric(1.0, 0.5);
  for (int N : {241, 721}) {
    for (Profile prof : {Profile::Cosine, Profile::Quintic}) {
      const BaseGrid g = gridOf(N);
      const DynamicsSignature sig = signatureOf(fullModel(), g, motionOf(g, prof));
      const Plan p = planTimeOptimal(sig, lim);
      ASSERT_EQ(p.status, PlanStatus::Optimal) << p.message;
      ASSERT_EQ(p.worst_excess_fine.size(), 2);
      // Independent re-check on an 8x finer grid (f and x linear per interval).
      Eigen::Vector2d excess = Eigen::Vector2d::Zero();
      double interior = 0.0;
      for (int k = 0; k + 1 < g.samples; ++k) {
        for (int m = 0; m <= 8; ++m) {
          for (int j = 0; j < 2; ++j) {
            const double u = intervalCurrent(sig, p, j, k, m / 8.0);
            const double e = std::max(u - lim.u_max(j), lim.u_min(j) - u);
            excess(j) = std::max(excess(j), e);
            if (k >= 4 && k + 1 < g.samples - 4) interior = std::max(interior, e);
          }
        }
      }
      const std::string info = "N " + std::to_string(N) + (prof == Profile::Cosine ? " cosine" : " quintic");
      for (int j = 0; j < 2; ++j) {
        EXPECT_NEAR(excess(j), p.worst_excess_fine(j), 1e-9) << info << " joint " << j;
      }
      EXPECT_LE(interior, 1e-4) << info;
      EXPECT_LE(excess.maxCoeff(), 1e-4) << info;
      EXPECT_NEAR(-p.worst_margin_fine, std::max(0.0, excess.maxCoeff()), 1e-9) << info;
      // The old tightening option is accepted and changes nothing.
      PlannerOptions o;
      o.fine_grid_tightening = 30;
      const Plan q = planTimeOptimal(sig, lim, o);
      EXPECT_EQ((q.lambda - p.lambda).cwiseAbs().maxCoeff(), 0.0);
      EXPECT_EQ(q.tightening_iterations, 0);
    }
  }
}

// evaluatePlan's figures against every point of the 8x grid (the planner's
// model of the interval, limits linear in between).
void expectCheckGridFigures(const DynamicsSignature& sig, const PlannerLimits& lim, Plan& p,
                            const std::string& info) {
  evaluatePlan(sig, lim, 8, 1e-3, p);
  const int n = sig.joints();
  Eigen::VectorXd excess = Eigen::VectorXd::Zero(n);
  double worst = std::numeric_limits<double>::infinity();
  for (int k = 0; k < sig.grid.samples; ++k) {
    for (int j = 0; j < n; ++j) {
      const double hi = detail::uMaxAt(lim, j, k), lo = detail::uMinAt(lim, j, k);
      worst = std::min({worst, p.u(j, k) - lo, hi - p.u(j, k)});
      excess(j) = std::max({excess(j), p.u(j, k) - hi, lo - p.u(j, k)});
    }
  }
  for (int k = 0; k + 1 < sig.grid.samples; ++k) {
    for (int m = 0; m <= 8; ++m) {
      const double tau = m / 8.0;
      for (int j = 0; j < n; ++j) {
        const double u = intervalCurrent(sig, p, j, k, tau);
        const double hi = (1 - tau) * detail::uMaxAt(lim, j, k) + tau * detail::uMaxAt(lim, j, k + 1);
        const double lo = (1 - tau) * detail::uMinAt(lim, j, k) + tau * detail::uMinAt(lim, j, k + 1);
        worst = std::min({worst, u - lo, hi - u});
        excess(j) = std::max({excess(j), u - hi, lo - u});
      }
    }
  }
  EXPECT_NEAR(p.worst_margin_fine, worst, 1e-12) << info;
  for (int j = 0; j < n; ++j) EXPECT_NEAR(p.worst_excess_fine(j), excess(j), 1e-12) << info << " joint " << j;
}

// evaluatePlan skips check points that a bound shows cannot change its
// figures: the same figures as every point, for plain and bent plans, with
// wider limits (positive margins), the plan's own and narrower ones (excess),
// constant and per-sample limits; and made-up plans whose current bulges
// inside every interval (f3 x: f3 = 3, 1, 3, ..., x = 1, 3, 1, ...; f2
// sqrt(x)), where the interior points give the figures.
TEST(ReachabilityPlanner, CheckGridFiguresMatchEveryPoint) {
  const BaseGrid g = gridOf(241);
  const DynamicsSignature sig = signatureOf(fullModel(), g, motionOf(g, Profile::Quintic));
  const PlannerLimits base = symmetric(1.0, 0.5);
  for (int passes : {0, 1}) {
    PlannerOptions o;
    o.bend_passes = passes;
    Plan p = planTimeOptimal(sig, base, o);
    ASSERT_EQ(p.status, PlanStatus::Optimal) << p.message;
    for (int variant = 0; variant < 4; ++variant) {
      PlannerLimits lim = base;
      if (variant == 0) lim = symmetric(1.3, 0.65);
      if (variant == 2) lim = symmetric(0.97, 0.49);
      if (variant == 3) {  // a limit that varies along the path
        lim.u_max_path = Eigen::MatrixXd::Constant(2, g.samples, 1.0);
        for (int k = 0; k < g.samples; ++k) lim.u_max_path(0, k) = 0.95 + 0.1 * std::sin(0.05 * k);
      }
      const std::string info = "bend passes " + std::to_string(passes) + ", limits " + std::to_string(variant);
      expectCheckGridFigures(sig, lim, p, info);
      if (variant == 0) {
        EXPECT_GT(p.worst_margin_fine, 0.01) << info;
      }
      if (variant == 2) {
        EXPECT_GT(p.worst_excess_fine.maxCoeff(), 1e-3) << info;
      }
    }
  }
  DynamicsSignature bulge;
  bulge.grid = gridOf(11, 1.0);
  bulge.f1 = Eigen::MatrixXd::Zero(2, 11);
  bulge.f2 = Eigen::MatrixXd::Constant(2, 11, 0.05);
  bulge.f3 = Eigen::MatrixXd::Constant(2, 11, 1.0);
  bulge.f4 = Eigen::MatrixXd::Constant(2, 11, 0.01);
  Eigen::VectorXd x(11);
  for (int k = 0; k < 11; ++k) {
    bulge.f3(0, k) = k % 2 == 0 ? 3.0 : 1.0;
    x(k) = k % 2 == 0 ? 1.0 : 3.0;
  }
  Plan p;
  planFromStates(bulge, x, p);
  for (double u_max : {4.5, 3.8}) {
    // Joint 1 (f3 = 1, u near x) has margins near 0.65 A everywhere: below
    // joint 0's ends, above its interior.
    PlannerLimits lim = symmetric(u_max, 3.8);
    const std::string info = "bulge, u_max " + std::to_string(u_max);
    expectCheckGridFigures(bulge, lim, p, info);
    // The interior gives them: the ends are near 3.2 A, the middle 4.17 A.
    EXPECT_NEAR(p.worst_margin_fine, u_max - 4.171, 0.005) << info;
  }
  // The same with the viscous term: f2 = 2, 0, 2, ... against x = 0.01, 4,
  // 0.01, ... peaks at 1.54 A inside the intervals, ends and samples stay
  // below 0.2 A (f3 = f4 = 0), joint 1 (u = x) has 0.8 A of margin.
  DynamicsSignature viscous = bulge;
  viscous.f3.row(0).setZero();
  viscous.f4.setZero();
  viscous.f2.row(1).setZero();
  for (int k = 0; k < 11; ++k) {
    viscous.f2(0, k) = k % 2 == 0 ? 2.0 : 0.0;
    x(k) = k % 2 == 0 ? 0.01 : 4.0;
  }
  planFromStates(viscous, x, p);
  PlannerLimits lim = symmetric(2.0, 4.8);
  expectCheckGridFigures(viscous, lim, p, "viscous");
  EXPECT_NEAR(p.worst_margin_fine, 2.0 - 1.534, 0.005);
}

TEST(ReachabilityPlanner, SubdivisionSolvesTheInterpolatedProblemAndConvergesFaster) {
  // m knots of x per interval = the planner on the signature (and per-sample
  // limits, speed caps) linearly interpolated to m sub-intervals: the same
  // plan as planning that interpolated problem directly, on its finer grid,
  // feasible on its check grid, and T is O(dt / m) from the converged value.
  const BaseGrid g = gridOf(181);
  const DynamicsSignature sig = signatureOf(fullModel(), g, motionOf(g, Profile::Cosine));
  PlannerLimits lim = symmetric(1.0, 0.5);
  lim.u_max_path = Eigen::MatrixXd::Constant(2, g.samples, 0.9);
  for (int k = 0; k < g.samples; ++k) lim.u_max_path(1, k) = 0.45 + 0.1 * k / (g.samples - 1.0);
  lim.lambda_min_samples = Eigen::VectorXd::Constant(g.samples, 0.2);
  for (int k = 0; k < g.samples; ++k) lim.lambda_min_samples(k) += 0.1 * std::sin(0.05 * k);
  const int m = 4;
  PlannerOptions o;
  o.subdivision = m;
  const Plan p = planTimeOptimal(sig, lim, o);
  ASSERT_EQ(p.status, PlanStatus::Optimal) << p.message;
  ASSERT_EQ(p.grid.samples, (g.samples - 1) * m + 1);
  EXPECT_DOUBLE_EQ(p.grid.dt, g.dt / m);
  // The interpolated problem, built here independently.
  DynamicsSignature fine;
  fine.grid = p.grid;
  PlannerLimits fl = lim;
  auto lerp = [&](const Eigen::MatrixXd& a) {
    Eigen::MatrixXd out(a.rows(), fine.grid.samples);
    for (int i = 0; i < fine.grid.samples; ++i) {
      const int k = std::min(i / m, g.samples - 2);
      const double tau = (i - k * m) / static_cast<double>(m);
      out.col(i) = (1.0 - tau) * a.col(k) + tau * a.col(k + 1);
    }
    return out;
  };
  fine.f1 = lerp(sig.f1);
  fine.f2 = lerp(sig.f2);
  fine.f3 = lerp(sig.f3);
  fine.f4 = lerp(sig.f4);
  fl.u_max_path = lerp(lim.u_max_path);
  fl.lambda_min_samples = lerp(lim.lambda_min_samples.transpose()).row(0).transpose();
  const Plan q = planTimeOptimal(fine, fl);
  ASSERT_EQ(q.status, PlanStatus::Optimal) << q.message;
  EXPECT_LE((p.lambda - q.lambda).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(p.duration_s, q.duration_s, 1e-12);
  EXPECT_LE(p.worst_excess_fine.maxCoeff(), 1e-6);
  for (int i = 0; i < fine.grid.samples; ++i) ASSERT_GE(p.lambda(i), fl.lambda_min_samples(i) * (1.0 - 1e-9));
  // Speed caps on the finer grid (a previous plan's lambda / factor, the
  // refinement rounds' trust region) are taken as they are.
  PlannerLimits trust = lim;
  trust.lambda_min_samples = p.lambda / 1.5;
  const Plan t = planTimeOptimal(sig, trust, o);
  ASSERT_EQ(t.status, PlanStatus::Optimal) << t.message;
  for (int i = 0; i < fine.grid.samples; ++i) ASSERT_GE(t.lambda(i), p.lambda(i) / 1.5 * (1.0 - 1e-9));
  trust.lambda_min_samples = p.lambda.head(fine.grid.samples - 1);
  EXPECT_THROW(planTimeOptimal(sig, trust, o), std::invalid_argument);
  // Convergence without the speed caps (which bind): m = 1, 2, 4 against a
  // converged reference (m = 64), first order in dt / m.
  lim.lambda_min_samples.resize(0);
  std::vector<double> T;
  for (int mm : {1, 2, 4, 64}) {
    o.subdivision = mm;
    const Plan r = planTimeOptimal(sig, lim, o);
    ASSERT_EQ(r.status, PlanStatus::Optimal) << r.message;
    T.push_back(r.duration_s);
  }
  EXPECT_GT(T[0], T[1]);
  EXPECT_GT(T[1], T[2]);
  EXPECT_LT(T[2] - T[3], 0.6 * (T[1] - T[3]));
  o.subdivision = 0;
  EXPECT_THROW(planTimeOptimal(sig, lim, o), std::invalid_argument);
}

TEST(ReachabilityPlanner, BendPassReachesTheConvergedOptimum) {
  // The converged optimum (limit of ever finer grids of the exact signature)
  // by Richardson extrapolation of the plain first-order hold, first order
  // in dt: T_inf = 2 T(2N') - T(N') at N' = 2881, 5761. The bend pass at
  // N = 361 lands within 0.05 % of it, 10x closer than the plain hold (0.08 -
  // 1.3 % above);
  // both plans meet the limits on the 8x check (independently re-evaluated
  // with the bent x here), and the bent plan is faster than the plain one.
  const Eigen::Vector2d q0(-0.4, 0.3), delta(1.6, 1.2);
  PlannerOptions plain;
  plain.bend_passes = 0;
  struct Case {
    const char* name;
    PlannerLimits lim;
    bool through;
  };
  for (const Case& c : {Case{"through 1.0/0.5", symmetric(1.0, 0.5), true},
                        Case{"through 0.8/0.8", symmetric(0.8, 0.8), true},
                        Case{"cosine rest-to-rest", symmetric(1.0, 0.5), false}}) {
    auto sigAt = [&](int N) {
      const BaseGrid g = gridOf(N);
      return signatureOf(fullModel(), g, c.through ? movingThrough(g, q0, delta) : motionOf(g, Profile::Cosine));
    };
    const Plan r1 = planTimeOptimal(sigAt(2881), c.lim, plain), r2 = planTimeOptimal(sigAt(5761), c.lim, plain);
    ASSERT_EQ(r1.status, PlanStatus::Optimal) << r1.message;
    ASSERT_EQ(r2.status, PlanStatus::Optimal) << r2.message;
    const double converged = 2.0 * r2.duration_s - r1.duration_s;
    const DynamicsSignature sig = sigAt(361);
    const Plan p = planTimeOptimal(sig, c.lim), q = planTimeOptimal(sig, c.lim, plain);
    ASSERT_EQ(p.status, PlanStatus::Optimal) << p.message;
    ASSERT_EQ(q.status, PlanStatus::Optimal) << q.message;
    const std::string info = std::string(c.name) + " T " + std::to_string(p.duration_s) + " plain " +
                             std::to_string(q.duration_s) + " converged " + std::to_string(converged);
    EXPECT_LT(std::abs(p.duration_s / converged - 1.0), 5e-4) << info;
    EXPECT_GT(q.duration_s / converged - 1.0, 5e-4) << info;
    EXPECT_LT(std::abs(p.duration_s / converged - 1.0), 0.1 * (q.duration_s / converged - 1.0)) << info;
    EXPECT_LT(p.duration_s, q.duration_s) << info;
    double excess = 0.0;
    for (int k = 0; k + 1 < sig.grid.samples; ++k) {
      for (int m = 0; m <= 8; ++m) {
        for (int j = 0; j < 2; ++j) {
          const double u = intervalCurrent(sig, p, j, k, m / 8.0);
          excess = std::max({excess, u - c.lim.u_max(j), c.lim.u_min(j) - u});
        }
      }
    }
    EXPECT_LE(excess, 1e-4) << info;
    EXPECT_NEAR(excess, p.worst_excess_fine.maxCoeff(), 1e-9) << info;
    EXPECT_NEAR(p.duration_s, modelDuration(p), 1e-10) << info;
  }
}

// The bend pass's passes against brute force (planner.hpp, "Bend
// correction"): bentSets' sets contain controllableSets' and every state in
// them (41 per set, ends included) has a successor in the next set, with its
// interval's bend or without (the best margin over x_{k+1}, maximised by
// golden section: the worst condition is unimodal in x_{k+1}), so the bent
// forward steps can never be stranded; somewhere they are larger (the bends
// buy speed). bentForward's states stay in them and meet every condition
// with the bends it reports, and the duration it sums as it goes is
// exactDuration's of them bit for bit. The windows (stages next to the
// ridden tops) give the plan of all stages rebuilt, to 1e-9 in T.
TEST(ReachabilityPlanner, BendPassSetsKeepASuccessorForEveryState) {
  const Eigen::Vector2d q0(-0.4, 0.3), delta(1.6, 1.2);
  struct Case {
    const char* name;
    bool through;
  };
  for (const Case& c : {Case{"through", true}, Case{"rest to rest", false}}) {
    const BaseGrid g = gridOf(41);
    const DynamicsSignature sig =
        signatureOf(fullModel(), g, c.through ? movingThrough(g, q0, delta) : motionOf(g, Profile::Cosine));
    const PlannerLimits lim = symmetric(1.0, 0.5);
    const int N = g.samples;
    ReachabilityPlanner planner;
    Plan plan;
    ASSERT_NO_FATAL_FAILURE(runFirstPasses(planner, sig, lim, plan));
    const Eigen::VectorXd lo1 = planner.setLower(), hi1 = planner.setUpper();
    const Eigen::VectorXd x1 = planner.states();
    ASSERT_TRUE(planner.estimateBends(sig)) << c.name;
    const Eigen::VectorXd bend = planner.bends();
    planner.bentSets(sig, lim);
    const Eigen::VectorXd lo2 = planner.setLower(), hi2 = planner.setUpper();
    double larger = 0.0;
    for (int k = 0; k < N; ++k) {
      EXPECT_LE(lo2(k), lo1(k)) << c.name << " sample " << k;
      EXPECT_GE(hi2(k), hi1(k)) << c.name << " sample " << k;
      larger = std::max(larger, hi2(k) / hi1(k) - 1.0);
    }
    EXPECT_GT(larger, 1e-3) << c.name;
    auto bestMargin = [&](int k, double s, const detail::IntervalBend& b) {
      auto m = [&](double y) { return detail::intervalMargin(sig, lim, k, s, y, -1, b); };
      double a = lo2(k + 1), z = hi2(k + 1);
      double best = std::max(m(a), m(z));
      const double r = 0.5 * (std::sqrt(5.0) - 1.0);
      double p = z - r * (z - a), q = a + r * (z - a), mp = m(p), mq = m(q);
      for (int it = 0; it < 200 && z - a > 1e-15 * (1.0 + z); ++it) {
        if (mp < mq) {
          a = p;
          p = q;
          mp = mq;
          q = a + r * (z - a);
          mq = m(q);
        } else {
          z = q;
          q = p;
          mq = mp;
          p = z - r * (z - a);
          mp = m(p);
        }
      }
      return std::max({best, mp, mq});
    };
    double worst = std::numeric_limits<double>::infinity();
    for (int k = 0; k + 1 < N; ++k) {
      const detail::IntervalBend b{bend(k), 0.5 * (x1(k) + x1(k + 1))};
      for (int i = 0; i <= 40; ++i) {
        const double s = lo2(k) + (hi2(k) - lo2(k)) * i / 40.0;
        worst = std::min(worst, std::max(bestMargin(k, s, b), bestMargin(k, s, {})));
      }
    }
    EXPECT_GE(worst, -1e-9) << c.name;
    planner.bentForward(sig, lim, plan);
    const Eigen::VectorXd x2 = planner.states(), used = planner.bends();
    for (int k = 0; k + 1 < N; ++k) {
      EXPECT_GE(x2(k), lo2(k) * (1 - 1e-12)) << c.name << " sample " << k;
      EXPECT_LE(x2(k), hi2(k) * (1 + 1e-12)) << c.name << " sample " << k;
      const detail::IntervalBend b{used(k), 0.5 * (x1(k) + x1(k + 1))};
      EXPECT_GE(detail::intervalMargin(sig, lim, k, x2(k), x2(k + 1), -1, b), -1e-9) << c.name << " interval " << k;
    }
    const double T_windows = detail::exactDuration(x2, g.dt, &used);
    EXPECT_EQ(planner.bentDuration(), T_windows) << c.name;  // the same sum, in the same order
    EXPECT_LT(T_windows, detail::exactDuration(x1, g.dt) * (1 - 1e-3)) << c.name;
    // All stages rebuilt, from the same first pass.
    ReachabilityPlanner all;
    ASSERT_NO_FATAL_FAILURE(runFirstPasses(all, sig, lim, plan));
    ASSERT_TRUE(all.estimateBends(sig));
    all.bentSets(sig, lim, true);
    all.bentForward(sig, lim, plan);
    EXPECT_NEAR(detail::exactDuration(all.states(), g.dt, &all.bends()), T_windows, 1e-9 * T_windows) << c.name;
  }
}

// bentForward's limits (detail::bentReachLimits on the unbent rows) are
// exactly bendLimits on reachCoefficients' limits, bends of both signs,
// with viscous terms and per-sample limits.
TEST(ReachabilityPlanner, BentReachLimitsAreTheBentRowsLimits) {
  test::PlanningProblem p = test::paperPlanningProblem(PaperPath().duration() / 60);
  const DynamicsSignature& sig = p.signature;
  const int n = sig.joints(), N = sig.grid.samples;
  p.limits.u_max_path = (0.9 * p.limits.u_max).replicate(1, N);
  for (int k = 0; k < N; ++k) p.limits.u_max_path.col(k) *= 1.0 + 0.05 * std::sin(0.3 * k);
  ASSERT_GT(sig.f2.cwiseAbs().maxCoeff(), 0.0);
  std::vector<detail::ReachJoint> row(static_cast<std::size_t>(n)), bent(static_cast<std::size_t>(n));
  int compared = 0, bent_compared = 0, moved = 0;
  for (int k = 0; k + 1 < N; k += 3) {
    for (const double beta : {0.0, 0.03, -0.02}) {
      detail::IntervalBend b;
      b.beta = beta;
      b.xm = 1.5;
      if (k % 2 == 0) b.root_shift = std::sqrt(b.xm + 0.25 * beta) - std::sqrt(b.xm);
      detail::reachCoefficients(sig, p.limits, k, row.data());
      detail::reachCoefficients(sig, p.limits, k, bent.data(), b);
      for (int j = 0; j < n; ++j) {
        const detail::ReachLimits l = detail::bentReachLimits(row[static_cast<std::size_t>(j)], sig, k, j, b);
        const detail::ReachJoint& r = bent[static_cast<std::size_t>(j)];
        EXPECT_EQ(l.A1, r.A1) << k << " " << j << " " << beta;
        EXPECT_EQ(l.B1, r.B1) << k << " " << j << " " << beta;
        EXPECT_EQ(l.A2, r.A2) << k << " " << j << " " << beta;
        EXPECT_EQ(l.B2, r.B2) << k << " " << j << " " << beta;
        EXPECT_EQ(l.Am, r.Am) << k << " " << j << " " << beta;
        EXPECT_EQ(l.Bm, r.Bm) << k << " " << j << " " << beta;
        const detail::ReachJoint& u = row[static_cast<std::size_t>(j)];
        if (beta != 0.0) {
          ++bent_compared;
          moved += l.A1 != u.A1 || l.A2 != u.A2 || l.Am != u.Am;
        }
        ++compared;
      }
    }
  }
  EXPECT_GT(compared, 50);
  EXPECT_GT(moved, bent_compared * 9 / 10);  // the bends do move the limits
}

// The forward steps' start-end range of x_{k+1} (the rows' bound form,
// ReachJoint::p1 .. y1hi, shifted by -beta for a bend) puts the start end's
// current exactly on its two limits: paper path, viscous terms, per-sample
// limits, bends of both signs.
TEST(ReachabilityPlanner, ReachRowsStartRangeMeetsTheStartLimits) {
  test::PlanningProblem p = test::paperPlanningProblem(PaperPath().duration() / 60);
  const DynamicsSignature& sig = p.signature;
  const int n = sig.joints(), N = sig.grid.samples;
  p.limits.u_min_path = (0.8 * p.limits.u_min).replicate(1, N);
  for (int k = 0; k < N; ++k) p.limits.u_min_path.col(k) *= 1.0 + 0.05 * std::cos(0.2 * k);
  std::vector<detail::ReachJoint> row(static_cast<std::size_t>(n));
  int checked = 0;
  for (int k = 0; k + 1 < N; k += 2) {
    detail::reachCoefficients(sig, p.limits, k, row.data());
    for (const double beta : {0.0, 0.03, -0.02}) {
      for (const double s : {0.3, 2.0, 9.0}) {
        const double w = std::sqrt(s);
        for (int j = 0; j < n; ++j) {
          const detail::ReachJoint& r = row[static_cast<std::size_t>(j)];
          const double t = (r.p1 * w + r.q1) * w - beta;
          const double ylo = t + r.y1lo, yhi = t + r.y1hi;
          if (r.c1 == 0.0) {
            EXPECT_TRUE(std::isinf(ylo) && ylo < 0.0 && std::isinf(yhi) && yhi > 0.0) << k << " " << j;
            continue;
          }
          EXPECT_LT(ylo, yhi) << k << " " << j;
          auto current = [&](double y) { return r.c1 * (y - s + beta) + r.f3a * s + r.f2a * w + r.f1a; };
          const double lo = std::min(current(ylo), current(yhi)), hi = std::max(current(ylo), current(yhi));
          const double tol = 1e-12 * (1.0 + std::abs(r.c1) * (std::abs(ylo) + std::abs(yhi) + s));
          EXPECT_NEAR(lo, r.A1, tol) << k << " " << j << " " << beta << " " << s;
          EXPECT_NEAR(hi, r.B1, tol) << k << " " << j << " " << beta << " " << s;
          ++checked;
        }
      }
    }
  }
  EXPECT_GT(checked, 200);
}

// The forward step's walk checks the condition that ended the last walk of
// the interval first (StageWorkspace::walk_hint); whichever condition the
// hint names, the step reaches the same x_{k+1} as from a fresh workspace,
// bit for bit, and that x_{k+1} is the highest the interval's conditions
// allow (a finer scan above it finds no feasible point): paper path, viscous
// terms, states across each set.
TEST(ReachabilityPlanner, WalkHintDoesNotChangeTheStep) {
  const test::PlanningProblem p = test::paperPlanningProblem(PaperPath().duration() / 80);
  const DynamicsSignature& sig = p.signature;
  const int n = sig.joints(), N = sig.grid.samples;
  ReachabilityPlanner planner;
  Plan plan;
  ASSERT_NO_FATAL_FAILURE(runFirstPasses(planner, sig, p.limits, plan));
  const Eigen::VectorXd lo = planner.setLower(), hi = planner.setUpper();
  std::vector<detail::ReachJoint> row(static_cast<std::size_t>(n));
  int walks = 0, compared = 0;
  for (int k = 0; k + 1 < N; ++k) {
    detail::reachCoefficients(sig, p.limits, k, row.data());
    for (int m = 0; m <= 6; ++m) {
      const double s = lo(k) + (hi(k) - lo(k)) * m / 6.0;
      detail::StageWorkspace fresh;
      fresh.reserve(n);
      double y0 = 0.0;
      if (!detail::reachHighestFrom(row.data(), sig, p.limits, k, s, lo(k + 1), hi(k + 1), fresh, y0)) continue;
      const detail::StageWorkspace::WalkHint ended = fresh.walk_hint[k & 1];
      if (ended.k == k) {
        ++walks;
        EXPECT_GE(detail::intervalMargin(sig, p.limits, k, s, y0), -1e-9) << k << " " << s;
        EXPECT_LT(detail::intervalMargin(sig, p.limits, k, s, std::min(hi(k + 1), y0 * (1.0 + 1e-6))), 0.0)
            << k << " " << s;
      }
      for (int c = 0; c < 2 * n; ++c) {
        detail::StageWorkspace ws;
        ws.reserve(n);
        ws.walk_hint[k & 1] = {k, c};
        double y = 0.0;
        EXPECT_TRUE(detail::reachHighestFrom(row.data(), sig, p.limits, k, s, lo(k + 1), hi(k + 1), ws, y));
        EXPECT_EQ(y, y0) << k << " " << s << " hint " << c;
        ++compared;
      }
    }
  }
  EXPECT_GT(walks, 20);
  EXPECT_GT(compared, 500);
}

// A second bend pass (PlannerOptions::bend_passes 2: bends re-estimated from
// the first bent plan, the sets rebuilt from the unbent ones again) on the
// paper path at N = 201 / 721: faster than one pass (measured 0.023 / 0.0037 %),
// never by more than one pass gained over the plain hold, feasible on its own
// model (8x check) and T its model's duration.
TEST(ReachabilityPlanner, SecondBendPassRefinesTheFirst) {
  for (double dt : {0.009, 0.0025}) {
    const test::PlanningProblem problem = test::paperPlanningProblem(dt);
    PlannerOptions plain, two;
    plain.bend_passes = 0;
    two.bend_passes = 2;
    const Plan p0 = planTimeOptimal(problem.signature, problem.limits, plain);
    const Plan p1 = planTimeOptimal(problem.signature, problem.limits);
    const Plan p2 = planTimeOptimal(problem.signature, problem.limits, two);
    ASSERT_EQ(p2.status, PlanStatus::Optimal) << p2.message;
    EXPECT_LT(p2.duration_s, p1.duration_s) << dt;
    EXPECT_LT(p1.duration_s - p2.duration_s, p0.duration_s - p1.duration_s) << dt;
    EXPECT_LE(p2.worst_excess_fine.maxCoeff(), 1e-4) << dt;
    EXPECT_NEAR(p2.duration_s, modelDuration(p2), 1e-10) << dt;
  }
}

// ------------------------------------------------------------------ reuse, arm

TEST(ReachabilityPlanner, ReusedWorkspaceGivesIdenticalResults) {
  const BaseGrid g = gridOf(361);
  const DynamicsSignature sig = signatureOf(fullModel(), g, motionOf(g, Profile::Quintic));
  ReachabilityPlanner planner;
  Plan p;
  planner.solve(sig, symmetric(1.0, 0.5), p);
  const Eigen::VectorXd first = p.lambda;
  planner.solve(sig, symmetric(0.7, 0.7), p);
  planner.solve(sig, symmetric(1.0, 0.5), p);
  EXPECT_EQ((p.lambda - first).cwiseAbs().maxCoeff(), 0.0);
  const Plan q = planTimeOptimal(sig, symmetric(1.0, 0.5));
  EXPECT_EQ((q.lambda - first).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(q.duration_s, p.duration_s);
}

TEST(ReachabilityPlanner, ReferenceArmSignature) {
  // The math library's analytic 3-DOF underwater arm along a joint-space
  // rest-to-rest move (cosine profile), limits in N m.
  const ReferenceArmDynamics model;
  const BaseGrid g = gridOf(721);
  JointPath path;
  path.grid = g;
  path.q.resize(3, g.samples);
  path.qd.resize(3, g.samples);
  path.qdd.resize(3, g.samples);
  const JointMotion a = restToRest(g, Eigen::Vector2d(0.2, 0.6), Eigen::Vector2d(0.8, -0.5), Profile::Cosine);
  const JointMotion b = restToRest(g, Eigen::Vector2d(-0.9, 0), Eigen::Vector2d(0.6, 0), Profile::Cosine);
  path.q << a.q, b.q.topRows(1);
  path.qd << a.qd, b.qd.topRows(1);
  path.qdd << a.qdd, b.qdd.topRows(1);
  const DynamicsSignature sig = signatureFromModel(model, path);
  PlannerLimits lim;
  lim.u_max = (sig.f1.cwiseAbs().rowwise().maxCoeff().array() + 2.0).matrix();
  lim.u_min = -lim.u_max;
  const Plan p = planTimeOptimal(sig, lim);
  ASSERT_EQ(p.status, PlanStatus::Optimal) << p.message;
  EXPECT_GE(p.worst_margin, -1e-9);
  EXPECT_GT(p.binding_fraction, 0.5) << p.message;
  // Inverse dynamics along the planned motion reproduce the plan's input.
  double max_err = 0.0;
  for (int k = 0; k < g.samples; ++k) {
    const double l = p.lambda(k), dl = p.dlambda(k);
    const Eigen::Vector3d qd = path.qd.col(k) / l;
    const Eigen::Vector3d qdd = (path.qdd.col(k) - path.qd.col(k) * dl / l) / (l * l);
    const Eigen::Vector3d u = model.inverseDynamics(path.q.col(k), qd, qdd);
    max_err = std::max(max_err, (u - p.u.col(k)).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(max_err, 1e-7);
}

TEST(ReachabilityPlanner, PolylineStopsHaveFiniteDurationsAndConverge) {
  // The arm stops at the interior corner (f2 = f3 = f4 = 0 there): lambda
  // there comes from the neighbouring intervals, not from lambda_max, and
  // the exact per-interval duration converges as the grid refines.
  const ReferenceArmDynamics model;
  const PolylinePath path({Eigen::Vector3d(0.35, -0.25, 0.75), Eigen::Vector3d(0.35, 0.0, 0.65),
                           Eigen::Vector3d(0.35, 0.25, 0.75)},
                          1.8);
  std::vector<double> T;
  Eigen::VectorXd u_max;
  for (int N : {361, 1441, 5761}) {
    const DynamicsSignature sig =
        signatureFromModel(model, sampleJointPath(path, model.arm(), paperGrid(1.8 / (N - 1), 1.8)));
    if (u_max.size() == 0) {  // 80 % of the base motion's peak, enough to hold the arm at rest
      u_max = (0.8 * (sig.f1 + sig.f2 + sig.f3).cwiseAbs().rowwise().maxCoeff())
                  .cwiseMax((sig.f1.cwiseAbs().rowwise().maxCoeff().array() + 0.2).matrix());
    }
    PlannerLimits lim;
    lim.u_max = u_max;
    lim.u_min = -u_max;
    const Plan p = planTimeOptimal(sig, lim);
    ASSERT_EQ(p.status, PlanStatus::Optimal) << p.message;
    EXPECT_FALSE(p.slow_bound_active) << "N " << N;
    EXPECT_LT(p.lambda.maxCoeff(), 0.5 * lim.lambda_max) << "N " << N;
    // The stops have zero acceleration (x unbounded next to them): feasible
    // between samples there too (see FirstOrderHoldIsFeasibleBetweenSamples).
    EXPECT_LE(p.worst_excess_fine.maxCoeff(), 1e-4) << "N " << N << ": " << p.message;
    T.push_back(p.duration_s);
  }
  EXPECT_LT(std::abs(T[2] - T[1]), 2e-3 * T[2]) << T[0] << " " << T[1] << " " << T[2];
  EXPECT_LT(std::abs(T[2] - T[1]), std::abs(T[1] - T[0]) + 1e-12);
}

// ------------------------------------------------------ current-rate limit

// Largest |u_j(t_{k+1}) - u_j(t_k)| / dtau_k of a plan, the currents
// recomputed from lambda and dlambda (f1 + f2/l + f3/l^2 - (l'/l^3) f4) and
// dtau_k the exact duration of interval k.
double sampleRate(const DynamicsSignature& s, const Plan& p) {
  double worst = 0.0;
  auto u = [&](int j, int k) {
    const double l = p.lambda(k);
    return s.f1(j, k) + s.f2(j, k) / l + s.f3(j, k) / (l * l) - p.dlambda(k) / (l * l * l) * s.f4(j, k);
  };
  for (int k = 0; k + 1 < s.grid.samples; ++k) {
    const double dtau = 2.0 * s.grid.dt / (1.0 / p.lambda(k) + 1.0 / p.lambda(k + 1));
    for (int j = 0; j < s.joints(); ++j) worst = std::max(worst, std::abs(u(j, k + 1) - u(j, k)) / dtau);
  }
  return worst;
}

TEST(ReachabilityPlanner, CurrentRateLimitMatchesTheJerkLimitedDoubleIntegrator) {
  // 1 joint, u = m q'' with |u| <= U and |du/dt| <= R over a distance D: the
  // minimum time has a trapezoidal current (ramps of U/R, holds of t1):
  //   D = (U/m) (tr + t1) (2 tr + t1), tr = U/R, T = 2 (2 tr + t1).
  // The interior point (the default) must meet R on its samples, stay within
  // +/-U and come within 0.2 % of T for switch ramps 2 U / R from 1.7 % to
  // half of the motion (measured at N = 1001 +0.09 % .. -0.02 %, the grid's share); the
  // rounds alone (rate_nlp_iterations_max 0) within 1 % up to ramps of 7 %
  // (measured +0.24 / +0.27 / +0.71 %), and not beyond (at R = 2, 16 %: no
  // plan within lambda_max).
  const double m = 0.8, D = 1.3, U = 0.5;
  const DynamicsSignature sig = doubleIntegrator(gridOf(501), m, D, Profile::Quintic);
  const PlannerLimits lim = oneJointLimits(U);
  const Plan free_plan = planTimeOptimal(sig, lim);
  ASSERT_EQ(free_plan.status, PlanStatus::Optimal) << free_plan.message;
  EXPECT_GT(sampleRate(sig, free_plan), 50.0);  // bang-bang: a jump of 2U within one interval
  auto exactT = [&](double R) {
    const double tr = U / R, a = U / m;
    const double t1 = 0.5 * (-3.0 * tr + std::sqrt(tr * tr + 4.0 * D / a));
    EXPECT_GT(t1, 0.0) << R;
    return 2.0 * (2.0 * tr + t1);
  };
  auto meetsTheLimits = [&](const Plan& p, double R) {
    EXPECT_LE(sampleRate(sig, p), R * (1.0 + 1e-3)) << R;
    EXPECT_NEAR(p.worst_rate, sampleRate(sig, p), 1e-6 * R);
    EXPECT_LE(p.worst_excess_fine.maxCoeff(), 1e-4);
    EXPECT_GE(sampleMargin(p, lim), -1e-9);
    EXPECT_GT(p.duration_s, free_plan.duration_s);
    EXPECT_GT(p.duration_s, exactT(R) * (1.0 - 2e-3)) << R;  // no plan beats the optimum (grid error aside)
  };
  for (double R : {20.0, 5.0, 2.0, 0.5}) {
    PlannerOptions o;
    o.current_rate_max = R;
    const Plan p = planTimeOptimal(sig, lim, o);
    ASSERT_EQ(p.status, PlanStatus::Optimal) << p.message;
    meetsTheLimits(p, R);
    EXPECT_LT(p.duration_s, exactT(R) * 1.002) << R << ": rounds " << p.rate_iterations << ", interior point "
                                               << p.rate_nlp_iterations;
    EXPECT_GT(p.rate_nlp_iterations, 0) << R;
    EXPECT_NE(p.message.find("interior point"), std::string::npos) << p.message;
    PlannerOptions rounds = o;
    rounds.rate_nlp_iterations_max = 0;
    const Plan r = planTimeOptimal(sig, lim, rounds);
    EXPECT_EQ(r.rate_nlp_iterations, 0);
    if (R >= 5.0) {
      ASSERT_EQ(r.status, PlanStatus::Optimal) << r.message;
      meetsTheLimits(r, R);
      EXPECT_LT(r.duration_s, exactT(R) * 1.01) << R << ": rounds " << r.rate_iterations;
      EXPECT_GT(r.rate_iterations, 1);
      EXPECT_LT(p.duration_s, r.duration_s) << R << ": the interior point starts from the rounds' plan";
    } else if (R == 2.0) {
      EXPECT_TRUE(r.status != PlanStatus::Optimal || r.duration_s > 1.01 * exactT(R)) << r.message;
    }
  }
}

TEST(ReachabilityPlanner, CurrentRateLimitOnThePaperArmCostsWhatTheRampsNeed) {
  // The paper path on the analytic arm (N = 361, the campaign test's limits):
  // the rounds alone needed 2.7x the time without the rate at R = 60 A/s and
  // found no plan at 30; the interior point 1.05x and 1.12x (measured).
  // R = 8 is below the rate the path's static currents change at at
  // lambda_max (12 A/s): no plan, and the message says why.
  const test::PlanningProblem problem = test::paperPlanningProblem(0.005);
  const DynamicsSignature& sig = problem.signature;
  const PlannerLimits& lim = problem.limits;
  PlannerOptions plain;
  plain.bend_passes = 0;
  const Plan free_plan = planTimeOptimal(sig, lim, plain);
  ASSERT_EQ(free_plan.status, PlanStatus::Optimal) << free_plan.message;
  for (const auto& [R, ratio] : {std::pair{60.0, 1.06}, std::pair{30.0, 1.13}}) {
    PlannerOptions o;
    o.current_rate_max = R;
    const Plan p = planTimeOptimal(sig, lim, o);
    ASSERT_EQ(p.status, PlanStatus::Optimal) << p.message;
    EXPECT_LE(sampleRate(sig, p), R * (1.0 + 1e-3)) << R;
    EXPECT_LE(p.worst_excess_fine.maxCoeff(), 1e-4) << R;
    EXPECT_GE(sampleMargin(p, lim), -1e-9) << R;
    EXPECT_LT(p.duration_s, ratio * free_plan.duration_s) << R;
    EXPECT_GT(p.duration_s, free_plan.duration_s) << R;
  }
  PlannerOptions low;
  low.current_rate_max = 8.0;
  const Plan none = planTimeOptimal(sig, lim, low);
  EXPECT_EQ(none.status, PlanStatus::Infeasible);
  EXPECT_NE(none.message.find("the interior point found no plan either"), std::string::npos) << none.message;
}

// The rate limit's banded interior point against Ipopt on the same problem
// (PlannerOptions::rate_nlp_banded false): the paper path at R = 100 / 60 /
// 30 (the rounds find a plan at 100, none at 30: both starts) lands within
// 1e-5 relative of Ipopt's T and meets the same rate and limits (the banded
// solver stopped after 8 iterations and taken as it is fails it).
TEST(ReachabilityPlanner, RateLimitBandedSolverMatchesIpopt) {
  const test::PlanningProblem problem = test::paperPlanningProblem(0.005);
  const DynamicsSignature& sig = problem.signature;
  const PlannerLimits& lim = problem.limits;
  for (double R : {100.0, 60.0, 30.0}) {
    PlannerOptions banded, ipopt;
    banded.current_rate_max = ipopt.current_rate_max = R;
    ipopt.rate_nlp_banded = false;
    const Plan a = planTimeOptimal(sig, lim, banded), b = planTimeOptimal(sig, lim, ipopt);
    ASSERT_EQ(a.status, PlanStatus::Optimal) << R << ": " << a.message;
    ASSERT_EQ(b.status, PlanStatus::Optimal) << R << ": " << b.message;
    EXPECT_GT(a.rate_nlp_iterations, 0) << R;
    EXPECT_NEAR(a.duration_s / b.duration_s, 1.0, 1e-5) << R;
    EXPECT_LE(sampleRate(sig, a), R * (1.0 + 1e-3)) << R;
    EXPECT_GE(sampleMargin(a, lim), -1e-9) << R;
    EXPECT_LE(a.worst_excess_fine.maxCoeff(), 1e-4) << R;
  }
}

TEST(ReachabilityPlanner, CurrentRateLimitOnTheTwoLinkArm) {
  // The arm with viscous terms: R = infinity reproduces the plan bit for bit,
  // an R far above every rate the plan without bend passes (the rate
  // iteration runs without them); finite R meets R on the samples (dense
  // recomputation from lambda, dlambda), keeps the limits and costs T.
  const BaseGrid g = gridOf(361);
  const DynamicsSignature sig = signatureOf(fullModel(), g, motionOf(g, Profile::Cosine));
  const PlannerLimits lim = symmetric(1.0, 0.5);
  PlannerOptions plain;
  plain.bend_passes = 0;
  const Plan bent = planTimeOptimal(sig, lim), unbent = planTimeOptimal(sig, lim, plain);
  ASSERT_EQ(bent.status, PlanStatus::Optimal) << bent.message;
  ASSERT_EQ(unbent.status, PlanStatus::Optimal) << unbent.message;
  const double free_rate = sampleRate(sig, unbent);
  for (double R : {std::numeric_limits<double>::infinity(), 1e3 * free_rate}) {
    PlannerOptions o;
    o.current_rate_max = R;
    const Plan& base = std::isinf(R) ? bent : unbent;
    const Plan p = planTimeOptimal(sig, lim, o);
    ASSERT_EQ(p.status, PlanStatus::Optimal) << p.message;
    ASSERT_EQ(p.lambda.size(), base.lambda.size());
    for (int k = 0; k < g.samples; ++k) {
      ASSERT_EQ(p.lambda(k), base.lambda(k)) << R << " " << k;
      ASSERT_EQ(p.dlambda(k), base.dlambda(k)) << R << " " << k;
    }
    EXPECT_EQ(p.duration_s, base.duration_s);
    EXPECT_EQ(p.rate_iterations, std::isinf(R) ? 0 : 1);
  }
  double previous_T = unbent.duration_s;
  for (double fraction : {0.3, 0.1}) {
    PlannerOptions o;
    o.current_rate_max = fraction * free_rate;
    const Plan p = planTimeOptimal(sig, lim, o);
    ASSERT_EQ(p.status, PlanStatus::Optimal) << p.message;
    EXPECT_LE(sampleRate(sig, p), o.current_rate_max * (1.0 + 1e-3));
    EXPECT_GE(sampleMargin(p, lim), -1e-9);
    EXPECT_LE(p.worst_excess_fine.maxCoeff(), 1e-4);
    EXPECT_GE(p.duration_s, previous_T);
    previous_T = p.duration_s;
  }
  // Bad options are refused by name; an unreachable rate is Infeasible and says so.
  PlannerOptions bad;
  bad.current_rate_max = 0.0;
  EXPECT_THROW(planTimeOptimal(sig, lim, bad), std::invalid_argument);
  bad.current_rate_max = std::numeric_limits<double>::quiet_NaN();
  try {
    planTimeOptimal(sig, lim, bad);
    ADD_FAILURE() << "NaN rate accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("current_rate_max"), std::string::npos) << e.what();
  }
  bad.current_rate_max = 5.0;
  bad.rate_nlp_iterations_max = -1;
  try {
    planTimeOptimal(sig, lim, bad);
    ADD_FAILURE() << "rate_nlp_iterations_max -1 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("rate_nlp_iterations_max"), std::string::npos) << e.what();
  }
  PlannerOptions tiny;
  tiny.current_rate_max = 1e-6;
  PlannerLimits slow = lim;
  slow.lambda_max = 2.0;
  const Plan none = planTimeOptimal(sig, slow, tiny);
  EXPECT_EQ(none.status, PlanStatus::Infeasible);
  EXPECT_NE(none.message.find("current-rate limit"), std::string::npos) << none.message;
}

}  // namespace
}  // namespace undertow
