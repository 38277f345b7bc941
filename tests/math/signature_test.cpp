// Structure (S), signature recovery and synthesis on the analytic plant.
#include <algorithm>
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include <Eigen/Dense>

#include "undertow/math/cartesian_path.hpp"
#include "undertow/math/reference_arm_dynamics.hpp"
#include "undertow/math/resampling.hpp"
#include "undertow/math/signature.hpp"

namespace undertow {
namespace {

// The model's inverse dynamics along the motion on `scale`, evaluated at the
// instants s = r(t_k) (so on the base grid): qd = a q1', qdd = a^2 q1'' - a^3 b q1'.
Eigen::MatrixXd modelPatternOnBaseGrid(const ReferenceArmDynamics& model, const JointPath& base,
                                       const TimeScale& scale) {
  Eigen::MatrixXd y(3, base.grid.samples);
  for (int k = 0; k < base.grid.samples; ++k) {
    const double t = base.grid.time(k);
    const double a = 1.0 / scale.lambda(t), b = scale.dlambda(t);
    const Eigen::Vector3d qd = a * base.qd.col(k);
    const Eigen::Vector3d qdd = a * a * base.qdd.col(k) - a * a * a * b * base.qd.col(k);
    y.col(k) = model.inverseDynamics(base.q.col(k), qd, qdd);
  }
  return y;
}

// The model's pattern in the motion's own time at `period`.
Eigen::MatrixXd modelPatternInMotionTime(const ReferenceArmDynamics& model, const JointPath& base,
                                         const TimeScale& scale, double period) {
  const MotionReference ref = referenceInMotionTime(base, scale, period);
  Eigen::MatrixXd u(3, ref.samples());
  for (int m = 0; m < ref.samples(); ++m) u.col(m) = model.inverseDynamics(ref.q.col(m), ref.qd.col(m), ref.qdd.col(m));
  return u;
}

double relativeError(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(1e-300, b.cwiseAbs().maxCoeff());
}

class SignatureTest : public ::testing::Test {
 protected:
  ReferenceArmDynamics model;
  JointPath base = sampleJointPath(PaperPath(), YawPitchPitchArm(), paperGrid());
  std::vector<TimeScale> paper_scales{TimeScale::uniform(1.0), TimeScale::uniform(3.0), TimeScale::uniform(1.5),
                                      TimeScale::polynomial({0.0, 1.0, 0.2})};
  std::vector<Eigen::MatrixXd> exactPatterns(const std::vector<TimeScale>& scales) const {
    std::vector<Eigen::MatrixXd> ys;
    for (const auto& s : scales) ys.push_back(modelPatternOnBaseGrid(model, base, s));
    return ys;
  }
  void lambdaOf(const TimeScale& s, Eigen::VectorXd& l, Eigen::VectorXd& dl) const {
    l.resize(base.grid.samples);
    dl.resize(base.grid.samples);
    for (int k = 0; k < base.grid.samples; ++k) {
      l[k] = s.lambda(base.grid.time(k));
      dl[k] = s.dlambda(base.grid.time(k));
    }
  }
};

TEST_F(SignatureTest, RecoveredSignatureEqualsTheModelsOwn) {
  const DynamicsSignature sig = recoverSignatureOnBaseGrid(paper_scales, exactPatterns(paper_scales), base.grid);
  const DynamicsSignature ref = signatureFromModel(model, base);
  EXPECT_LT(relativeError(sig.f1, ref.f1), 1e-9);
  EXPECT_LT(relativeError(sig.f2, ref.f2), 1e-9);
  EXPECT_LT(relativeError(sig.f3, ref.f3), 1e-9);
  EXPECT_LT(relativeError(sig.f4, ref.f4), 1e-9);
  // the reported conditioning is the worst 2-norm condition number (SVD reference)
  double worst = 0.0;
  for (int k = 0; k < base.grid.samples; ++k) {
    Eigen::Matrix4d A;
    for (int i = 0; i < 4; ++i) {
      const double t = base.grid.time(k), a = 1.0 / paper_scales[static_cast<std::size_t>(i)].lambda(t);
      A.row(i) << 1.0, a, a * a, -a * a * a * paper_scales[static_cast<std::size_t>(i)].dlambda(t);
    }
    const Eigen::Vector4d sv = Eigen::JacobiSVD<Eigen::Matrix4d>(A).singularValues();
    worst = std::max(worst, sv[0] / sv[3]);
  }
  EXPECT_NEAR(sig.condition_number, worst, 1e-10 * worst);
  EXPECT_GT(sig.condition_number, 10.0);
  EXPECT_LT(sig.condition_number, 1e3);
  // a max_condition below it is refused
  EXPECT_THROW(recoverSignatureOnBaseGrid(paper_scales, exactPatterns(paper_scales), base.grid, 0.5 * worst),
               std::invalid_argument);
}

TEST_F(SignatureTest, StructureHoldsToRoundOffAlongNewScales) {
  const DynamicsSignature sig = recoverSignatureOnBaseGrid(paper_scales, exactPatterns(paper_scales), base.grid);
  Eigen::VectorXd wave(base.grid.samples), dwave(base.grid.samples);
  for (int k = 0; k < base.grid.samples; ++k) {
    const double t = base.grid.time(k);
    wave[k] = 0.7 - 0.3 * std::sin(M_PI * t / 1.8);  // faster in the middle
    dwave[k] = -0.3 * M_PI / 1.8 * std::cos(M_PI * t / 1.8);
  }
  const std::vector<TimeScale> new_scales{TimeScale::uniform(0.7), TimeScale::uniform(2.2),
                                          TimeScale::polynomial({0.0, 0.8, -0.1, 0.05}),
                                          TimeScale::fromLambdaSamples(base.grid, wave, dwave),
                                          TimeScale::fromLambdaSamples(base.grid, wave)};
  for (const auto& s : new_scales) {
    Eigen::VectorXd l, dl;
    lambdaOf(s, l, dl);
    const Eigen::MatrixXd synthesized = synthesizeOnBaseGrid(sig, l, dl);
    EXPECT_LT(relativeError(synthesized, modelPatternOnBaseGrid(model, base, s)), 1e-9) << s.describe();
  }
}

TEST_F(SignatureTest, RecoveredSignatureReproducesEveryBasicPattern) {
  const auto ys = exactPatterns(paper_scales);
  const DynamicsSignature sig = recoverSignatureOnBaseGrid(paper_scales, ys, base.grid);
  for (std::size_t i = 0; i < paper_scales.size(); ++i) {
    Eigen::VectorXd l, dl;
    lambdaOf(paper_scales[i], l, dl);
    EXPECT_LT(relativeError(synthesizeOnBaseGrid(sig, l, dl), ys[i]), 1e-12) << i;
  }
}

TEST_F(SignatureTest, FivePatternLeastSquares) {
  std::vector<TimeScale> five = paper_scales;
  five.push_back(TimeScale::uniform(2.0));
  auto ys = exactPatterns(five);
  const DynamicsSignature sig = recoverSignatureOnBaseGrid(five, ys, base.grid);
  const DynamicsSignature ref = signatureFromModel(model, base);
  EXPECT_LT(relativeError(sig.f3, ref.f3), 1e-9);
  EXPECT_LT(relativeError(sig.f4, ref.f4), 1e-9);
  // with an inconsistent fifth pattern the solution is the least-squares one:
  // its residual is orthogonal to the design's columns
  ys[4].array() += 0.05;
  const DynamicsSignature noisy = recoverSignatureOnBaseGrid(five, ys, base.grid);
  const int k = 400;
  const double t = base.grid.time(k);
  Eigen::MatrixXd A(5, 4);
  Eigen::VectorXd y(5);
  for (int i = 0; i < 5; ++i) {
    const double a = 1.0 / five[static_cast<std::size_t>(i)].lambda(t), b = five[static_cast<std::size_t>(i)].dlambda(t);
    A.row(i) << 1.0, a, a * a, -a * a * a * b;
    y[i] = ys[static_cast<std::size_t>(i)](1, k);
  }
  const Eigen::Vector4d f(noisy.f1(1, k), noisy.f2(1, k), noisy.f3(1, k), noisy.f4(1, k));
  EXPECT_LT((A.transpose() * (y - A * f)).norm(), 1e-10);
  EXPECT_GT((y - A * f).norm(), 1e-3);
}

TEST_F(SignatureTest, PapersClosedFormAgreesWithTheNumericSolve) {
  const auto ys = exactPatterns(paper_scales);
  const DynamicsSignature sig = recoverSignatureOnBaseGrid(paper_scales, ys, base.grid);
  const double nodes[3] = {1.0, 1.0 / 3.0, 1.0 / 1.5};
  auto L = [&](int i, double a) {
    double v = 1.0;
    for (int m = 0; m < 3; ++m)
      if (m != i) v *= (a - nodes[m]) / (nodes[i] - nodes[m]);
    return v;
  };
  const TimeScale& r4 = paper_scales[3];
  double worst = 0.0;
  for (int k = 0; k < base.grid.samples; ++k) {
    const double t = base.grid.time(k);
    const double a4 = 1.0 / r4.lambda(t), b4 = r4.dlambda(t);
    const Eigen::Vector3d P = L(0, a4) * ys[0].col(k) + L(1, a4) * ys[1].col(k) + L(2, a4) * ys[2].col(k);
    const Eigen::Vector3d f4 = (P - ys[3].col(k)) / (a4 * a4 * a4 * b4);
    worst = std::max(worst, (f4 - sig.f4.col(k)).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-9 * sig.f4.cwiseAbs().maxCoeff());
}

TEST_F(SignatureTest, SingularAndBadDesignsAreRefused) {
  auto expectRefused = [&](const std::vector<TimeScale>& scales, const std::string& fragment) {
    try {
      recoverSignatureOnBaseGrid(scales, exactPatterns(scales), base.grid);
      ADD_FAILURE() << "expected refusal containing " << fragment;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  // two equal uniform scales
  expectRefused({TimeScale::uniform(1.0), TimeScale::uniform(3.0), TimeScale::uniform(3.0),
                 TimeScale::polynomial({0.0, 1.0, 0.2})},
                "condition number");
  // b4 = 0: four uniform scales cannot see f4
  expectRefused({TimeScale::uniform(1.0), TimeScale::uniform(3.0), TimeScale::uniform(1.5), TimeScale::uniform(2.0)},
                "t = 0 s");
  expectRefused({TimeScale::uniform(1.0), TimeScale::uniform(3.0), TimeScale::uniform(1.5)}, "at least 4");
  auto ys = exactPatterns(paper_scales);
  ys[2] = Eigen::MatrixXd(ys[2].topRows(2));
  try {
    recoverSignatureOnBaseGrid(paper_scales, ys, base.grid);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("pattern 2 has 2 joints"), std::string::npos) << e.what();
  }
  Eigen::VectorXd l = Eigen::VectorXd::Ones(base.grid.samples), dl = Eigen::VectorXd::Zero(base.grid.samples);
  const DynamicsSignature sig = signatureFromModel(model, base);
  l[5] = 0.0;
  EXPECT_THROW(synthesizeOnBaseGrid(sig, l, dl), std::invalid_argument);
  EXPECT_THROW(synthesizeOnBaseGrid(sig, l.head(10), dl), std::invalid_argument);
}

// The documented suggestion: the base motion fits the default limits, the
// uniform speed-up r = 0.8 t does not.
TEST_F(SignatureTest, SuggestedLimitsAdmitTheBaseMotionOnly) {
  const Eigen::Vector3d limit = model.parameters().torque_limit;
  auto peak = [&](const TimeScale& s) {
    const Eigen::MatrixXd y = modelPatternOnBaseGrid(model, base, s);
    return Eigen::Vector3d(y.rowwise().lpNorm<Eigen::Infinity>());
  };
  EXPECT_TRUE((peak(TimeScale::uniform(1.0)).array() < limit.array()).all());
  EXPECT_FALSE((peak(TimeScale::uniform(0.8)).array() < limit.array()).all());
}

// The whole chain in motion time at a 1 kHz control period: patterns recorded
// in their own time, resampled (cubic Hermite), recovered, synthesised for a
// new scale and mapped back to motion time. Coulomb friction is switched off
// here: its jump at a velocity reversal is not representable by any smooth
// interpolant and is covered by the base-grid tests above.
TEST_F(SignatureTest, MotionTimePipelineOnASmoothPlant) {
  ReferenceArmParameters p;
  p.coulomb.setZero();
  const ReferenceArmDynamics smooth(p);
  const double period = 0.001;
  std::vector<LearnedPattern> patterns;
  for (const auto& s : paper_scales) patterns.push_back({s, period, modelPatternInMotionTime(smooth, base, s, period)});
  const DynamicsSignature sig = recoverSignature(patterns, base.grid);
  const DynamicsSignature ref = signatureFromModel(smooth, base);
  EXPECT_LT(relativeError(sig.f1, ref.f1), 1e-6);
  EXPECT_LT(relativeError(sig.f3, ref.f3), 1e-4);
  EXPECT_LT(relativeError(sig.f4, ref.f4), 1e-3);
  const TimeScale r0 = TimeScale::polynomial({0.0, 0.8, -0.1, 0.05});
  const Eigen::MatrixXd u = synthesize(sig, r0, period);
  const Eigen::MatrixXd truth = modelPatternInMotionTime(smooth, base, r0, period);
  ASSERT_EQ(u.cols(), truth.cols());
  EXPECT_LT(relativeError(u, truth), 1e-5);
  // bad pattern sizes name the pattern
  patterns[1].u = Eigen::MatrixXd(patterns[1].u.leftCols(100));
  try {
    recoverSignature(patterns, base.grid);
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("pattern 1"), std::string::npos) << e.what();
  }
}

// Joint viscous friction imposed (recoverSignatureJointViscous): on exact
// patterns it returns the model's own f2 = B q1' (B = the model's viscous
// diagonal) and f1, f3, f4; with smooth errors in the learned patterns its
// input for a motion three times faster than the base (a = 3, where the
// optimum runs) is closer to the model's than the per-sample recovery's, whose
// f2/f3 split the basic motions (a <= 1) hardly determine.
TEST_F(SignatureTest, JointViscousRecoveryIsExactAndExtrapolatesBetter) {
  ReferenceArmParameters p;
  p.coulomb.setZero();
  const ReferenceArmDynamics smooth(p);
  const double period = 0.001;
  std::vector<LearnedPattern> exact, perturbed;
  int i = 0;
  for (const auto& s : paper_scales) {
    const Eigen::MatrixXd u = modelPatternInMotionTime(smooth, base, s, period);
    exact.push_back({s, period, u});
    Eigen::MatrixXd e(u.rows(), u.cols());
    for (int m = 0; m < u.cols(); ++m) {
      for (int j = 0; j < u.rows(); ++j) {
        const double sm = m * period;
        e(j, m) = 0.004 * u.row(j).cwiseAbs().maxCoeff() * std::sin((4.0 + 2.7 * i) * sm + 1.3 * i + 0.7 * j) *
                  std::sin(3.14159 * sm / (static_cast<double>(u.cols()) * period));
      }
    }
    perturbed.push_back({s, period, u + e});
    ++i;
  }
  const DynamicsSignature ref = signatureFromModel(smooth, base);
  const DynamicsSignature sig = recoverSignatureJointViscous(exact, base);
  EXPECT_LT(relativeError(sig.f1, ref.f1), 1e-6);
  EXPECT_LT(relativeError(sig.f2, ref.f2), 1e-5);
  EXPECT_LT(relativeError(sig.f3, ref.f3), 1e-4);
  EXPECT_LT(relativeError(sig.f4, ref.f4), 1e-3);
  const int k = base.grid.samples / 3;
  for (int j = 0; j < 3; ++j) EXPECT_NEAR(sig.f2(j, k) / base.qd(j, k), p.viscous[j], 1e-5 * p.viscous[j]) << j;

  const TimeScale fast = TimeScale::uniform(1.0 / 3.0);
  const Eigen::MatrixXd truth = modelPatternInMotionTime(smooth, base, fast, period);
  const Eigen::MatrixXd u_per_sample = synthesize(recoverSignature(perturbed, base.grid), fast, period);
  const Eigen::MatrixXd u_joint = synthesize(recoverSignatureJointViscous(perturbed, base), fast, period);
  ASSERT_EQ(u_joint.cols(), truth.cols());
  const double err_per_sample = (u_per_sample - truth).cwiseAbs().maxCoeff();
  const double err_joint = (u_joint - truth).cwiseAbs().maxCoeff();
  EXPECT_LT(err_joint, 0.5 * err_per_sample) << err_joint << " vs " << err_per_sample;
  std::printf("a = 3: worst input error %.4f (joint viscous) vs %.4f (per sample) N m\n", err_joint, err_per_sample);

  base.qd.conservativeResize(3, 10);
  EXPECT_THROW(recoverSignatureJointViscous(exact, base), std::invalid_argument);
}

// An arm that acts on a command `d` after it is written: the feedforward that
// makes it follow motion i is u_i(s + d). Taken as the current (the paper),
// those patterns give an input for a motion three times faster than the base
// that is off by the lead, amplified; delayed back first (delayedPattern),
// the recovery is the model's own again except next to the start, where the
// pattern holds its first sample.
TEST_F(SignatureTest, DelayedPatternsRecoverTheSignatureOfADelayedArm) {
  ReferenceArmParameters p;
  p.coulomb.setZero();
  const ReferenceArmDynamics smooth(p);
  const double period = 0.001, d = 2 * period;
  std::vector<LearnedPattern> leading, back;
  for (const auto& s : paper_scales) {
    const Eigen::MatrixXd u = modelPatternInMotionTime(smooth, base, s, period);
    LearnedPattern ff{s, period, u};
    for (Eigen::Index m = 0; m < u.cols(); ++m) ff.u.col(m) = u.col(std::min<Eigen::Index>(m + 2, u.cols() - 1));
    leading.push_back(ff);
    back.push_back(delayedPattern(ff, d));
    for (Eigen::Index m = 2; m < u.cols(); ++m) ASSERT_EQ(back.back().u.col(m), u.col(m)) << m;
    ASSERT_EQ(back.back().u.col(0), u.col(2));
  }
  const TimeScale fast = TimeScale::uniform(1.0 / 3.0);
  const Eigen::MatrixXd truth = modelPatternInMotionTime(smooth, base, fast, period);
  const Eigen::Index from = truth.cols() / 20;  // past the start, where `back` holds its first sample
  auto worst = [&](const std::vector<LearnedPattern>& ps) {
    const Eigen::MatrixXd u = synthesize(recoverSignatureJointViscous(ps, base), fast, period);
    return (u - truth).middleCols(from, truth.cols() - 2 * from).cwiseAbs().maxCoeff();
  };
  const double err_leading = worst(leading), err_back = worst(back);
  EXPECT_LT(err_back, 0.05 * err_leading) << err_back << " vs " << err_leading;
  std::printf("a = 3, arm acting 2 ms late: worst input error %.5f (patterns delayed back) vs %.5f (taken as the current) N m\n",
              err_back, err_leading);

  // a fractional delay interpolates linearly: a ramp moves by exactly delay / period samples
  LearnedPattern ramp{TimeScale::uniform(1.0), period, Eigen::RowVectorXd::LinSpaced(50, 0.0, 49.0)};
  const LearnedPattern r = delayedPattern(ramp, 1.5 * period);
  for (Eigen::Index m = 2; m < 50; ++m) EXPECT_NEAR(r.u(0, m), static_cast<double>(m) - 1.5, 1e-12) << m;
  EXPECT_EQ(r.u(0, 0), 0.0);
  EXPECT_EQ(delayedPattern(ramp, 0.0).u, ramp.u);
  EXPECT_THROW(delayedPattern(ramp, -1e-3), std::invalid_argument);
  EXPECT_THROW(delayedPattern(ramp, std::nan("")), std::invalid_argument);
  ramp.period = 0.0;
  EXPECT_THROW(delayedPattern(ramp, 1e-3), std::invalid_argument);
}

}  // namespace
}  // namespace undertow
