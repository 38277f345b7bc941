// undertow_learning: on CAMPAIGN_START, learns every basic motion of the
// campaign config by PD-type ILC (campaign::MotionLearner), running each trial
// on the gateway over DDS (DdsTrialExecutor), and publishes each learned
// pattern with its learning curve (ut/learned_pattern, latched, key motion_id).
//
// Campaign commands (ut/campaign_command is volatile: a restarted service
// does not see old commands, the supervisor re-sends):
//   - START with the campaign id being learned: ignored (a re-send);
//   - START with the id of a persisted or earlier campaign of this process:
//     resumed where it stopped (completed motions are republished, the current
//     one continues from its checkpoint); a campaign already learned is only
//     republished;
//   - START with another id: a new campaign (the old state is cleared);
//   - STOP / E-STOP: stop between trials (the state is kept, marked stopped:
//     a later START with the same id resumes). A trial the gateway aborted or
//     refused for a STOP/E-STOP (which may reach the gateway first) is not
//     learned from: it is repeated after the resume.
// A service restarted after a crash in the middle of a persisted campaign
// (record stage "learning": neither stopped nor finished) continues it at
// once, without waiting for the supervisor's re-sent START (which it then
// ignores): commands are volatile and the first re-sends can be lost while
// the new participant is being discovered.
//
// Refinement rounds (refinement.hpp): a RefinementRequest of the campaign
// this process has learned (ut/refinement_request, latched: a restarted
// service gets the latest round's at once) lists the round's copies with
// their time scale and u_0. They are learned in order by MotionLearner(...,
// u_0) with the request's iterations, average_last and Q cutoff; each copy's
// pattern is published under its motion id (beyond the basic motions) with
// the requested time scale; learning stops after a copy that
// campaign::copyRejection refuses (the round is rolled back, as in process).
// A copy already learned (a re-sent request, a restart) is republished; each
// copy's learner is checkpointed like a basic motion's (journal index =
// motion id - 1), so a kill -9 mid-refinement resumes it.
//
// Durable state (campaign::CampaignJournal, journal.hpp) in
// <root>/learning, root = env UNDERTOW_STATE_DIR (undertow_launch
// --state-dir) or learning_service.state_dir ("" = none, the default): the
// campaign record, every completed trial's result (before the learner
// absorbs it), the learner checkpoint after every trial, every finished
// pattern. At start-up leftover temporary files are removed and every file
// verified; a damaged file is logged (level error, file and status) and never
// loaded (journal.hpp says what is started over). A persisted campaign's
// learned patterns are republished at start-up. Heartbeat activity IDLE
// (waiting for a START; also after a campaign: a supervisor re-sends its
// START on it), WORKING while learning or refining (detail "learning <motion>").
//
//   in : ut/campaign_command, ut/refinement_request, ut/trial_result
//   out: ut/trial_request, ut/learned_pattern
// Config: learning_service.{campaign_config, trial_timeout_ms, state_dir};
// metrics: (service_metrics.hpp). Metrics: learning iteration and latest RMS
// error per motion, RMS per motion and iteration (iterations
// 1..learning.iterations, all created at start-up), time per trial (request
// sent -> result received).

#include <cmath>
#include <map>
#include <memory>
#include <optional>

#include "undertow/config/environment.hpp"
#include "undertow/campaign/journal.hpp"
#include "undertow/campaign/refinement.hpp"
#include "undertow/dds_runtime/campaign_conversions.hpp"
#include "undertow/dds_runtime/conversions.hpp"
#include "undertow/dds_runtime/dds_trial_executor.hpp"
#include "undertow/dds_runtime/heartbeat.hpp"
#include "undertow/dds_runtime/service.hpp"
#include "undertow/dds_runtime/topics.hpp"
#include "undertow/persistence/state_dir.hpp"
#include "undertow/service_metrics/service_metrics.hpp"

namespace ud = undertow::dds;
namespace idl = undertow::idl;
namespace campaign = undertow::campaign;
namespace up = undertow::persistence;
namespace cat = undertow::metrics::catalog;
using namespace std::chrono_literals;

