// Every panel of deploy/grafana/undertow.json shows data in a real Prometheus.
//
// Starts the Debian `prometheus` server on a free loopback port with its own
// data dir (both removed at the end, also on failure; Prometheus stopped by
// its PID), scraping every 1 s the exporters of the five services, then runs
// each panel's PromQL through GET /api/v1/query until it returns a non-empty
// result with a finite value, or fails the test after the deadline.
//
// The scrape targets come from startTargets(): today one helper process
// (undertow_metrics_sample_exporter) serving every catalog metric of each
// service with moving values, one port per service. With
// UNDERTOW_METRICS_TARGETS set (e.g. "gateway=9464,learning=9465,synthesis=9466,
// planner=9467,supervisor=9468") it starts nothing and scrapes those loopback
// ports instead: run the live services (deploy/local.yaml through the
// launcher) and point it at them.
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
#include <sstream>
#include <thread>

#include "prometheus_harness.hpp"

namespace mt = undertow::metrics::testing;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using mt::ChildProcess;
using mt::ScrapeTarget;
using undertow::test::TempDir;

namespace {

/// Starts the processes that serve metrics; returns where to scrape them.
std::vector<ScrapeTarget> startTargets(const TempDir& dir, std::vector<std::unique_ptr<ChildProcess>>& processes) {
  if (const char* given = std::getenv("UNDERTOW_METRICS_TARGETS")) {
    std::vector<ScrapeTarget> targets;
    std::stringstream list(given);
    std::string item;
    while (std::getline(list, item, ',')) {
      const auto eq = item.find('=');
      if (eq == std::string::npos) throw std::runtime_error("UNDERTOW_METRICS_TARGETS: expected service=port, got " + item);
      targets.push_back({item.substr(0, eq), static_cast<std::uint16_t>(std::stoul(item.substr(eq + 1)))});
    }
    return targets;
  }
  std::string services;
  for (const auto& s : undertow::metrics::catalog::kServices) services += (services.empty() ? "" : ",") + s;
  const std::string port_file = dir.path() + "/exporter.ports";
  processes.push_back(std::make_unique<ChildProcess>(
      std::vector<std::string>{UNDERTOW_SAMPLE_EXPORTER, "--services", services, "--port-file", port_file,
                               "--interval-ms", "100"},
      dir.path() + "/exporter.log"));
  const auto deadline = Clock::now() + std::chrono::seconds(10);
  while (!fs::exists(port_file)) {
    if (Clock::now() > deadline || !processes.back()->running()) {
      throw std::runtime_error("sample exporter did not start: " + processes.back()->log());
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  std::vector<ScrapeTarget> targets;
  std::ifstream in(port_file);
  std::string service;
  unsigned port = 0;
  while (in >> service >> port) targets.push_back({service, static_cast<std::uint16_t>(port)});
  return targets;
}

}  // namespace

TEST(PrometheusDashboard, EveryPanelQueryReturnsDataFromARealPrometheus) {
  const auto test_start = Clock::now();
  const auto deadline = test_start + std::chrono::seconds(50);
  ASSERT_TRUE(fs::exists("/usr/bin/prometheus")) << "prometheus missing: run scripts/deps (package prometheus)";
  TempDir dir("undertow-prometheus");
  std::vector<std::unique_ptr<ChildProcess>> processes;  // stopped in reverse order at scope exit
  const std::vector<ScrapeTarget> targets = startTargets(dir, processes);
  ASSERT_EQ(targets.size(), undertow::metrics::catalog::kServices.size());

  expectEveryPanelHasData(targets, dir, processes, test_start, deadline);
  for (auto it = processes.rbegin(); it != processes.rend(); ++it) (*it)->stop();
}
