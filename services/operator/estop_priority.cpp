#include "estop_priority.hpp"

#include <sched.h>
#include <sys/resource.h>

#include <cerrno>
#include <cstdio>

namespace undertow::ops {

const char* raiseEstopPriority() noexcept {
  rlimit rt{};
  if (::getrlimit(RLIMIT_RTTIME, &rt) == 0) {
    const auto cap = static_cast<rlim_t>(kEstopRtTimeUs);
    if (rt.rlim_max == RLIM_INFINITY || rt.rlim_max > cap) rt.rlim_max = cap;
    rt.rlim_cur = rt.rlim_max;
    ::setrlimit(RLIMIT_RTTIME, &rt);
  }
  sched_param p{};
  p.sched_priority = kEstopFifoPriority;
  if (::sched_setscheduler(0, SCHED_FIFO, &p) == 0) return "fifo:20";
  if (::setpriority(PRIO_PROCESS, 0, -10) == 0) return "nice:-10";
  return "normal";
}

void describePriority(char* out, std::size_t size) noexcept {
  if (size == 0) return;
  const int policy = ::sched_getscheduler(0);
  sched_param p{};
  ::sched_getparam(0, &p);
  if (policy == SCHED_FIFO || policy == SCHED_RR) {
    std::snprintf(out, size, "%s:%d", policy == SCHED_FIFO ? "fifo" : "rr", p.sched_priority);
    return;
  }
  errno = 0;
  const int nice = ::getpriority(PRIO_PROCESS, 0);
  if (errno == 0 && nice != 0) {
    std::snprintf(out, size, "nice:%d", nice);
    return;
  }
  std::snprintf(out, size, "normal");
}

}  // namespace undertow::ops
