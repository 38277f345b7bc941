#pragma once
// The BPL arm emulator in a test (test-support library; a test target gets it
// with undertow_test_uses_bpl_emulator(<target>), tests/support/CMakeLists.txt):
// tools/bpl_emulator as a child process (path from the BPL_EMULATOR_PATH
// compile definition) that waits for its "ready <endpoint>" line and stops it
// (SIGTERM, then SIGKILL after 5 s) when destroyed, and the backend options
// every emulator test starts from.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>
#include "test_support.hpp"
#include "undertow/bpl/bpl_backend.hpp"

namespace undertow::test {

/// config/bpl/emulator.yaml: the arm the emulator simulates (devices 5, 4, 3).
inline std::string emulatorConfig() { return sourcePath("config/bpl/emulator.yaml"); }

/// --timing of the emulator: lockstep (one plant period per demand) or realtime (wall clock).
enum class EmulatorTiming { Lockstep, Realtime };

/// One received packet as the emulator's --record file lists it.
struct Recorded {
  double t_s;
  int packet_id;
  int device_id;
  double value;
};

class EmulatorProcess {
 public:
  /// The emulator of emulatorConfig() with `timing`, on a free UDP port
  /// (--port 0) unless `extra` names the port or --serial; `extra` are further
  /// arguments (--record FILE, --delay-ms D, ...).
  explicit EmulatorProcess(EmulatorTiming timing, const std::vector<std::string>& extra = {})
      : EmulatorProcess(arguments(timing, extra)) {}
  /// The emulator with exactly these arguments.
  explicit EmulatorProcess(std::vector<std::string> args) {
    int out[2];
    if (pipe(out) != 0) throw std::runtime_error("pipe failed");
    pid_ = fork();
    if (pid_ < 0) throw std::runtime_error("fork failed");
    if (pid_ == 0) {
      dup2(out[1], STDOUT_FILENO);
      close(out[0]);
      close(out[1]);
      std::vector<char*> argv;
      static std::string exe = BPL_EMULATOR_PATH;
      argv.push_back(exe.data());
      for (auto& a : args) argv.push_back(a.data());
      argv.push_back(nullptr);
      execv(exe.c_str(), argv.data());
      _exit(127);
    }
    close(out[1]);
    stdout_ = out[0];
    std::string line;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (line.find('\n') == std::string::npos) {
      pollfd p{stdout_, POLLIN, 0};
      if (std::chrono::steady_clock::now() > deadline || poll(&p, 1, 100) < 0) break;
      if (!(p.revents & (POLLIN | POLLHUP))) continue;
      char c[256];
      const ssize_t n = read(stdout_, c, sizeof c);
      if (n <= 0) break;
      line.append(c, static_cast<std::size_t>(n));
    }
    const std::string prefix = "undertow_bpl_emulator: ready ";
    if (line.rfind(prefix, 0) != 0) {
      stop();
      throw std::runtime_error("emulator did not start: '" + line + "'");
    }
    endpoint_ = line.substr(prefix.size(), line.find('\n') - prefix.size());
  }
  ~EmulatorProcess() { stop(); }
  EmulatorProcess(const EmulatorProcess&) = delete;
  EmulatorProcess& operator=(const EmulatorProcess&) = delete;

  /// "udp 127.0.0.1:PORT" or "serial /dev/pts/N".
  const std::string& endpoint() const { return endpoint_; }
  int udpPort() const { return std::stoi(endpoint_.substr(endpoint_.rfind(':') + 1)); }
  std::string serialDevice() const { return endpoint_.substr(endpoint_.find(' ') + 1); }
  pid_t pid() const { return pid_; }
  /// False once the process has exited (crashed or quit).
  bool alive() {
    if (pid_ <= 0) return false;
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      return false;
    }
    return true;
  }

  /// SIGTERM and wait (the emulator processes what arrived, writes --record).
  void stop() {
    if (pid_ <= 0) return;
    kill(pid_, SIGTERM);
    int status = 0;
    for (int i = 0; i < 500; ++i) {
      if (waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, &status, 0);
      pid_ = -1;
    }
    if (stdout_ >= 0) close(stdout_);
    stdout_ = -1;
  }

  static std::vector<Recorded> readRecord(const std::string& path) {
    std::vector<Recorded> out;
    std::ifstream in(path);
    Recorded r{};
    while (in >> r.t_s >> r.packet_id >> r.device_id >> r.value) out.push_back(r);
    return out;
  }

 private:
  static std::vector<std::string> arguments(EmulatorTiming timing, const std::vector<std::string>& extra) {
    std::vector<std::string> args = {"--config", emulatorConfig(), "--timing",
                                     timing == EmulatorTiming::Lockstep ? "lockstep" : "realtime"};
    bool port_given = false;
    for (const std::string& a : extra) port_given = port_given || a == "--port" || a == "--serial";
    if (!port_given) args.insert(args.end(), {"--port", "0"});
    args.insert(args.end(), extra.begin(), extra.end());
    return args;
  }

  pid_t pid_ = -1;
  int stdout_ = -1;
  std::string endpoint_;
};

/// The emulator's start-up pose (emulator.yaml home_rad) [rad].
inline Eigen::VectorXd emulatorHome() {
  Eigen::VectorXd q(3);
  q << 0.0, 0.6, -1.5;
  return q;
}

/// What every emulator test's backend starts from: UDP to 127.0.0.1:`port`
/// (EmulatorProcess::udpPort()), the emulator's devices 5, 4, 3, no settle
/// time; each test sets its sync, state source and timeouts on top.
inline bpl::BplBackendOptions emulatorBackendOptions(int port) {
  bpl::BplBackendOptions o;
  o.transport = "udp";
  o.udp_host = "127.0.0.1";
  o.udp_port = port;
  o.device_ids = {5, 4, 3};
  o.settle_time_s = 0.0;
  return o;
}

}  // namespace undertow::test
