// The records a resume adds: LearnerCheckpoint and CampaignRecord round trip
// bit-exactly, refuse inconsistency, and every truncation, trailing byte or
// (through the store) bit flip is detected; FNV-1a-64 digests and the state
// directory layout.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <random>

#include "../support/test_support.hpp"
#include "undertow/persistence/digest.hpp"
#include "undertow/persistence/records.hpp"
#include "undertow/persistence/state_dir.hpp"

namespace up = undertow::persistence;
using undertow::TimeScale;

namespace {

Eigen::MatrixXd randomMatrix(int rows, int cols, unsigned seed) {
  std::mt19937 gen(seed);
  std::normal_distribution<double> dist(0.0, 1.0);
  Eigen::MatrixXd m(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) m(i, j) = dist(gen);
  return m;
}

using undertow::test::sameBits;
bool sameBits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) == 0);
}

up::LearnerCheckpoint checkpoint() {
  up::LearnerCheckpoint c;
  c.motion_id = "r4";
  c.fingerprint = 0x0123456789abcdefull;
  c.u_ff = randomMatrix(3, 40, 1);
  c.pattern = {TimeScale::polynomial({0.0, 1.0, 0.2}), 0.001, randomMatrix(3, 30, 2)};
  c.rms_mm = {13.9, 2.5, -0.0, std::numeric_limits<double>::quiet_NaN()};
  c.trial_wall_s = {0.015, 0.016, 0.017, std::numeric_limits<double>::infinity()};
  c.trials = 6;
  c.clamped_feedforward_samples = 3;
  c.converged = true;
  c.failure = "motion r4 trial 5 aborted: joint 2 left [q_min, q_max]";
  c.pattern_sum = randomMatrix(3, 30, 3);
  c.pattern_terms = 2;
  c.retries = 1;
  return c;
}

struct TempDir : undertow::test::TempDir {
  TempDir() : undertow::test::TempDir("undertow-ckpt") {}
};

void everyPrefixAndTrailingByteThrow(const up::Bytes& full, const std::function<void(const up::Bytes&)>& decode) {
  for (std::size_t n = 0; n < full.size(); ++n) {
    const up::Bytes prefix(full.begin(), full.begin() + static_cast<std::ptrdiff_t>(n));
    EXPECT_THROW(decode(prefix), up::DecodeError) << "prefix of " << n << " bytes";
  }
  up::Bytes longer = full;
  longer.push_back(0);
  EXPECT_THROW(decode(longer), up::DecodeError);
}

TEST(CheckpointRecords, LearnerCheckpointRoundTripsBitExactly) {
  const up::LearnerCheckpoint c = checkpoint();
  const up::LearnerCheckpoint d = up::decodeLearnerCheckpoint(up::encodeLearnerCheckpoint(c));
  EXPECT_EQ(d.motion_id, c.motion_id);
  EXPECT_EQ(d.fingerprint, c.fingerprint);
  EXPECT_TRUE(sameBits(d.u_ff, c.u_ff));
  EXPECT_EQ(d.pattern.scale.describe(), c.pattern.scale.describe());
  EXPECT_EQ(d.pattern.scale.polynomialCoefficients(), c.pattern.scale.polynomialCoefficients());
  EXPECT_TRUE(sameBits(d.pattern.u, c.pattern.u));
  EXPECT_TRUE(sameBits(d.rms_mm, c.rms_mm));
  EXPECT_TRUE(sameBits(d.trial_wall_s, c.trial_wall_s));
  EXPECT_EQ(d.trials, c.trials);
  EXPECT_EQ(d.clamped_feedforward_samples, c.clamped_feedforward_samples);
  EXPECT_EQ(d.converged, c.converged);
  EXPECT_EQ(d.failure, c.failure);
  EXPECT_TRUE(sameBits(d.pattern_sum, c.pattern_sum));
  EXPECT_EQ(d.pattern_terms, c.pattern_terms);
  EXPECT_EQ(d.retries, c.retries);
  // Before the averaging starts the running sum is empty.
  up::LearnerCheckpoint early = c;
  early.pattern_sum = Eigen::MatrixXd();
  early.pattern_terms = 0;
  EXPECT_EQ(up::decodeLearnerCheckpoint(up::encodeLearnerCheckpoint(early)).pattern_sum.size(), 0);
}

TEST(CheckpointRecords, InconsistentCheckpointsAreRefusedBothWays) {
  for (int what = 0; what < 4; ++what) {
    up::LearnerCheckpoint c = checkpoint();
    if (what == 0) c.motion_id.clear();
    if (what == 1) c.trial_wall_s.pop_back();
    if (what == 2) c.trials = 2;  // fewer than the completed iterations
    if (what == 3) c.retries = -1;
    EXPECT_THROW(up::encodeLearnerCheckpoint(c), std::invalid_argument) << what;
  }
  // A payload that encodes a pattern_sum of another size than the pattern:
  // decoded field by field, then refused as a whole.
  up::LearnerCheckpoint c = checkpoint();
  c.pattern_sum = randomMatrix(3, 29, 4);
  EXPECT_THROW(up::decodeLearnerCheckpoint(up::encodeLearnerCheckpoint(c)), up::DecodeError);
}

TEST(CheckpointRecords, CampaignRecordRoundTripsAndRefusesIdZero) {
  up::CampaignRecord r{1765770000123456789ull, 0xfeedfacecafebeefull, 1765770000123456789ll, "execute"};
  const up::CampaignRecord d = up::decodeCampaignRecord(up::encodeCampaignRecord(r));
  EXPECT_EQ(d.campaign_id, r.campaign_id);
  EXPECT_EQ(d.fingerprint, r.fingerprint);
  EXPECT_EQ(d.start_unix_ns, r.start_unix_ns);
  EXPECT_EQ(d.stage, r.stage);
  r.campaign_id = 0;
  EXPECT_THROW(up::encodeCampaignRecord(r), std::invalid_argument);
}

