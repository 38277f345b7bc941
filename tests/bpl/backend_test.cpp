// BplBackend against the BPL arm emulator (a child process on loopback):
// lifecycle and wire traffic, lock-step state equal to the direct MuJoCo
// backend, state at the heartbeat rate, silent arm -> Error within the
// timeout with the safe stop on the wire, serial over a pseudo-terminal.
#include <gtest/gtest.h>

#include <chrono>
#include <algorithm>
#include <cstdio>
#include <string>
#include <thread>

#include "../support/bpl_emulator.hpp"
#include "undertow/bpl/bpl_backend.hpp"
#include "undertow/config/node.hpp"
#include "undertow/gateway/gateway_config.hpp"
#include "undertow/gateway/mujoco_backend.hpp"
#include "undertow/gateway/trial_runner.hpp"

namespace {

using namespace undertow;
using namespace undertow::bpl;
using namespace undertow::test;
using Clock = std::chrono::steady_clock;

std::string tempPath(const char* name) {
  return std::string(::testing::TempDir()) + "bpl_" + name + "_" + std::to_string(getpid()) + ".txt";
}

BplBackendOptions optionsFor(const EmulatorProcess& e, SyncMode sync, StateSource state, double timeout_s) {
  BplBackendOptions o = emulatorBackendOptions(e.udpPort());
  o.state = state;
  o.heartbeat_hz = 200;
  o.sync = sync;
  o.state_timeout_s = timeout_s;
  o.activate_timeout_s = 3.0;
  o.settle_timeout_s = 5.0;
  o.velocity_tolerance_rad_s = 0.05;
  return o;
}

Eigen::VectorXd pose(double q1, double q2, double q3) {
  Eigen::VectorXd q(3);
  q << q1, q2, q3;
  return q;
}

// The set-up the backend tests share: configure `bpl` with `o`, activate it,
// start a trial at `q0` with a 1 ms period, size `m` for the 3 joints.
// Call it as ASSERT_NO_FATAL_FAILURE(startArm(...)).
void startArm(BplBackend& bpl, const BplBackendOptions& o, gateway::JointMeasurement& m,
              const Eigen::VectorXd& q0 = emulatorHome()) {
  ASSERT_TRUE(bpl.configure(o)) << bpl.lastError();
  ASSERT_TRUE(bpl.activate()) << bpl.lastError();
  ASSERT_TRUE(bpl.startTrial(q0, 0.001)) << bpl.lastError();
  m.resize(3);
}

Eigen::VectorXd demandAt(int k) {
  Eigen::VectorXd u(3);
  u << 0.05 * std::sin(0.01 * k), 0.4 + 0.001 * k, -0.1;
  return u;
}

TEST(BplBackend, LockstepRunMatchesTheDirectMujocoBackendAndPutsTheProtocolOnTheWire) {
  const std::string record = tempPath("lockstep");
  EmulatorProcess emulator(EmulatorTiming::Lockstep, {"--record", record});
  BplBackend bpl;
  ASSERT_TRUE(bpl.configure(optionsFor(emulator, SyncMode::Lockstep, StateSource::Heartbeat, 0.5))) << bpl.lastError();
  EXPECT_EQ(bpl.state(), gateway::BackendState::Inactive);
  ASSERT_TRUE(bpl.activate()) << bpl.lastError();
  EXPECT_EQ(bpl.state(), gateway::BackendState::Active);

  // The reference: the same plant and realism in this process.
  const config::Node gw = config::Node::loadFile(sourceDir() + "/config/gateway/gateway.yaml").child("gateway");
  gateway::MujocoBackend direct;
  ASSERT_TRUE(direct.configure(gw.child("mujoco"))) << direct.lastError();
  ASSERT_TRUE(direct.activate());

  const Eigen::VectorXd q0 = pose(0.2, 0.55, -1.6);
  bpl.setTrialKey(42);  // the key crosses the wire: the emulator draws this trial's noise like `direct`
  direct.setTrialKey(42);
  ASSERT_TRUE(bpl.startTrial(q0, 0.001)) << bpl.lastError();
  ASSERT_TRUE(direct.startTrial(q0, 0.001));
  gateway::JointMeasurement mb, md;
  mb.resize(3);
  md.resize(3);
  const int steps = 300;
  for (int k = 0; k < steps; ++k) {
    ASSERT_TRUE(bpl.read(mb)) << k << ": " << bpl.lastError();
    ASSERT_TRUE(direct.read(md));
    for (int j = 0; j < 3; ++j) {
      // float32 on the wire: ~1e-7 relative.
      ASSERT_NEAR(mb.q(j), md.q(j), 1e-6) << "k " << k << " joint " << j;
      ASSERT_NEAR(mb.qd(j), md.qd(j), 1e-5 + 1e-6 * std::abs(md.qd(j))) << "k " << k << " joint " << j;
    }
    ASSERT_TRUE(bpl.write(demandAt(k))) << bpl.lastError();
    ASSERT_TRUE(direct.write(demandAt(k)));
  }
  EXPECT_GT((mb.q - q0).norm(), 1e-3);  // the arm moved
  ASSERT_TRUE(bpl.deactivate()) << bpl.lastError();
  EXPECT_EQ(bpl.state(), gateway::BackendState::Inactive);
  emulator.stop();

  const std::vector<Recorded> r = EmulatorProcess::readRecord(record);
  std::remove(record.c_str());
  ASSERT_FALSE(r.empty());
  auto countOf = [&](int id, int device, double value) {
    int n = 0;
    for (const auto& x : r) n += (x.packet_id == id && x.device_id == device && std::abs(x.value - value) < 2e-6) ? 1 : 0;  // %.6f
    return n;
  };
  const int devices[3] = {5, 4, 3};
  for (int j = 0; j < 3; ++j) {
    const int d = devices[j];
    EXPECT_GE(countOf(packet_id::kHeartbeatFrequency, d, 200), 1) << d;
    EXPECT_EQ(countOf(packet_id::kMode, d, 2), 1) << d;  // position for the start
    EXPECT_EQ(countOf(packet_id::kMode, d, 4), 1) << d;  // current for the trial
    EXPECT_EQ(countOf(packet_id::kMode, d, 1), 1) << d;  // disable at deactivate
    EXPECT_EQ(countOf(packet_id::kPosition, d, static_cast<double>(static_cast<float>(q0(j)))), 1) << d;
    // Every current demand arrived, in order, in mA.
    std::vector<double> currents;
    for (const auto& x : r) {
      if (x.packet_id == packet_id::kCurrent && x.device_id == d) currents.push_back(x.value);
    }
    ASSERT_EQ(currents.size(), static_cast<std::size_t>(steps + 1)) << d;  // + the zero of the safe stop
    for (int k = 0; k < steps; ++k) EXPECT_NEAR(currents[static_cast<std::size_t>(k)], 1000.0 * demandAt(k)(j), 1e-3);
    EXPECT_EQ(currents.back(), 0.0);
  }
  // The safe stop is the last thing on the wire: CURRENT 0, MODE disable, heartbeat off.
  ASSERT_GE(r.size(), 9u);
  const Recorded& last = r.back();
  EXPECT_EQ(last.packet_id, packet_id::kHeartbeatFrequency);
  EXPECT_EQ(last.value, 0.0);
}

TEST(BplBackend, LockstepTrialNoiseIsDrawnPerTrialFromTheKey) {
  // Like MujocoBackend's noise_stream: per_trial: the same key gives the same
  // bits whatever ran before (a retried trial), another key other noise.
  EmulatorProcess emulator(EmulatorTiming::Lockstep);
  BplBackend bpl;
  ASSERT_TRUE(bpl.configure(optionsFor(emulator, SyncMode::Lockstep, StateSource::Heartbeat, 0.5))) << bpl.lastError();
  ASSERT_TRUE(bpl.activate()) << bpl.lastError();
  auto trial = [&](std::uint64_t key) {
    bpl.setTrialKey(key);
    EXPECT_TRUE(bpl.startTrial(pose(0.2, 0.55, -1.6), 0.001)) << bpl.lastError();
    gateway::JointMeasurement m;
    m.resize(3);
    std::vector<double> qd;
    for (int k = 0; k < 100; ++k) {
      EXPECT_TRUE(bpl.read(m)) << bpl.lastError();
      for (int j = 0; j < 3; ++j) qd.push_back(m.qd(j));
      EXPECT_TRUE(bpl.write(demandAt(k))) << bpl.lastError();
    }
    return qd;
  };
  const std::vector<double> first = trial(7);
  const std::vector<double> other = trial(8);
  const std::vector<double> again = trial(7);
  EXPECT_EQ(first, again);
  EXPECT_NE(first, other);
}

TEST(BplBackend, StateArrivesAtTheHeartbeatRateInRealTime) {
  EmulatorProcess emulator(EmulatorTiming::Realtime);
  BplBackend bpl;
  // A generous timeout: this test is about the rate, not silence (2 shared cores).
  gateway::JointMeasurement m;
  ASSERT_NO_FATAL_FAILURE(startArm(bpl, optionsFor(emulator, SyncMode::Latest, StateSource::Heartbeat, 0.5), m));
  const std::uint64_t before = bpl.statesReceived();
  const auto t0 = Clock::now();
  auto next = t0;
  int k = 0;
  while (Clock::now() - t0 < std::chrono::seconds(1)) {
    ASSERT_TRUE(bpl.read(m)) << bpl.lastError();
    ASSERT_TRUE(bpl.write(demandAt(k++))) << bpl.lastError();
    next += std::chrono::milliseconds(1);
    std::this_thread::sleep_until(next);
  }
  const double elapsed = std::chrono::duration<double>(Clock::now() - t0).count();
  const double rate = static_cast<double>(bpl.statesReceived() - before) / elapsed;
  EXPECT_GT(rate, 0.75 * 200.0);
  EXPECT_LT(rate, 1.25 * 200.0);
  EXPECT_EQ(bpl.malformedReceived(), 0u);
  ASSERT_TRUE(bpl.deactivate());
}

TEST(BplBackend, RequestModeGivesOneStatePerDemand) {
  EmulatorProcess emulator(EmulatorTiming::Lockstep);
  BplBackend bpl;
  gateway::JointMeasurement m;
  ASSERT_NO_FATAL_FAILURE(startArm(bpl, optionsFor(emulator, SyncMode::Lockstep, StateSource::Request, 0.5), m));
  const std::uint64_t before = bpl.statesReceived();
  for (int k = 0; k < 100; ++k) {
    ASSERT_TRUE(bpl.read(m)) << bpl.lastError();
    ASSERT_TRUE(bpl.write(demandAt(k)));
  }
  ASSERT_TRUE(bpl.read(m));
  EXPECT_EQ(bpl.statesReceived() - before, 100u);
  ASSERT_TRUE(bpl.deactivate());
}

TEST(BplBackend, SilentArmIsAnErrorWithinTheTimeoutAndGetsTheSafeStop) {
  const std::string record = tempPath("silent");
  EmulatorProcess emulator(EmulatorTiming::Realtime, {"--silent-after-demands", "200", "--record", record});
  const double timeout_s = 0.1;
  BplBackend bpl;
  gateway::JointMeasurement m;
  ASSERT_NO_FATAL_FAILURE(startArm(bpl, optionsFor(emulator, SyncMode::Latest, StateSource::Heartbeat, timeout_s), m));
  std::uint64_t seen = bpl.statesReceived();
  auto last_state = Clock::now();
  const auto t0 = Clock::now();
  auto next = t0;
  bool failed = false;
  int k = 0;
  while (Clock::now() - t0 < std::chrono::seconds(5)) {
    if (bpl.statesReceived() != seen) {
      seen = bpl.statesReceived();
      last_state = Clock::now();
    }
    if (!bpl.read(m) || !bpl.write(demandAt(k++))) {
      failed = true;
      break;
    }
    next += std::chrono::milliseconds(1);
    std::this_thread::sleep_until(next);
  }
  const double detected_after = std::chrono::duration<double>(Clock::now() - last_state).count();
  ASSERT_TRUE(failed) << "the backend never noticed the silent arm";
  EXPECT_GT(k, 150);  // it ran while the arm talked
  EXPECT_EQ(bpl.state(), gateway::BackendState::Error);
  EXPECT_NE(bpl.lastError().find("silent"), std::string::npos) << bpl.lastError();
  EXPECT_GE(detected_after, timeout_s - 0.006);            // not before the timeout (one beat = 5 ms)
  EXPECT_LE(detected_after, timeout_s + 0.030);            // within it plus a control period and scheduling slack
  emulator.stop();
  const std::vector<Recorded> r = EmulatorProcess::readRecord(record);
  std::remove(record.c_str());
  for (int d : {5, 4, 3}) {
    bool zero = false, disable = false;
    for (auto it = r.rbegin(); it != r.rend(); ++it) {
      if (it->device_id != d) continue;
      if (it->packet_id == packet_id::kCurrent) {
        zero = it->value == 0.0;  // the last current demand of this device
        break;
      }
    }
    for (const auto& x : r) disable |= x.device_id == d && x.packet_id == packet_id::kMode && x.value == 1.0;
    EXPECT_TRUE(zero) << "device " << d;
    EXPECT_TRUE(disable) << "device " << d;
  }
}

TEST(BplBackend, LockstepReadFailsAfterTheTimeoutWhenTheArmStopsAnswering) {
  EmulatorProcess emulator(EmulatorTiming::Lockstep, {"--silent-after-demands", "10"});
  const double timeout_s = 0.1;
  BplBackend bpl;
  gateway::JointMeasurement m;
  ASSERT_NO_FATAL_FAILURE(startArm(bpl, optionsFor(emulator, SyncMode::Lockstep, StateSource::Heartbeat, timeout_s), m));
  int k = 0;
  auto t = Clock::now();
  for (; k < 20; ++k) {
    t = Clock::now();
    if (!bpl.read(m)) break;
    ASSERT_TRUE(bpl.write(demandAt(k)));
  }
  const double waited = std::chrono::duration<double>(Clock::now() - t).count();
  EXPECT_EQ(k, 10);  // states for the start and the 9 demands that the arm still answered
  EXPECT_EQ(bpl.state(), gateway::BackendState::Error);
  EXPECT_GE(waited, timeout_s);
  EXPECT_LT(waited, timeout_s + 0.05);
  // configure() from Error starts over.
  EXPECT_TRUE(bpl.configure(optionsFor(emulator, SyncMode::Lockstep, StateSource::Heartbeat, timeout_s)));
  EXPECT_EQ(bpl.state(), gateway::BackendState::Inactive);
}

TEST(BplBackend, DemandWatchdogPutsTheArmOnPositionHoldWhenDemandsStop) {
  const std::string record = tempPath("watchdog");
  EmulatorProcess emulator(EmulatorTiming::Lockstep, {"--record", record});
  BplBackendOptions o = optionsFor(emulator, SyncMode::Lockstep, StateSource::Heartbeat, 0.5);
  o.demand_timeout_s = 0.05;
  BplBackend bpl;
  gateway::JointMeasurement m;
  ASSERT_NO_FATAL_FAILURE(startArm(bpl, o, m));
  for (int k = 0; k < 50; ++k) {
    ASSERT_TRUE(bpl.read(m));
    ASSERT_TRUE(bpl.write(demandAt(k)));
  }
  ASSERT_TRUE(bpl.read(m));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the trial ended: no demands
  EXPECT_EQ(bpl.state(), gateway::BackendState::Active);         // a hold is not a fault
  // A demand after the hold is refused: the arm is no longer in current mode.
  EXPECT_FALSE(bpl.write(demandAt(50)));
  EXPECT_EQ(bpl.state(), gateway::BackendState::Error);
  EXPECT_NE(bpl.lastError().find("watchdog"), std::string::npos) << bpl.lastError();
  emulator.stop();
  const std::vector<Recorded> r = EmulatorProcess::readRecord(record);
  std::remove(record.c_str());
  const int devices[3] = {5, 4, 3};
  for (int j = 0; j < 3; ++j) {
    // After the last current demand of the trial: MODE position, POSITION = the measured q.
    std::size_t last_current = 0;
    for (std::size_t i = 0; i < r.size(); ++i) {
      if (r[i].packet_id == packet_id::kCurrent && r[i].device_id == devices[j] && r[i].value != 0.0) last_current = i;
    }
    bool mode = false, position = false;
    for (std::size_t i = last_current; i < r.size(); ++i) {
      if (r[i].device_id != devices[j]) continue;
      mode |= r[i].packet_id == packet_id::kMode && r[i].value == 2.0;
      position |= mode && r[i].packet_id == packet_id::kPosition && std::abs(r[i].value - m.q(j)) < 1e-5;
    }
    EXPECT_TRUE(mode && position) << "device " << devices[j];
  }
}

TEST(BplBackend, RealTimeTrialRunsAtOneKilohertzAgainstTheRealTimeEmulator) {
  EmulatorProcess emulator(EmulatorTiming::Realtime);
  const gateway::GatewayConfig gw = gateway::GatewayConfig::loadFile(sourceDir() + "/config/gateway/gateway_bpl.yaml");
  const gateway::GatewayConfig td = gateway::GatewayConfig::loadFile(sourceDir() + "/tests/support/trial_defaults.yaml");
  gateway::GatewayConfig cfg = gw;
  cfg.clock = gateway::ClockMode::RealTime;
  auto bpl = std::make_unique<BplBackend>();
  // A generous silence timeout: this test is about the 1 kHz loop, not silence
  // (SilentArmIsAnErrorWithinTheTimeoutAndGetsTheSafeStop); with 0.1 s the
  // emulator, starved for 100 ms on 2 loaded cores, aborted the trial.
  BplBackendOptions o = optionsFor(emulator, SyncMode::Latest, StateSource::Request, 0.5);
  ASSERT_TRUE(bpl->configure(o)) << bpl->lastError();
  ASSERT_TRUE(bpl->activate()) << bpl->lastError();
  gateway::TrialRunner runner(*bpl, cfg);
  const int samples = 1000;  // 1 s at 1 kHz: hold the start pose under PD
  const Eigen::VectorXd q0 = emulatorHome();
  const Eigen::MatrixXd q_ref = q0.replicate(1, samples);
  const Eigen::MatrixXd zeros = Eigen::MatrixXd::Zero(3, samples);
  gateway::TrialRequest req = gateway::makeTrialRequest(td.trial_defaults, q_ref, zeros, zeros);
  const std::uint64_t before = bpl->statesReceived();
  const gateway::TrialResult r = runner.run(req);
  ASSERT_EQ(r.status, gateway::TrialStatus::Completed) << r.reason;
  const double states_per_period = static_cast<double>(bpl->statesReceived() - before) / samples;
  std::printf("real-time 1 kHz over BPL: wall %.3f s, overruns %d, p99 jitter %.1f us, states/period %.3f\n",
              r.wall_time_s, r.overruns, 1e6 * r.p99_period_jitter_s, states_per_period);
  EXPECT_GT(states_per_period, 0.9);  // request mode: one answer per demand
  EXPECT_LT(r.max_abs_joint_error_rad, 0.3);
  ASSERT_TRUE(bpl->deactivate());
}

TEST(BplBackend, TransportDelayOfTheEmulatorShowsInTheRoundTrip) {
  EmulatorProcess emulator(EmulatorTiming::Realtime, {"--delay-ms", "5"});
  BplBackend bpl;
  gateway::JointMeasurement m;
  ASSERT_NO_FATAL_FAILURE(startArm(bpl, optionsFor(emulator, SyncMode::Latest, StateSource::Request, 0.2), m));
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // answers to the settle polls arrive
  std::vector<double> rt;
  for (int k = 0; k < 20; ++k) {
    ASSERT_TRUE(bpl.read(m)) << bpl.lastError();
    const std::uint64_t c = bpl.statesReceived();
    const auto t = Clock::now();
    ASSERT_TRUE(bpl.write(demandAt(k)));
    while (bpl.statesReceived() == c && Clock::now() - t < std::chrono::milliseconds(100)) std::this_thread::yield();
    rt.push_back(std::chrono::duration<double>(Clock::now() - t).count());
  }
  std::sort(rt.begin(), rt.end());
  const double median = rt[rt.size() / 2];
  EXPECT_GE(median, 0.010);  // 5 ms in, 5 ms out
  EXPECT_LT(median, 0.050);
  ASSERT_TRUE(bpl.deactivate());
}

TEST(BplBackend, NoArmMeansActivateFailsWithTheEndpointInTheMessage) {
  BplBackendOptions o;
  o.udp_host = "127.0.0.1";
  o.udp_port = 9;  // discard: nothing answers on loopback
  o.device_ids = {1, 2};
  o.activate_timeout_s = 0.2;
  BplBackend bpl;
  ASSERT_TRUE(bpl.configure(o)) << bpl.lastError();
  EXPECT_FALSE(bpl.activate());
  EXPECT_EQ(bpl.state(), gateway::BackendState::Error);
  EXPECT_NE(bpl.lastError().find("udp 127.0.0.1:9"), std::string::npos) << bpl.lastError();
}

TEST(BplBackend, WorksOverSerialThroughAPseudoTerminal) {
  EmulatorProcess emulator(EmulatorTiming::Lockstep, {"--serial"});
  BplBackendOptions o;
  o.transport = "serial";
  o.serial_device = emulator.serialDevice();
  o.device_ids = {5, 4, 3};
  o.sync = SyncMode::Lockstep;
  o.state_timeout_s = 0.5;
  o.settle_time_s = 0.0;
  o.velocity_tolerance_rad_s = 0.05;
  BplBackend bpl;
  gateway::JointMeasurement m;
  ASSERT_NO_FATAL_FAILURE(startArm(bpl, o, m, pose(0.1, 0.6, -1.5)));
  for (int k = 0; k < 50; ++k) {
    ASSERT_TRUE(bpl.read(m)) << k << ": " << bpl.lastError();
    if (k == 0) {
      EXPECT_NEAR(m.q(0), 0.1, 1e-3);
    }
    ASSERT_TRUE(bpl.write(demandAt(k)));
  }
  EXPECT_EQ(bpl.malformedReceived(), 0u);
  ASSERT_TRUE(bpl.deactivate());
}

TEST(BplBackendOptions, BadConfigNamesFileAndKey) {
  const std::string text =
      "bpl:\n  transport: udp\n  udp: {host: 127.0.0.1, port: 6789}\n  device_ids: [5, 5]\n"
      "  state: heartbeat\n  sync: latest\n  state_timeout_s: 0.05\n";
  try {
    BplBackendOptions::fromConfig(config::Node::loadString(text, "bad.yaml").child("bpl"));
    FAIL() << "accepted duplicate device ids";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.yaml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("bpl.device_ids"), std::string::npos) << e.what();
  }
  const BplBackendOptions ok = BplBackendOptions::fromConfig(
      config::Node::loadFile(sourceDir() + "/config/gateway/gateway_bpl.yaml").child("gateway").child("bpl"));
  EXPECT_EQ(ok.device_ids, (std::vector<std::uint8_t>{5, 4, 3}));
  EXPECT_EQ(ok.sync, SyncMode::Lockstep);
}

TEST(BplBackendFactory, RegistersKindBpl) {
  registerBplBackend();
  const auto kinds = gateway::backendKinds();
  EXPECT_NE(std::find(kinds.begin(), kinds.end(), "bpl"), kinds.end());
  EXPECT_EQ(gateway::createBackend("bpl")->kind(), "bpl");
}

}  // namespace
