#pragma once
// The supervisor's state machine without DDS: the campaign over the other
// services, seen through SupervisorPorts (their status, the samples they
// latch, the commands and requests it sends, the trials it runs). The DDS
// service (supervisor_service.cpp) implements the ports over topics; tests
// implement them with fakes (tests/services/supervisor_core_test.cpp), as
// Drake tests its receiver without LCM.
//
//   wait_services -> learning (CAMPAIGN_START; one pattern per basic motion)
//   -> signature (round 0) -> plan -> refine (campaign.refinement rounds) ->
//   execute (the optimum FF+FB, then FB-only) -> report -> done; any stage ->
//   failed (a service error that endsCampaign, a service of another interface
//   version, a failed learning/signature/plan, timeouts) or stopped (stop
//   requested: CAMPAIGN_STOP sent, the durable state kept).
//
// While it waits for the basic motions' patterns it re-sends the campaign's
// START (same id, at most once per Options::start_resend_s) whenever the
// learning service reports ServiceActivity::Idle: a restarted learning
// service then resumes from its checkpoint (campaign/supervisor.hpp decides).
//
// One campaign per arm: before its START the core reads the other
// supervisors' progress (SupervisorPorts::takeCampaignProgress) for at least
// Options::ownership_listen_s while it waits for the services: another
// unfinished campaign that is past wait_services, or that started earlier
// (smaller id) and waits too, owns the arm; run() then returns 4 (refused)
// with a log line naming that campaign, its stage and detail, sends no
// command, and publishes its progress as Refused, finished (a new campaign's
// journal record is cleared; a resumed one's is kept). Two supervisors
// started at once: the later one yields.
//
// Stage timeouts (Options::stage_timeouts, supervisor_service.stage_timeouts):
// learning each basic motion or refinement copy (from the START or the
// previous pattern to the next one), the signature and the plan of each
// round, and each execution (ff_fb, fb_only, with its repeats) have a bound.
// A stage past its bound ends the campaign as failed (exit 1) with
// Failure::StageTimeout, the stage (Progress::failed_stage) and a reason
// naming the key; like every failure it sends CAMPAIGN_STOP first (the
// gateway aborts a running trial into the safe hold and refuses trials) and
// then CAMPAIGN_RELEASE. The execution's bound is checked after each trial
// returns: the supervisor's DDS executor waits for a result at most
// execution_s (supervisor_service.cpp). A pause by an operator does not count.
//
// An operator's command (SupervisorPorts::takeOperatorCommand: STOP or
// E-STOP from another issuer) pauses the campaign wherever it waits: its
// progress says Stopped ("<kind> by <issuer> in <stage>"), its own status
// Idle, the campaign timeout does not run meanwhile, until a START with this
// campaign's id (`undertow resume`), after which it continues where it was
// (progress back to its stage, "resumed by <issuer>"), or a stop request
// (then it ends as stopped, exit 3).
//
// The refinement rounds use the same decision functions as the in-process
// campaign (refinement.hpp), so both give identical results. Round k: the
// copies and their u_0 (beginRefinementRound) go out as one refinement
// request; each copy's pattern is judged (absorbRefinementCopy); then a
// signature request (the kept signature, the copies with their factors, the
// trust region) and the round's signature and plan are awaited by their
// round number (finishRefinementRound). With a truth model (the simulated
// plant, via the model-truth helper process) every accepted round's true
// peak current is computed as in process.
//
// Durable state (campaign::CampaignJournal) in Options::state_dir ("" =
// none): the campaign record (id, start time, stage) and the results of the
// FF+FB / FB-only executions. An unfinished campaign of the same
// configuration is resumed: same id, START re-sent, the latched samples
// received again, the rounds before the journal's "refine:<k>" replayed from
// the latched copies' patterns (no request re-sent; round 0's signature asked
// for again), executions already done not run again; campaign_wall_s counts
// from the original start. After the report the state is reduced to the
// record with stage "done": a restart (Options::restarted) then ends at once
// with 0, any other start begins a new campaign. A failed campaign's state is
// cleared; a stopped one's kept. Damaged files are logged and not loaded.

