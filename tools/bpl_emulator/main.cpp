// undertow_bpl_emulator: a Reach BPL arm (one device per joint) over UDP on a local
// address or over a pseudo-terminal, backed by the MuJoCo underwater arm
// (undertow::gateway::MujocoBackend: the same plant, encoder, velocity filter,
// current noise and command delay as the gateway's direct `mujoco` backend).
//
// Config (config/bpl/emulator.yaml, top-level key `emulator`):
//   mujoco_of: ../gateway/gateway.yaml  # use that gateway file's `gateway.mujoco` section
//   device_ids: [5, 4, 3]               # joint j of the plant is device device_ids[j]
//   home_rad: [0.0, 0.6, -1.5]          # pose at start-up
//   udp: {host: 127.0.0.1, port: 6789}
//   timing: lockstep                    # lockstep | realtime
//   control_period_s: 0.001             # plant advance per step
//   transport_delay_s: 0.0              # added in each direction (packets in and out)
//   max_current_mA: 4000                # |CURRENT| above this is rejected (not clamped)
//   max_position_rad: 6.2832            # |POSITION| above this is rejected
//
// Hostile input: every rejection is counted by reason, logged on stderr (the
// first 5 of each reason, then every 1000th) and summed up at exit; nothing
// received ends the process. Rejected: non-finite or out-of-range CURRENT and
// POSITION demands, a POSITION set the plant cannot take, a second CURRENT
// for the same joint within one demand set, unknown ids in REQUEST and
// HEARTBEAT_SET, and REQUEST to the broadcast device (it would make one
// datagram answer for every joint). Over UDP each datagram is decoded on its
// own (a fragment without delimiter is dropped at its end) and, in lock-step,
// a demand set is the CURRENT packets of one datagram: a set left incomplete
// at the datagram's end is dropped, so injected or duplicated CURRENT frames
// never shift the sets. A REQUEST is answered once per (joint, id) per
// datagram whatever it repeats; reply datagrams stay <= kMaxReplyBytes.
//
// Timing:
//   realtime : the plant advances by control_period_s on the wall clock
//              (CLOCK_MONOTONIC) with the latest current demands, while every
//              joint is in MODE current (otherwise it is held, brakes on).
//              The heartbeat packets go out at HEARTBEAT_FREQUENCY.
//   lockstep : deterministic; the plant advances by one control period when a
//              CURRENT demand has arrived for every joint (in MODE current),
//              then the heartbeat set goes out once (if the heartbeat is on).
//              No wall clock is involved: a run is bit-identical to the
//              gateway's direct MuJoCo backend (up to float32 on the wire).
// Noise: the plant's own noise settings (gateway.mujoco: seed, noise_stream).
// With noise_stream per_trial (the default) each trial start that follows a
// trial key (packet 0xEE, the backend sends it in lock-step) draws its noise
// from the seed and that key, like the direct MuJoCo backend: a trial executed
// again (a retry after a lost datagram) gives the same bits. Without a key (a
// realtime backend) the stream continues from the seed.
// Both: MODE position followed by a POSITION demand for every joint places
// the arm there at rest (an ideal position controller; MujocoBackend's exact
// trial reset), except when the demands equal the positions last reported
// (float32): then the arm holds where it is (plant frozen, no reset). REQUEST is answered with the latest measurement. HEARTBEAT_SET
// and HEARTBEAT_FREQUENCY configure the periodic state (any device; the set
// applies to every device).
//
// Command line:
//   undertow_bpl_emulator --config FILE [--port N] [--serial] [--timing lockstep|realtime]
//                [--delay-ms X] [--silent-after-demands N] [--record FILE]
//   --port 0 picks a free port. --serial opens a pty instead of UDP.
//   --silent-after-demands N stops sending (keeps receiving) after N complete
//   current demand sets: a silent arm for tests. --record writes one line per
//   received packet "<t_s> <packet_id> <device_id> <value>" at exit.
// Prints "undertow_bpl_emulator: ready <endpoint>" on stdout when it listens. Exits on
// SIGTERM/SIGINT after processing what has already arrived.

