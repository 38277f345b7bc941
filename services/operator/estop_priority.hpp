#pragma once
// The e-stop path's scheduling (docs/operations.md 1b, "E-stop latency"):
// C library calls only, so that the CLI's entry (front.cpp, a static binary
// without DDS) can raise the priority before the CLI's body with Fast DDS is
// even loaded: loading that body costs ~27 ms of CPU on the development VM
// (65 % of it the dynamic loader and its page faults), which a busy host
// stretched to 0.1-0.5 s before main(); the policy and the limit survive the
// exec, and every thread the body's DDS participant creates inherits them.

#include <cstddef>

namespace undertow::ops {

/// The SCHED_FIFO priority of an e-stop: above every normal process, below
/// the gateway loop's usual real-time priority (gateway core
/// `realtime_priority`, 50-80) when both run on one host.
inline constexpr int kEstopFifoPriority = 20;
/// [us] of CPU a real-time thread of the CLI may use without blocking
/// (RLIMIT_RTTIME): a runaway e-stop CLI gets SIGXCPU instead of starving the host.
inline constexpr long kEstopRtTimeUs = 2000000;

/// Lowers RLIMIT_RTTIME to kEstopRtTimeUs, then switches the calling thread to
/// SCHED_FIFO kEstopFifoPriority; where that is not permitted (no CAP_SYS_NICE
/// and RLIMIT_RTPRIO too low) to nice -10 where that is permitted; else leaves
/// it. Never fails; returns what it got: "fifo:20", "nice:-10" or "normal".
const char* raiseEstopPriority() noexcept;

/// What the calling thread runs at, NUL-terminated into out: "fifo:N",
/// "rr:N", "nice:N" (N != 0) or "normal".
void describePriority(char* out, std::size_t size) noexcept;

}  // namespace undertow::ops
