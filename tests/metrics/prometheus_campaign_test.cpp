// Every panel of deploy/grafana/undertow.json shows data from the five LIVE
// services of a campaign run through the launcher, scraped by a real
// Prometheus.
//
// Picks five consecutive free loopback ports B..B+4 (the services' ports via
// undertow_launch --metrics-port-base B), starts /usr/bin/prometheus on a
// free loopback port with its own data dir scraping them every 1 s, then
// starts the paper campaign (deploy/local.yaml, config/campaign/paper.yaml,
// a DDS domain of its own: the four worker services first, the supervisor
// with --linger once they have been scraped, so every service stays up after
// the campaign), and runs each panel's PromQL until it returns finite data.
// Everything (launcher and its services, Prometheus) is stopped by PID and
// the temporary directory removed, also on failure.
#include <netinet/in.h>
#include <sys/socket.h>

#include <random>
#include <sstream>

#include "prometheus_harness.hpp"

namespace mt = undertow::metrics::testing;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

bool loopbackPortFree(std::uint16_t port) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  if (fd < 0) return false;
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(port);
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  const bool ok = ::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) == 0;
  ::close(fd);
  return ok;
}

/// B such that B..B+count-1 are free now (random in 20000..32000: below
/// Linux's ephemeral range 32768.., which outgoing connections and port-0
/// listeners of parallel tests take).
std::uint16_t freePortBase(std::size_t count) {
  std::mt19937 rng(static_cast<unsigned>(::getpid()) ^ static_cast<unsigned>(Clock::now().time_since_epoch().count()));
  std::uniform_int_distribution<int> pick(20000, 32000);
  for (int attempt = 0; attempt < 200; ++attempt) {
    const auto base = static_cast<std::uint16_t>(pick(rng));
    bool free = true;
    for (std::size_t i = 0; i < count && free; ++i) free = loopbackPortFree(static_cast<std::uint16_t>(base + i));
    if (free) return base;
  }
  throw std::runtime_error("no 5 consecutive free loopback ports found");
}

}  // namespace

TEST(PrometheusLiveCampaign, EveryPanelQueryReturnsDataFromTheFiveServicesOfACampaign) {
  const auto test_start = Clock::now();
  const auto deadline = test_start + std::chrono::seconds(75);
  ASSERT_TRUE(fs::exists("/usr/bin/prometheus")) << "prometheus missing: run scripts/deps (package prometheus)";
  const std::string launcher_exe = UNDERTOW_LAUNCHER;
  ASSERT_TRUE(fs::exists(launcher_exe)) << launcher_exe;

  undertow::test::TempDir dir("undertow-prometheus");
  std::vector<std::unique_ptr<mt::ChildProcess>> processes;  // stopped in reverse order at scope exit
  const auto& services = undertow::metrics::catalog::kServices;
  const std::uint16_t base = freePortBase(services.size());
  std::vector<mt::ScrapeTarget> targets;
  for (std::size_t i = 0; i < services.size(); ++i) targets.push_back({services[i], static_cast<std::uint16_t>(base + i)});

  // 190..199: clear of the security tests (150..169), resume_dds_test (170..179),
  // the tether tests (180..189) and bench_dds (200).
  const std::string domain = std::to_string(190 + ::getpid() % 10);
  const std::string launch_log = dir.path() + "/launch.log";
  mt::ChildProcess* launcher = nullptr;
  mt::ChildProcess* workers = nullptr;
  // The campaign runs in ~3-10 s: to have a scrape before and after every
  // update (rate() and histogram panels need both), the four worker services
  // start first (one launcher, --only), and the supervisor, which starts the
  // campaign, only once Prometheus has scraped them twice (a second launcher).
  auto launch = [&](const std::string& only, const std::string& log_file, bool linger) {
    std::vector<std::string> argv{launcher_exe, "--profile", mt::sourceDir() + "/deploy/local.yaml", "--only", only,
                                  "--campaign", mt::sourceDir() + "/config/campaign/paper.yaml", "--out",
                                  dir.path() + "/out", "--domain", domain, "--metrics-port-base",
                                  std::to_string(base)};
    if (linger) argv.insert(argv.end(), {"--linger", "60"});
    processes.push_back(std::make_unique<mt::ChildProcess>(argv, log_file, std::chrono::seconds(10)));
    return processes.back().get();
  };
  mt::expectEveryPanelHasData(targets, dir, processes, test_start, deadline, [&](std::uint16_t prom_port) {
    workers = launch("gateway,learning,synthesis,planner", dir.path() + "/workers.log", false);
    std::string workers_up = "count(up{job=\"undertow-local\",instance!=\"127.0.0.1:" + std::to_string(base + 4) +
                             "\"} == 1) == 4";
    bool up = false;
    while (!up && Clock::now() < deadline && workers->running()) {
      up = mt::query(prom_port, workers_up).has_data;
      if (!up) std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    ASSERT_TRUE(up) << "worker services not scraped: " << workers->log();
    std::this_thread::sleep_for(std::chrono::milliseconds(2500));  // two more scrapes of the start-up values
    launcher = launch("supervisor", launch_log, true);
  });
  ASSERT_NE(launcher, nullptr);
  const std::string log = launcher->log() + workers->log();
  auto tail = [](const std::string& text) { return text.substr(text.size() > 4000 ? text.size() - 4000 : 0); };
  EXPECT_NE(log.find("msg=\"campaign finished\" ok=true"), std::string::npos);
  for (const auto& s : services) {
    EXPECT_NE(log.find("service=" + s + " level=info msg=\"metrics served\" url=http://127.0.0.1:"), std::string::npos)
        << s << " did not serve its metrics";
  }
  if (HasFailure()) {
    // Every service's metrics lines (a bind failure, "metrics not served", is
    // logged at start-up, before the tails below).
    std::cout << "--- metrics lines of both launchers ---\n";
    std::istringstream lines(log);
    for (std::string line; std::getline(lines, line);) {
      if (line.find("metrics") != std::string::npos) std::cout << line << "\n";
    }
    std::cout << "--- supervisor launcher (tail) ---\n" << tail(launcher->log()) << "\n--- worker launcher (tail) ---\n"
              << tail(workers->log()) << "\n";
  }
  for (auto it = processes.rbegin(); it != processes.rend(); ++it) (*it)->stop();
}
