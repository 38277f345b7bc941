// undertow: the operator CLI's entry (bin/undertow), a static binary without
// DDS: for an e-stop (an argument `estop`) it first raises the process's
// priority (estop_priority.hpp) and hands the e-stop to the e-stop agent
// when one listens (operator_core.hpp "E-stop agent", estop_agent_protocol.hpp:
// env UNDERTOW_ESTOP_AGENT or kEstopAgentSocket; "off" = never) and the
// command line holds nothing the agent cannot honour (--config,
// --security-dir, --identity: another participant than the agent's); it
// prints the agent's line and exits with its code. Otherwise (no agent, a
// refusal, no "sent" within kEstopAgentSentBudgetMs) it runs the CLI's body
// (undertow_operator, main.cpp) with the same arguments: beside it in the
// build tree, in <prefix>/libexec/undertow/operator when installed.
// Exit code 2 when the body cannot be run.

#include <limits.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "estop_agent_protocol.hpp"
#include "estop_priority.hpp"

namespace {

/// One LF-terminated line from `fd` into out (without the LF) within `ms`; false: none.
bool readLine(int fd, char* out, std::size_t size, int ms) {
  std::size_t n = 0;
  timespec start{};
  ::clock_gettime(CLOCK_MONOTONIC, &start);
  while (n + 1 < size) {
    timespec now{};
    ::clock_gettime(CLOCK_MONOTONIC, &now);
    const long spent = (now.tv_sec - start.tv_sec) * 1000 + (now.tv_nsec - start.tv_nsec) / 1000000;
    pollfd p{fd, POLLIN, 0};
    if (spent >= ms || ::poll(&p, 1, static_cast<int>(ms - spent)) <= 0) return false;
    char c = 0;
    if (::read(fd, &c, 1) != 1) return false;
    if (c == '\n') break;
    out[n++] = c;
  }
  out[n] = '\0';
  return true;
}

/// The e-stop through the agent: the exit code, or -1 when the direct path must run.
int estopViaAgent(int argc, char** argv, long long main_unix_ns) {
  const char* path = std::getenv("UNDERTOW_ESTOP_AGENT");
  if (path == nullptr || *path == '\0') path = undertow::ops::kEstopAgentSocket;
  if (std::strcmp(path, "off") == 0) return -1;
  const char* domain = std::getenv("UNDERTOW_DDS_DOMAIN");
  const char* arm = "-";
  const char* note = "";
  bool after_estop = false;
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    if (std::strcmp(a, "--config") == 0 || std::strcmp(a, "--security-dir") == 0 || std::strcmp(a, "--identity") == 0) return -1;
    if ((std::strcmp(a, "--domain") == 0 || std::strcmp(a, "--arm") == 0 || std::strcmp(a, "--timeout") == 0) && i + 1 < argc) {
      if (a[2] == 'd') domain = argv[i + 1];
      if (a[2] == 'a') arm = argv[i + 1];
      ++i;
    } else if (std::strcmp(a, "estop") == 0) {
      after_estop = true;
    } else if (after_estop && *note == '\0') {
      note = a;
    } else {
      return -1;  // something this entry does not know: the body decides
    }
  }
  if (std::strpbrk(arm, "\t\n") != nullptr || std::strpbrk(note, "\t\n") != nullptr) return -1;
  sockaddr_un addr{};
  if (std::strlen(path) >= sizeof addr.sun_path) return -1;
  addr.sun_family = AF_UNIX;
  std::strcpy(addr.sun_path, path);
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return -1;
  if (::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) != 0) {
    ::close(fd);
    return -1;  // no agent: quietly the direct path
  }
  char line[undertow::ops::kEstopAgentLineMax + 1];
  const int n = std::snprintf(line, sizeof line, "estop\t%s\t%s\t%s\n", domain != nullptr && *domain ? domain : "-", arm, note);
  int rc = -1;
  if (n > 0 && static_cast<std::size_t>(n) < sizeof line && ::send(fd, line, static_cast<std::size_t>(n), MSG_NOSIGNAL) == n) {
    if (!readLine(fd, line, sizeof line, undertow::ops::kEstopAgentSentBudgetMs)) {
      std::fprintf(stderr, "undertow: the e-stop agent at %s did not send within %d ms: the direct path\n", path,
                   undertow::ops::kEstopAgentSentBudgetMs);
    } else if (std::strncmp(line, "sent\t", 5) != 0) {
      std::fprintf(stderr, "undertow: the e-stop agent at %s: %s: the direct path\n", path, line);
    } else if (!readLine(fd, line, sizeof line, undertow::ops::kEstopAgentDoneBudgetMs) || std::strncmp(line, "done\t", 5) != 0 ||
               (line[5] != '0' && line[5] != '1') || line[6] != '\t') {
      std::printf("estop: sent via the agent at %s, no outcome from it (main_unix_ns=%lld)\n", path, main_unix_ns);
      rc = 1;
    } else {
      char priority[32];
      undertow::ops::describePriority(priority, sizeof priority);
      std::printf("estop: %s (main_unix_ns=%lld priority=%s agent=%s)\n", line + 7, main_unix_ns, priority, path);
      rc = line[5] - '0';
    }
  }
  ::close(fd);
  return rc;
}

/// `dir` + "/" + `rest` into out when it fits and names an executable.
bool executable(char* out, std::size_t size, const char* dir, const char* rest) {
  const int n = std::snprintf(out, size, "%s/%s", dir, rest);
  return n > 0 && static_cast<std::size_t>(n) < size && ::access(out, X_OK) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  timespec t{};
  ::clock_gettime(CLOCK_REALTIME, &t);
  const long long main_unix_ns = static_cast<long long>(t.tv_sec) * 1000000000LL + t.tv_nsec;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "estop") == 0) {
      undertow::ops::raiseEstopPriority();
      const int rc = estopViaAgent(argc, argv, main_unix_ns);
      if (rc >= 0) return rc;
      std::fflush(stdout);
      break;
    }
  }
  char dir[PATH_MAX] = {};
  const ssize_t n = ::readlink("/proc/self/exe", dir, sizeof dir - 1);
  if (n <= 0) {
    std::fprintf(stderr, "undertow: cannot read /proc/self/exe: %s\n", std::strerror(errno));
    return 2;
  }
  dir[n] = '\0';
  if (char* slash = std::strrchr(dir, '/')) *slash = '\0';
  char body[PATH_MAX];
  if (!executable(body, sizeof body, dir, UNDERTOW_OPERATOR_BODY) &&
      !executable(body, sizeof body, dir, UNDERTOW_INSTALL_SERVICES_REL "/operator/" UNDERTOW_OPERATOR_BODY)) {
    std::fprintf(stderr, "undertow: the CLI's body %s is neither in %s nor in %s/%s/operator (a broken install?)\n",
                 UNDERTOW_OPERATOR_BODY, dir, dir, UNDERTOW_INSTALL_SERVICES_REL);
    return 2;
  }
  argv[0] = body;
  ::execv(body, argv);
  std::fprintf(stderr, "undertow: cannot run %s: %s\n", body, std::strerror(errno));
  return 2;
}