#include <atomic>
#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "undertow/campaign/campaign.hpp"
#include "undertow/campaign/journal.hpp"
#include "undertow/campaign/learning.hpp"
#include "undertow/campaign/refinement.hpp"
#include "undertow/campaign/service_status.hpp"
#include "undertow/campaign/trial_executor.hpp"
#include "undertow/config/node.hpp"
#include "undertow/dds_runtime/log.hpp"

namespace undertow::supervisor {

/// supervisor_service.stage_timeouts: the bound of each stage [s] (see the file
/// header); each key optional, > 0.
struct StageTimeouts {
  double learning_motion_s = 300;  ///< one basic motion or refinement copy learned
  double signature_s = 60;         ///< the signature of a round after its patterns
  double plan_s = 60;              ///< the plan of a round after its signature
  double execution_s = 120;        ///< one execution (ff_fb or fb_only) with its repeats
};

/// Why a campaign failed (campaign::CampaignFailure, service_status.hpp).
using Failure = campaign::CampaignFailure;

/// supervisor_service.{watch, startup_timeout_s, campaign_timeout_s,
/// stage_timeouts, out_dir, truth, state_dir, start_resend_s,
/// ownership_listen_s} (campaign_config is read by the caller).
struct Options {
  std::vector<std::string> watch;     ///< services that must be alive (heartbeats)
  double startup_timeout_s = 30;      ///< for every watched service to be alive [s]
  double campaign_timeout_s = 600;    ///< from the campaign's (original) start [s]
  StageTimeouts stage_timeouts;       ///< per stage [s]
  std::string out_dir = "out";        ///< report.json and the CSVs
  bool truth = true;                  ///< model-based truth when the gateway file simulates
  std::string state_dir;              ///< this service's state directory ("" = none)
  double start_resend_s = 0.25;       ///< minimum interval between re-sent STARTs [s]
  double ownership_listen_s = 1.0;    ///< listen for another campaign on the arm before the START [s]
  bool restarted = false;             ///< a launcher restart of this service (env UNDERTOW_RESTART_COUNT > 0)
  std::uint32_t interface_version = 0;  ///< this build's (idl::UNDERTOW_INTERFACE_VERSION)
  std::chrono::milliseconds poll{100};  ///< longest wait for one sample or heartbeat
};

/// Options from the supervisor_service node (unknown keys refused); env
/// UNDERTOW_OUT_DIR overrides out_dir, UNDERTOW_STATE_DIR the state root,
/// UNDERTOW_RESTART_COUNT sets restarted (config/environment.hpp).
Options readOptions(const config::Node& service_node, std::uint32_t interface_version);

/// A learned pattern (basic motion or refinement copy) of some campaign.
struct PatternSample {
  std::uint64_t campaign_id = 0;
  campaign::LearningOutcome outcome;  ///< outcome.motion_id is the motion's id
};

/// A dynamics signature of some campaign and round (failure: the recovery failed).
struct SignatureSample {
  std::uint64_t campaign_id = 0;
  int round = 0;
  std::string failure;
  DynamicsSignature signature;
};

/// A plan of some campaign and round.
struct PlanSample {
  std::uint64_t campaign_id = 0;
  int round = 0;
  Plan plan;
};

/// Progress of the campaign for operators (a CampaignReport sample).
struct Progress {
  std::uint64_t campaign_id = 0;
  campaign::CampaignStage stage = campaign::CampaignStage::Init;
  std::string detail;
  bool finished = false;
  const campaign::CampaignReport* report = nullptr;  ///< when finished with a report
  std::string json;                                  ///< report.json's contents, then
  Failure failure = Failure::None;                   ///< stage Failed: why
  campaign::CampaignStage failed_stage = campaign::CampaignStage::Init;  ///< stage Failed: the stage that failed
};

/// Release: the campaign finished (done or failed), the gateway's claim is
/// freed at once (gateway/arm_claim.hpp); a stopped campaign keeps it (its lease runs out).
enum class Command { Start, Stop, Estop, Release };

/// A campaign command from another issuer (an operator's `undertow` CLI).
struct OperatorCommand {
  Command command = Command::Stop;
  std::uint64_t command_id = 0;  ///< a START's campaign id
  std::string issuer, note;
};

/// What the state machine needs from the other services. take*() wait at
/// most `timeout` for the next sample (of any campaign: the core filters).
class SupervisorPorts {
 public:
  virtual ~SupervisorPorts() = default;
  /// The last heartbeat of every service heard of.
  virtual std::vector<campaign::ServiceStatus> services() = 0;
  /// Sleeps up to `timeout`; true if a stop was requested (then at once).
  virtual bool waitFor(std::chrono::milliseconds timeout) = 0;
  virtual bool stopRequested() = 0;
  /// True once a learning service reads the commands (within `timeout`).
  virtual bool learnerListening(std::chrono::milliseconds timeout) = 0;
  /// Thread-safe (a stop is sent from the signal thread).
  virtual void sendCommand(Command command, std::uint64_t command_id, const std::string& note) = 0;
  virtual void requestRefinement(const std::vector<campaign::RefinementCopy>& copies, int round,
                                 std::uint64_t campaign_id, const BaseGrid& grid,
                                 const campaign::RefinementSettings& refinement) = 0;
  virtual void requestSignature(const std::vector<campaign::RefinementCopy>& copies, int round,
                                std::uint64_t campaign_id, const DynamicsSignature& previous,
                                const Eigen::VectorXd& lambda_min_samples) = 0;
  virtual void requestBasicSignature(const std::vector<std::string>& motion_ids, std::uint64_t campaign_id) = 0;
  virtual std::optional<PatternSample> takePattern(std::chrono::milliseconds timeout) = 0;
  virtual std::optional<SignatureSample> takeSignature(std::chrono::milliseconds timeout) = 0;
  virtual std::optional<PlanSample> takePlan(std::chrono::milliseconds timeout) = 0;
  /// The next campaign command from another issuer than this supervisor.
  virtual std::optional<OperatorCommand> takeOperatorCommand(std::chrono::milliseconds timeout) = 0;
  /// The next progress sample of any supervisor's campaign (this one's too; latched: ownership).
  virtual std::optional<Progress> takeCampaignProgress(std::chrono::milliseconds timeout) = 0;
  /// The gateway, its next requests labelled (motion id, "" = the optimum; purpose).
  virtual campaign::TrialExecutor& executor(const std::string& motion_id, const std::string& purpose) = 0;
  virtual void publishProgress(const Progress& progress) = 0;
  /// This service's own heartbeat.
  virtual void setOwnStatus(campaign::HealthState state, campaign::ServiceActivity activity, const std::string& detail,
                            campaign::ServiceError error) = 0;
  // Observers (metrics); no-ops by default.
  virtual void onStage(campaign::CampaignStage) {}
  virtual void onRoundStarted(int /*round*/) {}
  /// Round `round`'s kept plan (round 0: the basic motions' plan).
  virtual void onRoundPlanned(int /*round*/, double /*t_opt_s*/) {}
  virtual void onPeers(const std::vector<campaign::ServiceStatus>&) {}
  /// An operator's E-STOP seen (the supervisor's e-stops{reason="operator"}).
  virtual void onOperatorEstop() {}
  virtual void onFinished(const campaign::CampaignReport&, std::uint64_t /*campaign_id*/) {}
};

class SupervisorCore {
 public:
  SupervisorCore(Options options, campaign::CampaignSettings settings, SupervisorPorts& ports, dds::Logger& log);