#include <fcntl.h>
#include <signal.h>
#include <stdlib.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <deque>
#include <map>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "undertow/bpl/codec.hpp"
#include "undertow/bpl/transport.hpp"
#include "undertow/config/node.hpp"
#include "undertow/gateway/mujoco_backend.hpp"

namespace {

using namespace undertow;
using namespace undertow::bpl;

volatile std::sig_atomic_t g_stop = 0;
void onSignal(int) { g_stop = 1; }

struct Options {
  std::string config;
  gateway::MujocoBackendOptions mujoco;
  std::vector<std::uint8_t> device_ids;
  std::vector<double> home;
  std::string host = "127.0.0.1";
  int port = 6789;
  bool serial = false;
  int baud = 115200;
  bool lockstep = true;
  double period_s = 0.001;
  double delay_s = 0.0;
  double max_current_mA = 4000.0;
  double max_position_rad = 6.2832;
  long silent_after = -1;
  std::string record;
};

Options parse(int argc, char** argv) {
  Options o;
  std::string timing, port, delay;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) throw std::runtime_error("missing value after " + a);
      return argv[++i];
    };
    if (a == "--config") o.config = next();
    else if (a == "--port") port = next();
    else if (a == "--serial") o.serial = true;
    else if (a == "--timing") timing = next();
    else if (a == "--delay-ms") delay = next();
    else if (a == "--silent-after-demands") o.silent_after = std::stol(next());
    else if (a == "--record") o.record = next();
    else throw std::runtime_error("unknown argument '" + a + "' (see tools/bpl_emulator/main.cpp)");
  }
  if (o.config.empty()) throw std::runtime_error("--config FILE is required");
  const config::Node root = config::Node::loadFile(o.config);
  const config::Node e = root.child("emulator");
  e.rejectUnknownKeys({"mujoco_of", "device_ids", "home_rad", "udp", "serial", "timing", "control_period_s",
                       "transport_delay_s", "max_current_mA", "max_position_rad"});
  const config::Node gw = config::Node::loadFile(e.resolvePath(e.get<std::string>("mujoco_of"))).child("gateway");
  o.mujoco = gateway::MujocoBackendOptions::fromConfig(gw.child("mujoco"));
  for (double id : e.getVector("device_ids")) {
    if (id != std::floor(id) || id < 1 || id > 254) e.fail("device_ids", "integer ids 1 .. 254");
    o.device_ids.push_back(static_cast<std::uint8_t>(id));
  }
  o.home = e.getVector("home_rad", o.device_ids.size());
  if (e.has("udp")) {
    const config::Node u = e.child("udp");
    u.rejectUnknownKeys({"host", "port"});
    o.host = u.get<std::string>("host", o.host);
    o.port = u.get<int>("port", o.port);
  }
  if (e.has("serial")) {
    e.child("serial").rejectUnknownKeys({"baud"});
    o.baud = e.child("serial").get<int>("baud", o.baud);
  }
  o.lockstep = e.getEnum("timing", {"lockstep", "realtime"}) == "lockstep";
  o.period_s = e.getPositive("control_period_s");
  o.delay_s = e.has("transport_delay_s") ? e.getPositive("transport_delay_s", true) : 0.0;
  if (e.has("max_current_mA")) o.max_current_mA = e.getPositive("max_current_mA");
  if (e.has("max_position_rad")) o.max_position_rad = e.getPositive("max_position_rad");
  if (!timing.empty()) {
    if (timing != "lockstep" && timing != "realtime") throw std::runtime_error("--timing: lockstep or realtime");
    o.lockstep = timing == "lockstep";
  }
  if (!port.empty()) o.port = std::stoi(port);
  if (!delay.empty()) o.delay_s = std::stod(delay) / 1000.0;
  return o;
}

