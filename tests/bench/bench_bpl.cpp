// BPL protocol costs (owner: bpl). Not run by ctest.
//   BM_BplEncodeDecode3Currents : codec only, one control period's demand datagram.
//   BM_BplLockstepRoundTrip     : write(u) + read() against the emulator in
//                                 lock-step timing on 127.0.0.1 (UDP): the
//                                 demand-to-state round trip including one
//                                 plant step; its inverse is the highest
//                                 closed-loop control rate over BPL on loopback.
//   BM_BplRealtimeRequest/<period_us> : the emulator in real-time timing, the
//                                 backend in `state: request` mode, one
//                                 read/write per period on absolute deadlines:
//                                 counters rt_us (mean write -> new state
//                                 seen by the receive thread), answered (share
//                                 of periods whose state came back within the
//                                 period).
#include <benchmark/benchmark.h>

#include <chrono>
#include <thread>

#include "../support/bpl_emulator.hpp"
#include "undertow/bpl/bpl_backend.hpp"
#include "undertow/bpl/codec.hpp"

namespace {

using namespace undertow;
using namespace undertow::bpl;
using namespace undertow::test;
using Clock = std::chrono::steady_clock;

void BM_BplEncodeDecode3Currents(benchmark::State& state) {
  std::uint8_t wire[3 * kMaxEncodedBytes];
  StreamDecoder decoder;
  Packet p;
  float mA = 100.0f;
  for (auto _ : state) {
    std::size_t n = 0;
    for (std::uint8_t d = 3; d <= 5; ++d) {
      n += encodePacket(makeFloatPacket(packet_id::kCurrent, d, mA), wire + n, sizeof wire - n);
    }
    int got = 0;
    for (std::size_t i = 0; i < n; ++i) got += decoder.push(wire[i], p) ? 1 : 0;
    benchmark::DoNotOptimize(got);
    mA += 1.0f;
  }
}
BENCHMARK(BM_BplEncodeDecode3Currents);

BplBackendOptions options(int port, SyncMode sync, StateSource source) {
  BplBackendOptions o = emulatorBackendOptions(port);
  o.sync = sync;
  o.state = source;
  o.state_timeout_s = 0.5;
  o.velocity_tolerance_rad_s = 0.05;
  return o;
}

void BM_BplLockstepRoundTrip(benchmark::State& state) {
  EmulatorProcess emulator(EmulatorTiming::Lockstep);
  BplBackend bpl;
  if (!bpl.configure(options(emulator.udpPort(), SyncMode::Lockstep, StateSource::Heartbeat)) || !bpl.activate() ||
      !bpl.startTrial(emulatorHome(), 0.001)) {
    state.SkipWithError(bpl.lastError().c_str());
    return;
  }
  gateway::JointMeasurement m;
  m.resize(3);
  Eigen::VectorXd u = Eigen::VectorXd::Constant(3, 0.0);
  u(1) = 0.45;  // roughly holds joint 2 against gravity
  int k = 0;
  for (auto _ : state) {
    if (!bpl.write(u) || !bpl.read(m)) {
      state.SkipWithError(bpl.lastError().c_str());
      break;
    }
    if (++k == 2000) {  // back to the start before the arm drifts far
      state.PauseTiming();
      bpl.startTrial(emulatorHome(), 0.001);
      k = 0;
      state.ResumeTiming();
    }
  }
  state.counters["rate_hz"] = benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
  bpl.deactivate();
}
BENCHMARK(BM_BplLockstepRoundTrip)->UseRealTime()->MinTime(2.0);

void BM_BplRealtimeRequest(benchmark::State& state) {
  const auto period = std::chrono::microseconds(state.range(0));
  EmulatorProcess emulator(EmulatorTiming::Realtime);
  BplBackend bpl;
  if (!bpl.configure(options(emulator.udpPort(), SyncMode::Latest, StateSource::Request)) || !bpl.activate() ||
      !bpl.startTrial(emulatorHome(), 0.001)) {
    state.SkipWithError(bpl.lastError().c_str());
    return;
  }
  gateway::JointMeasurement m;
  m.resize(3);
  Eigen::VectorXd u = Eigen::VectorXd::Constant(3, 0.0);
  u(1) = 0.45;
  double rt_sum = 0.0;
  std::int64_t rt_n = 0, periods = 0;
  auto next = Clock::now();
  for (auto _ : state) {
    if (!bpl.read(m)) {
      state.SkipWithError(bpl.lastError().c_str());
      break;
    }
    const std::uint64_t c = bpl.statesReceived();
    ++periods;
    const auto t_write = Clock::now();
    if (!bpl.write(u)) {
      state.SkipWithError(bpl.lastError().c_str());
      break;
    }
    while (bpl.statesReceived() == c && Clock::now() - t_write < period) std::this_thread::yield();
    if (bpl.statesReceived() != c) {
      rt_sum += std::chrono::duration<double, std::micro>(Clock::now() - t_write).count();
      ++rt_n;
    }
    next += period;
    std::this_thread::sleep_until(next);
  }
  state.counters["rt_us"] = rt_n ? rt_sum / static_cast<double>(rt_n) : -1.0;
  state.counters["answered"] = periods ? static_cast<double>(rt_n) / static_cast<double>(periods) : 0.0;
  bpl.deactivate();
}
BENCHMARK(BM_BplRealtimeRequest)->Arg(1000)->Arg(500)->Arg(250)->UseRealTime()->Iterations(3000);

}  // namespace

BENCHMARK_MAIN();
