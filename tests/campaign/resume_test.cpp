// Crash and resume of the learning core, without DDS: a MotionLearner
// restored from a checkpoint continues bit for bit as the uninterrupted one;
// the CampaignJournal persists trials and checkpoints so that a "killed"
// learner (objects destroyed at any point) resumes exactly, replays persisted
// trials instead of running them, and a damaged checkpoint or campaign record
// is reported naming the file and never loaded.
//
// The trials are recorded once on the MuJoCo gateway core and then answered
// from that recording by request digest (ReplayExecutor): every learner of a
// test therefore sees the same plant, and a request the uninterrupted run did
// not make fails the test.
#include <algorithm>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>

#include "../support/test_support.hpp"
#include "undertow/campaign/in_process_executor.hpp"
#include "undertow/campaign/campaign.hpp"
#include "undertow/campaign/journal.hpp"
#include "undertow/persistence/digest.hpp"

namespace {

using namespace undertow;
namespace up = undertow::persistence;

using undertow::test::sourceDir;

using undertow::test::sameBits;

void expectSameOutcome(const campaign::LearningOutcome& a, const campaign::LearningOutcome& b) {
  EXPECT_EQ(a.motion_id, b.motion_id);
  EXPECT_EQ(a.rms_mm, b.rms_mm);  // doubles compared exactly
  EXPECT_EQ(a.trials, b.trials);
  EXPECT_EQ(a.clamped_feedforward_samples, b.clamped_feedforward_samples);
  EXPECT_EQ(a.converged, b.converged);
  EXPECT_EQ(a.failure, b.failure);
  EXPECT_TRUE(sameBits(a.pattern.u, b.pattern.u)) << "pattern differs";
  EXPECT_EQ(campaign::patternDigest(a.pattern), campaign::patternDigest(b.pattern));
}

/// Answers requests from a recording, by request digest; counts calls.
class ReplayExecutor final : public campaign::TrialExecutor {
 public:
  explicit ReplayExecutor(const std::map<std::uint64_t, gateway::TrialResult>& recording) : recording_(recording) {}
  gateway::TrialResult execute(const gateway::TrialRequest& request) override {
    ++calls;
    const auto it = recording_.find(up::digest(request));
    if (it == recording_.end()) {
      ADD_FAILURE() << "a request the uninterrupted run never made";
      gateway::TrialResult r;
      r.reason = "unknown request";
      return r;
    }
    return it->second;
  }
  int calls = 0;

 private:
  const std::map<std::uint64_t, gateway::TrialResult>& recording_;
};

struct TempDir : undertow::test::TempDir {
  TempDir() : undertow::test::TempDir("undertow-resume") {}
};

/// One motion (r1) with a short learning (6 iterations, mean of the last 3,
/// so checkpoints before and during the averaging are both exercised),
/// recorded once on the MuJoCo gateway core.
struct Fixture {
  campaign::CampaignSettings settings;
  JointPath base;
  kinematics::Arm arm;
  campaign::BasicMotion motion;
  std::map<std::uint64_t, gateway::TrialResult> recording;
  campaign::LearningOutcome uninterrupted;