class Emulator {
 public:
  explicit Emulator(Options o) : o_(std::move(o)) {
    const int n = static_cast<int>(o_.device_ids.size());
    if (!arm_.configure(o_.mujoco)) throw std::runtime_error(arm_.lastError());
    if (arm_.joints() != n) {
      throw std::runtime_error(o_.config + ": device_ids has " + std::to_string(n) + " entries, the plant " +
                               std::to_string(arm_.joints()) + " joints");
    }
    if (!arm_.activate()) throw std::runtime_error(arm_.lastError());
    joint_of_.assign(256, -1);
    for (int j = 0; j < n; ++j) joint_of_[o_.device_ids[static_cast<std::size_t>(j)]] = j;
    mode_.assign(static_cast<std::size_t>(n), Mode::Standby);
    requested_.assign(static_cast<std::size_t>(n), 0u);
    current_A_ = Eigen::VectorXd::Zero(n);
    target_ = Eigen::VectorXd::Zero(n);
    all_ = (1u << n) - 1u;
    m_.resize(n);
    place(Eigen::Map<const Eigen::VectorXd>(o_.home.data(), n));
    // The noise streams start from the seed as in a freshly configured direct
    // backend: runs through the emulator match runs on MujocoBackend.
    arm_.reseed(o_.mujoco.seed);
    if (o_.serial) {
      const int master = posix_openpt(O_RDWR | O_NOCTTY);
      if (master < 0 || grantpt(master) != 0 || unlockpt(master) != 0) throw std::runtime_error("posix_openpt failed");
      endpoint_ = std::string("serial ") + ptsname(master);
      transport_ = std::make_unique<SerialTransport>(SerialTransport::adopt(master, ptsname(master), o_.baud));
    } else {
      auto udp = std::make_unique<UdpTransport>(UdpTransport::bind(o_.host, o_.port));
      endpoint_ = "udp " + o_.host + ":" + std::to_string(udp->localPort());
      transport_ = std::move(udp);
    }
    if (!o_.record.empty()) {
      record_ = std::fopen(o_.record.c_str(), "w");
      if (!record_) throw std::runtime_error("cannot write --record file " + o_.record);
    }
  }
  ~Emulator() {
    if (record_) std::fclose(record_);
  }

  const std::string& endpoint() const { return endpoint_; }

  /// Rejections so far, by reason.
  const std::map<std::string, long>& rejections() const { return rejected_; }

  void run() {
    epoch_ = Clock::now();
    double next_tick = now() + o_.period_s, next_beat = now();
    std::vector<std::uint8_t> buffer(65536);
    while (!g_stop) {
      double wake = now() + 0.005;
      if (!o_.lockstep) wake = std::min(wake, next_tick);
      if (!incoming_.empty()) wake = std::min(wake, incoming_.front().first);
      if (!outgoing_.empty()) wake = std::min(wake, outgoing_.front().first);
      const long timeout_us = std::max(0L, static_cast<long>((wake - now()) * 1e6));
      receiveOnce(buffer, timeout_us);
      const double t = now();
      while (!incoming_.empty() && incoming_.front().first <= t) {
        handleDatagram(incoming_.front().second);
        incoming_.pop_front();
      }
      if (!o_.lockstep) {
        if (t - next_tick > 0.1) next_tick = t;  // far behind (e.g. suspended): no catch-up burst
        while (t >= next_tick) {
          if (allInMode(Mode::Current)) step();
          next_tick += o_.period_s;
        }
        if (beat_hz_ > 0 && t >= next_beat) {
          sendHeartbeat();
          next_beat = std::max(next_beat + 1.0 / beat_hz_, t - 0.1);
        }
      }
      flushOutgoing(false);
    }
    // Process what already arrived (e.g. the gateway's safe stop), then leave.
    while (receiveOnce(buffer, 20000) > 0) {
    }
    while (!incoming_.empty()) {
      handleDatagram(incoming_.front().second);
      incoming_.pop_front();
    }
    flushOutgoing(true);
    if (transport_->truncatedDatagrams() > 0) {
      rejected_["datagram longer than the receive buffer"] += static_cast<long>(transport_->truncatedDatagrams());
    }
    if (decoder_.errors() > 0) rejected_["malformed frame"] += static_cast<long>(decoder_.errors());
    for (const auto& [why, count] : rejected_) std::fprintf(stderr, "undertow_bpl_emulator: rejected %ld x %s\n", count, why.c_str());
  }

 private:
  using Clock = std::chrono::steady_clock;
  double now() const { return std::chrono::duration<double>(Clock::now() - epoch_).count(); }

