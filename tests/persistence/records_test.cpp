// Typed records: bit-exact round trips of every record, through the store too;
// damaged payloads throw DecodeError and never yield a partial record.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <random>

#include "../support/test_support.hpp"
#include "undertow/persistence/records.hpp"

namespace up = undertow::persistence;
namespace ug = undertow::gateway;
using undertow::BaseGrid;
using undertow::DynamicsSignature;
using undertow::LearnedPattern;
using undertow::TimeScale;

namespace {

Eigen::MatrixXd randomMatrix(int rows, int cols, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> dist(0.0, 3.0);
  Eigen::MatrixXd m(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) m(i, j) = dist(gen);
  return m;
}

using undertow::test::sameBits;
bool sameBits(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

ug::TrialResult abortedTrial() {
  ug::TrialResult r;
  r.status = ug::TrialStatus::Aborted;
  r.reason = "joint 2 left [q_min, q_max] at sample 37";
  r.period_s = 0.001;
  r.samples_completed = 37;
  r.q = randomMatrix(3, 50, 1);
  r.qd = randomMatrix(3, 50, 2);
  r.u = randomMatrix(3, 50, 3);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  r.u.col(37).setConstant(nan);
  r.q.rightCols(12).setConstant(nan);
  r.qd.rightCols(12).setConstant(nan);
  r.u.rightCols(12).setConstant(nan);
  r.q_true = randomMatrix(3, 50, 4);
  r.hold_q = randomMatrix(3, 20, 5);
  r.hold_qd = randomMatrix(3, 20, 6);
  r.hold_u = randomMatrix(3, 20, 7);
  r.saturation_count = Eigen::VectorXi(3);
  r.saturation_count << 0, 4, 123;
  r.rms_joint_error_rad = 0.0123;
  r.max_abs_joint_error_rad = 0.0456;
  r.max_period_jitter_s = 3.1e-5;
  r.median_period_jitter_s = 1.2e-6;
  r.p99_period_jitter_s = 2.2e-5;
  r.overruns = 2;
  r.wall_time_s = std::numeric_limits<double>::infinity();
  return r;
}

void expectSameTrial(const ug::TrialResult& a, const ug::TrialResult& b) {
  EXPECT_EQ(a.status, b.status);
  EXPECT_EQ(a.reason, b.reason);
  EXPECT_TRUE(sameBits(a.period_s, b.period_s));
  EXPECT_EQ(a.samples_completed, b.samples_completed);
  EXPECT_TRUE(sameBits(a.q, b.q));
  EXPECT_TRUE(sameBits(a.qd, b.qd));
  EXPECT_TRUE(sameBits(a.u, b.u));
  EXPECT_TRUE(sameBits(a.q_true, b.q_true));
  EXPECT_TRUE(sameBits(a.hold_q, b.hold_q));
  EXPECT_TRUE(sameBits(a.hold_qd, b.hold_qd));
  EXPECT_TRUE(sameBits(a.hold_u, b.hold_u));
  EXPECT_EQ(a.saturation_count, b.saturation_count);
  EXPECT_TRUE(sameBits(a.rms_joint_error_rad, b.rms_joint_error_rad));
  EXPECT_TRUE(sameBits(a.max_abs_joint_error_rad, b.max_abs_joint_error_rad));
  EXPECT_TRUE(sameBits(a.max_period_jitter_s, b.max_period_jitter_s));
  EXPECT_TRUE(sameBits(a.median_period_jitter_s, b.median_period_jitter_s));
  EXPECT_TRUE(sameBits(a.p99_period_jitter_s, b.p99_period_jitter_s));
  EXPECT_EQ(a.overruns, b.overruns);
  EXPECT_TRUE(sameBits(a.wall_time_s, b.wall_time_s));
}

DynamicsSignature signature() {
  DynamicsSignature s;
  s.grid.dt = 0.0025;
  s.grid.samples = 41;
  s.f1 = randomMatrix(3, 41, 11);
  s.f2 = randomMatrix(3, 41, 12);
  s.f3 = randomMatrix(3, 41, 13);
  s.f4 = randomMatrix(3, 41, 14);
  s.condition_number = 17.25;
  return s;
}

// A sampled scale on a grid whose dt is not short in decimal (as a planner's
// T1 / (N - 1) grid), through both factories.
TimeScale sampledScale(bool with_slopes) {
  BaseGrid grid;
  grid.samples = 61;
  grid.dt = 0.7 / 60.0;
  Eigen::VectorXd lambda(grid.samples), dlambda(grid.samples);
  for (int k = 0; k < grid.samples; ++k) {
    const double t = grid.time(k);
    lambda[k] = 1.5 + 0.4 * std::sin(5.0 * t);
    dlambda[k] = 2.0 * std::cos(5.0 * t);
  }
  return with_slopes ? TimeScale::fromLambdaSamples(grid, lambda, dlambda) : TimeScale::fromLambdaSamples(grid, lambda);
}

class TempStore {
 public:
  TempStore() {
    char pattern[] = "/tmp/undertow-records-XXXXXX";
    const char* made = ::mkdtemp(pattern);
    if (made == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = made;
  }
  ~TempStore() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

}  // namespace

TEST(Records, EigenMatrixEncodingIsRowsColsThenLittleEndianColumnMajor) {
  up::BinaryWriter out;
  Eigen::MatrixXd m(2, 3);
  m << 1, 2, 3, 4, 5, 6;
  out.matrix(m);
  const up::Bytes& b = out.bytes();
  ASSERT_EQ(b.size(), 8u + 6u * 8u);
  EXPECT_EQ(b[0], 2);  // rows, little-endian u32
  EXPECT_EQ(b[1] | b[2] | b[3], 0);
  EXPECT_EQ(b[4], 3);  // cols
  // Second stored double is m(1, 0) = 4.0 = 0x4010000000000000.
  const up::Bytes four = {0, 0, 0, 0, 0, 0, 0x10, 0x40};
  EXPECT_TRUE(std::equal(four.begin(), four.end(), b.begin() + 16));
  up::BinaryReader in(b);
  EXPECT_TRUE(sameBits(in.matrix("m"), m));
  in.expectEnd("m");
}

TEST(Records, MatrixSizeChecksRefuseLyingDimensions) {
  up::BinaryWriter out;
  out.matrix(randomMatrix(3, 4, 1));
  up::Bytes b = out.take();
  up::Bytes lying = b;
  lying[4] = 5;  // cols 4 -> 5: one more column than the bytes hold
  up::BinaryReader in1(lying);
  EXPECT_THROW(in1.matrix("u"), up::DecodeError);
  up::Bytes huge = b;
  huge[3] = 0x7F;  // rows ~ 2^30: above the bound
  up::BinaryReader in2(huge);
  try {
    in2.matrix("feedforward");
    FAIL() << "no DecodeError";
  } catch (const up::DecodeError& e) {
    EXPECT_NE(std::string(e.what()).find("feedforward"), std::string::npos) << e.what();
  }
  up::Bytes shortened(b.begin(), b.end() - 1);
  up::BinaryReader in3(shortened);
  EXPECT_THROW(in3.matrix("u"), up::DecodeError);
}

TEST(Records, TrialResultRoundTripsBitExactly) {
  const ug::TrialResult r = abortedTrial();
  expectSameTrial(up::decodeTrialResult(up::encodeTrialResult(r)), r);
  ug::TrialResult completed;
  completed.status = ug::TrialStatus::Completed;
  completed.period_s = 0.002;
  completed.samples_completed = 10;
  completed.q = randomMatrix(3, 10, 31);
  completed.qd = randomMatrix(3, 10, 32);
  completed.u = randomMatrix(3, 10, 33);
  completed.saturation_count = Eigen::VectorXi::Zero(3);
  expectSameTrial(up::decodeTrialResult(up::encodeTrialResult(completed)), completed);
}

TEST(Records, LearnedPatternRoundTripsEveryTimeScaleKind) {
  const std::vector<TimeScale> scales = {TimeScale::uniform(1.0), TimeScale::uniform(3.0),
                                         TimeScale::polynomial({0.0, 1.0, 0.2}),
                                         TimeScale::polynomial({0.0, 1.5, -0.1, 0.05})};
  for (const TimeScale& scale : scales) {
    LearnedPattern p{scale, 0.001, randomMatrix(3, 123, 41)};
    const LearnedPattern d = up::decodeLearnedPattern(up::encodeLearnedPattern(p));
    EXPECT_EQ(d.scale.kind(), scale.kind()) << scale.describe();
    EXPECT_EQ(d.scale.describe(), scale.describe());
    EXPECT_EQ(d.scale.polynomialCoefficients(), scale.polynomialCoefficients());
    EXPECT_TRUE(sameBits(d.period, p.period));
    EXPECT_TRUE(sameBits(d.u, p.u));
  }
}

TEST(Records, SquaredSpeedTimeScaleRoundTripsBitExactly) {
  BaseGrid g;
  g.dt = 0.05;
  g.samples = 15;
  Eigen::VectorXd x = (randomMatrix(g.samples, 1, 7).array().abs() + 0.5).matrix();
  const TimeScale scale = TimeScale::fromSquaredSpeedSamples(g, x);
  LearnedPattern p{scale, 0.001, randomMatrix(3, 20, 43)};
  const LearnedPattern d = up::decodeLearnedPattern(up::encodeLearnedPattern(p));
  ASSERT_EQ(d.scale.kind(), TimeScale::Kind::SquaredSpeed);
  EXPECT_TRUE(sameBits(d.scale.squaredSpeedSamples(), x));
  EXPECT_TRUE(sameBits(d.scale.r(0.33), scale.r(0.33)));
  // A bent scale (planner.bend_passes) keeps its bends (kind 4), so that it
  // resumes as the same motion; without bends the record is as before.
  Eigen::VectorXd bend = Eigen::VectorXd::Zero(g.samples - 1);
  bend(2) = 0.01;
  bend(7) = -0.02;
  const LearnedPattern bent{TimeScale::fromSquaredSpeedSamples(g, x, bend), 0.001, randomMatrix(3, 20, 43)};
  const up::Bytes plain_bytes = up::encodeLearnedPattern(p), bent_bytes = up::encodeLearnedPattern(bent);
  EXPECT_EQ(bent_bytes.size(), plain_bytes.size() + 8 + 8 * bend.size()) << "x, then the bends (u32 rows, u32 cols, values)";
  const LearnedPattern db = up::decodeLearnedPattern(bent_bytes);
  ASSERT_EQ(db.scale.kind(), TimeScale::Kind::SquaredSpeed);
  EXPECT_TRUE(sameBits(db.scale.squaredSpeedSamples(), x));
  EXPECT_TRUE(sameBits(db.scale.squaredSpeedBend(), bend));
  for (double t : {0.11, 0.125, 0.37, 0.69}) {  // inside the bent intervals 2 and 7, and elsewhere
    EXPECT_TRUE(sameBits(db.scale.r(t), bent.scale.r(t))) << t;
    EXPECT_TRUE(sameBits(db.scale.lambda(t), bent.scale.lambda(t))) << t;
  }
  EXPECT_NE(db.scale.r(0.37), scale.r(0.37)) << "the bend moves r";
}

TEST(Records, SampledTimeScaleRoundTripsToRounding) {
  for (bool with_slopes : {false, true}) {
    const TimeScale scale = sampledScale(with_slopes);
    LearnedPattern p{scale, 0.001, randomMatrix(3, 20, 42)};
    const LearnedPattern d = up::decodeLearnedPattern(up::encodeLearnedPattern(p));
    ASSERT_EQ(d.scale.kind(), TimeScale::Kind::Sampled);
    EXPECT_EQ(d.scale.describe(), scale.describe());
    const double T1 = 0.7;
    EXPECT_NEAR(d.scale.motionDuration(T1), scale.motionDuration(T1), 1e-13);
    // Between the nodes, not only at them: the same piecewise cubic.
    for (int i = 0; i <= 1000; ++i) {
      const double t = T1 * i / 1000.0;
      EXPECT_NEAR(d.scale.r(t), scale.r(t), 1e-13) << t;
      EXPECT_NEAR(d.scale.lambda(t), scale.lambda(t), 1e-12) << t;
      EXPECT_NEAR(d.scale.dlambda(t), scale.dlambda(t), 1e-10) << t;
    }
    // Same domain: both refuse beyond it.
    EXPECT_THROW(d.scale.lambda(T1 + 1e-6), std::out_of_range);
    EXPECT_TRUE(sameBits(d.u, p.u));
  }
}

TEST(Records, LearningProgressRoundTripsAndRefusesInconsistency) {
  up::LearningProgress p;
  p.motion_id = "r4";
  p.iteration = 3;
  p.learning_curve = {0.2, 0.05, 0.011};
  p.period_s = 0.001;
  p.feedforward = randomMatrix(3, 700, 51);
  const up::LearningProgress d = up::decodeLearningProgress(up::encodeLearningProgress(p));
  EXPECT_EQ(d.motion_id, p.motion_id);
  EXPECT_EQ(d.iteration, p.iteration);
  EXPECT_EQ(d.learning_curve, p.learning_curve);
  EXPECT_TRUE(sameBits(d.period_s, p.period_s));
  EXPECT_TRUE(sameBits(d.feedforward, p.feedforward));
  up::LearningProgress wrong = p;
  wrong.learning_curve.pop_back();
  EXPECT_THROW(up::encodeLearningProgress(wrong), std::invalid_argument);
  wrong = p;
  wrong.motion_id.clear();
  EXPECT_THROW(up::encodeLearningProgress(wrong), std::invalid_argument);
}

TEST(Records, DynamicsSignatureRoundTripsAndChecksSizes) {
  const DynamicsSignature s = signature();
  const DynamicsSignature d = up::decodeDynamicsSignature(up::encodeDynamicsSignature(s));
  EXPECT_TRUE(sameBits(d.grid.dt, s.grid.dt));
  EXPECT_EQ(d.grid.samples, s.grid.samples);
  EXPECT_TRUE(sameBits(d.f1, s.f1));
  EXPECT_TRUE(sameBits(d.f2, s.f2));
  EXPECT_TRUE(sameBits(d.f3, s.f3));
  EXPECT_TRUE(sameBits(d.f4, s.f4));
  EXPECT_TRUE(sameBits(d.condition_number, s.condition_number));
  DynamicsSignature bad = s;
  bad.f3 = randomMatrix(3, 40, 1);
  EXPECT_THROW(up::encodeDynamicsSignature(bad), std::invalid_argument);
}

TEST(Records, NonFiniteNumbersAreRefusedOnLoadNamingTheField) {
  LearnedPattern p{TimeScale::uniform(1.0), 0.001, randomMatrix(3, 20, 51)};
  p.u(1, 7) = std::nan("");
  try {
    up::decodeLearnedPattern(up::encodeLearnedPattern(p));
    FAIL() << "a NaN in a learned pattern was loaded";
  } catch (const up::DecodeError& e) {
    EXPECT_NE(std::string(e.what()).find("learned pattern u"), std::string::npos) << e.what();
  }
  DynamicsSignature s = signature();
  s.f2(0, 3) = INFINITY;
  EXPECT_THROW(up::decodeDynamicsSignature(up::encodeDynamicsSignature(s)), up::DecodeError);
  // A trial result: NaN after samples_completed (an abort) is by design, before it refused.
  ug::TrialResult r = abortedTrial();
  ASSERT_GT(r.samples_completed, 1);
  ug::TrialResult nan_inside = r;
  nan_inside.q(0, r.samples_completed - 1) = std::nan("");
  EXPECT_THROW(up::decodeTrialResult(up::encodeTrialResult(nan_inside)), up::DecodeError);
  EXPECT_NO_THROW(up::decodeTrialResult(up::encodeTrialResult(r)));
}

TEST(Records, WrongRecordTypeAndEveryTruncationThrowDecodeError) {
  const up::Bytes trial = up::encodeTrialResult(abortedTrial());
  EXPECT_THROW(up::decodeLearnedPattern(trial), up::DecodeError);
  EXPECT_THROW(up::decodeDynamicsSignature(trial), up::DecodeError);
  const up::Bytes pattern = up::encodeLearnedPattern({TimeScale::polynomial({0.0, 1.0, 0.2}), 0.001,
                                                      randomMatrix(3, 8, 61)});
  const up::Bytes progress = up::encodeLearningProgress({"r1", 1, {0.1}, 0.001, randomMatrix(3, 8, 62)});
  const up::Bytes sig = up::encodeDynamicsSignature(signature());
  // The payload layer is checked independently of the file CRC: every prefix
  // and one trailing byte are refused.
  auto everyPrefixThrows = [](const up::Bytes& full, auto decoder) {
    for (std::size_t n = 0; n < full.size(); ++n) {
      const up::Bytes prefix(full.begin(), full.begin() + static_cast<std::ptrdiff_t>(n));
      EXPECT_THROW(decoder(prefix), up::DecodeError) << "prefix of " << n << " bytes";
    }
    up::Bytes longer = full;
    longer.push_back(0);
    EXPECT_THROW(decoder(longer), up::DecodeError);
  };
  everyPrefixThrows(pattern, up::decodeLearnedPattern);
  everyPrefixThrows(progress, up::decodeLearningProgress);
  everyPrefixThrows(sig, up::decodeDynamicsSignature);
  everyPrefixThrows(up::encodeTrialResult(ug::TrialResult{}), up::decodeTrialResult);
}

TEST(Records, ThroughTheStoreAndDamageNamesTheFile) {
  TempStore dir;
  up::StateStore store(dir.path());
  const ug::TrialResult trial = abortedTrial();
  const LearnedPattern pattern{TimeScale::uniform(1.5), 0.001, randomMatrix(3, 30, 71)};
  const up::LearningProgress progress{"r2", 2, {0.3, 0.1}, 0.001, randomMatrix(3, 30, 72)};
  const DynamicsSignature sig = signature();
  up::save(store, "trial-r1-0004", trial);
  up::save(store, "pattern-r3", pattern);
  up::save(store, "progress-r2", progress);
  up::save(store, "signature", sig);
  expectSameTrial(up::loadTrialResult(store, "trial-r1-0004"), trial);
  EXPECT_TRUE(sameBits(up::loadLearnedPattern(store, "pattern-r3").u, pattern.u));
  EXPECT_EQ(up::loadLearningProgress(store, "progress-r2").learning_curve, progress.learning_curve);
  EXPECT_TRUE(sameBits(up::loadDynamicsSignature(store, "signature").f4, sig.f4));
  // Loading the wrong type names the file.
  try {
    up::loadDynamicsSignature(store, "pattern-r3");
    FAIL() << "no DecodeError";
  } catch (const up::DecodeError& e) {
    EXPECT_NE(std::string(e.what()).find(store.pathOf("pattern-r3")), std::string::npos) << e.what();
  }
  // A damaged file is a StateError naming it, never a partial record.
  std::filesystem::resize_file(store.pathOf("signature"), std::filesystem::file_size(store.pathOf("signature")) - 9);
  try {
    up::loadDynamicsSignature(store, "signature");
    FAIL() << "no StateError";
  } catch (const up::StateError& e) {
    EXPECT_NE(std::string(e.what()).find(store.pathOf("signature")), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("truncated"), std::string::npos) << e.what();
  }
  EXPECT_THROW(up::loadTrialResult(store, "never-written"), up::StateError);
}