  Fixture() : settings(campaign::CampaignSettings::loadFile(sourceDir() + "/config/campaign/paper.yaml")) {
    settings.learning.iterations = 6;
    settings.learning.average_last = 3;
    base = campaign::makeBasePath(settings);
    arm = settings.arm;
    motion = settings.motions.at(0);
    auto gateway = campaign::InProcessTrialExecutor::fromCampaign(settings);
    campaign::MotionLearner learner = make();
    while (!learner.done()) {
      const gateway::TrialResult r = gateway->execute(learner.nextRequest());
      recording[up::digest(learner.nextRequest())] = r;
      learner.absorb(r);
    }
    uninterrupted = learner.outcome();
  }
  campaign::MotionLearner make() const {
    return campaign::MotionLearner(base, arm, motion, settings.trial, settings.learning);
  }
};

const Fixture& fixture() {
  static const Fixture f;
  return f;
}

TEST(LearnerCheckpoint, RestoredAfterAnyIterationContinuesBitForBit) {
  const Fixture& f = fixture();
  ASSERT_TRUE(f.uninterrupted.failure.empty()) << f.uninterrupted.failure;
  ASSERT_EQ(f.uninterrupted.rms_mm.size(), 6u);
  for (int stop_after = 0; stop_after < 6; ++stop_after) {
    ReplayExecutor exec(f.recording);
    campaign::MotionLearner first = f.make();
    for (int k = 0; k < stop_after; ++k) first.absorb(exec.execute(first.nextRequest()));
    // Through the bytes a service writes, into a learner built anew.
    const up::LearnerCheckpoint cp = up::decodeLearnerCheckpoint(up::encodeLearnerCheckpoint(first.checkpoint()));
    campaign::MotionLearner resumed = f.make();
    resumed.restore(cp);
    EXPECT_EQ(resumed.iteration(), stop_after);
    EXPECT_EQ(up::digest(resumed.nextRequest()), up::digest(first.nextRequest())) << stop_after;
    while (!resumed.done()) resumed.absorb(exec.execute(resumed.nextRequest()));
    SCOPED_TRACE("stopped after " + std::to_string(stop_after));
    expectSameOutcome(resumed.outcome(), f.uninterrupted);
    EXPECT_EQ(exec.calls, 6);  // no trial run twice, none skipped
  }
}

TEST(LearnerCheckpoint, RefusesACheckpointOfAnotherMotionOrConfiguration) {
  const Fixture& f = fixture();
  campaign::MotionLearner learner = f.make();
  const up::LearnerCheckpoint good = learner.checkpoint();
  campaign::LearningSettings other_learning = f.settings.learning;
  other_learning.gains.phi *= 2.0;
  campaign::MotionLearner other(f.base, f.arm, f.motion, f.settings.trial, other_learning);
  EXPECT_NE(other.fingerprint(), learner.fingerprint());
  EXPECT_THROW(other.restore(good), std::invalid_argument);
  campaign::MotionLearner r2(f.base, f.arm, f.settings.motions.at(1), f.settings.trial, f.settings.learning);
  EXPECT_THROW(r2.restore(good), std::invalid_argument);
  up::LearnerCheckpoint wrong_size = good;
  wrong_size.u_ff = Eigen::MatrixXd::Zero(3, 10);
  EXPECT_THROW(learner.restore(wrong_size), std::invalid_argument);
  EXPECT_EQ(learner.iteration(), 0);  // unchanged
}

/// Runs `learner` as the learning service does (journaled trial, absorb,
/// checkpoint) for at most `trials` trials.
void runJournaled(campaign::CampaignJournal& journal, campaign::MotionLearner& learner, campaign::TrialExecutor& exec,
                  int trials, bool checkpoint_last = true) {
  campaign::JournalingExecutor jexec(exec, &journal.store(), campaign::CampaignJournal::learningTrialPrefix(learner.motion().id));
  for (int k = 0; k < trials && !learner.done(); ++k) {
    learner.absorb(jexec.execute(learner.nextRequest()));
    if (checkpoint_last || k + 1 < trials) journal.saveLearner(learner);
  }
}

TEST(CampaignJournal, KilledAnywhereResumesExactlyAndNeverRunsACompletedTrialAgain) {
  const Fixture& f = fixture();
  const std::uint64_t fp = campaign::campaignFingerprint(f.settings);
  for (int kill_after = 1; kill_after < 6; ++kill_after) {
    for (bool before_checkpoint : {false, true}) {
      SCOPED_TRACE("killed after trial " + std::to_string(kill_after) +
                   (before_checkpoint ? " before its checkpoint" : " after its checkpoint"));
      TempDir dir;
      ReplayExecutor gateway(f.recording);
      {
        campaign::CampaignJournal journal(dir.path());
        journal.begin({77, fp, 1, "learning"});
        campaign::MotionLearner learner = f.make();
        runJournaled(journal, learner, gateway, kill_after, !before_checkpoint);
      }  // "kill -9": nothing else is written
      campaign::CampaignJournal journal(dir.path());
      EXPECT_TRUE(journal.damagedAtStartup().empty());
      const auto record = journal.campaign(fp);
      ASSERT_TRUE(record.has_value());
      EXPECT_EQ(record->campaign_id, 77u);
      campaign::MotionLearner learner = f.make();
      const auto restore = journal.restoreLearner(learner);
      if (before_checkpoint && kill_after == 1) {
        EXPECT_EQ(restore, campaign::CampaignJournal::Restore::Missing);
      } else {
        EXPECT_EQ(restore, campaign::CampaignJournal::Restore::Restored);
      }
      EXPECT_EQ(learner.iteration(), before_checkpoint ? kill_after - 1 : kill_after);
      runJournaled(journal, learner, gateway, 100);
      expectSameOutcome(learner.outcome(), f.uninterrupted);
      EXPECT_EQ(gateway.calls, 6) << "a persisted trial was run again";
      EXPECT_TRUE(up::loadLearnedPattern(journal.store(), "motion-r1-pattern").u == f.uninterrupted.pattern.u);
    }
  }
}

TEST(CampaignJournal, DamagedCheckpointIsReportedRemovedAndTheMotionReplaysItsPersistedTrials) {
  const Fixture& f = fixture();
  const std::uint64_t fp = campaign::campaignFingerprint(f.settings);
  TempDir dir;
  ReplayExecutor gateway(f.recording);
  std::string path;
  {
    campaign::CampaignJournal journal(dir.path());
    journal.begin({78, fp, 1, "learning"});
    campaign::MotionLearner learner = f.make();
    runJournaled(journal, learner, gateway, 4);
    path = journal.store().pathOf("motion-r1-checkpoint");
  }
  std::filesystem::resize_file(path, std::filesystem::file_size(path) - 100);
  std::vector<std::string> reported;
  campaign::CampaignJournal journal(dir.path(), [&](const std::string& key, up::ReadStatus status, const std::string& msg) {
    reported.push_back(key + "|" + up::toString(status) + "|" + msg);
  });
  ASSERT_EQ(journal.damagedAtStartup().size(), 1u);
  ASSERT_EQ(reported.size(), 1u);
  EXPECT_NE(reported[0].find("motion-r1-checkpoint|truncated|"), std::string::npos) << reported[0];
  EXPECT_NE(reported[0].find(path), std::string::npos) << reported[0];
  campaign::MotionLearner learner = f.make();
  std::string message;
  EXPECT_EQ(journal.restoreLearner(learner, &message), campaign::CampaignJournal::Restore::Damaged);
  EXPECT_NE(message.find(path), std::string::npos) << message;
  EXPECT_EQ(learner.iteration(), 0);  // nothing half-loaded
  EXPECT_FALSE(std::filesystem::exists(path));
  // From iteration 1: the 4 persisted trials are replayed, 2 are run.
  const int before = gateway.calls;
  runJournaled(journal, learner, gateway, 100);
  EXPECT_EQ(gateway.calls - before, 2);
  expectSameOutcome(learner.outcome(), f.uninterrupted);
}

TEST(CampaignJournal, DamagedTrialResultIsRunAgainAndDamagedCampaignRecordIsNotResumed) {
  const Fixture& f = fixture();
  const std::uint64_t fp = campaign::campaignFingerprint(f.settings);
  TempDir dir;
  ReplayExecutor gateway(f.recording);
  std::vector<std::string> before_third;
  {
    campaign::CampaignJournal journal(dir.path());
    journal.begin({79, fp, 1, "learning"});
    campaign::MotionLearner learner = f.make();
    runJournaled(journal, learner, gateway, 2);
    before_third = up::StateStore(dir.path()).list();
    runJournaled(journal, learner, gateway, 1, /*checkpoint_last=*/false);  // trial 3 persisted, not its checkpoint
  }
  up::StateStore store(dir.path());
  // The newest trial result: the key trial 3 added (file times can tie on a
  // busy machine, so not by modification time).
  std::string trial_key;
  for (const auto& k : store.list())
    if (k.rfind("motion-r1-trial-", 0) == 0 && std::find(before_third.begin(), before_third.end(), k) == before_third.end())
      trial_key = k;
  ASSERT_FALSE(trial_key.empty());
  {  // flip one payload bit of the newest trial result
    std::fstream io(store.pathOf(trial_key), std::ios::in | std::ios::out | std::ios::binary);
    io.seekg(200);
    char c = 0;
    io.read(&c, 1);
    c = static_cast<char>(c ^ 0x10);
    io.seekp(200);
    io.write(&c, 1);
  }
  int damaged_reports = 0;
  campaign::CampaignJournal journal(dir.path(), [&](const std::string&, up::ReadStatus, const std::string&) { ++damaged_reports; });
  EXPECT_EQ(damaged_reports, 1);
  campaign::MotionLearner learner = f.make();
  ASSERT_EQ(journal.restoreLearner(learner), campaign::CampaignJournal::Restore::Restored);
  ASSERT_EQ(learner.iteration(), 2);
  const int before = gateway.calls;
  runJournaled(journal, learner, gateway, 100);
  EXPECT_EQ(gateway.calls - before, 4);  // trial 3 (damaged) run again, then 4..6
  expectSameOutcome(learner.outcome(), f.uninterrupted);

  // Campaign record: damaged -> not resumed, the reason names the file;
  // another configuration -> not resumed.
  std::string why;
  EXPECT_FALSE(journal.campaign(fp ^ 1, &why).has_value());
  EXPECT_NE(why.find("another campaign configuration"), std::string::npos) << why;
  const std::string rec = journal.store().pathOf("campaign");
  std::filesystem::resize_file(rec, 20);
  EXPECT_FALSE(journal.campaign(fp, &why).has_value());
  EXPECT_NE(why.find(rec), std::string::npos) << why;
  EXPECT_NE(why.find("truncated"), std::string::npos) << why;
  journal.begin({80, fp, 2, "learning"});  // a new campaign clears everything
  EXPECT_EQ(journal.store().list(), std::vector<std::string>{"campaign"});
  EXPECT_EQ(journal.campaign(fp)->campaign_id, 80u);
}

TEST(CampaignJournal, FingerprintFollowsTheConfiguration) {
  const Fixture& f = fixture();
  campaign::CampaignSettings s = f.settings;
  const std::uint64_t fp = campaign::campaignFingerprint(s);
  EXPECT_EQ(campaign::campaignFingerprint(s), fp);
  s.learning.iterations = 7;
  EXPECT_NE(campaign::campaignFingerprint(s), fp);
  s = f.settings;
  s.planner_limits.u_max *= 0.9;
  EXPECT_NE(campaign::campaignFingerprint(s), fp);
  s = f.settings;
  s.trial.kp(1) += 1e-12;
  EXPECT_NE(campaign::campaignFingerprint(s), fp);
}

}  // namespace