namespace {

int serve(ud::ServiceContext& ctx) {
  const undertow::config::Node svc = ctx.config.child("learning_service");
  svc.rejectUnknownKeys({"campaign_config", "trial_timeout_ms", "state_dir"});
  const auto settings = ud::loadCampaignSettings(svc);
  ud::DdsTrialExecutorOptions exec_options;
  const int trial_timeout_ms = svc.get<int>("trial_timeout_ms", 30000);
  if (trial_timeout_ms <= 0) svc.fail("trial_timeout_ms", "an integer > 0 [ms]");
  exec_options.result_timeout = std::chrono::milliseconds(trial_timeout_ms);
  const std::string state_dir =
      up::serviceStateDirectory(svc.get<std::string>("state_dir", ""), undertow::config::envValue("UNDERTOW_STATE_DIR"), ctx.info.name);
  const undertow::JointPath base = campaign::makeBasePath(settings);
  const undertow::kinematics::Arm& arm = settings.arm;
  const std::uint64_t fingerprint = campaign::campaignFingerprint(settings);
  const std::size_t motions = settings.motions.size();

  const campaign::CampaignJournal::DamageFn on_damage = [&ctx](const std::string& key, up::ReadStatus status,
                                                               const std::string& message) {
    ctx.log.error("damaged state file not loaded", {{"key", key}, {"status", up::toString(status)}, {"error", message}});
  };
  std::unique_ptr<campaign::CampaignJournal> journal;
  if (!state_dir.empty()) {
    journal = std::make_unique<campaign::CampaignJournal>(state_dir, on_damage);
    ctx.log.info("state directory", {{"dir", state_dir}, {"temp_files_removed", journal->removedTempFiles()},
                                     {"damaged_files", journal->damagedAtStartup().size()}});
  }

  ctx.arm = settings.arm_name;  // samples of other arms are not seen (runtime.hpp)
  ud::Runtime rt(ctx.runtimeOptions());
  undertow::service_metrics::ServiceMetrics metrics(ctx, rt);
  auto& reg = metrics.registry();
  std::vector<undertow::metrics::Gauge> m_iteration, m_rms;
  std::vector<std::vector<undertow::metrics::Gauge>> m_iteration_rms;
  for (std::size_t i = 0; i < motions; ++i) {
    const std::string motion = std::to_string(i + 1);
    m_iteration.push_back(reg.gauge(cat::learningIteration(), {{cat::kLabelMotion, motion}}));
    m_rms.push_back(reg.gauge(cat::learningRmsError(), {{cat::kLabelMotion, motion}}));
    m_iteration_rms.emplace_back();
    for (int k = 1; k <= settings.learning.iterations; ++k) {
      m_iteration_rms.back().push_back(
          reg.gauge(cat::learningIterationRmsError(), {{cat::kLabelMotion, motion}, {cat::kLabelIteration, std::to_string(k)}}));
    }
  }
  const undertow::metrics::Histogram m_trial_time = reg.histogram(cat::learningTrialDuration());
  auto& commands = rt.makeReader<idl::CampaignCommand>(ud::topics::kCampaignCommand, ud::topics::kProfileCommand);
  auto& refinements = rt.makeReader<idl::RefinementRequest>(ud::topics::kRefinementRequest, ud::topics::kProfileLatched,
                                                            [](const idl::RefinementRequest& r) { return ud::check(r); });
  refinements.onRejected([&ctx](const std::string& why) {
    ctx.log.warn("sample rejected", {{"topic", ud::topics::kRefinementRequest}, {"reason", why}});
  });
  auto& patterns = rt.makeWriter<idl::LearnedPattern>(ud::topics::kLearnedPattern, ud::topics::kProfileLatched,
                                                      [](const idl::LearnedPattern& p) { return ud::check(p); });
  ud::DdsTrialExecutor executor(rt, exec_options);
  ud::HeartbeatPublisher heartbeat(rt, ctx.info.name, std::chrono::milliseconds(ctx.dds.heartbeat_period_ms));

  // The campaign this process knows (persisted or run here) and its learners.
  unsigned long long campaign_id = 0;
  std::vector<std::unique_ptr<campaign::MotionLearner>> learners;
  std::map<std::string, std::unique_ptr<campaign::MotionLearner>> copies;  // refinement copies by motion id
  auto freshLearners = [&]() {
    learners.clear();
    copies.clear();
    for (const auto& motion : settings.motions)
      learners.push_back(std::make_unique<campaign::MotionLearner>(base, arm, motion, settings.trial, settings.learning));
  };
  auto publish = [&](std::size_t i) {
    const campaign::MotionLearner& learner = *learners[i];
    idl::LearnedPattern sample =
        ud::toIdl(learner.outcome(), settings.motions[i], campaign_id, base.grid);
    std::string why;
    if (!patterns.write(sample, &why)) ctx.log.error("cannot publish pattern", {{"motion", learner.motion().id}, {"error", why}});
    ctx.log.info("pattern published", {{"motion", learner.motion().id}, {"campaign", campaign_id},
                                       {"trials", learner.outcome().trials}, {"failure", learner.outcome().failure}});
  };
  auto setStage = [&](const char* stage) {
    if (!journal) return;
    std::string why;
    if (auto record = journal->campaign(fingerprint, &why); record && record->campaign_id == campaign_id) {
      record->stage = stage;
      journal->update(*record);
    }
  };
  auto republishDone = [&]() {
    for (std::size_t i = 0; i < learners.size(); ++i) {
      if (!learners[i]->done()) break;
      publish(i);
    }
  };

  if (journal) {
    std::string why;
    if (auto record = journal->campaign(fingerprint, &why)) {
      campaign_id = record->campaign_id;
      freshLearners();
      int restored = 0, damaged = 0;
      for (std::size_t i = 0; i < motions; ++i) {
        switch (journal->restoreLearner(*learners[i])) {
          case campaign::CampaignJournal::Restore::Restored: ++restored; break;
          case campaign::CampaignJournal::Restore::Damaged: ++damaged; break;
          case campaign::CampaignJournal::Restore::Missing: break;
        }
      }
      ctx.log.info("campaign state restored", {{"campaign", campaign_id}, {"motions_restored", restored},
                                               {"motions_damaged", damaged}, {"dir", state_dir}});
      republishDone();
    } else if (journal->store().read("campaign").status != up::ReadStatus::Missing) {
      ctx.log.error("campaign state not resumed", {{"reason", why}});
    }
  }
  // Resume a campaign interrupted by a crash at once (see the header).
  std::optional<idl::CampaignCommand> pending;
  if (journal && campaign_id != 0) {
    std::string why;
    const auto record = journal->campaign(fingerprint, &why);
    if (record && record->stage == "learning") {
      idl::CampaignCommand self;
      self.command_id(campaign_id);
      self.kind(idl::CAMPAIGN_START);
      self.issuer("learning (persisted campaign)");
      pending = self;
    }
  }
  heartbeat.setState(idl::HEALTH_OK, pending ? idl::ACTIVITY_WORKING : idl::ACTIVITY_IDLE,
                     pending ? "learning (resuming)" : "idle");

  std::optional<idl::RefinementRequest> refinement;  // the newest request not yet served
  std::optional<idl::RefinementRequest> held;        // stopped mid-refinement, waiting for a START
  auto basicsLearned = [&]() {
    if (learners.size() != motions) return false;
    for (const auto& l : learners) {
      if (!l->done() || !l->outcome().failure.empty()) return false;
    }
    return true;
  };

  // Commands during a campaign: a re-sent START of this campaign is ignored;
  // a STOP/E-STOP or another campaign's START ends it (the START runs next).
  auto stopRequested = [&]() {
    if (ctx.shutdown.requested()) return true;
    while (auto c = commands.take(0ms)) {
      if (c->kind() == idl::CAMPAIGN_RELEASE) continue;  // the gateway's claim only
      if (c->kind() == idl::CAMPAIGN_START && c->command_id() == campaign_id) {
        ctx.log.debug("campaign start re-sent, already running", {{"campaign", campaign_id}, {"issuer", c->issuer()}});
        continue;
      }
      ctx.log.warn("campaign interrupted", {{"kind", static_cast<int>(c->kind())}, {"issuer", c->issuer()},
                                            {"command", c->command_id()}});
      if (c->kind() == idl::CAMPAIGN_START) pending = *c;
      return true;
    }
    return false;
  };

  // A trial the gateway refused or aborted because of an operator's STOP or
  // E-STOP (its operator_hold, gateway_service.hpp). The command can reach the
  // gateway before it reaches this service: such a trial is not learned from
  // (not absorbed, not journaled) but repeated after the START that resumes.
  auto stoppedOnGateway = [](const undertow::gateway::TrialResult& r) {
    return r.status != undertow::gateway::TrialStatus::Completed && r.operator_hold != undertow::gateway::OperatorHold::None;
  };

  // One trial of `learner`: run (or replayed), absorbed, checkpointed, logged.
  // False when the gateway stopped it for an operator (see stoppedOnGateway).
  auto runTrial = [&](campaign::MotionLearner& learner, campaign::JournalingExecutor& jexec) {
    const auto t0 = std::chrono::steady_clock::now();
    const undertow::gateway::TrialResult result = jexec.execute(learner.nextRequest());
    m_trial_time.observe(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    if (stoppedOnGateway(result)) {
      ctx.log.warn("trial stopped on the gateway, repeated after a resume",
                   {{"motion", learner.motion().id}, {"iteration", learner.iteration()},
                    {"hold", undertow::gateway::toString(result.operator_hold)}, {"reason", result.reason}});
      return false;
    }
    const bool ok = learner.absorb(result);
    if (journal) journal->saveLearner(learner);
    const auto& o = learner.outcome();
    ctx.log.info("ilc trial", {{"motion", learner.motion().id}, {"iteration", learner.iteration()},
                               {"rms_mm", o.rms_mm.empty() ? 0.0 : o.rms_mm.back()}, {"ok", ok},
                               {"replayed", jexec.lastReplayed()}, {"reason", result.reason}});
    return true;
  };

  // Learns (or republishes) the copies of one refinement request; false when
  // stopped by a command.
  auto serveRefinement = [&](const idl::RefinementRequest& request) {
    if (request.campaign_id() != campaign_id || !basicsLearned()) {
      ctx.log.warn("refinement request ignored", {{"campaign", request.campaign_id()}, {"round", request.round()},
                                                 {"reason", request.campaign_id() != campaign_id
                                                                ? "not the campaign learned here"
                                                                : "basic motions not learned"}});
      return true;
    }
    const campaign::RefinementSettings rs = ud::toCore(request, settings.refinement);
    const campaign::LearningSettings copy_learning = campaign::copyLearningSettings(settings.learning, rs);
    const std::vector<campaign::RefinementCopy> wanted = ud::toCore(request);
    ctx.log.info("refinement started", {{"campaign", campaign_id}, {"round", request.round()}, {"copies", wanted.size()}});
    for (std::size_t c = 0; c < wanted.size(); ++c) {
      const std::string& id = wanted[c].motion.id;
      auto learner = std::make_unique<campaign::MotionLearner>(base, arm, wanted[c].motion, settings.trial, copy_learning,
                                                               wanted[c].u0, wanted[c].u0_rest);
      auto known = copies.find(id);
      if (known != copies.end() && known->second->fingerprint() == learner->fingerprint()) {
        learner = std::move(known->second);
      } else if (journal) {
        journal->restoreLearner(*learner);
      }
      campaign::MotionLearner& l = *learner;
      copies[id] = std::move(learner);
      executor.setLabel(id, "refine");
      campaign::JournalingExecutor jexec(executor, journal ? &journal->store() : nullptr,
                                         campaign::CampaignJournal::learningTrialPrefix(id), on_damage);
      executor.setCampaign(campaign_id);
      heartbeat.setCampaign(campaign_id);
      heartbeat.setState(idl::HEALTH_OK, idl::ACTIVITY_WORKING, "refining " + l.motion().id);
      while (!l.done()) {
        if (stopRequested() || !runTrial(l, jexec)) return false;
      }
      idl::LearnedPattern sample = ud::toIdl(l.outcome(), l.motion(), campaign_id, base.grid);
      sample.time_scale(request.motions()[c].time_scale());  // exactly the requested samples
      std::string why;
      if (!patterns.write(sample, &why)) ctx.log.error("cannot publish pattern", {{"motion", l.motion().id}, {"error", why}});
      const std::string rejected = campaign::copyRejection(l.outcome(), rs);
      ctx.log.info("pattern published", {{"motion", l.motion().id}, {"campaign", campaign_id}, {"round", request.round()},
                                         {"trials", l.outcome().trials}, {"rejected", rejected}});
      if (!rejected.empty()) break;  // the round is rolled back: no further copy
    }
    return true;
  };

  while (!ctx.shutdown.requested()) {
    while (auto r = refinements.take(0ms)) refinement = std::move(*r);
    if (refinement && !pending) {
      const idl::RefinementRequest request = std::move(*refinement);
      refinement.reset();
      if (!serveRefinement(request) && !pending && !ctx.shutdown.requested()) {
        held = request;  // a STOP/E-STOP: a START of this campaign resumes it
        setStage("stopped");
      }
      heartbeat.setCampaign(0);
      heartbeat.setState(idl::HEALTH_OK, idl::ACTIVITY_IDLE, "idle");
      continue;
    }
    std::optional<idl::CampaignCommand> cmd;
    if (pending) {
      cmd.swap(pending);
    } else {
      cmd = commands.take(100ms);
    }
    if (!cmd || cmd->kind() != idl::CAMPAIGN_START) continue;
    const bool resume = cmd->command_id() == campaign_id && !learners.empty();
    if (!resume) {
      campaign_id = cmd->command_id();
      freshLearners();
      if (journal) {
        up::CampaignRecord record;
        record.campaign_id = campaign_id;
        record.fingerprint = fingerprint;
        record.start_unix_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                   std::chrono::system_clock::now().time_since_epoch()).count();
        record.stage = "learning";
        journal->begin(record);
      }
    }
    // Motions already learned are skipped; a campaign whose learning failed
    // stays failed (its failure pattern is republished).
    std::size_t first = 0;
    while (first < motions && learners[first]->done() && learners[first]->outcome().failure.empty()) ++first;
    if (first < motions && !learners[first]->outcome().failure.empty()) first = motions;
    ctx.log.info(resume ? "learning resumed" : "learning started",
                 {{"campaign", campaign_id}, {"motions", motions}, {"iterations", settings.learning.iterations},
                  {"motions_done", first},
                  {"iteration", first < motions ? learners[first]->iteration() : 0}});
    if (resume) republishDone();
    bool stopped = false;
    for (std::size_t i = first; i < motions && !stopped; ++i) {
      campaign::MotionLearner& learner = *learners[i];
      const campaign::BasicMotion& motion = settings.motions[i];
      executor.setLabel(motion.id, "ilc");
      campaign::JournalingExecutor jexec(executor, journal ? &journal->store() : nullptr,
                                         campaign::CampaignJournal::learningTrialPrefix(motion.id), on_damage);
      executor.setCampaign(campaign_id);
      heartbeat.setCampaign(campaign_id);
      heartbeat.setState(idl::HEALTH_OK, idl::ACTIVITY_WORKING, "learning " + motion.id);
      while (!learner.done()) {
        if (stopRequested() || !runTrial(learner, jexec)) {
          stopped = true;
          break;
        }
        const auto& o = learner.outcome();
        m_iteration[i].set(learner.iteration());
        if (!o.rms_mm.empty() && std::isfinite(o.rms_mm.back())) {
          m_rms[i].set(o.rms_mm.back() * 1e-3);
          const auto k = static_cast<std::size_t>(learner.iteration() - 1);
          if (k < m_iteration_rms[i].size()) m_iteration_rms[i][k].set(o.rms_mm.back() * 1e-3);
        }
      }
      if (stopped) break;
      publish(i);
      if (!learner.outcome().failure.empty()) break;
    }
    if (!stopped && held) {
      if (held->campaign_id() == campaign_id && !refinement) refinement = std::move(held);
      held.reset();
    }
    if (!stopped) {
      setStage("learned");
    } else if (!pending && !ctx.shutdown.requested()) {
      setStage("stopped");  // a STOP/E-STOP: wait for a START to resume
    }
    heartbeat.setCampaign(0);  // idle: no longer renews the gateway's claim
    heartbeat.setState(idl::HEALTH_OK, idl::ACTIVITY_IDLE, "idle");
  }
  heartbeat.stop();
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return ud::runService(argc, argv, {"learning", "Learns the basic motions by ILC, trials on the gateway over DDS."},
                        serve);
}