  long receiveOnce(std::vector<std::uint8_t>& buffer, long timeout_us) {
    const long got = transport_->receive(buffer.data(), buffer.size(), timeout_us);
    if (got <= 0) return got;
    std::vector<Packet> packets;
    Packet p;
    for (long i = 0; i < got; ++i) {
      if (decoder_.push(buffer[static_cast<std::size_t>(i)], p)) packets.push_back(p);
    }
    if (transport_->datagrams() && decoder_.endDatagram()) reject("datagram ended inside a frame (no 0x00)");
    if (o_.delay_s > 0.0) {
      incoming_.emplace_back(now() + o_.delay_s, std::move(packets));
    } else {
      handleDatagram(packets);
    }
    return got;
  }

  // Counts a rejection; logs the first few of each reason, then every 1000th.
  void reject(const std::string& why) {
    const long count = ++rejected_[why];
    if (count <= 5 || count % 1000 == 0) std::fprintf(stderr, "undertow_bpl_emulator: rejected (%ld so far): %s\n", count, why.c_str());
  }

  // One datagram (UDP) or one read (serial): its packets, then the answers to
  // its REQUESTs (once per joint and id) and, over UDP in lock-step, the end
  // of its demand set.
  void handleDatagram(const std::vector<Packet>& packets) {
    for (const Packet& p : packets) handle(p);
    if (o_.lockstep && transport_->datagrams() && demanded_ != 0) {
      reject("incomplete CURRENT demand set in one datagram (dropped)");
      demanded_ = 0;
    }
    for (std::size_t j = 0; j < requested_.size(); ++j) {
      for (std::uint8_t id : kReportIds) {
        if (requested_[j] & reportBit(id)) queueReport(id, static_cast<int>(j));
      }
      requested_[j] = 0;
    }
  }

  static constexpr std::uint8_t kReportIds[4] = {packet_id::kPosition, packet_id::kVelocity, packet_id::kCurrent,
                                                 packet_id::kMode};
  static unsigned reportBit(std::uint8_t id) {
    for (unsigned b = 0; b < 4; ++b) {
      if (kReportIds[b] == id) return 1u << b;
    }
    return 0;
  }

  bool allInMode(Mode m) const {
    for (Mode x : mode_) {
      if (x != m) return false;
    }
    return true;
  }

  void place(const Eigen::VectorXd& q) {
    if (!arm_.startTrial(q, o_.period_s)) throw std::runtime_error(arm_.lastError());
    if (!arm_.read(m_)) throw std::runtime_error(arm_.lastError());
  }

  // A POSITION set from the wire: the plant refusing it is a rejection, not an exit.
  void placeFromWire(const Eigen::VectorXd& q) {
    const Eigen::VectorXd before_q = m_.q;
    if (arm_.startTrial(q, o_.period_s) && arm_.read(m_)) return;
    reject("POSITION set the plant refused: " + arm_.lastError());
    if (arm_.state() != gateway::BackendState::Active) {
      if (!arm_.configure(o_.mujoco) || !arm_.activate()) {
        std::fprintf(stderr, "undertow_bpl_emulator: plant cannot be restarted: %s\n", arm_.lastError().c_str());
        g_stop = 1;
        return;
      }
    }
    place(before_q);
  }

  // Position demands equal (as float32) to the position last reported: a hold
  // where the arm is (the gateway's demand watchdog). The plant is frozen
  // without a reset, so the noise streams stay those of the direct backend.
  bool isHoldHere() const {
    for (int j = 0; j < target_.size(); ++j) {
      if (static_cast<float>(target_(j)) != static_cast<float>(m_.q(j))) return false;
    }
    return true;
  }

  void step() {
    if (!arm_.write(current_A_) || !arm_.read(m_)) {
      std::fprintf(stderr, "undertow_bpl_emulator: plant failed: %s\n", arm_.lastError().c_str());
      g_stop = 1;
    }
  }

  void record(const Packet& p) {
    if (!record_) return;
    const double value = p.floatCount() >= 1 && p.packet_id != packet_id::kMode ? static_cast<double>(p.floatAt(0))
                         : p.size >= 1                                       ? static_cast<double>(p.data[0])
                                                                             : 0.0;
    std::fprintf(record_, "%.6f %d %d %.6f\n", now(), p.packet_id, p.device_id, value);
  }

