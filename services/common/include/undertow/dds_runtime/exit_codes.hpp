#pragma once
// Exit codes of the undertow services, the launcher (undertow_launch) and the
// operator CLI (undertow). One table, so that the launcher's restart policy,
// the systemd unit (deploy/systemd/undertow@.service) and scripts agree:
//
//   0  done: the campaign finished and its report is written (a service:
//      clean shutdown on SIGINT/SIGTERM)
//   1  failed: the campaign ended with a reason (logged and in the report:
//      a stage timeout, a service error, a failed execution), or any other
//      failure the process reported
//   2  bad command line, configuration, QoS or security file (the message
//      names file, key and expectation); nothing was started
//   3  stopped: SIGINT/SIGTERM or an operator stop/e-stop ended the campaign
//      before it finished; the arm was put in the safe hold; its durable
//      state is kept (the next start resumes it)
//   4  refused: the arm is owned by another campaign (the message names it)
//
// Every one of them is final: the launcher restarts a service only when it
// died of a signal or exited with a code outside this table (a crash).

namespace undertow::dds::exit_code {

inline constexpr int kDone = 0;
inline constexpr int kFailed = 1;
inline constexpr int kBadConfig = 2;
inline constexpr int kStopped = 3;
inline constexpr int kRefused = 4;

/// True for the codes above (not a crash: never restarted).
inline constexpr bool isFinal(int code) { return code >= kDone && code <= kRefused; }

}  // namespace undertow::dds::exit_code
