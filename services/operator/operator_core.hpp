#pragma once
// The operator CLI's core (`undertow`, services/operator/main.cpp): what each
// command does over one DDS participant, DDS-free to call and to format.
// The participant is set up exactly as a service's (service.hpp
// readDdsSettings / runtimeOptions: domain, QoS file, participant profile,
// DDS-Security from the same YAML keys and environment), with identity
// "operator" (deploy/security/make_pki.sh grants it ut/campaign_command and
// reading the status topics).
//
//   status   services seen, one row per service and arm (heartbeats: arm, state, activity, error, interface
//            version, detail, age; the versions seen against this CLI's), the newest
//            campaign (ut/campaign_report, latched: id, stage, progress) and
//            the gateway's last trial (ut/joint_state: trial id, running)
//   list     services seen and every topic with its QoS profile and type
//   estop    CAMPAIGN_ESTOP: the gateway aborts a running trial into the safe
//            hold and refuses trials until a START; learning stops; the
//            supervisor pauses. Written as soon as a command reader matched
//            (the gateways announce themselves to a newcomer at once:
//            runtime.hpp "Discovery"), waited for its acknowledgement, re-sent
//            every ~25 ms until every gateway seen in heartbeats reports
//            SERVICE_ERROR_ESTOP (confirmed) or the timeout.
//   stop     CAMPAIGN_STOP of the newest campaign: the same hold, not latched
//            on the gateway beyond the campaign; the supervisor pauses
//            ("stopped") until a resume
//   resume   CAMPAIGN_START with the newest campaign's id: clears the
//            gateway's e-stop/stop, learning and the supervisor continue the
//            same campaign
//   echo T   prints every sample of T (joint_state, trial_result, plan,
//            report) as one line, live, until SIGINT/SIGTERM or --count/--timeout
// Arms: the Runtime's arm (the CLI's --arm NAME, RuntimeOptions::arm) stamps
// every command with that arm, so that only that arm's gateway and services
// take it, and drops every other arm's heartbeats, reports and samples: status,
// echo and resume (that arm's newest campaign) see that arm only. Without an
// arm a command reaches every arm, an e-stop is confirmed when every gateway
// seen reports it, and resume continues the newest campaign of any arm.
// Commands are volatile (topics.hpp "command" profile): a command is written
// only after a reader matched, and re-sent until confirmed where a
// confirmation exists (estop), else until the command readers of every
// gateway, learning and supervisor seen in heartbeats are matched, plus 300 ms.

#include <chrono>
#include <functional>
#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "undertow/dds_runtime/runtime.hpp"