  void handle(const Packet& p) {
    record(p);
    if (p.device_id == kBroadcastDevice) {
      if (p.packet_id == packet_id::kRequest) {
        reject("REQUEST to the broadcast device (not answered)");
        return;
      }
      for (std::uint8_t d : o_.device_ids) {
        Packet q = p;
        q.device_id = d;
        handleDevice(q, joint_of_[d]);
      }
      return;
    }
    const int j = joint_of_[p.device_id];
    if (j >= 0) handleDevice(p, j);
  }

  void handleDevice(const Packet& p, int j) {
    const auto jj = static_cast<std::size_t>(j);
    switch (p.packet_id) {
      case packet_id::kMode:
        if (p.size >= 1 && p.data[0] <= 4) mode_[jj] = static_cast<Mode>(p.data[0]);
        if (mode_[jj] != Mode::Current) {
          current_A_(j) = 0.0;
          demanded_ &= ~(1u << j);
        }
        if (mode_[jj] != Mode::Position) placed_ &= ~(1u << j);
        break;
      case packet_id::kCurrent: {
        if (mode_[jj] != Mode::Current || p.floatCount() < 1) break;
        const double mA = static_cast<double>(p.floatAt(0));
        if (!std::isfinite(mA)) {
          reject("non-finite CURRENT demand");
          break;
        }
        if (std::abs(mA) > o_.max_current_mA) {
          reject("CURRENT demand beyond max_current_mA");
          break;
        }
        if (o_.lockstep && (demanded_ & (1u << j))) {
          reject("second CURRENT for one joint within a demand set (duplicate ignored)");
          break;
        }
        current_A_(j) = mA / 1000.0;
        demanded_ |= 1u << j;
        if (o_.lockstep && demanded_ == all_) {
          demanded_ = 0;
          ++demand_sets_;
          step();
          if (beat_hz_ > 0) sendHeartbeat();
        } else if (!o_.lockstep && demanded_ == all_) {
          demanded_ = 0;
          ++demand_sets_;
        }
        break;
      }
      case packet_id::kPosition: {
        if (mode_[jj] != Mode::Position || p.floatCount() < 1) break;
        const double q = static_cast<double>(p.floatAt(0));
        if (!std::isfinite(q)) {
          reject("non-finite POSITION demand");
          break;
        }
        if (std::abs(q) > o_.max_position_rad) {
          reject("POSITION demand beyond max_position_rad");
          break;
        }
        target_(j) = q;
        placed_ |= 1u << j;
        if (placed_ == all_) {
          placed_ = 0;
          // A trial's start: its noise from the seed and the key sent before it
          // (noise_stream: per_trial), as MujocoBackend gets it from TrialRunner.
          // A keyed set is a trial start even where the arm holds: always placed.
          const bool trial_start = has_pending_key_;
          if (trial_start) arm_.setTrialKey(pending_key_);
          has_pending_key_ = false;
          if (trial_start || !isHoldHere()) placeFromWire(target_);
          if (o_.lockstep && beat_hz_ > 0) sendHeartbeat();
        }
        break;
      }
      case packet_id::kRequest:
        for (std::size_t k = 0; k < p.size; ++k) {
          const unsigned bit = reportBit(p.data[k]);
          if (bit == 0) reject("REQUEST for an unknown packet id");
          requested_[jj] |= bit;
        }
        break;
      case packet_id::kHeartbeatSet:
        beat_ids_.clear();
        for (std::size_t k = 0; k < p.size; ++k) {
          const std::uint8_t id = p.data[k];
          if (reportBit(id) == 0) {
            reject("HEARTBEAT_SET with an unknown packet id");
          } else if (std::find(beat_ids_.begin(), beat_ids_.end(), id) == beat_ids_.end()) {
            beat_ids_.push_back(id);
          }
        }
        break;
      case packet_id::kHeartbeatFrequency:
        if (p.size >= 1) beat_hz_ = p.data[0];
        break;
      case packet_id::kEmulatorTrialKey: {
        if (p.size != 8) {
          reject("trial key packet without 8 bytes");
          break;
        }
        std::uint64_t key = 0;
        for (int b = 0; b < 8; ++b) key |= static_cast<std::uint64_t>(p.data[static_cast<std::size_t>(b)]) << (8 * b);
        pending_key_ = key;
        has_pending_key_ = true;
        break;
      }
      default:
        break;
    }
  }

