#pragma once
// Durable campaign state of one service (its own state directory,
// persistence::StateStore), so that a service killed at any instant (kill -9)
// resumes the same campaign without losing a completed trial, a learned
// pattern or a signature. No DDS here: the services are thin adapters.
//
// Files (keys) in the directory:
//   campaign                   CampaignRecord: campaign id, configuration
//                              fingerprint, start time, last stage
//   m<i>-checkpoint            LearnerCheckpoint of motion i (1-based) after its
//                              last absorbed trial (learning service)
//   m<i>-pattern               LearnedPattern of motion i once it is learned
//   m<i>-trial-<digest>        TrialResult of a completed learning trial of
//                              motion i, <digest> = FNV-1a-64 of its request
//   exec-trial-<digest>        TrialResult of a completed execution (supervisor)
//   signature                  DynamicsSignature (synthesis service)
//
// Write order of a learning trial: the result (JournalingExecutor, before
// the learner sees it), then the learner's checkpoint. A kill between the
// two leaves the result: the restarted learner, restored from the previous
// checkpoint, issues the identical request and gets the persisted result
// back instead of running the trial again. A kill during a trial loses only
// that trial, which is executed again.
//
// Damaged files (truncated, bit flips: StateStore's checks) are reported
// with the file and the status and never loaded. What is then done, by
// design, starts the damaged part over rather than guessing:
//   - damaged campaign record: campaign() says so; nothing of that directory
//     is resumed (the next START begins the campaign's state afresh);
//   - damaged checkpoint: the file is removed and the motion is learned from
//     iteration 1, replaying its persisted trial results (the same requests
//     give the same persisted results, so the outcome is the same unless a
//     trial had failed and been retried: failed attempts are not persisted);
//   - damaged trial result: that trial is run again (and re-persisted).
// Nothing here throws for damaged state; I/O failures when writing throw
// persistence::StateError naming the file.

#include <cstddef>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "undertow/campaign/campaign.hpp"
#include "undertow/campaign/learning.hpp"
#include "undertow/campaign/trial_executor.hpp"
#include "undertow/persistence/records.hpp"
#include "undertow/persistence/state_store.hpp"

namespace undertow::campaign {

/// FNV-1a-64 over what decides a campaign's learned patterns and plan: arm,
/// path, base grid, motions, trial gains and limits, learning settings,
/// planner limits and solver. State is resumed only with the same fingerprint.
std::uint64_t campaignFingerprint(const CampaignSettings& settings);

/// FNV-1a-64 of a learned pattern's doubles (persistence::digest of u):
/// report.json's pattern_digest, to compare two runs bit for bit.
std::uint64_t patternDigest(const LearnedPattern& pattern);

class CampaignJournal {
 public:
  /// Called for every damaged file met (start-up verification, or a later
  /// read): the key, the status and the message naming the file.
  using DamageFn = std::function<void(const std::string& key, persistence::ReadStatus status,
                                      const std::string& message)>;

  /// Opens (creates) `directory`, removes temporary files left by
  /// interrupted writes and verifies every file, reporting damaged ones to
  /// `on_damage` (which may be empty). Throws persistence::StateError if the
  /// directory cannot be used.
  CampaignJournal(const std::string& directory, DamageFn on_damage = {});

  const persistence::StateStore& store() const { return store_; }
  /// Temporary files removed at start-up.
  int removedTempFiles() const { return removed_temp_; }
  /// Files that failed verification at start-up.
  const std::vector<persistence::StateStore::Damaged>& damagedAtStartup() const { return damaged_; }

  /// The persisted campaign, if its record verifies and was written with
  /// `fingerprint`; otherwise nullopt and *why (if given) says why
  /// ("no campaign record", the damage message naming the file, or
  /// "another configuration").
  std::optional<persistence::CampaignRecord> campaign(std::uint64_t fingerprint, std::string* why = nullptr) const;
  /// Starts new state: removes every file, then writes `record`.
  void begin(const persistence::CampaignRecord& record);
  /// Rewrites the campaign record (e.g. a new stage), keeping the rest.
  void update(const persistence::CampaignRecord& record);
  /// Removes every file (a finished campaign).
  void clear();

  // ---- learning service
  // Files of a motion are keyed by its id (the campaign file's motion id, a
  // refinement copy's refinementMotionId): "motion-<id>-checkpoint",
  // "motion-<id>-pattern", "motion-<id>-trial-...", the same id the IDL's
  // motion_id carries.
  /// Persists the learner's checkpoint (key from learner.motion().id), and
  /// its pattern once the learner is done.
  void saveLearner(const MotionLearner& learner) const;
  enum class Restore { Missing, Restored, Damaged };
  /// Restores `learner` from its motion's checkpoint. Damaged
  /// (unreadable, undecodable, or refused by MotionLearner::restore): the
  /// file is reported to on_damage, removed, *message says why, and the
  /// learner is left as it was.
  Restore restoreLearner(MotionLearner& learner, std::string* message = nullptr) const;
  /// Key prefix of motion `motion_id`'s trial results (for JournalingExecutor).
  static std::string learningTrialPrefix(const std::string& motion_id);

  // ---- synthesis service
  void saveSignature(const DynamicsSignature& signature) const;
  /// The persisted signature; nullopt when missing or damaged (reported).
  std::optional<DynamicsSignature> loadSignature() const;

 private:
  void reportDamage(const std::string& key, persistence::ReadStatus status, const std::string& message) const;
  persistence::StateStore store_;
  DamageFn on_damage_;
  int removed_temp_ = 0;
  std::vector<persistence::StateStore::Damaged> damaged_;
};

/// A TrialExecutor that persists every completed trial's result under
/// <prefix>-<digest of the request> and answers a request whose result is
/// already persisted from the store, without running it (a resumed
/// campaign). Failed (aborted/rejected) results are not persisted: they are
/// tried again. `store` may be null: then it only forwards to `inner`.
class JournalingExecutor final : public TrialExecutor {
 public:
  JournalingExecutor(TrialExecutor& inner, const persistence::StateStore* store, std::string prefix,
                     CampaignJournal::DamageFn on_damage = {});
  gateway::TrialResult execute(const gateway::TrialRequest& request) override;
  /// True if the last execute() answered from the store.
  bool lastReplayed() const { return last_replayed_; }
  int replayed() const { return replayed_; }

 private:
  TrialExecutor& inner_;
  const persistence::StateStore* store_;
  std::string prefix_;
  CampaignJournal::DamageFn on_damage_;
  bool last_replayed_ = false;
  int replayed_ = 0;
};

}  // namespace undertow::campaign
