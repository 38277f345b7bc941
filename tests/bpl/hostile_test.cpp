// Hostile and broken input on the BPL path (one test per row of the bad-input
// matrix in common/bpl/README.md): an arm reporting NaN (a scripted arm on
// loopback), stray fragments and injected CURRENT frames between the backend
// and the lock-step emulator (the trial is bit-identical to a clean one),
// NaN / huge demands and amplifying requests sent to the emulator (rejected,
// the emulator stays up), and a demand-watchdog hold (the next trial recovers
// the backend).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "../support/bpl_emulator.hpp"
#include "scripted_arm.hpp"
#include "undertow/bpl/bpl_backend.hpp"
#include "undertow/gateway/trial_runner.hpp"

namespace {

using namespace undertow;
using namespace undertow::bpl;
using namespace undertow::test;
using namespace undertow::bpl::test;  // ScriptedArm, encodeAll, decodeAll

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();
const std::vector<std::uint8_t> kDevices = {5, 4, 3};

// The emulator's defaults (emulatorBackendOptions) for the scripted arm on `port`.
BplBackendOptions scriptedOptions(int port) {
  BplBackendOptions o = emulatorBackendOptions(port);
  o.state = StateSource::Request;
  o.sync = SyncMode::Latest;
  o.state_timeout_s = 0.5;
  o.activate_timeout_s = 2.0;
  o.demand_timeout_s = 0.05;
  o.settle_timeout_s = 1.0;
  return o;
}

// Every float demand the backend put on the wire (POSITION, CURRENT) is finite and in range.
void expectOnlyFiniteDemands(const std::vector<Packet>& sent, double max_mA) {
  int demands = 0;
  for (const Packet& p : sent) {
    if (p.packet_id != packet_id::kPosition && p.packet_id != packet_id::kCurrent) continue;
    ++demands;
    const double v = static_cast<double>(p.floatAt(0));
    EXPECT_TRUE(std::isfinite(v)) << "packet " << int(p.packet_id) << " to device " << int(p.device_id);
    if (p.packet_id == packet_id::kCurrent) {
      EXPECT_LE(std::abs(v), max_mA);
    }
  }
  EXPECT_GT(demands, 0);
}

TEST(BplHostile, ArmReportingNaNIsNeverSettledAndTheStartFailsWithAReason) {
  ScriptedArm arm;
  BplBackend bpl;
  ASSERT_TRUE(bpl.configure(scriptedOptions(arm.port())));
  ASSERT_TRUE(bpl.activate()) << bpl.lastError();
  arm.setJoint(1, kNaN);
  EXPECT_FALSE(bpl.startTrial(emulatorHome(), 0.001));
  EXPECT_EQ(bpl.state(), gateway::BackendState::Error);
  EXPECT_NE(bpl.lastError().find("non-finite"), std::string::npos) << bpl.lastError();
  EXPECT_GT(bpl.nonFiniteReceived(), 0u);
  const std::vector<Packet> sent = arm.received();
  for (const Packet& p : sent) {
    EXPECT_FALSE(p.packet_id == packet_id::kMode && p.data[0] == static_cast<std::uint8_t>(Mode::Current))
        << "switched to current mode on a NaN state";
  }
  expectOnlyFiniteDemands(sent, bpl.options().max_current_mA);
}

TEST(BplHostile, NaNDuringATrialIsRefusedByReadAndTheWatchdogHoldsTheLastFinitePosition) {
  for (const bool read_it : {true, false}) {
    ScriptedArm arm;
    BplBackend bpl;
    ASSERT_TRUE(bpl.configure(scriptedOptions(arm.port())));
    ASSERT_TRUE(bpl.activate()) << bpl.lastError();
    ASSERT_TRUE(bpl.startTrial(emulatorHome(), 0.001)) << bpl.lastError();
    gateway::JointMeasurement m;
    m.resize(3);
    Eigen::VectorXd u = Eigen::VectorXd::Constant(3, 0.1);
    ASSERT_TRUE(bpl.read(m)) << bpl.lastError();
    ASSERT_TRUE(bpl.write(u)) << bpl.lastError();
    arm.setJoint(1, kNaN);
    const auto t0 = std::chrono::steady_clock::now();
    while (bpl.nonFiniteReceived() == 0 && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(2)) {
      ASSERT_TRUE(bpl.write(u)) << bpl.lastError();  // in request mode each write asks for the state
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    ASSERT_GT(bpl.nonFiniteReceived(), 0u);
    if (read_it) {
      EXPECT_FALSE(bpl.read(m));
      EXPECT_NE(bpl.lastError().find("non-finite"), std::string::npos) << bpl.lastError();
      EXPECT_EQ(bpl.state(), gateway::BackendState::Error);
    } else {
      std::this_thread::sleep_for(std::chrono::milliseconds(200));  // no demand: the watchdog holds
    }
    const std::vector<Packet> sent = arm.received();
    expectOnlyFiniteDemands(sent, bpl.options().max_current_mA);
    if (!read_it) {
      int holds = 0;
      for (const Packet& p : sent) holds += p.packet_id == packet_id::kPosition && p.device_id == 4 && p.floatAt(0) == 0.6f;
      EXPECT_GE(holds, 2) << "start + watchdog hold at the last finite position of joint 1";
    }
  }
}

TEST(BplHostile, NonFiniteOrHugeCurrentDemandsAreNeverSent) {
  for (const double bad : {1e30, std::nan(""), 5.0}) {
    ScriptedArm arm;
    BplBackend bpl;
    ASSERT_TRUE(bpl.configure(scriptedOptions(arm.port())));
    ASSERT_TRUE(bpl.activate()) << bpl.lastError();
    ASSERT_TRUE(bpl.startTrial(emulatorHome(), 0.001)) << bpl.lastError();
    Eigen::VectorXd u = Eigen::VectorXd::Constant(3, 0.1);
    u(2) = bad;  // 5 A = 5000 mA > max_current_mA 4000
    EXPECT_FALSE(bpl.write(u));
    EXPECT_EQ(bpl.state(), gateway::BackendState::Error);
    EXPECT_NE(bpl.lastError().find("not sent"), std::string::npos) << bpl.lastError();
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    expectOnlyFiniteDemands(arm.received(), bpl.options().max_current_mA);
  }
}

// ---- against the lock-step emulator

// The scripted arm's options, for the lock-step emulator (heartbeat state).
BplBackendOptions emulatorOptions(const EmulatorProcess& e) {
  BplBackendOptions o = scriptedOptions(e.udpPort());
  o.state = StateSource::Heartbeat;
  o.heartbeat_hz = 200;
  o.sync = SyncMode::Lockstep;
  o.activate_timeout_s = 3.0;
  o.demand_timeout_s = 1.0;
  o.settle_timeout_s = 5.0;
  o.velocity_tolerance_rad_s = 0.05;
  return o;
}

// 300 lock-step periods; before period 150 `inject` (if given) sends its bytes
// to the emulator from another socket. Returns the measured q, joint-major.
std::vector<double> lockstepRun(const std::vector<std::uint8_t>& inject) {
  EmulatorProcess emulator(EmulatorTiming::Lockstep);
  BplBackend bpl;
  EXPECT_TRUE(bpl.configure(emulatorOptions(emulator)));
  EXPECT_TRUE(bpl.activate()) << bpl.lastError();
  EXPECT_TRUE(bpl.startTrial(emulatorHome(), 0.001)) << bpl.lastError();
  UdpTransport stranger = UdpTransport::connect("127.0.0.1", emulator.udpPort());
  gateway::JointMeasurement m;
  m.resize(3);
  std::vector<double> q;
  for (int k = 0; k < 300; ++k) {
    if (!bpl.read(m)) {
      ADD_FAILURE() << "period " << k << ": " << bpl.lastError();
      break;
    }
    for (int j = 0; j < 3; ++j) q.push_back(m.q(j));
    if (k == 150 && !inject.empty()) {
      EXPECT_TRUE(stranger.send(inject.data(), inject.size()));
    }
    Eigen::VectorXd u(3);
    u << 0.05 * std::sin(0.02 * k), 0.7, -0.1;
    if (!bpl.write(u)) {
      ADD_FAILURE() << "period " << k << ": " << bpl.lastError();
      break;
    }
  }
  EXPECT_TRUE(emulator.alive());
  EXPECT_EQ(bpl.unrequestedStates(), 0u);
  return q;
}

TEST(BplHostile, AStrayFragmentOrInjectedCurrentFramesLeaveTheLockstepTrialBitIdentical) {
  const std::vector<double> clean = lockstepRun({});
  ASSERT_EQ(clean.size(), 900u);
  // One 9-byte datagram without its 0x00 delimiter (the start of a valid CURRENT packet).
  std::vector<std::uint8_t> fragment = encodeAll({makeFloatPacket(packet_id::kCurrent, 5, 300.0f)});
  fragment.resize(9);
  ASSERT_EQ(lockstepRun(fragment), clean) << "a fragment changed the trial";
  // Valid CURRENT frames, not a whole demand set: one joint twice, another once.
  const std::vector<std::uint8_t> duplicates = encodeAll({makeFloatPacket(packet_id::kCurrent, 3, -900.0f),
                                                          makeFloatPacket(packet_id::kCurrent, 3, -900.0f),
                                                          makeFloatPacket(packet_id::kCurrent, 4, 900.0f)});
  ASSERT_EQ(lockstepRun(duplicates), clean) << "injected CURRENT frames changed the trial";
}

// A raw client speaking to the emulator: sends a datagram, collects what comes back within `wait_ms`.
struct RawClient {
  explicit RawClient(int port) : udp(UdpTransport::connect("127.0.0.1", port)) {}
  std::vector<Packet> exchange(const std::vector<Packet>& packets, int wait_ms = 100) {
    const std::vector<std::uint8_t> bytes = encodeAll(packets);
    EXPECT_TRUE(udp.send(bytes.data(), bytes.size()));
    return collect(wait_ms);
  }
  std::vector<Packet> collect(int wait_ms) {
    std::vector<Packet> out;
    std::vector<std::uint8_t> buffer(65536);
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(wait_ms);
    while (std::chrono::steady_clock::now() < until) {
      const long got = udp.receive(buffer.data(), buffer.size(), 10000);
      if (got <= 0) continue;
      EXPECT_LE(got, 1400) << "reply datagram above the bound";
      const std::vector<Packet> p = decodeAll(buffer.data(), got);
      out.insert(out.end(), p.begin(), p.end());
    }
    return out;
  }
  UdpTransport udp;
};

double positionOf(const std::vector<Packet>& reply, std::uint8_t device) {
  for (const Packet& p : reply) {
    if (p.packet_id == packet_id::kPosition && p.device_id == device) return static_cast<double>(p.floatAt(0));
  }
  return std::nan("");
}

TEST(BplHostile, EmulatorRejectsNaNAndHugeDemandsAndBoundsItsReplies) {
  EmulatorProcess emulator(EmulatorTiming::Lockstep);
  RawClient c(emulator.udpPort());
  const std::uint8_t pos_id = packet_id::kPosition;
  auto request = [&](std::uint8_t d) { return makeBytePacket(packet_id::kRequest, d, &pos_id, 1); };
  const double q0 = positionOf(c.exchange({request(4)}), 4);
  ASSERT_TRUE(std::isfinite(q0));

  // POSITION NaN and 1e30 rad for every joint (MODE position first): rejected, the arm stays.
  for (const float bad : {kNaN, 1e30f}) {
    std::vector<Packet> set;
    for (std::uint8_t d : kDevices) set.push_back(makeModePacket(d, Mode::Position));
    for (std::uint8_t d : kDevices) set.push_back(makeFloatPacket(packet_id::kPosition, d, bad));
    c.exchange(set, 50);
    ASSERT_TRUE(emulator.alive()) << "POSITION " << bad << " ended the emulator";
    EXPECT_EQ(positionOf(c.exchange({request(4)}), 4), q0) << "POSITION " << bad << " moved the arm";
  }
  // CURRENT 1e9 mA (and NaN) in current mode: rejected, so no demand set completes and the plant does not step.
  for (const float bad : {1e9f, kNaN}) {
    std::vector<Packet> set;
    for (std::uint8_t d : kDevices) set.push_back(makeModePacket(d, Mode::Current));
    for (std::uint8_t d : kDevices) set.push_back(makeFloatPacket(packet_id::kCurrent, d, bad));
    c.exchange(set, 50);
    ASSERT_TRUE(emulator.alive());
    EXPECT_EQ(positionOf(c.exchange({request(4)}), 4), q0) << "CURRENT " << bad << " stepped the plant";
  }
  // A REQUEST repeating POSITION 200 times: one report. A broadcast REQUEST: no answer.
  const std::vector<std::uint8_t> many(200, packet_id::kPosition);
  const std::vector<Packet> one = c.exchange({makeBytePacket(packet_id::kRequest, 4, many.data(), many.size())});
  EXPECT_EQ(one.size(), 1u);
  const std::vector<std::uint8_t> all_ids(200, packet_id::kVelocity);
  EXPECT_TRUE(c.exchange({makeBytePacket(packet_id::kRequest, kBroadcastDevice, all_ids.data(), all_ids.size())}).empty());
  // Forty REQUESTs of two ids in one datagram: each (joint, id) answered once.
  std::vector<Packet> flood;
  const std::uint8_t two[2] = {packet_id::kPosition, packet_id::kVelocity};
  for (int i = 0; i < 40; ++i) flood.push_back(makeBytePacket(packet_id::kRequest, kDevices[i % 3], two, 2));
  EXPECT_EQ(c.exchange(flood).size(), 6u);
  EXPECT_TRUE(emulator.alive());
}

TEST(BplHostile, ADemandWatchdogHoldCostsOneTrialAndTheNextTrialRecoversTheBackend) {
  EmulatorProcess emulator(EmulatorTiming::Lockstep);
  BplBackendOptions o = emulatorOptions(emulator);
  o.demand_timeout_s = 0.05;
  BplBackend bpl;
  ASSERT_TRUE(bpl.configure(o));
  ASSERT_TRUE(bpl.activate()) << bpl.lastError();
  // A control loop that stalls mid-trial (a loaded machine): the watchdog holds, the next write fails.
  ASSERT_TRUE(bpl.startTrial(emulatorHome(), 0.001)) << bpl.lastError();
  gateway::JointMeasurement m;
  m.resize(3);
  ASSERT_TRUE(bpl.read(m));
  ASSERT_TRUE(bpl.write(Eigen::VectorXd::Constant(3, 0.1)));
  std::this_thread::sleep_for(std::chrono::milliseconds(150));
  ASSERT_FALSE(bpl.write(Eigen::VectorXd::Constant(3, 0.1)));
  ASSERT_EQ(bpl.state(), gateway::BackendState::Error);
  // The next trial through the TrialRunner recovers the backend and completes.
  gateway::TrialRunner runner(bpl, gateway::GatewayConfig{});
  gateway::TrialRequest r;
  r.period_s = 0.001;
  r.q_ref = emulatorHome().replicate(1, 100);
  r.qd_ref = Eigen::MatrixXd::Zero(3, 100);
  r.u_ff = Eigen::MatrixXd::Zero(3, 100);
  r.kp = Eigen::VectorXd::Constant(3, 3.0);
  r.kd = Eigen::VectorXd::Constant(3, 0.15);
  r.u_min = Eigen::VectorXd::Constant(3, -1.0);
  r.u_max = Eigen::VectorXd::Constant(3, 1.0);
  r.q_min = Eigen::VectorXd::Constant(3, -3.0);
  r.q_max = Eigen::VectorXd::Constant(3, 3.0);
  r.qd_max = Eigen::VectorXd::Constant(3, 8.0);
  const gateway::TrialResult res = runner.run(r);
  EXPECT_EQ(res.status, gateway::TrialStatus::Completed) << res.reason;
  EXPECT_EQ(runner.recoveries(), 1);
  EXPECT_EQ(bpl.state(), gateway::BackendState::Active);
}

}  // namespace