TEST(CheckpointRecords, EveryTruncationAndWrongTypeThrowDecodeError) {
  const up::Bytes ckpt = up::encodeLearnerCheckpoint(checkpoint());
  const up::Bytes rec = up::encodeCampaignRecord({42, 7, 1, "learning"});
  everyPrefixAndTrailingByteThrow(ckpt, [](const up::Bytes& b) { (void)up::decodeLearnerCheckpoint(b); });
  everyPrefixAndTrailingByteThrow(rec, [](const up::Bytes& b) { (void)up::decodeCampaignRecord(b); });
  EXPECT_THROW(up::decodeCampaignRecord(ckpt), up::DecodeError);
  EXPECT_THROW(up::decodeLearnerCheckpoint(rec), up::DecodeError);
  EXPECT_THROW(up::decodeLearnedPattern(ckpt), up::DecodeError);
}

TEST(CheckpointRecords, ThroughTheStoreEveryBitFlipAndTruncationIsDetectedAndNamesTheFile) {
  TempDir dir;
  up::StateStore store(dir.path());
  up::save(store, "m1-checkpoint", checkpoint());
  up::save(store, "campaign", up::CampaignRecord{42, 7, 1, "learning"});
  EXPECT_EQ(up::loadLearnerCheckpoint(store, "m1-checkpoint").failure, checkpoint().failure);
  EXPECT_EQ(up::loadCampaignRecord(store, "campaign").campaign_id, 42u);
  const std::string path = store.pathOf("campaign");
  std::ifstream in(path, std::ios::binary);
  const std::vector<char> good((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  in.close();
  // Every single-bit flip anywhere in the file (header or payload).
  for (std::size_t byte = 0; byte < good.size(); ++byte) {
    for (int bit = 0; bit < 8; ++bit) {
      std::vector<char> bad = good;
      bad[byte] = static_cast<char>(bad[byte] ^ (1 << bit));
      std::ofstream(path, std::ios::binary | std::ios::trunc).write(bad.data(), static_cast<std::streamsize>(bad.size()));
      const up::ReadResult r = store.read("campaign");
      ASSERT_FALSE(r.ok()) << "flip of bit " << bit << " of byte " << byte << " not detected";
      EXPECT_TRUE(r.payload.empty());
      EXPECT_NE(r.message.find(path), std::string::npos) << r.message;
      EXPECT_THROW(up::loadCampaignRecord(store, "campaign"), up::StateError);
    }
  }
  // Every truncation.
  for (std::size_t n = 0; n < good.size(); ++n) {
    std::ofstream(path, std::ios::binary | std::ios::trunc).write(good.data(), static_cast<std::streamsize>(n));
    const up::ReadResult r = store.read("campaign");
    ASSERT_FALSE(r.ok()) << n;
    EXPECT_EQ(r.status, up::ReadStatus::Truncated) << n;
  }
  const auto damaged = store.verifyAll();
  ASSERT_EQ(damaged.size(), 1u);
  EXPECT_EQ(damaged[0].key, "campaign");
}

TEST(Digest, Fnv1a64MatchesTheReferenceVectorsAndSeesEveryBit) {
  // Reference values of FNV-1a-64: "" and "a" and "foobar".
  EXPECT_EQ(up::Fnv1a64().value(), 0xcbf29ce484222325ull);
  EXPECT_EQ(up::Fnv1a64().bytes("a", 1).value(), 0xaf63dc4c8601ec8cull);
  EXPECT_EQ(up::Fnv1a64().bytes("foobar", 6).value(), 0x85944171f73967e8ull);
  EXPECT_EQ(up::hex64(0xaf63dc4c8601ec8cull), "af63dc4c8601ec8c");
  const Eigen::MatrixXd m = randomMatrix(3, 50, 9);
  EXPECT_EQ(up::digest(m), up::digest(Eigen::MatrixXd(m)));
  Eigen::MatrixXd n = m;
  std::uint64_t bits = 0;
  std::memcpy(&bits, &n(2, 17), sizeof bits);
  bits ^= 1;  // the last bit of one mantissa
  std::memcpy(&n(2, 17), &bits, sizeof bits);
  EXPECT_NE(up::digest(m), up::digest(n));
  EXPECT_NE(up::digest(Eigen::MatrixXd::Zero(2, 3)), up::digest(Eigen::MatrixXd::Zero(3, 2)));
  undertow::gateway::TrialRequest a;
  a.q_ref = m;
  a.qd_ref = m;
  a.u_ff = m;
  undertow::gateway::TrialRequest b = a;
  EXPECT_EQ(up::digest(a), up::digest(b));
  b.u_ff(0, 0) = -b.u_ff(0, 0);
  EXPECT_NE(up::digest(a), up::digest(b));
}

TEST(StateDirectory, EnvOverridesTheConfiguredRootAndEachServiceHasItsOwnSubdirectory) {
  EXPECT_EQ(up::serviceStateDirectory("", nullptr, "learning"), "");
  EXPECT_EQ(up::serviceStateDirectory("", "", "learning"), "");
  EXPECT_EQ(up::serviceStateDirectory("/var/lib/undertow", nullptr, "learning"), "/var/lib/undertow/learning");
  EXPECT_EQ(up::serviceStateDirectory("/var/lib/undertow/", "", "synthesis"), "/var/lib/undertow/synthesis");
  EXPECT_EQ(up::serviceStateDirectory("/var/lib/undertow", "/tmp/st", "supervisor"), "/tmp/st/supervisor");
  EXPECT_EQ(up::serviceStateDirectory("", "state", "learning"), "state/learning");
}

}  // namespace
