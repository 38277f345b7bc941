// undertow: the operator CLI's entry (bin/undertow), a static binary without
// DDS: for an e-stop (an argument `estop`) it first raises the process's
// priority (estop_priority.hpp), then it runs the CLI's body
// (undertow_operator, main.cpp) with the same arguments: beside it in the
// build tree, in <prefix>/libexec/undertow/operator when installed.
// Exit code 2 when the body cannot be run.

#include <limits.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>

#include "estop_priority.hpp"

namespace {

/// `dir` + "/" + `rest` into out when it fits and names an executable.
bool executable(char* out, std::size_t size, const char* dir, const char* rest) {
  const int n = std::snprintf(out, size, "%s/%s", dir, rest);
  return n > 0 && static_cast<std::size_t>(n) < size && ::access(out, X_OK) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "estop") == 0) {
      undertow::ops::raiseEstopPriority();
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
