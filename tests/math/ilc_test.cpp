// The PD-type ILC law on a linear test system, the zero-phase Q filter, and
// the paper's (18).
#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "undertow/math/ilc.hpp"

namespace undertow {
namespace {

// A discrete double integrator per joint (exact zero-order-hold step) under
// PD feedback, the way a trial runs (feedforward u plus feedback):
// x+ = x + h v + h^2/2 w, v+ = v + h w, w = u + kp e + kd de, started on the
// reference. Returns the position error e and velocity error de.
void runTrial(const Eigen::MatrixXd& u, double h, const Eigen::MatrixXd& q_ref, const Eigen::MatrixXd& qd_ref,
              Eigen::MatrixXd& e, Eigen::MatrixXd& de) {
  const double kp = 100.0, kd = 20.0;
  const Eigen::Index M = u.cols();
  Eigen::MatrixXd x(u.rows(), M), v(u.rows(), M);
  x.col(0) = q_ref.col(0);
  v.col(0) = qd_ref.col(0);
  for (Eigen::Index m = 0; m + 1 < M; ++m) {
    const Eigen::VectorXd w = u.col(m) + kp * (q_ref.col(m) - x.col(m)) + kd * (qd_ref.col(m) - v.col(m));
    x.col(m + 1) = x.col(m) + h * v.col(m) + 0.5 * h * h * w;
    v.col(m + 1) = v.col(m) + h * w;
  }
  e = q_ref - x;
  de = qd_ref - v;
}

TEST(IlcLaw, ConvergesOnAFeedbackControlledDoubleIntegrator) {
  const double h = 0.001;
  const int M = 2001;
  Eigen::MatrixXd q_ref(2, M), qd_ref(2, M);
  for (int m = 0; m < M; ++m) {
    const double s = m * h / 2.0;  // minimum-jerk rest-to-rest over 2 s
    const double p = 10 * std::pow(s, 3) - 15 * std::pow(s, 4) + 6 * std::pow(s, 5);
    const double dp = (30 * s * s - 60 * s * s * s + 30 * s * s * s * s) / 2.0;
    q_ref(0, m) = p;
    qd_ref(0, m) = dp;
    q_ref(1, m) = -0.5 * p;
    qd_ref(1, m) = -0.5 * dp;
  }
  for (double cutoff : {0.0, 20.0}) {
    IlcGains gains;
    gains.phi = Eigen::Vector2d(100.0, 100.0);
    gains.gamma = Eigen::Vector2d(20.0, 20.0);
    gains.shift = 1;  // u(m) first shows in v(m + 1)
    gains.q_cutoff_hz = cutoff;
    Eigen::MatrixXd u = Eigen::MatrixXd::Zero(2, M), e, de;
    std::vector<double> rms;
    for (int it = 0; it < 40; ++it) {
      runTrial(u, h, q_ref, qd_ref, e, de);
      rms.push_back(std::sqrt(e.squaredNorm() / static_cast<double>(e.size())));
      u = ilcUpdate(u, e, de, h, gains);
    }
    EXPECT_GT(rms.front(), 1e-3);
    EXPECT_LT(rms.back(), 1e-3 * rms.front()) << "cutoff " << cutoff;
    for (std::size_t i = 5; i < rms.size(); i += 5) EXPECT_LT(rms[i], rms[i - 5]) << "iteration " << i;
  }
}

TEST(IlcLaw, SegmentsAtTheRestsLearnTheKinkOfAFastStart) {
  // A trial with dwells: rest, a fast motion whose acceleration (the current
  // of a double integrator) leaves 0 with a slope, rest. With the Q filter
  // across the kinks the learned input stays smeared there; cut at them, it
  // comes 4x closer to the true input (the rest of the error is the Q
  // filter's bias on the input's curvature, as inside any segment).
  const double h = 0.001;
  const int dwell = 300, motion = 600, M = 2 * dwell + motion;
  const double T = motion * h;
  Eigen::MatrixXd q_ref(1, M), qd_ref(1, M), u_true = Eigen::MatrixXd::Zero(1, M);
  for (int m = 0; m < M; ++m) {
    const double s = std::clamp((m - dwell) * h, 0.0, T) / T;  // quintic rest-to-rest
    q_ref(0, m) = 10 * std::pow(s, 3) - 15 * std::pow(s, 4) + 6 * std::pow(s, 5);
    qd_ref(0, m) = (30 * s * s - 60 * s * s * s + 30 * s * s * s * s) / T;
    u_true(0, m) = (m > dwell && m < dwell + motion) ? (60 * s - 180 * s * s + 120 * s * s * s) / (T * T) : 0.0;
  }
  double error[2];
  for (int cut = 0; cut < 2; ++cut) {
    IlcGains gains;
    gains.phi = Eigen::VectorXd::Constant(1, 100.0);
    gains.gamma = Eigen::VectorXd::Constant(1, 20.0);
    gains.shift = 1;
    gains.q_cutoff_hz = 10.0;
    if (cut) gains.q_segments = {dwell, dwell + motion};
    Eigen::MatrixXd u = Eigen::MatrixXd::Zero(1, M), e, de;
    for (int it = 0; it < 60; ++it) {
      runTrial(u, h, q_ref, qd_ref, e, de);
      u = ilcUpdate(u, e, de, h, gains);
    }
    error[cut] = (u - u_true).middleCols(dwell, motion).cwiseAbs().maxCoeff();
  }
  const double peak = u_true.cwiseAbs().maxCoeff();
  EXPECT_GT(error[0], 0.05 * peak);
  // measured: 1.81 across the kinks, 0.44 cut (at the motion's last sample)
  EXPECT_LT(error[1], 0.3 * error[0]) << error[0] << " " << error[1];
}

TEST(IlcLaw, UpdateIsTheDocumentedFormula) {
  Eigen::MatrixXd u(1, 4), e(1, 4), de(1, 4);
  u << 1, 2, 3, 4;
  e << 0.1, 0.2, 0.3, 0.4;
  de << 1, 2, 3, 4;
  IlcGains g;
  g.phi = Eigen::VectorXd::Constant(1, 10.0);
  g.gamma = Eigen::VectorXd::Constant(1, 0.5);
  g.shift = 2;
  const Eigen::MatrixXd next = ilcUpdate(u, e, de, 0.01, g);
  // m = 0 uses sample 2, m = 1 sample 3, m = 2, 3 the last sample
  EXPECT_DOUBLE_EQ(next(0, 0), 1 + 3 + 1.5);
  EXPECT_DOUBLE_EQ(next(0, 1), 2 + 4 + 2.0);
  EXPECT_DOUBLE_EQ(next(0, 2), 3 + 4 + 2.0);
  EXPECT_DOUBLE_EQ(next(0, 3), 4 + 4 + 2.0);
}

TEST(IlcLaw, SizeAndParameterErrorsAreClear) {
  const Eigen::MatrixXd u = Eigen::MatrixXd::Zero(3, 10);
  IlcGains g;
  g.phi = Eigen::Vector3d::Ones();
  g.gamma = Eigen::Vector3d::Ones();
  try {
    ilcUpdate(u, Eigen::MatrixXd::Zero(3, 9), u, 0.01, g);
    FAIL();
  } catch (const std::invalid_argument& ex) {
    EXPECT_NE(std::string(ex.what()).find("e is 3 x 9"), std::string::npos) << ex.what();
  }
  EXPECT_THROW(ilcUpdate(u, u, Eigen::MatrixXd::Zero(2, 10), 0.01, g), std::invalid_argument);
  IlcGains short_gains = g;
  short_gains.phi = Eigen::Vector2d::Ones();
  EXPECT_THROW(ilcUpdate(u, u, u, 0.01, short_gains), std::invalid_argument);
  IlcGains bad = g;
  bad.shift = -1;
  EXPECT_THROW(ilcUpdate(u, u, u, 0.01, bad), std::invalid_argument);
  bad = g;
  bad.q_cutoff_hz = 60.0;  // above Nyquist at 100 Hz
  EXPECT_THROW(ilcUpdate(u, u, u, 0.01, bad), std::invalid_argument);
  bad.q_cutoff_hz = 5.0;
  bad.q_order = 3;
  EXPECT_THROW(ilcUpdate(u, u, u, 0.01, bad), std::invalid_argument);
  EXPECT_THROW(ilcUpdate(u, u, u, 0.0, g), std::invalid_argument);
  Eigen::MatrixXd nan_e = u;
  nan_e(1, 3) = NAN;
  EXPECT_THROW(ilcUpdate(u, nan_e, u, 0.01, g), std::invalid_argument);
}

TEST(QFilter, IsZeroPhaseWithSquaredButterworthMagnitude) {
  const double h = 0.001, fc = 10.0;
  const int n = 4001;
  for (int order : {1, 2}) {
    // a symmetric pulse keeps its centre (no delay) and its symmetry
    Eigen::MatrixXd pulse(1, n);
    for (int m = 0; m < n; ++m) pulse(0, m) = std::exp(-std::pow((m - 2000) * h / 0.05, 2));
    const Eigen::MatrixXd y = zeroPhaseLowPass(pulse, h, fc, order);
    double mass = 0, moment = 0, asym = 0;
    for (int m = 0; m < n; ++m) {
      mass += y(0, m);
      moment += y(0, m) * m;
      asym = std::max(asym, std::abs(y(0, m) - y(0, n - 1 - m)));
    }
    EXPECT_NEAR(moment / mass, 2000.0, 1e-6) << order;
    EXPECT_LT(asym, 1e-9) << order;
    Eigen::Index peak;
    y.row(0).maxCoeff(&peak);
    EXPECT_EQ(peak, 2000);
    // magnitude |H|^2: 0.5 at the cutoff, ~1 well below, in phase
    for (double f : {fc, 0.1 * fc}) {
      Eigen::MatrixXd s(1, n);
      for (int m = 0; m < n; ++m) s(0, m) = std::sin(2 * M_PI * f * m * h);
      const Eigen::MatrixXd ys = zeroPhaseLowPass(s, h, fc, order);
      // least-squares fit of A sin + B cos in the middle
      double ss = 0, sc = 0, cc = 0, ys_s = 0, ys_c = 0;
      for (int m = 1000; m < 3000; ++m) {
        const double sn = std::sin(2 * M_PI * f * m * h), cs = std::cos(2 * M_PI * f * m * h);
        ss += sn * sn;
        sc += sn * cs;
        cc += cs * cs;
        ys_s += ys(0, m) * sn;
        ys_c += ys(0, m) * cs;
      }
      const double det = ss * cc - sc * sc;
      const double A = (ys_s * cc - ys_c * sc) / det, B = (ys_c * ss - ys_s * sc) / det;
      const double expected = (f == fc) ? 0.5 : 1.0 / (1.0 + std::pow(std::tan(M_PI * f * h) / std::tan(M_PI * fc * h), 2 * order));
      EXPECT_NEAR(A, expected, 1e-6) << "order " << order << " f " << f;
      EXPECT_NEAR(B, 0.0, 1e-6) << "order " << order << " f " << f;
    }
    // constants pass unchanged; ramps too, including at the edges, up to the
    // decay of the start-up transient over the padding (3 / fc)
    Eigen::MatrixXd ramp(1, 600), level = Eigen::MatrixXd::Constant(1, 600, 2.5);
    for (int m = 0; m < 600; ++m) ramp(0, m) = 2.0 + 0.01 * m;
    EXPECT_LT((zeroPhaseLowPass(level, h, fc, order) - level).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((zeroPhaseLowPass(ramp, h, fc, order) - ramp).cwiseAbs().maxCoeff(), 1e-6 * 8.0);
  }
}

TEST(QFilter, SegmentsKeepTheKinksAtTheirBoundaries) {
  // a rest (constant), a motion leaving it with a finite slope, a rest again:
  // the current of a trial with dwells. Cut at the two kinks, every segment is
  // a constant or a ramp and passes the filter unchanged; filtered across,
  // the kinks are smeared by ~1/fc.
  const double h = 0.001;
  const int dwell = 300, motion = 400, M = 2 * dwell + motion;
  Eigen::MatrixXd u(1, M);
  for (int m = 0; m < M; ++m) {
    const int k = std::clamp(m - dwell, 0, motion);
    u(0, m) = 0.2 + 1.5 * h * k;
  }
  const Eigen::MatrixXd zero = Eigen::MatrixXd::Zero(1, M);
  IlcGains g;
  g.phi = g.gamma = Eigen::VectorXd::Zero(1);
  g.q_cutoff_hz = 10.0;
  const double smeared = (ilcUpdate(u, zero, zero, h, g) - u).cwiseAbs().maxCoeff();
  g.q_segments = {dwell, dwell + motion};
  const double kept = (ilcUpdate(u, zero, zero, h, g) - u).cwiseAbs().maxCoeff();
  EXPECT_GT(smeared, 0.005);  // ~ slope / (2 pi fc)
  EXPECT_LT(kept, 1e-5);
  g.q_segments = {dwell + motion, dwell};
  EXPECT_THROW(ilcUpdate(u, zero, zero, h, g), std::invalid_argument);
  g.q_segments = {0};
  EXPECT_THROW(ilcUpdate(u, zero, zero, h, g), std::invalid_argument);
}

TEST(EndEffectorRmsError, MatchesAConstantKnownOffset) {
  const YawPitchPitchArm arm;
  const Eigen::Vector3d q0(0.2, 0.5, -1.5);
  const double delta = 0.01;
  Eigen::MatrixXd q_ref(3, 50), q(3, 50);
  for (int m = 0; m < 50; ++m) {
    q_ref.col(m) = q0;
    q.col(m) = q0 + Eigen::Vector3d(delta, 0, 0);
  }
  const Eigen::Vector3d d = arm.forward(q0) - arm.geometry().base;
  const double rho = std::hypot(d.x(), d.y());
  EXPECT_NEAR(endEffectorRmsErrorMm(arm, q_ref, q, 0.001), 1000.0 * 2.0 * rho * std::sin(delta / 2), 1e-9);
  EXPECT_EQ(endEffectorRmsErrorMm(arm, q_ref, q_ref, 0.001), 0.0);
  EXPECT_THROW(endEffectorRmsErrorMm(arm, q_ref, q.leftCols(10), 0.001), std::invalid_argument);
}

}  // namespace
}  // namespace undertow
