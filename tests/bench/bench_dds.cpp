// DDS round trip of the largest trial request/result on loopback, across two
// processes (the real deployment shape: no intra-process shortcut).
//
// A child process (forked before any DDS entity exists) echoes every
// TrialRequest as a TrialResult of the same size; the parent measures
// write(request) -> result received. Sizes: a 5.4 s trial at 1 kHz, 3 joints
// (5401 samples): request 3 matrices = 389 KB, result 4 matrices = 519 KB.
// Reports median and p99 [ms] as counters (plus Google Benchmark's mean).
//   bench_dds [--benchmark_min_time=...]   domain 200 (UNDERTOW_BENCH_DOMAIN overrides)
// UNDERTOW_BENCH_SECURITY_DIR=PKI (deploy/security/make_pki.sh): both sides
// with DDS-Security (requester = learning identity, echo = gateway identity).

#include <benchmark/benchmark.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <memory>
#include <vector>

#include "undertow/dds_runtime/runtime.hpp"
#include "undertow/dds_runtime/topics.hpp"

namespace {

namespace ud = undertow::dds;
namespace idl = undertow::idl;
using namespace std::chrono_literals;

int domain() {
  const char* d = std::getenv("UNDERTOW_BENCH_DOMAIN");
  return d ? std::atoi(d) : 200;
}

ud::RuntimeOptions opts(const char* name) {
  ud::RuntimeOptions o;
  o.service = name;
  o.domain_id = domain();
  o.qos_file = UNDERTOW_QOS_FILE;
  if (const char* pki = std::getenv("UNDERTOW_BENCH_SECURITY_DIR"); pki != nullptr && *pki != '\0') {
    o.security = ud::securityFromDir(pki, std::string(name) == "bench_echo" ? "gateway" : "learning");
  }
  return o;
}

idl::Matrix matrix(uint32_t rows, uint32_t cols) {
  idl::Matrix m;
  m.rows(rows);
  m.cols(cols);
  m.data().resize(static_cast<std::size_t>(rows) * cols);
  for (std::size_t i = 0; i < m.data().size(); ++i) m.data()[i] = std::sin(0.001 * static_cast<double>(i));
  return m;
}

[[noreturn]] void echoChild() {
  {
    ud::Runtime rt(opts("bench_echo"));
    auto& results = rt.makeWriter<idl::TrialResult>(ud::topics::kTrialResult, ud::topics::kProfileTrial);
    auto& requests = rt.makeReader<idl::TrialRequest>(ud::topics::kTrialRequest, ud::topics::kProfileTrial);
    idl::TrialResult r;
    r.q_rad(matrix(3, 5401));
    r.qd_rad_s(matrix(3, 5401));
    r.u_A(matrix(3, 5401));
    r.q_true_rad(matrix(3, 5401));
    for (;;) {
      auto req = requests.take(1000ms);
      if (getppid() == 1) break;  // parent gone
      if (!req) continue;
      if (req->trial_id() == 0) break;  // stop
      r.trial_id(req->trial_id());
      results.write(r);
    }
  }
  _exit(0);
}

pid_t g_child = -1;
std::unique_ptr<ud::Runtime> g_rt;

void BM_TrialRoundTrip(benchmark::State& state) {
  auto& requests = g_rt->makeWriter<idl::TrialRequest>(ud::topics::kTrialRequest, ud::topics::kProfileTrial);
  auto& results = g_rt->makeReader<idl::TrialResult>(ud::topics::kTrialResult, ud::topics::kProfileTrial);
  if (!requests.waitForReaders(1, 20s) || !results.waitForWriters(1, 20s)) {
    state.SkipWithError("echo process did not match");
    return;
  }
  idl::TrialRequest req;
  req.control_period_s(0.001);
  req.reference_q_rad(matrix(3, 5401));
  req.reference_qd_rad_s(matrix(3, 5401));
  req.feedforward_A(matrix(3, 5401));
  std::vector<double> ms;
  unsigned long long id = 1;
  for (auto _ : state) {
    req.trial_id(id);
    const auto t0 = std::chrono::steady_clock::now();
    requests.write(req);
    auto res = results.takeIf([id](const idl::TrialResult& r) { return r.trial_id() == id; }, 10s);
    const auto t1 = std::chrono::steady_clock::now();
    if (!res) {
      state.SkipWithError("lost a round trip");
      break;
    }
    ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
    ++id;
  }
  if (ms.empty()) return;
  std::sort(ms.begin(), ms.end());
  state.counters["median_ms"] = ms[ms.size() / 2];
  state.counters["p99_ms"] = ms[std::min(ms.size() - 1, static_cast<std::size_t>(0.99 * static_cast<double>(ms.size())))];
  state.counters["max_ms"] = ms.back();
  state.counters["samples"] = static_cast<double>(ms.size());
  state.SetBytesProcessed(static_cast<int64_t>(ms.size()) * (3 + 4) * 3 * 5401 * 8);
}
BENCHMARK(BM_TrialRoundTrip)->Unit(benchmark::kMillisecond)->Iterations(300);

}  // namespace

int main(int argc, char** argv) {
  g_child = fork();
  if (g_child == 0) echoChild();
  g_rt = std::make_unique<ud::Runtime>(opts("bench_client"));
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  {
    auto& stop = g_rt->makeWriter<idl::TrialRequest>(ud::topics::kTrialRequest, ud::topics::kProfileTrial);
    idl::TrialRequest r;
    r.trial_id(0);
    stop.write(r);
  }
  int st = 0;
  for (int i = 0; i < 300 && waitpid(g_child, &st, WNOHANG) == 0; ++i) usleep(10000);
  if (waitpid(g_child, &st, WNOHANG) == 0) {
    kill(g_child, SIGKILL);
    waitpid(g_child, &st, 0);
  }
  g_rt.reset();
  return 0;
}
