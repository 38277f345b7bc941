// The signature next to the base motion's rests (math/rest_model.hpp) and the
// smoothing of the learned f4 between them (math/inertia_term_smoothing.hpp).
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "undertow/math/inertia_term_smoothing.hpp"
#include "undertow/math/rest_model.hpp"

namespace undertow {
namespace {

// Two joints moving rest-to-rest with quintic timing over each of `segments`
// equal segments (the arm stops between them), T1 = 1.8 s, dt = 2.5 ms.
JointPath quinticPath(int segments) {
  JointPath p;
  p.grid.dt = 0.0025;
  p.grid.samples = 721;
  p.q.resize(2, p.grid.samples);
  p.qd.resize(2, p.grid.samples);
  p.qdd.resize(2, p.grid.samples);
  const double Ts = 1.8 / segments;
  const Eigen::Vector2d d(0.8, -0.5);
  for (int k = 0; k < p.grid.samples; ++k) {
    const double t = p.grid.time(k);
    const int seg = std::min(segments - 1, static_cast<int>(t / Ts));
    const double s = (t - seg * Ts) / Ts;
    const double th = 10 * std::pow(s, 3) - 15 * std::pow(s, 4) + 6 * std::pow(s, 5);
    const double th1 = (30 * s * s - 60 * std::pow(s, 3) + 30 * std::pow(s, 4)) / Ts;
    const double th2 = (60 * s - 180 * s * s + 120 * std::pow(s, 3)) / (Ts * Ts);
    p.q.col(k) = d * (seg + th);
    p.qd.col(k) = d * th1;
    p.qdd.col(k) = d * th2;
  }
  return p;
}

// f2 = B q1', f3 = M q1'' + c |q1'|^2, f4 = M q1' (the structure of the note,
// section 2, with constant B, M); f1 = gravity-like constant.
DynamicsSignature structuredSignature(const JointPath& p) {
  Eigen::Matrix2d M, B;
  M << 0.30, 0.05, 0.05, 0.12;
  B << 0.20, 0.0, 0.0, 0.10;
  DynamicsSignature s;
  s.grid = p.grid;
  for (Eigen::MatrixXd* m : {&s.f1, &s.f2, &s.f3, &s.f4}) m->resize(2, p.grid.samples);
  for (int k = 0; k < p.grid.samples; ++k) {
    const Eigen::Vector2d v = p.qd.col(k);
    s.f1.col(k) = Eigen::Vector2d(0.4, 0.7);
    s.f2.col(k) = B * v;
    s.f3.col(k) = M * Eigen::Vector2d(p.qdd.col(k)) + 0.02 * v.squaredNorm() * Eigen::Vector2d(1.0, -1.0);
    s.f4.col(k) = M * v;
  }
  return s;
}

TEST(RestModel, RestSamplesAreTheEndsAndTheStops) {
  EXPECT_EQ(restSamples(quinticPath(1)), (std::vector<int>{0, 720}));
  EXPECT_EQ(restSamples(quinticPath(2)), (std::vector<int>{0, 360, 720}));
}

TEST(RestModel, ReplacesWhatTheLearningGotWrongNextToTheRests) {
  for (int segments : {1, 2}) {
    const JointPath path = quinticPath(segments);
    const DynamicsSignature truth = structuredSignature(path);
    // "learned": errors that grow towards every rest (the kink there), as
    // measured on the plant, on top of the truth
    DynamicsSignature learned = truth;
    const std::vector<int> rests = restSamples(path);
    for (int k = 0; k < path.grid.samples; ++k) {
      double near = 0.0;
      for (int r : rests) near = std::max(near, std::exp(-std::abs(k - r) * path.grid.dt / 0.03));
      learned.f2.col(k) += Eigen::Vector2d(0.004, -0.003) * near;
      learned.f3.col(k) += Eigen::Vector2d(0.010, 0.008) * near;
      learned.f4.col(k) += Eigen::Vector2d(-0.002, 0.001) * near;
    }
    const DynamicsSignature out = withRestModel(learned, path, RestModelSettings{});
    // the current error an optimum with x = a^2 ~ c / t next to a rest would
    // see: f3 x + f4 x'/2 + f2 sqrt(x) with x = 1/tau, tau the time to the rest
    double before = 0.0, after = 0.0;
    for (int r : rests) {
      for (int side : {+1, -1}) {
        for (int i = 1; i <= 20; ++i) {
          const int k = r + side * i;
          if (k < 0 || k >= path.grid.samples) continue;
          const double tau = i * path.grid.dt, x = 1.0 / tau, dx = -side / (tau * tau);
          auto err = [&](const DynamicsSignature& s) {
            return ((s.f3.col(k) - truth.f3.col(k)) * x + (s.f4.col(k) - truth.f4.col(k)) * 0.5 * dx +
                    (s.f2.col(k) - truth.f2.col(k)) * std::sqrt(x)).cwiseAbs().maxCoeff();
          };
          before = std::max(before, err(learned));
          after = std::max(after, err(out));
        }
      }
    }
    EXPECT_GT(before, 1.0) << segments;           // the learned errors, amplified
    EXPECT_LT(after, 0.01 * before) << segments;  // the model is the truth up to c |q1'|^2
    EXPECT_TRUE(out.f1.isApprox(learned.f1));
    // beyond the model and fit windows nothing changes
    const int mid = segments == 1 ? 360 : 180;
    EXPECT_EQ(out.f3.col(mid), learned.f3.col(mid));
  }
}

// Coming to rest, the learned values are wrong over a longer reach than
// leaving it (the time-scaled motions end at different base times with their
// delays): the approach windows of their own keep the fit beyond that reach.
TEST(RestModel, ApproachWindowsReachBeyondTheEndArtefacts) {
  const JointPath path = quinticPath(1);
  const DynamicsSignature truth = structuredSignature(path);
  DynamicsSignature learned = truth;
  const int end = path.grid.samples - 1;
  for (int k = 0; k < path.grid.samples; ++k) {  // errors over the last ~0.4 s only
    const double near_end = std::exp(-(end - k) * path.grid.dt / 0.15);
    learned.f3.col(k) += Eigen::Vector2d(0.05, -0.04) * near_end;
    learned.f4.col(k) += Eigen::Vector2d(-0.004, 0.003) * near_end;
  }
  auto endError = [&](const RestModelSettings& settings) {
    const DynamicsSignature out = withRestModel(learned, path, settings);
    double worst = 0.0;
    for (int i = 1; i <= 40; ++i) {
      const int k = end - i;
      const double x = 1.0 / (i * path.grid.dt);
      worst = std::max(worst, ((out.f3.col(k) - truth.f3.col(k)) * x).cwiseAbs().maxCoeff());
    }
    return worst;
  };
  RestModelSettings symmetric;
  symmetric.model_fraction = symmetric.approach_model_fraction = 0.15;
  symmetric.fit_fraction = symmetric.approach_fit_fraction = 0.15;
  RestModelSettings own = symmetric;
  own.approach_model_fraction = own.approach_fit_fraction = 0.4;
  const double short_windows = endError(symmetric), approach_windows = endError(own);
  EXPECT_LT(approach_windows, 0.7 * short_windows) << approach_windows << " vs " << short_windows;
  // the departure side is the same either way
  const DynamicsSignature a = withRestModel(learned, path, symmetric), c = withRestModel(learned, path, own);
  EXPECT_EQ(a.f3.leftCols(200), c.f3.leftCols(200));
}

// Errors of the learned f3, f4 in the fit window excite the direction of M0
// that q1', q1'' hardly span (next to a rest they are nearly parallel); the
// untruncated fit follows them, and they count where the direction of q1''
// differs from the window's. rank_tolerance trades: with errors of 10 % of
// f3 (as the learned values next to the end of the paper's path) the
// truncated fit is better; with 0.7 % it discards information the window did
// hold and is worse. Both are asserted: the trade is the setting's.
TEST(RestModel, RankToleranceTradesResolutionForRobustness) {
  JointPath path = quinticPath(1);
  // a path that turns slowly: joint 2 runs th + 0.3 th^2 (th the quintic)
  const double Ts = 1.8;
  for (int k = 0; k < path.grid.samples; ++k) {
    const double s = path.grid.time(k) / Ts;
    const double th = 10 * std::pow(s, 3) - 15 * std::pow(s, 4) + 6 * std::pow(s, 5);
    const double th1 = (30 * s * s - 60 * std::pow(s, 3) + 30 * std::pow(s, 4)) / Ts;
    const double th2 = (60 * s - 180 * s * s + 120 * std::pow(s, 3)) / (Ts * Ts);
    path.q(1, k) = -0.5 * (th + 0.005 * th * th);
    path.qd(1, k) = -0.5 * (th1 + 0.01 * th * th1);
    path.qdd(1, k) = -0.5 * (th2 + 0.01 * (th1 * th1 + th * th2));
  }
  const DynamicsSignature truth = structuredSignature(path);
  unsigned state = 12345u;
  auto noise = [&state]() {  // uniform in [-1, 1], deterministic
    state = state * 1664525u + 1013904223u;
    return static_cast<double>(state >> 8) / static_cast<double>(1u << 23) - 1.0;
  };
  auto withNoise = [&](double amplitude) {
    DynamicsSignature learned = truth;
    for (int k = 0; k < path.grid.samples; ++k) {
      for (int j = 0; j < 2; ++j) {
        learned.f3(j, k) += amplitude * noise();
        learned.f4(j, k) += amplitude * noise();
      }
    }
    return learned;
  };
  // the current error an optimum with x = a^2 ~ c / t next to a rest would see (as above)
  auto currentError = [&](const DynamicsSignature& learned, double tolerance) {
    RestModelSettings settings;
    settings.rank_tolerance = tolerance;
    const DynamicsSignature out = withRestModel(learned, path, settings);
    double worst = 0.0;
    for (int r : {0, path.grid.samples - 1}) {
      for (int i = 1; i <= 20; ++i) {
        const int k = r == 0 ? i : r - i;
        const double tau = i * path.grid.dt, x = 1.0 / tau, dx = (r == 0 ? -1.0 : 1.0) / (tau * tau);
        worst = std::max(worst, ((out.f3.col(k) - truth.f3.col(k)) * x +
                                 (out.f4.col(k) - truth.f4.col(k)) * 0.5 * dx).cwiseAbs().maxCoeff());
      }
    }
    return worst;
  };
  for (double amplitude : {0.03, 0.002}) {
    const DynamicsSignature learned = withNoise(amplitude);
    const double untruncated = currentError(learned, 0.0), truncated = currentError(learned, 0.01);
    std::printf("[ figure ] rest model, noise %.3f A: current error next to the rests %.4f A untruncated, %.4f A "
                "with rank_tolerance 0.01\n", amplitude, untruncated, truncated);
    if (amplitude > 0.01) EXPECT_LT(truncated, 0.8 * untruncated);
    else EXPECT_GT(truncated, 2.0 * untruncated);
  }
  RestModelSettings bad;
  bad.rank_tolerance = 1.0;
  EXPECT_THROW(withRestModel(truth, path, bad), std::invalid_argument);
}

// friction_onset_immediate: leaving a rest the learned f1 carries the slow
// basic motions' build-up of the Coulomb friction, H tanh(q1'/eps); with the
// option f1 next to the rest is the full friction (its value at the fit
// window's edge), the departure side only.
TEST(RestModel, FrictionIsOnAtOnceLeavingARest) {
  const JointPath path = quinticPath(2);
  DynamicsSignature learned = structuredSignature(path);
  const Eigen::Vector2d H(0.11, 0.05), gravity(0.4, -0.2);
  for (int k = 0; k < path.grid.samples; ++k) {
    for (int j = 0; j < 2; ++j) learned.f1(j, k) = gravity[j] + H[j] * std::tanh(path.qd(j, k) / 0.01);
  }
  RestModelSettings settings;
  settings.model_fraction = 0.15;
  const DynamicsSignature kept = withRestModel(learned, path, settings);
  settings.friction_onset_immediate = true;
  const DynamicsSignature out = withRestModel(learned, path, settings);
  EXPECT_TRUE(kept.f1.isApprox(learned.f1));
  const int n_model = static_cast<int>(std::lround(0.15 * 180));
  for (int rest : {0, 360}) {
    for (int i = 0; i <= n_model; ++i) {
      for (int j = 0; j < 2; ++j) {
        const double full = gravity[j] + H[j] * (path.qd(j, rest + n_model + 1) > 0 ? 1.0 : -1.0);
        EXPECT_NEAR(out.f1(j, rest + i), full, 1e-4 * H[j]) << rest << " " << i << " " << j;
      }
    }
    // the learned onset there is far from it
    EXPECT_GT(std::abs(learned.f1(0, rest + 2) - out.f1(0, rest + 2)), 0.5 * H[0]);
  }
  // coming to rest (before the stop and the end) and beyond the window: kept
  for (int k : {359, 358, 720, 719, 100, 500}) EXPECT_EQ(out.f1.col(k), learned.f1.col(k)) << k;
  EXPECT_EQ(out.f3, kept.f3);
}

TEST(RestModel, RefusesWindowsThatDoNotFit) {
  const JointPath path = quinticPath(1);
  const DynamicsSignature s = structuredSignature(path);
  RestModelSettings bad;
  bad.model_fraction = 0.7;
  bad.fit_fraction = 0.5;
  EXPECT_THROW(withRestModel(s, path, bad), std::invalid_argument);
  bad.model_fraction = 0.0;
  bad.fit_fraction = 0.2;
  EXPECT_THROW(withRestModel(s, path, bad), std::invalid_argument);
  JointPath other = path;
  other.grid.samples = 100;
  EXPECT_THROW(withRestModel(s, other, RestModelSettings{}), std::invalid_argument);
}

// Between two rests a cubic in s passes the smoothing unchanged, whatever it
// is on the other side of a stop (the window never reaches across a rest:
// the cubics meet at the stop with a kink).
TEST(InertiaTermSmoothing, KeepsCubicsBetweenRestsAndNeverSmoothsAcrossAStop) {
  const JointPath path = quinticPath(2);
  DynamicsSignature s = structuredSignature(path);
  for (int k = 0; k < path.grid.samples; ++k) {
    const double t = path.grid.time(k);
    const double u = t - 0.9;  // 0 at the stop
    s.f4(0, k) = k <= 360 ? 0.3 - 0.5 * u + 0.9 * u * u - 0.7 * u * u * u : 0.3 + 2.0 * u - 0.4 * u * u * u;
    s.f4(1, k) = k <= 360 ? 0.05 * u : -u * u;
  }
  const DynamicsSignature out = smoothInertiaTerm(s, path, 0.15);
  for (int k = 0; k < path.grid.samples; ++k) {
    for (int j = 0; j < 2; ++j) EXPECT_NEAR(out.f4(j, k), s.f4(j, k), 1e-9) << j << " " << k;
  }
  EXPECT_EQ(out.f1, s.f1);
  EXPECT_EQ(out.f2, s.f2);
  EXPECT_EQ(out.f3, s.f3);
}

// The learned f4 rings about the plant's M q1' (8 Hz of base time, 8 % of its
// peak, as measured on the paper arm's polyline): the smoothed f4 is within
// 2 % of the peak of the truth beyond 0.15 s from a rest, where the window
// is whole, and no worse than the learned one closer to it; the truth itself
// moves by < 0.6 %.
TEST(InertiaTermSmoothing, AveragesOutTheRingingAndFollowsTheInertiaTerm) {
  for (int segments : {1, 2}) {
    const JointPath path = quinticPath(segments);
    const DynamicsSignature truth = structuredSignature(path);
    DynamicsSignature learned = truth;
    const Eigen::VectorXd peak = truth.f4.cwiseAbs().rowwise().maxCoeff();
    for (int k = 0; k < path.grid.samples; ++k) {
      const double t = path.grid.time(k);
      learned.f4.col(k) += 0.08 * peak * std::sin(2.0 * M_PI * 8.0 * t + 0.3);
    }
    const DynamicsSignature clean = smoothInertiaTerm(truth, path, 0.15);
    const DynamicsSignature out = smoothInertiaTerm(learned, path, 0.15);
    const std::vector<int> rests = restSamples(path);
    for (int j = 0; j < 2; ++j) {
      const double bias = (clean.f4.row(j) - truth.f4.row(j)).cwiseAbs().maxCoeff() / peak[j];
      double after = 0.0, before = 0.0;
      for (int k = 0; k < path.grid.samples; ++k) {
        int to_rest = path.grid.samples;
        for (int r : rests) to_rest = std::min(to_rest, std::abs(k - r));
        const double e_out = std::abs(out.f4(j, k) - truth.f4(j, k)) / peak[j];
        const double e_in = std::abs(learned.f4(j, k) - truth.f4(j, k)) / peak[j];
        if (to_rest >= 60) {
          after = std::max(after, e_out);
          before = std::max(before, e_in);
        } else {
          EXPECT_LE(e_out, 0.081) << segments << " " << j << " " << k;
        }
      }
      std::printf("segments %d joint %d: f4 error / peak %.4f -> %.4f (bias on the truth %.4f)\n", segments, j, before,
                  after, bias);
      EXPECT_LT(bias, 0.006) << segments << " " << j;
      EXPECT_LT(after, 0.02) << segments << " " << j;
      EXPECT_GT(before, 0.07) << segments << " " << j;
    }
  }
}

TEST(InertiaTermSmoothing, RefusesAWindowShorterThanThreeStepsAndOtherGrids) {
  const JointPath path = quinticPath(1);
  const DynamicsSignature s = structuredSignature(path);
  EXPECT_THROW(smoothInertiaTerm(s, path, 0.005), std::invalid_argument);
  EXPECT_THROW(smoothInertiaTerm(s, path, std::nan("")), std::invalid_argument);
  EXPECT_NO_THROW(smoothInertiaTerm(s, path, 0.0075));
  JointPath other = path;
  other.grid.samples = 100;
  EXPECT_THROW(smoothInertiaTerm(s, other, 0.15), std::invalid_argument);
}

}  // namespace
}  // namespace undertow