namespace undertow::ops {

struct ServiceSeen {
  std::string service, state, detail;
  std::string activity;                ///< idle, waiting, working (the heartbeat's activity)
  std::string error;                   ///< none, estop, plan, signature, peers_silent
  unsigned long interface_version = 0; ///< the service build's idl::UNDERTOW_INTERFACE_VERSION
  double age_s = 0;
  std::string arm;                     ///< the arm it serves ("" = none; one row per service and arm)
};

struct CampaignSeen {
  std::string campaign_id, state, detail;
  bool finished = false;
  unsigned trials = 0;
  double t_opt_s = 0;
};

struct TrialSeen {
  std::string source;
  unsigned long long trial_id = 0;  ///< the running trial, or the last one when idle (0 = none yet)
  bool running = false;
};

struct Status {
  std::vector<ServiceSeen> services;
  std::optional<CampaignSeen> campaign;  ///< the newest (largest id) seen
  std::vector<TrialSeen> trials;          ///< one per gateway
};

/// Listens until no new service has appeared for `window` (heartbeats come
/// every heartbeat_period_ms), at most 4 x `window`.
Status collectStatus(dds::Runtime& rt, std::chrono::milliseconds window);
void printStatus(const Status& s, int domain, std::ostream& out);

/// Every topic of topics.hpp with its profile and sample type.
void printTopics(std::ostream& out);

struct CommandOutcome {
  bool sent = false;       ///< written to at least one matched reader
  bool refused = false;    ///< no writer: this identity may not publish ut/campaign_command (DDS-Security)
  bool acknowledged = false;  ///< the readers matched at a write acknowledged it (reliable)
  bool confirmed = false;  ///< estop: every gateway seen says e-stop active in its heartbeat
  bool reached = false;    ///< stop/resume: a gateway seen, every command reader seen matched
  std::string campaign_id; ///< stop/resume: the campaign addressed
  std::string message;     ///< what happened, for the operator
  long long first_write_unix_ns = 0;
  long long confirmed_unix_ns = 0;  ///< estop: when the gateway's confirmation was seen (CLOCK_REALTIME) [ns]
  double matched_ms = -1;    ///< from the call to the first matched ut/campaign_command reader [ms]
  double acknowledged_ms = -1;  ///< from the call to the first acknowledgement [ms]
  double confirmed_ms = -1;  ///< estop: from the call to the gateway's confirmation [ms]
  std::size_t gateways_seen = 0;     ///< gateways (one per arm) seen in heartbeats
  std::size_t readers_matched = 0;   ///< ut/campaign_command readers matched at the end
  std::size_t readers_expected = 0;  ///< gateway/learning/supervisor services seen in heartbeats
};

enum class CommandKind { Estop, Stop, Resume };
/// Sends the command (see the header); `timeout` bounds discovery + confirmation.
CommandOutcome sendCommand(dds::Runtime& rt, CommandKind kind, const std::string& issuer, const std::string& note,
                           std::chrono::milliseconds timeout);
/// sendCommand's write-and-confirm loop on endpoints made before (the
/// agent's, matched long ago): writes `c` whenever a reader is matched until
/// confirmed (see the header) or `timeout`; only heartbeats of `arm` count
/// ("" = every arm). `on_first_write` runs right after the first write.
CommandOutcome sendOn(dds::Writer<idl::CampaignCommand>& commands, dds::Reader<idl::Heartbeat>& beats, CommandKind kind,
                      const idl::CampaignCommand& c, const std::string& arm, std::chrono::milliseconds timeout,
                      const std::function<void(const CommandOutcome&)>& on_first_write);

/// The figures of an e-stop's line, " (first_write_unix_ns=... confirmed_ms=...)"
/// without the CLI's own phases.
std::string outcomeFigures(const CommandOutcome& o);

/// E-stop agent (`undertow agent`, docs/operations.md 1b "E-stop agent"):
/// the DDS part of an e-stop done before it is needed. A fresh `undertow
/// estop` must discover the gateway, authenticate with it (DDS-Security) and
/// match its command reader before it can write; with Fast DDS 2.9.1 one lost
/// or early authentication message costs a fixed 1 s (its handshake resend
/// timer), whatever the QoS. The agent keeps one participant (identity
/// operator) with its ut/campaign_command writer matched to every gateway, and
/// listens on a Unix socket (estop_agent_protocol.hpp, mode 0660: the socket's
/// group says who may e-stop through it; the issuer is the peer's uid); the
/// CLI's entry sends it the e-stop before loading anything of DDS, and runs
/// the direct path itself when no agent answers within
/// kEstopAgentSentBudgetMs. One request at a time; runs until `keep_going()`
/// is false. Returns 0, or 1 when the socket cannot be bound (logged to `log`).
int runEstopAgent(dds::Runtime& rt, const std::string& socket_path, int domain, std::ostream& log,
                  const std::function<bool()>& keep_going);

/// Prints samples of `topic` (joint_state | trial_result | plan | report)
/// until `keep_going()` is false, `count` samples (0 = no limit) or `timeout`
/// (0 = none). Returns the number printed, -1 for an unknown topic.
int echo(dds::Runtime& rt, const std::string& topic, std::ostream& out, int count, std::chrono::milliseconds timeout,
         const std::function<bool()>& keep_going);

}  // namespace undertow::ops
