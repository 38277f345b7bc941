#pragma once
// The e-stop agent's socket protocol (operator_core.hpp "E-stop agent"):
// plain C library calls only, shared by the CLI's static entry (front.cpp)
// and the agent (operator_core.cpp). One request and its replies per
// connection on a Unix stream socket, each a line of tab-separated fields:
//
//   request   "estop" TAB DOMAIN TAB ARM TAB NOTE LF     DOMAIN "-": the agent's; ARM "-": every arm
//   replies   "sent" TAB TEXT LF         the CAMPAIGN_ESTOP is written (at once: the agent's writer is matched)
//             "done" TAB 0|1 TAB TEXT LF the outcome, as `undertow estop`'s exit code and line
//             "refused" TAB TEXT LF      not served here (another domain, a bad request): use the direct path
//
// TEXT carries the same "(first_write_unix_ns=... confirmed_ms=...)" figures
// as the direct path's line. NOTE and ARM hold no tab or newline.

#include <cstddef>

namespace undertow::ops {

/// Where `undertow agent` listens and `undertow estop` looks first (env
/// UNDERTOW_ESTOP_AGENT overrides; "off" = never use an agent).
inline constexpr const char* kEstopAgentSocket = "/run/undertow/estop.sock";
/// [ms] the entry waits for the agent's "sent" before it runs the direct
/// path itself: a hung or unmatched agent costs at most this.
inline constexpr int kEstopAgentSentBudgetMs = 150;
/// [ms] after "sent", how long the entry waits for "done" (the agent's own
/// confirmation timeout is 5 s).
inline constexpr int kEstopAgentDoneBudgetMs = 6000;
/// Longest request or reply line [B] (longer: refused).
inline constexpr std::size_t kEstopAgentLineMax = 1024;

}  // namespace undertow::ops
