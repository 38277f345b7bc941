// Time scales (validation, exact integrals, inverse map) and resampling
// between base time and motion time.
#include <algorithm>
#include <cmath>

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "undertow/math/bent_interval.hpp"
#include "undertow/math/cartesian_path.hpp"
#include "undertow/math/resampling.hpp"
#include "undertow/math/time_scale.hpp"

namespace undertow {
namespace {

template <class F>
void expectThrowsWith(F f, const std::string& fragment) {
  try {
    f();
    ADD_FAILURE() << "expected std::invalid_argument containing '" << fragment << "'";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(TimeScale, PaperBasicScales) {
  EXPECT_DOUBLE_EQ(TimeScale::uniform(3.0).motionDuration(1.8), 5.4);
  EXPECT_DOUBLE_EQ(TimeScale::uniform(1.5).motionDuration(1.8), 2.7);
  const TimeScale r4 = TimeScale::polynomial({0.0, 1.0, 0.2});
  EXPECT_NEAR(r4.motionDuration(1.8), 2.448, 1e-15);
  EXPECT_NEAR(r4.lambda(1.0), 1.4, 1e-15);
  EXPECT_NEAR(r4.dlambda(0.3), 0.4, 1e-15);
  EXPECT_EQ(r4.polynomialCoefficients(), (std::vector<double>{0.0, 1.0, 0.2}));
  EXPECT_EQ(TimeScale::uniform(3.0).polynomialCoefficients(), (std::vector<double>{0.0, 3.0}));
  const TimeScale id;
  EXPECT_DOUBLE_EQ(id.r(1.2), 1.2);
  EXPECT_DOUBLE_EQ(id.lambda(0.4), 1.0);
}

// x = 1/lambda^2 linear between samples: r, lambda, lambda' against a dense
// numerical integral and finite differences, and the closed-form inverse.
TEST(TimeScale, SquaredSpeedIsExactForLinearX) {
  BaseGrid g;
  g.dt = 0.1;
  g.samples = 11;
  Eigen::VectorXd x(g.samples);
  for (int k = 0; k < g.samples; ++k) x[k] = 4.0 + 30.0 * std::sin(0.7 * k) * std::sin(0.7 * k);
  const TimeScale s = TimeScale::fromSquaredSpeedSamples(g, x);
  EXPECT_EQ(s.kind(), TimeScale::Kind::SquaredSpeed);
  // r by the midpoint rule on 2e5 steps of lambda = 1/sqrt(x(t)), x linear.
  double r = 0.0;
  const int steps = 200000;
  const double h = g.duration() / steps;
  for (int i = 0; i < steps; ++i) {
    const double t = (i + 0.5) * h;
    const int k = std::min(g.samples - 2, static_cast<int>(t / g.dt));
    const double xt = x[k] + (x[k + 1] - x[k]) * (t - g.time(k)) / g.dt;
    r += h / std::sqrt(xt);
  }
  EXPECT_NEAR(s.r(g.duration()), r, 1e-9);
  EXPECT_NEAR(s.lambda(0.35), 1.0 / std::sqrt(x[3] + (x[4] - x[3]) * 0.5), 1e-14);
  const double e = 1e-6;
  EXPECT_NEAR(s.dlambda(0.35), (s.lambda(0.35 + e) - s.lambda(0.35 - e)) / (2 * e), 1e-6);
  EXPECT_NEAR(s.lambda(0.35), (s.r(0.35 + e) - s.r(0.35 - e)) / (2 * e), 1e-7);
  for (double t : {0.0, 0.05, 0.3, 0.55, 0.999, 1.0}) EXPECT_NEAR(s.baseTime(s.r(t)), t, 1e-12) << t;
  expectThrowsWith([&] { TimeScale::fromSquaredSpeedSamples(g, Eigen::VectorXd::Zero(g.samples)); }, "x[0]");
  expectThrowsWith([&] { TimeScale::fromSquaredSpeedSamples(g, Eigen::VectorXd::Ones(3)); }, "3 samples");
}

// The same with a bend per interval (the planner's Plan::bend): x = linear +
// b tau (1 - tau); r against the dense integral, lambda, lambda' and the
// inverse (Newton) against their definitions; no bend = the linear scale.
TEST(TimeScale, SquaredSpeedWithBends) {
  BaseGrid g;
  g.dt = 0.1;
  g.samples = 11;
  Eigen::VectorXd x(g.samples), bend(g.samples - 1);
  // As the planner bends: x within a factor 2 on an interval, |bend| <= x / 4.
  for (int k = 0; k < g.samples; ++k) x[k] = 4.0 + 3.0 * std::sin(0.7 * k) * std::sin(0.7 * k);
  for (int k = 0; k + 1 < g.samples; ++k) bend[k] = 0.25 * std::cos(1.3 * k) * std::min(x[k], x[k + 1]);
  const TimeScale s = TimeScale::fromSquaredSpeedSamples(g, x, bend);
  auto xAt = [&](double t) {
    const int k = std::min(g.samples - 2, static_cast<int>(t / g.dt));
    const double tau = (t - g.time(k)) / g.dt;
    return x[k] + (x[k + 1] - x[k]) * tau + bend[k] * tau * (1 - tau);
  };
  // The dense integral (midpoint rule, 2e5 steps: error ~1e-12) at the end and
  // inside intervals (r is exact there too: bent_interval.hpp).
  const int steps = 200000;
  const double h = g.duration() / steps;
  auto dense = [&](double t_end) {
    double r = 0.0;
    const int n = static_cast<int>(std::lround(t_end / h));
    for (int i = 0; i < n; ++i) r += h / std::sqrt(xAt((i + 0.5) * h));
    return r;
  };
  for (double t : {0.02, 0.37, 0.55, 0.91, 1.0}) EXPECT_NEAR(s.r(t), dense(t), 1e-11) << t;
  EXPECT_NEAR(s.lambda(0.37), 1.0 / std::sqrt(xAt(0.37)), 1e-14);
  const double e = 1e-6;
  EXPECT_NEAR(s.dlambda(0.37), (s.lambda(0.37 + e) - s.lambda(0.37 - e)) / (2 * e), 1e-6);
  EXPECT_NEAR(s.lambda(0.37), (s.r(0.37 + e) - s.r(0.37 - e)) / (2 * e), 1e-7);
  for (double t : {0.0, 0.05, 0.3, 0.37, 0.55, 0.999, 1.0}) EXPECT_NEAR(s.baseTime(s.r(t)), t, 1e-12) << t;
  const TimeScale flat = TimeScale::fromSquaredSpeedSamples(g, x, Eigen::VectorXd::Zero(g.samples - 1));
  EXPECT_EQ(flat.r(0.55), TimeScale::fromSquaredSpeedSamples(g, x).r(0.55));
  expectThrowsWith([&] { TimeScale::fromSquaredSpeedSamples(g, x, Eigen::VectorXd::Zero(3)); }, "bend has 3");
  Eigen::VectorXd bad = bend;
  bad[4] = -4.0 * std::min(x[4], x[5]) - 1.0;  // x <= 0 inside the interval
  expectThrowsWith([&] { TimeScale::fromSquaredSpeedSamples(g, x, bad); }, "bend[4]");
}

// A bent interval's duration (bent_interval.hpp) against composite Simpson
// quadrature (2e5 panels, long double): where the planner bends (|z| <= 1/16,
// the series), beyond it (atan, atanh), a straight interval (0) and a stop at
// one end (x0 = 0); the series meets the closed form at |z| = 1/16.
TEST(BentInterval, DurationIsExact) {
  struct Case {
    double x0, x1, b;
  };
  const Case cases[] = {{1.0, 2.0, 0.25},   {1.0, 2.0, -0.25}, {100.0, 101.0, 1.0}, {3.0, 3.0, -0.7},
                        {1.0, 0.5, 0.125},  {1.0, 4.0, 2.5},   {1.0, 4.0, -4.0},    {2.0, 2.0, -7.0},
                        {0.0, 2.0, 0.4},    {5.0, 5.0, 0.0}};
  for (const Case& c : cases) {
    auto f = [&](long double tau) {
      return 1.0L / std::sqrt((1.0L - tau) * c.x0 + tau * c.x1 + c.b * tau * (1.0L - tau));
    };
    // x0 = 0: 1/sqrt(x) ~ tau^(-1/2) at 0; u = tau^2 removes it.
    const bool stop = c.x0 == 0.0;
    const int panels = 200000;
    long double sum = 0.0L;
    for (int i = 0; i <= 2 * panels; ++i) {
      const long double v = static_cast<long double>(i) / (2 * panels);
      const long double w = i == 0 || i == 2 * panels ? 1.0L : (i % 2 == 1 ? 4.0L : 2.0L);
      sum += w * (stop ? (v == 0.0L ? 2.0L / std::sqrt(static_cast<long double>(c.x1 + c.b)) : 2.0L * v * f(v * v)) : f(v));
    }
    const double quad = static_cast<double>(sum / (6.0L * panels));
    const double S = std::sqrt(c.x0) + std::sqrt(c.x1), z = c.b / (S * S);
    const double exact = 2.0 / S * (1.0 + bentShareFactor(z));
    EXPECT_NEAR(exact / quad - 1.0, 0.0, 1e-13) << c.x0 << " " << c.x1 << " " << c.b << " z " << z;
  }
  EXPECT_EQ(bentShareFactor(0.0), 0.0);
  for (double z : {0.0625, -0.0625}) {
    const double r = std::sqrt(std::abs(z));
    const double closed = z > 0.0 ? std::atan(r) / r - 1.0 : std::atanh(r) / r - 1.0;
    EXPECT_NEAR(bentShareFactor(z), closed, 1e-16) << z;
  }
  EXPECT_TRUE(std::isinf(bentShareFactor(-1.0)));
  EXPECT_TRUE(std::isnan(bentShareFactor(-1.5)));
}

TEST(TimeScale, ValidationErrorsNameTheProblem) {
  // the paper's printed r4 = (5 t^2 + 10)/5 has r(0) = 2
  expectThrowsWith([] { TimeScale::polynomial({2.0, 0.0, 1.0}); }, "r(0)");
  expectThrowsWith([] { TimeScale::uniform(0.0); }, "k = 0");
  expectThrowsWith([] { TimeScale::uniform(-2.0); }, "k = -2");
  expectThrowsWith([] { TimeScale::uniform(NAN); }, "finite");
  expectThrowsWith([] { TimeScale::polynomial({0.0, NAN}); }, "not finite");
  expectThrowsWith([] { TimeScale::polynomial({0.0, -1.0, 3.0}); }, "lambda(0)");
  // lambda = 1 - 2t: zero at t = 0.5, negative at T1
  expectThrowsWith([] { TimeScale::polynomial({0.0, 1.0, -1.0}).validateOn(1.8); }, "lambda");
  // lambda = 1 - 4.4 t + 4 t^2: positive at both ends, -0.21 at t = 0.55
  expectThrowsWith([] { TimeScale::polynomial({0.0, 1.0, -2.2, 4.0 / 3.0}).motionDuration(1.8); }, "t = 0.55");
  // and fine on a shorter interval
  EXPECT_NO_THROW(TimeScale::polynomial({0.0, 1.0, -2.2, 4.0 / 3.0}).validateOn(0.3));

  const BaseGrid g = paperGrid(0.01);
  Eigen::VectorXd lambda = Eigen::VectorXd::Ones(g.samples);
  expectThrowsWith([&] { TimeScale::fromLambdaSamples(g, Eigen::VectorXd::Ones(10)); }, "10 samples");
  lambda[17] = NAN;
  expectThrowsWith([&] { TimeScale::fromLambdaSamples(g, lambda); }, "lambda[17]");
  lambda[17] = -0.1;
  expectThrowsWith([&] { TimeScale::fromLambdaSamples(g, lambda); }, "lambda[17]");
  lambda[17] = 0.0;
  expectThrowsWith([&] { TimeScale::fromLambdaSamples(g, lambda); }, "t = 0.17");
  // positive samples whose interpolant dips below zero between them
  lambda.setOnes();
  lambda[50] = 0.01;
  lambda[51] = 0.01;
  Eigen::VectorXd slope = Eigen::VectorXd::Zero(g.samples);
  slope[50] = -50.0;
  slope[51] = 50.0;
  expectThrowsWith([&] { TimeScale::fromLambdaSamples(g, lambda, slope); }, "between samples 50 and 51");
  // sampled scales refuse a T1 beyond their domain
  lambda.setOnes();
  expectThrowsWith([&] { TimeScale::fromLambdaSamples(g, lambda).validateOn(2.0); }, "beyond");
}

TEST(TimeScale, SampledScalesIntegrateTheirInterpolantExactly) {
  const BaseGrid g = paperGrid(0.0025);
  Eigen::VectorXd lin(g.samples), dlin(g.samples), wave(g.samples), dwave(g.samples);
  const double w = 2.0 * M_PI / 1.8;
  for (int k = 0; k < g.samples; ++k) {
    const double t = g.time(k);
    lin[k] = 1.0 + 0.4 * t;
    dlin[k] = 0.4;
    wave[k] = 1.0 + 0.3 * std::sin(w * t);
    dwave[k] = 0.3 * w * std::cos(w * t);
  }
  // a linear lambda is reproduced exactly by both interpolants: r = r4
  const TimeScale r4 = TimeScale::polynomial({0.0, 1.0, 0.2});
  for (const TimeScale& s : {TimeScale::fromLambdaSamples(g, lin), TimeScale::fromLambdaSamples(g, lin, dlin)}) {
    for (int i = 0; i <= 97; ++i) {
      const double t = 1.8 * i / 97.0;
      EXPECT_NEAR(s.r(t), r4.r(t), 1e-13);
      EXPECT_NEAR(s.lambda(t), r4.lambda(t), 1e-13);
      EXPECT_NEAR(s.dlambda(t), 0.4, 1e-10);
    }
    EXPECT_NEAR(s.motionDuration(1.8), 2.448, 1e-13);
  }
  // a smooth lambda: r against the analytic integral
  const TimeScale hermite = TimeScale::fromLambdaSamples(g, wave, dwave);
  const TimeScale spline = TimeScale::fromLambdaSamples(g, wave);
  for (int i = 0; i <= 101; ++i) {
    const double t = 1.8 * i / 101.0;
    const double r_exact = t + 0.3 * (1.0 - std::cos(w * t)) / w;
    EXPECT_NEAR(hermite.r(t), r_exact, 1e-11);
    EXPECT_NEAR(spline.r(t), r_exact, 1e-8);
    EXPECT_NEAR(hermite.lambda(t), 1.0 + 0.3 * std::sin(w * t), 1e-10);
    EXPECT_NEAR(hermite.dlambda(t), 0.3 * w * std::cos(w * t), 1e-6);
  }
  // the Hermite lambda is C^1 across samples
  const double t = g.time(300), e = 1e-9;
  EXPECT_NEAR(hermite.dlambda(t - e), hermite.dlambda(t + e), 1e-6);
}

TEST(TimeScale, InverseMapIsExact) {
  const BaseGrid g = paperGrid(0.0025);
  Eigen::VectorXd wave(g.samples);
  for (int k = 0; k < g.samples; ++k) wave[k] = 0.6 + 0.3 * std::sin(3.0 * g.time(k));
  const std::vector<TimeScale> scales{TimeScale::uniform(3.0), TimeScale::polynomial({0.0, 1.0, 0.2}),
                                      TimeScale::polynomial({0.0, 0.8, -0.1, 0.05}),
                                      TimeScale::fromLambdaSamples(g, wave)};
  for (const auto& s : scales) {
    for (int i = 0; i <= 500; ++i) {
      const double t = 1.8 * i / 500.0;
      const double back = s.baseTime(s.r(t));
      EXPECT_NEAR(back, t, 1e-12) << s.describe();
      EXPECT_NEAR(s.r(back), s.r(t), 1e-12) << s.describe();
    }
  }
  EXPECT_THROW(scales[0].baseTime(-0.1), std::out_of_range);
  // r = t - t^2/2 peaks at r(1) = 0.5: s = 1 is never reached; r(0.5) = 0.375
  EXPECT_THROW(TimeScale::polynomial({0.0, 1.0, -0.5}).baseTime(1.0), std::out_of_range);
  EXPECT_NEAR(TimeScale::polynomial({0.0, 1.0, -0.5}).baseTime(0.375), 0.5, 1e-12);
  EXPECT_THROW(scales[3].baseTime(scales[3].r(1.8) + 0.01), std::out_of_range);
  EXPECT_THROW(scales[3].lambda(1.9), std::out_of_range);
}

TEST(TimeScale, InverseOfAScaleIncreasingOnlyOnItsInterval) {
  // lambda = 0.15 + 2.3328 t - 1.296 t^2: fast at both rest ends of [0, 1.8],
  // lambda < 0 after t = 1.862 s; the first guess s / 0.15 lies beyond it
  const TimeScale fast_ends = TimeScale::polynomial({0.0, 0.15, 1.1664, -0.432});
  fast_ends.validateOn(1.8);
  for (int i = 0; i <= 500; ++i) {
    const double t = 1.8 * i / 500.0;
    EXPECT_NEAR(fast_ends.baseTime(fast_ends.r(t)), t, 1e-12) << t;
  }
  EXPECT_THROW(fast_ends.baseTime(fast_ends.r(1.862) + 0.01), std::out_of_range);
}

// ---------------------------------------------------------------- resampling

TEST(Resampling, SampleCountRule) {
  EXPECT_EQ(motionSampleCount(TimeScale::uniform(3.0), 1.8, 0.002), 2701);          // 5.4 s, ends on T
  EXPECT_EQ(motionSampleCount(TimeScale::polynomial({0, 1, 0.2}), 1.8, 0.001), 2449);  // 2.448 s
  EXPECT_EQ(motionSampleCount(TimeScale::polynomial({0, 1, 0.2}), 1.8, 0.005), 490);   // last at 2.445 s
  EXPECT_THROW(motionSampleCount(TimeScale::uniform(1.0), 1.8, 0.0), std::invalid_argument);
}

TEST(Resampling, ReferenceInMotionTimeMatchesDirectKinematics) {
  const YawPitchPitchArm arm;
  const PaperPath path;
  const JointPath base = sampleJointPath(path, arm, paperGrid());
  // identity at the base period: exactly the base samples
  const MotionReference same = referenceInMotionTime(base, TimeScale::uniform(1.0), 0.0025);
  ASSERT_EQ(same.samples(), 721);
  EXPECT_EQ((same.q - base.q).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((same.qdd - base.qdd).cwiseAbs().maxCoeff(), 0.0);
  // r4 at 1 kHz against IK of the path at t = r^-1(s), and the chain rule
  const TimeScale r4 = TimeScale::polynomial({0.0, 1.0, 0.2});
  const MotionReference ref = referenceInMotionTime(base, r4, 0.001);
  ASSERT_EQ(ref.samples(), 2449);
  double wq = 0, wv = 0, wa = 0;
  for (int m = 0; m < ref.samples(); m += 3) {
    const double t = r4.baseTime(m * 0.001);
    const Eigen::Vector3d q = arm.inverse(path.position(t));
    const Eigen::Matrix3d J = arm.jacobian(q);
    const double a = 1.0 / r4.lambda(t), b = r4.dlambda(t);
    // motion-time derivatives of p(t(s)): dp/ds = a p', d2p/ds2 = a^2 p'' - a^3 b p'
    const Eigen::Vector3d ps = a * path.velocity(t);
    const Eigen::Vector3d pss = a * a * path.acceleration(t) - a * a * a * b * path.velocity(t);
    const Eigen::Vector3d qs = J.lu().solve(ps);
    const Eigen::Vector3d qss = J.lu().solve(pss - arm.jacobianDotTimesVelocity(q, qs));
    wq = std::max(wq, (ref.q.col(m) - q).cwiseAbs().maxCoeff());
    wv = std::max(wv, (ref.qd.col(m) - qs).cwiseAbs().maxCoeff());
    wa = std::max(wa, (ref.qdd.col(m) - qss).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(wq, 1e-10);
  EXPECT_LT(wv, 1e-8);
  EXPECT_LT(wa, 1e-5);
}

TEST(Resampling, BaseAndMotionTimeRoundTrips) {
  const BaseGrid g = paperGrid();
  const TimeScale r4 = TimeScale::polynomial({0.0, 1.0, 0.2});
  const double period = 0.001;
  const int M = motionSampleCount(r4, 1.8, period);
  auto signal = [](double s) { return Eigen::Vector2d(std::sin(2.0 * s) + 0.3 * s * s, std::cos(5.0 * s)); };
  Eigen::MatrixXd u(2, M);
  for (int m = 0; m < M; ++m) u.col(m) = signal(m * period);
  const Eigen::MatrixXd y = resampleToBaseGrid(u, period, r4, g);
  ASSERT_EQ(y.cols(), g.samples);
  double worst = 0.0;
  for (int k = 0; k < g.samples; ++k) worst = std::max(worst, (y.col(k) - signal(r4.r(g.time(k)))).norm());
  EXPECT_LT(worst, 1e-7);  // cubic Hermite, O(period^3)
  const Eigen::MatrixXd back = resampleToMotionTime(y, r4, g, period);
  ASSERT_EQ(back.cols(), M);
  EXPECT_LT((back - u).cwiseAbs().maxCoeff(), 1e-6);  // base grid step 2.5 ms
  // uniform scale whose times coincide with samples: exact both ways
  const TimeScale k3 = TimeScale::uniform(3.0);
  Eigen::MatrixXd u3(2, motionSampleCount(k3, 1.8, 0.0025));
  for (int m = 0; m < u3.cols(); ++m) u3.col(m) = signal(m * 0.0025);
  const Eigen::MatrixXd y3 = resampleToBaseGrid(u3, 0.0025, k3, g);
  for (int k = 0; k < g.samples; ++k) EXPECT_EQ((y3.col(k) - u3.col(3 * k)).norm(), 0.0);
  EXPECT_EQ((resampleToMotionTime(y3, k3, g, 0.0075) - y3).norm(), 0.0);
  // size errors
  EXPECT_THROW(resampleToBaseGrid(u.leftCols(100), period, r4, g), std::invalid_argument);
  EXPECT_THROW(resampleToMotionTime(y.leftCols(100), r4, g, period), std::invalid_argument);
}

// A zero-order hold's current: the trapezoid mean over each period is exact
// for a signal linear within the period, puts a step inside a period at its
// share of the period, and reads the last sample past the end.
TEST(PeriodMeans, ExactForRampsStepsWeightedAndEndHeld) {
  constexpr int sub = 8;
  Eigen::MatrixXd fine(2, 8 * 3 + 1);
  for (Eigen::Index i = 0; i < fine.cols(); ++i) {
    const double t = static_cast<double>(i) / sub;  // in periods
    fine(0, i) = 2.0 * t + 1.0;
    fine(1, i) = i >= 2 ? 1.0 : 0.0;                  // a step 2/8 into period 0
  }
  const Eigen::MatrixXd m = periodMeans(fine, sub, 4);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(m(0, k), 2.0 * (k + 0.5) + 1.0, 1e-12) << k;
  EXPECT_NEAR(m(0, 3), fine(0, fine.cols() - 1), 1e-12);  // past the end: the last sample held
  EXPECT_NEAR(m(1, 0), (6.0 + 0.5) / sub, 1e-12);            // samples 2..7 whole, 8 half (trapezoid)
  EXPECT_NEAR(m(1, 1), 1.0, 1e-12);
  EXPECT_THROW(periodMeans(fine, 0, 2), std::invalid_argument);
  EXPECT_THROW(periodMeans(fine, sub, 0), std::invalid_argument);
  EXPECT_THROW(periodMeans(Eigen::MatrixXd(2, 0), sub, 1), std::invalid_argument);
}

}  // namespace
}  // namespace undertow
