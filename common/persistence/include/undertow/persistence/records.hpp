#pragma once
// Typed records a campaign persists so that a restarted service resumes
// without losing a completed trial, a learned pattern or a signature.
//
// Each encode*() returns a payload for StateStore::write():
//     u32 record tag (ASCII, e.g. "TRES"), u32 record version, fields
// in the order of the struct, matrices as binary_codec.hpp describes. decode*()
// checks tag, version, every size and that nothing trails, and throws
// DecodeError (naming record, field, offset) otherwise; it never returns a
// partly filled record. Round trips are bit-exact for every double (NaN and
// infinities included), except the sampled TimeScale (see encodeTimeScale).
//
// save(store, key, record) / load*(store, key) combine both with the store:
// load throws StateError (missing or damaged file: the store's message naming
// the file) or DecodeError prefixed with the file path.

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "undertow/gateway/trial.hpp"
#include "undertow/math/dynamics_signature.hpp"
#include "undertow/math/signature.hpp"
#include "undertow/math/time_scale.hpp"
#include "undertow/persistence/binary_codec.hpp"
#include "undertow/persistence/state_store.hpp"

namespace undertow::persistence {

/// Where one basic motion's learning stands after `iteration` iterations.
struct LearningProgress {
  std::string motion_id;             ///< e.g. "r1" (non-empty)
  int iteration = 0;                 ///< iterations completed (>= 0)
  /// RMS joint tracking error [rad] of each completed iteration (size == iteration).
  std::vector<double> learning_curve;
  double period_s = 0.0;             ///< sample period of the feedforward [s]
  /// The feedforward current [A] for the next iteration, joints x samples.
  Eigen::MatrixXd feedforward;
};

/// Everything a campaign::MotionLearner needs to continue exactly where it
/// stopped (MotionLearner::checkpoint()/restore()): the ILC state after
/// `rms_mm.size()` completed iterations. Units as in campaign::LearningOutcome.
struct LearnerCheckpoint {
  std::string motion_id;            ///< e.g. "r1" (non-empty)
  /// MotionLearner::fingerprint() of the learner that wrote it: restore()
  /// refuses a checkpoint of another motion/configuration.
  std::uint64_t fingerprint = 0;
  Eigen::MatrixXd u_ff;             ///< feedforward of the next trial [A], joints x trial samples (dwell included)
  LearnedPattern pattern;           ///< the pattern so far (scale, period [s], u [A] in motion time)
  std::vector<double> rms_mm;       ///< (18) of each completed trial [mm]
  std::vector<double> trial_wall_s; ///< wall time of each completed trial [s] (same size as rms_mm)
  int trials = 0;                   ///< trials executed, failed ones included (>= rms_mm.size())
  int clamped_feedforward_samples = 0;
  bool converged = false;
  std::string failure;              ///< non-empty: learning stopped on a failed trial
  Eigen::MatrixXd pattern_sum;      ///< running sum of the averaged feedforwards [A] (empty before averaging)
  int pattern_terms = 0;            ///< terms in pattern_sum (>= 0)
  int retries = 0;                  ///< failed attempts of the current iteration (>= 0)
};

/// The campaign a service's state belongs to (learning, synthesis, supervisor).
struct CampaignRecord {
  std::uint64_t campaign_id = 0;    ///< the CAMPAIGN_START command_id (non-zero)
  /// Fingerprint of the campaign configuration (campaign::campaignFingerprint):
  /// state of another configuration is never resumed.
  std::uint64_t fingerprint = 0;
  std::int64_t start_unix_ns = 0;   ///< when the campaign started [ns since the Unix epoch, system clock]
  std::string stage;                ///< last stage reached, free text (e.g. "learning", "execute")
};

/// Time scale: u32 kind (0 uniform, 1 polynomial, 2 sampled, 3 squared speed,
/// 4 squared speed with bends), then for uniform
/// and polynomial the coefficients {c0 = 0, c1, ...} (polynomialCoefficients(),
/// exact); for sampled f64 dt, u32 samples, lambda and lambda' at the grid
/// nodes t_k = k dt (these determine every cubic piece, so the decoded
/// fromLambdaSamples(grid, lambda, dlambda) is the same piecewise cubic). The
/// grid is read from the scale itself (sample count from describe(), its
/// domain end by bisection at the domain check), so the decoded sampled scale
/// agrees with the original to rounding (~1e-15 relative), not bit-exactly.
/// For squared speed f64 dt, u32 samples and x at the samples (exact); a
/// scale with bends (TimeScale::squaredSpeedBend, planner.bend_passes) is
/// kind 4 with its bends per interval after x (exact), so that it resumes as
/// the same motion; records without bends are as they always were (kind 3).
void encodeTimeScale(BinaryWriter& out, const TimeScale& scale);
TimeScale decodeTimeScale(BinaryReader& in);

Bytes encodeTrialResult(const gateway::TrialResult& result);
gateway::TrialResult decodeTrialResult(const Bytes& payload);

Bytes encodeLearnedPattern(const LearnedPattern& pattern);
LearnedPattern decodeLearnedPattern(const Bytes& payload);

/// Throws std::invalid_argument if learning_curve.size() != iteration or
/// motion_id is empty (refuses to write an inconsistent record).
Bytes encodeLearningProgress(const LearningProgress& progress);
LearningProgress decodeLearningProgress(const Bytes& payload);

/// Checks that f1..f4 have one size, joints x grid.samples.
Bytes encodeDynamicsSignature(const DynamicsSignature& signature);
DynamicsSignature decodeDynamicsSignature(const Bytes& payload);

/// Throws std::invalid_argument for an inconsistent checkpoint (empty motion
/// id, rms_mm/trial_wall_s sizes differ, trials < rms_mm.size(), negative counts).
Bytes encodeLearnerCheckpoint(const LearnerCheckpoint& checkpoint);
LearnerCheckpoint decodeLearnerCheckpoint(const Bytes& payload);

/// Throws std::invalid_argument for campaign_id 0.
Bytes encodeCampaignRecord(const CampaignRecord& record);
CampaignRecord decodeCampaignRecord(const Bytes& payload);

void save(const StateStore& store, const std::string& key, const gateway::TrialResult& result);
void save(const StateStore& store, const std::string& key, const LearnedPattern& pattern);
void save(const StateStore& store, const std::string& key, const LearningProgress& progress);
void save(const StateStore& store, const std::string& key, const DynamicsSignature& signature);
void save(const StateStore& store, const std::string& key, const LearnerCheckpoint& checkpoint);
void save(const StateStore& store, const std::string& key, const CampaignRecord& record);

gateway::TrialResult loadTrialResult(const StateStore& store, const std::string& key);
LearnedPattern loadLearnedPattern(const StateStore& store, const std::string& key);
LearningProgress loadLearningProgress(const StateStore& store, const std::string& key);
DynamicsSignature loadDynamicsSignature(const StateStore& store, const std::string& key);
LearnerCheckpoint loadLearnerCheckpoint(const StateStore& store, const std::string& key);
CampaignRecord loadCampaignRecord(const StateStore& store, const std::string& key);

}  // namespace undertow::persistence