  /// Runs the campaign (see the file header). Returns the exit code:
  /// 0 done (or nothing to resume), 1 failed, 3 stopped, 4 refused.
  int run();
  /// CAMPAIGN_STOP of this campaign, once. Thread-safe.
  void sendStop(const std::string& note);

  std::uint64_t campaignId() const { return campaign_id_.load(); }
  campaign::CampaignStage stage() const { return stage_; }
  /// Why the campaign failed ("" while it has not).
  const std::string& failure() const { return failure_; }
  /// The kind of failure (None while it has not) and the stage it happened in.
  Failure failureKind() const { return failure_kind_; }
  campaign::CampaignStage failedStage() const { return failed_stage_; }
  const Options& options() const { return options_; }

 private:
  bool beginOrResume();
  double elapsedS() const;
  std::optional<PatternSample> takePattern();
  std::optional<std::string> awaitPattern(const std::string& id, campaign::LearningOutcome& out);
  /// Waits for this campaign's sample of `round` from `take` (signature or plan).
  template <class Sample>
  std::optional<std::string> awaitRound(std::optional<Sample> (SupervisorPorts::*take)(std::chrono::milliseconds),
                                        int round, std::optional<Sample>& out);
  std::optional<std::string> refine(campaign::CampaignReport& report, const campaign::TruthModel& truth);
  std::string missing(const std::vector<campaign::ServiceStatus>& statuses) const;
  std::optional<std::string> interrupted();
  /// Another supervisor's unfinished campaign that owns the arm (file header).
  std::optional<Progress> owningCampaign();
  /// Publishes this campaign's progress: `stage`, `detail`, `finished`.
  void publishStage(campaign::CampaignStage stage, const std::string& detail, bool finished = false);
  /// Ends without touching the arm: 4.
  int refuse(const Progress& owner);
  /// An operator's STOP/E-STOP: waits for the resume (nullopt) or a stop request (its reason).
  std::optional<std::string> pausedByOperator();
  void enter(campaign::CampaignStage s, const std::string& detail, const std::string& journal_stage = "");
  /// The current stage's bound: `key` of stage_timeouts, `seconds` from now, `what` for the reason.
  void bound(const char* key, double seconds, const std::string& what);
  /// Fails with `kind` (default: the kind interrupted() found, else Result).
  int fail(const std::string& why, Failure kind = Failure::None);
  void reportDamage(const std::string& key, persistence::ReadStatus status, const std::string& message);