  void queueReport(std::uint8_t id, int j) {
    const std::uint8_t d = o_.device_ids[static_cast<std::size_t>(j)];
    Packet p;
    switch (id) {
      case packet_id::kPosition: p = makeFloatPacket(id, d, static_cast<float>(m_.q(j))); break;
      case packet_id::kVelocity: p = makeFloatPacket(id, d, static_cast<float>(m_.qd(j))); break;
      case packet_id::kCurrent: p = makeFloatPacket(id, d, static_cast<float>(current_A_(j) * 1000.0)); break;
      case packet_id::kMode: p = makeModePacket(d, mode_[static_cast<std::size_t>(j)]); break;
      default: return;
    }
    std::vector<std::uint8_t> bytes(kMaxEncodedBytes);
    bytes.resize(encodePacket(p, bytes.data(), bytes.size()));
    if (!outgoing_.empty() && outgoing_.back().first == pending_time_ &&
        outgoing_.back().second.size() + bytes.size() <= kMaxReplyBytes) {
      outgoing_.back().second.insert(outgoing_.back().second.end(), bytes.begin(), bytes.end());
    } else {
      pending_time_ = now() + o_.delay_s;
      outgoing_.emplace_back(pending_time_, std::move(bytes));
    }
  }

  void sendHeartbeat() {
    pending_time_ = -1.0;  // one datagram per beat
    for (int j = 0; j < static_cast<int>(o_.device_ids.size()); ++j) {
      for (std::uint8_t id : beat_ids_) queueReport(id, j);
    }
    pending_time_ = -1.0;
  }

  void flushOutgoing(bool all) {
    const double t = now();
    while (!outgoing_.empty() && (all || outgoing_.front().first <= t)) {
      const bool silent = o_.silent_after >= 0 && demand_sets_ >= o_.silent_after;
      if (!silent) transport_->send(outgoing_.front().second.data(), outgoing_.front().second.size());
      outgoing_.pop_front();
    }
    pending_time_ = -1.0;
  }

  static constexpr std::size_t kMaxReplyBytes = 1400;  ///< one reply datagram, below a 1500-byte MTU

  Options o_;
  gateway::MujocoBackend arm_;
  gateway::JointMeasurement m_;
  std::unique_ptr<Transport> transport_;
  std::string endpoint_;
  StreamDecoder decoder_;
  std::vector<int> joint_of_;
  std::vector<Mode> mode_;
  Eigen::VectorXd current_A_, target_;
  unsigned all_ = 0, demanded_ = 0, placed_ = 0;
  long demand_sets_ = 0;
  std::uint64_t pending_key_ = 0;  ///< kEmulatorTrialKey of the next trial start
  bool has_pending_key_ = false;
  std::vector<std::uint8_t> beat_ids_;
  int beat_hz_ = 0;
  std::vector<unsigned> requested_;  ///< per joint: reportBit()s asked for in this datagram
  std::map<std::string, long> rejected_;
  std::deque<std::pair<double, std::vector<Packet>>> incoming_;
  std::deque<std::pair<double, std::vector<std::uint8_t>>> outgoing_;
  double pending_time_ = -1.0;
  Clock::time_point epoch_ = Clock::now();
  std::FILE* record_ = nullptr;
};

}  // namespace

int main(int argc, char** argv) {
  try {
    Emulator emulator(parse(argc, argv));
    struct sigaction sa {};
    sa.sa_handler = onSignal;
    sigaction(SIGTERM, &sa, nullptr);
    sigaction(SIGINT, &sa, nullptr);
    std::signal(SIGPIPE, SIG_IGN);
    std::printf("undertow_bpl_emulator: ready %s\n", emulator.endpoint().c_str());
    std::fflush(stdout);
    emulator.run();
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "undertow_bpl_emulator: %s\n", e.what());
    return 1;
  }
}
