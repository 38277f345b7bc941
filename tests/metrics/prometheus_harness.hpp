#pragma once
// Shared by the real-Prometheus tests: child processes stopped by PID, a
// temporary directory removed at the end, and the check that every panel
// query of deploy/grafana/undertow.json returns data from a Prometheus that
// scrapes the given targets every 1 s.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <memory>
#include <sstream>
#include <thread>

#include "dashboard_queries.hpp"
#include "http_get.hpp"
#include "undertow/metrics/catalog.hpp"
#include "../support/test_support.hpp"

namespace undertow::metrics::testing {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
namespace mt = undertow::metrics::testing;


using undertow::test::sourceDir;

/// A child process started with fork/exec, stdout+stderr to a log file;
/// stopped (SIGTERM, SIGKILL after 5 s) by its PID when this goes away.
class ChildProcess {
 public:
  ChildProcess(const std::vector<std::string>& argv, const std::string& log_file,
               std::chrono::milliseconds stop_timeout = std::chrono::seconds(5))
      : log_file_(log_file), stop_timeout_(stop_timeout) {
    pid_ = ::fork();
    if (pid_ == 0) {
      const int fd = ::open(log_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd >= 0) {
        ::dup2(fd, STDOUT_FILENO);
        ::dup2(fd, STDERR_FILENO);
        ::close(fd);
      }
      std::vector<char*> args;
      for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
      args.push_back(nullptr);
      ::execv(args[0], args.data());
      ::_exit(127);
    }
    if (pid_ < 0) throw std::runtime_error("fork failed for " + argv.at(0));
  }
  ~ChildProcess() { stop(); }
  ChildProcess(const ChildProcess&) = delete;
  ChildProcess& operator=(const ChildProcess&) = delete;

  bool running() {
    if (pid_ <= 0) return false;
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      pid_ = -1;
      return false;
    }
    return true;
  }
  void stop() {
    if (!running()) return;
    ::kill(pid_, SIGTERM);
    const auto deadline = Clock::now() + stop_timeout_;
    int status = 0;
    while (Clock::now() < deadline) {
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
  }
  std::string log() const {
    std::ifstream in(log_file_);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  }

 private:
  pid_t pid_ = -1;
  std::string log_file_;
  std::chrono::milliseconds stop_timeout_;
};

struct ScrapeTarget {
  std::string service;
  std::uint16_t port;
};

/// Same job name and target labels as deploy/prometheus/local.yml's
/// job, 1 s scrape.
inline std::string prometheusConfig(const std::vector<ScrapeTarget>& targets) {
  std::ostringstream y;
  y << "global:\n  scrape_interval: 1s\n  scrape_timeout: 900ms\n  evaluation_interval: 1s\n"
    << "scrape_configs:\n  - job_name: undertow-local\n    static_configs:\n      - targets:\n";
  for (const auto& t : targets) y << "          - 127.0.0.1:" << t.port << "   # " << t.service << "\n";
  y << "        labels:\n          deployment: local\n          host: local\n";
  return y.str();
}

struct QueryOutcome {
  bool has_data = false;
  std::string detail;
};

inline QueryOutcome query(std::uint16_t port, const std::string& expr) {
  QueryOutcome out;
  const mt::HttpResponse r = mt::httpGet(port, "/api/v1/query?query=" + mt::urlEncode(expr));
  out.detail = "HTTP " + std::to_string(r.status) + ": " + r.body.substr(0, 400);
  if (r.status != 200) return out;
  const mt::Json answer = mt::Json::parse(r.body);
  if (answer["status"].string != "success") return out;
  const mt::Json& data = answer["data"];
  if (data["resultType"].string == "scalar") {
    out.has_data = std::isfinite(std::strtod(data["result"].array.at(1).string.c_str(), nullptr));
    return out;
  }
  for (const mt::Json& series : data["result"].array) {
    if (!series.has("value")) continue;
    const double v = std::strtod(series["value"].array.at(1).string.c_str(), nullptr);
    out.has_data = out.has_data || std::isfinite(v);
  }
  return out;
}

/// Starts Prometheus (own data dir under `dir`, free loopback port, pushed
/// onto `processes` so it is stopped with them), waits until every target is
/// up and then until every panel query of the dashboard returns data or
/// `deadline` passes; one failure per panel without data.
inline void expectEveryPanelHasData(const std::vector<ScrapeTarget>& targets, const undertow::test::TempDir& dir,
                                    std::vector<std::unique_ptr<ChildProcess>>& processes,
                                    Clock::time_point test_start, Clock::time_point deadline,
                                    const std::function<void(std::uint16_t)>& on_ready = {}) {
  const auto queries = mt::dashboardQueries(mt::loadJsonFile(sourceDir() + "/deploy/grafana/undertow.json"));
  ASSERT_FALSE(queries.empty());
  const std::string config_file = dir.path() + "/prometheus.yml";
  std::ofstream(config_file) << prometheusConfig(targets);
  const std::uint16_t prom_port = mt::freeLoopbackPort();
  processes.push_back(std::make_unique<ChildProcess>(
      std::vector<std::string>{"/usr/bin/prometheus", "--config.file=" + config_file,
                               "--storage.tsdb.path=" + dir.path() + "/data",
                               "--web.listen-address=127.0.0.1:" + std::to_string(prom_port), "--log.level=warn"},
      dir.path() + "/prometheus.log"));
  ChildProcess& prometheus = *processes.back();

  // Ready, then every target up.
  bool ready = false;
  while (!ready && Clock::now() < deadline && prometheus.running()) {
    ready = mt::httpGet(prom_port, "/-/ready", 1.0).status == 200;
    if (!ready) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  ASSERT_TRUE(ready) << "Prometheus not ready on 127.0.0.1:" << prom_port << "\n" << prometheus.log();
  if (on_ready) on_ready(prom_port);
  const std::string all_up = "count(up{job=\"undertow-local\"} == 1) == " + std::to_string(targets.size());
  bool up = false;
  while (!up && Clock::now() < deadline) {
    up = query(prom_port, all_up).has_data;
    if (!up) std::this_thread::sleep_for(std::chrono::milliseconds(250));
  }
  ASSERT_TRUE(up) << "not every target up: " << query(prom_port, "up").detail;
  const double seconds_to_up = std::chrono::duration<double>(Clock::now() - test_start).count();

  // Every panel query until it has data (rate() needs two scrapes).
  std::vector<bool> done(queries.size(), false);
  std::vector<std::string> last(queries.size());
  std::size_t remaining = queries.size();
  while (remaining > 0 && Clock::now() < deadline) {
    for (std::size_t i = 0; i < queries.size(); ++i) {
      if (done[i]) continue;
      const QueryOutcome outcome = query(prom_port, queries[i].expr);
      last[i] = outcome.detail;
      if (outcome.has_data) {
        done[i] = true;
        --remaining;
      }
    }
    if (remaining > 0) std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
  for (std::size_t i = 0; i < queries.size(); ++i) {
    EXPECT_TRUE(done[i]) << "panel '" << queries[i].panel_title << "' target " << queries[i].ref_id
                         << " returned no data:\n  " << queries[i].expr << "\n  " << last[i];
  }
  std::cout << "[prometheus] " << queries.size() << " panel queries, all targets up after " << seconds_to_up
            << " s, done after " << std::chrono::duration<double>(Clock::now() - test_start).count() << " s\n";

}

}  // namespace undertow::metrics::testing