  Options options_;
  campaign::CampaignSettings settings_;
  SupervisorPorts& ports_;
  dds::Logger& log_;
  std::map<std::string, campaign::LearningOutcome> by_id_;  ///< this campaign's patterns, by motion id
  int resume_round_ = 0;    ///< rounds before it were finished before a restart
  bool replaying_ = false;  ///< a restart is replaying the stages before resume_round_
  bool resumed_ = false;    ///< this campaign was resumed from the journal
  std::map<std::uint64_t, Progress> others_;  ///< newest progress per campaign id seen (ownership)
  std::atomic<std::uint64_t> campaign_id_{0};
  std::atomic<bool> stop_sent_{false};
  std::unique_ptr<campaign::CampaignJournal> journal_;
  persistence::CampaignRecord record_;
  std::chrono::steady_clock::time_point deadline_;
  std::chrono::steady_clock::time_point stage_deadline_;  ///< the current stage's bound (bound())
  std::string stage_key_;                                 ///< its stage_timeouts key, "" = none
  double stage_seconds_ = 0;
  std::string stage_what_;
  Failure interrupted_kind_ = Failure::None;  ///< set by interrupted() with its reason
  Failure failure_kind_ = Failure::None;
  campaign::CampaignStage failed_stage_ = campaign::CampaignStage::Init;
  bool started_ = false;  ///< the START was sent (a RELEASE is due at the end)
  campaign::CampaignStage stage_ = campaign::CampaignStage::Init;
  std::string last_missing_;
  std::string failure_;
};

}  // namespace undertow::supervisor
