#include "undertow/bpl/bpl_backend.hpp"

#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "undertow/config/node.hpp"

namespace undertow::bpl {

namespace {
constexpr std::uint8_t kStateIds[2] = {packet_id::kPosition, packet_id::kVelocity};

// First joint with a non-finite position or velocity in the first n, or -1.
template <class Q>
int firstNonFinite(const Q& q, const Q& qd, int n) {
  for (int j = 0; j < n; ++j) {
    if (!std::isfinite(q[static_cast<std::size_t>(j)]) || !std::isfinite(qd[static_cast<std::size_t>(j)])) return j;
  }
  return -1;
}
}  // namespace

BplBackendOptions BplBackendOptions::fromConfig(const config::Node& n) {
  n.rejectUnknownKeys({"transport", "udp", "serial", "device_ids", "state", "heartbeat_hz", "sync", "state_timeout_s",
                       "activate_timeout_s", "demand_timeout_s", "max_current_mA", "start"});
  BplBackendOptions o;
  o.transport = n.getEnum("transport", {"udp", "serial"});
  if (o.transport == "udp") {
    const config::Node u = n.child("udp");
    u.rejectUnknownKeys({"host", "port"});
    o.udp_host = u.get<std::string>("host");
    o.udp_port = u.get<int>("port");
    if (o.udp_port < 1 || o.udp_port > 65535) u.fail("port", "a UDP port 1 .. 65535");
  } else {
    const config::Node s = n.child("serial");
    s.rejectUnknownKeys({"device", "baud"});
    o.serial_device = s.get<std::string>("device");
    o.serial_baud = s.get<int>("baud", o.serial_baud);
  }
  const std::vector<double> ids = n.getVector("device_ids");
  if (ids.empty() || ids.size() > static_cast<std::size_t>(BplBackend::kMaxJoints)) {
    n.fail("device_ids", "1 .. 8 device ids, one per joint");
  }
  for (double id : ids) {
    if (id != std::floor(id) || id < 1 || id > 254) n.fail("device_ids", "integer device ids 1 .. 254 (0xFF is broadcast)");
    const auto d = static_cast<std::uint8_t>(id);
    for (std::uint8_t seen : o.device_ids) {
      if (seen == d) n.fail("device_ids", "distinct device ids");
    }
    o.device_ids.push_back(d);
  }
  o.state = n.getEnum("state", {"heartbeat", "request"}) == "heartbeat" ? StateSource::Heartbeat : StateSource::Request;
  o.heartbeat_hz = n.get<int>("heartbeat_hz", o.heartbeat_hz);
  if (o.heartbeat_hz < 1 || o.heartbeat_hz > 255) n.fail("heartbeat_hz", "1 .. 255 Hz (one byte on the wire)");
  o.sync = n.getEnum("sync", {"latest", "lockstep"}) == "latest" ? SyncMode::Latest : SyncMode::Lockstep;
  o.state_timeout_s = n.getPositive("state_timeout_s");
  if (n.has("activate_timeout_s")) o.activate_timeout_s = n.getPositive("activate_timeout_s");
  if (n.has("demand_timeout_s")) o.demand_timeout_s = n.getPositive("demand_timeout_s");
  if (n.has("max_current_mA")) o.max_current_mA = n.getPositive("max_current_mA");
  if (n.has("start")) {
    const config::Node s = n.child("start");
    s.rejectUnknownKeys({"position_tolerance_rad", "velocity_tolerance_rad_s", "settle_time_s", "settle_timeout_s"});
    if (s.has("position_tolerance_rad")) o.position_tolerance_rad = s.getPositive("position_tolerance_rad");
    if (s.has("velocity_tolerance_rad_s")) o.velocity_tolerance_rad_s = s.getPositive("velocity_tolerance_rad_s");
    if (s.has("settle_time_s")) o.settle_time_s = s.getPositive("settle_time_s", true);
    if (s.has("settle_timeout_s")) o.settle_timeout_s = s.getPositive("settle_timeout_s");
  }
  return o;
}

BplBackend::BplBackend() { joint_of_device_.fill(-1); }

BplBackend::~BplBackend() {
  if (state() == gateway::BackendState::Active && transport_) sendSafeStop();
  stopReceiver();
}

bool BplBackend::configure(const BplBackendOptions& options) {
  direct_options_ = std::make_unique<BplBackendOptions>(options);
  const bool ok = HardwareBackend::configure(config::Node::loadString("{}", "<BplBackendOptions>"));
  direct_options_.reset();
  return ok;
}

void BplBackend::onConfigure(const config::Node& node) {
  stopReceiver();
  transport_.reset();
  setUp(direct_options_ ? *direct_options_ : BplBackendOptions::fromConfig(node));
}

void BplBackend::setUp(const BplBackendOptions& o) {
  if (o.device_ids.empty() || o.device_ids.size() > static_cast<std::size_t>(kMaxJoints)) {
    throw std::invalid_argument("bpl: 1 .. 8 device ids needed");
  }
  if (!(o.max_current_mA > 0.0) || !std::isfinite(o.max_current_mA)) {
    throw std::invalid_argument("bpl: max_current_mA must be finite and > 0");
  }
  options_ = o;
  joint_of_device_.fill(-1);
  for (std::size_t j = 0; j < o.device_ids.size(); ++j) joint_of_device_[o.device_ids[j]] = static_cast<int>(j);
  if (o.transport == "udp") {
    transport_ = std::make_unique<UdpTransport>(UdpTransport::connect(o.udp_host, o.udp_port));
  } else if (o.transport == "serial") {
    transport_ = std::make_unique<SerialTransport>(SerialTransport::open(o.serial_device, o.serial_baud));
  } else {
    throw std::invalid_argument("bpl: transport '" + o.transport + "' is neither udp nor serial");
  }
  // Worst case per flush: CURRENT + REQUEST for every joint, or the 3-packet safe stop.
  tx_.assign(static_cast<std::size_t>(kMaxJoints) * 3 * kMaxEncodedBytes, 0);
  tx_fill_ = 0;
  endpoint_ = transport_->describe();
}

double BplBackend::now() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - epoch_).count();
}

void BplBackend::startReceiver() {
  stopReceiver();
  shared_.count.store(0, std::memory_order_relaxed);
  consumed_count_ = 0;
  awaiting_state_ = false;
  epoch_ = std::chrono::steady_clock::now();
  running_.store(true);
  receiver_ = std::thread([this] { receiveLoop(); });
}

void BplBackend::stopReceiver() {
  running_.store(false);
  if (receiver_.joinable()) receiver_.join();
}

void BplBackend::receiveLoop() {
  std::array<std::uint8_t, 4096> buffer{};
  std::vector<std::uint8_t> hold(static_cast<std::size_t>(kMaxJoints) * 2 * kMaxEncodedBytes);
  StreamDecoder decoder;
  Packet packet;
  std::array<double, kMaxJoints> q{}, qd{}, finite_q{};
  const int n = joints();
  const unsigned all = (1u << (2 * n)) - 1u;
  unsigned have = 0, finite_known = 0;
  const bool datagrams = transport_->datagrams();
  // The decoder and the transport count from their own start: add their
  // increments, so the backend's counts survive a new activate().
  constexpr DecodeError kFrameErrors[] = {DecodeError::Cobs, DecodeError::Length, DecodeError::Crc,
                                          DecodeError::Overflow, DecodeError::Unterminated};
  constexpr Rejection kFrameReasons[] = {Rejection::FrameCobs, Rejection::FrameLength, Rejection::FrameCrc,
                                         Rejection::FrameOverflow, Rejection::FrameUnterminated};
  std::array<std::uint64_t, 5> frame_errors{};
  std::uint64_t truncated = transport_->truncatedDatagrams();
  while (running_.load(std::memory_order_relaxed)) {
    const long got = transport_->receive(buffer.data(), buffer.size(), 5000);
    watchdog(hold, finite_q, finite_known);
    const std::uint64_t truncated_now = transport_->truncatedDatagrams();
    countRejected(Rejection::DatagramTruncated, truncated_now - truncated);
    truncated = truncated_now;
    if (got <= 0) continue;  // timeouts; errors show up as a silent arm
    for (long i = 0; i < got; ++i) {
      if (!decoder.push(buffer[static_cast<std::size_t>(i)], packet)) continue;
      packets_.fetch_add(1, std::memory_order_relaxed);
      const int j = joint_of_device_[packet.device_id];
      if (j < 0) {
        countRejected(Rejection::UnknownDevice);
        continue;
      }
      if (packet.floatCount() < 1) continue;
      const auto jj = static_cast<std::size_t>(j);
      const double value = static_cast<double>(packet.floatAt(0));
      const bool state_packet = packet.packet_id == packet_id::kPosition || packet.packet_id == packet_id::kVelocity;
      if (state_packet && !std::isfinite(value)) countRejected(Rejection::NonFiniteState);
      if (packet.packet_id == packet_id::kPosition) {
        q[jj] = value;
        have |= 1u << (2 * j);
        if (std::isfinite(value)) {
          finite_q[jj] = value;
          finite_known |= 1u << j;
        }
      } else if (packet.packet_id == packet_id::kVelocity) {
        qd[jj] = value;
        have |= 1u << (2 * j + 1);
      }
      if (have == all) {
        // Published as received (NaN included): read() and the settle loop refuse it with a reason.
        publish(q, qd);
        have = 0;
        const double demand = last_demand_s_.load(std::memory_order_relaxed);
        if (answered_demand_s_ != demand) {
          answered_demand_s_ = demand;
          answered_at_s_ = now();
        }
      }
    }
    if (datagrams) decoder.endDatagram();
    for (std::size_t e = 0; e < frame_errors.size(); ++e) {
      const std::uint64_t now_errors = decoder.errors(kFrameErrors[e]);
      countRejected(kFrameReasons[e], now_errors - frame_errors[e]);
      frame_errors[e] = now_errors;
    }
  }
}

void BplBackend::publish(const std::array<double, kMaxJoints>& q, const std::array<double, kMaxJoints>& qd) {
  const std::uint64_t s = shared_.seq.load(std::memory_order_relaxed);
  shared_.seq.store(s + 1, std::memory_order_relaxed);
  std::atomic_thread_fence(std::memory_order_release);
  for (int j = 0; j < kMaxJoints; ++j) {
    shared_.q[static_cast<std::size_t>(j)].store(q[static_cast<std::size_t>(j)], std::memory_order_relaxed);
    shared_.qd[static_cast<std::size_t>(j)].store(qd[static_cast<std::size_t>(j)], std::memory_order_relaxed);
  }
  shared_.time_s.store(now(), std::memory_order_relaxed);
  shared_.count.store(shared_.count.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  shared_.seq.store(s + 2, std::memory_order_release);
}

void BplBackend::watchdog(std::vector<std::uint8_t>& buffer, const std::array<double, kMaxJoints>& hold_q,
                          unsigned finite_q) {
  if (!watchdog_armed_.load(std::memory_order_acquire)) return;
  double since = last_demand_s_.load(std::memory_order_relaxed);
  if (options_.sync == SyncMode::Lockstep) {
    // The plant waits for the demand: time spent waiting for its answer is
    // not a stall (read() times out on a silent arm); count from the answer.
    const bool no_demand_yet = since == armed_s_.load(std::memory_order_relaxed);
    if (!no_demand_yet) {
      if (answered_demand_s_ != since) return;
      since = answered_at_s_;
    }
  }
  if (now() - since <= options_.demand_timeout_s) return;
  watchdog_armed_.store(false);
  watchdog_fired_.store(true);
  std::size_t n = 0;
  for (std::size_t j = 0; j < options_.device_ids.size(); ++j) {
    const std::uint8_t d = options_.device_ids[j];
    n += encodePacket(makeModePacket(d, Mode::Position), buffer.data() + n, buffer.size() - n);
    // Without a finite position MODE position alone: the arm's own loop holds where it is.
    if (!(finite_q & (1u << j))) continue;
    n += encodePacket(makeFloatPacket(packet_id::kPosition, d, static_cast<float>(hold_q[j])), buffer.data() + n,
                      buffer.size() - n);
  }
  sendLocked(buffer.data(), n);
}

bool BplBackend::sendLocked(const std::uint8_t* bytes, std::size_t n) {
  std::lock_guard<std::mutex> lock(send_mutex_);
  return transport_->send(bytes, n);
}

BplBackend::Snapshot BplBackend::snapshot() const {
  Snapshot out;
  for (;;) {
    const std::uint64_t s1 = shared_.seq.load(std::memory_order_acquire);
    if (s1 & 1u) continue;
    for (int j = 0; j < kMaxJoints; ++j) {
      out.q[static_cast<std::size_t>(j)] = shared_.q[static_cast<std::size_t>(j)].load(std::memory_order_relaxed);
      out.qd[static_cast<std::size_t>(j)] = shared_.qd[static_cast<std::size_t>(j)].load(std::memory_order_relaxed);
    }
    out.time_s = shared_.time_s.load(std::memory_order_relaxed);
    out.count = shared_.count.load(std::memory_order_relaxed);
    std::atomic_thread_fence(std::memory_order_acquire);
    if (shared_.seq.load(std::memory_order_relaxed) == s1) return out;
  }
}

void BplBackend::queue(const Packet& packet) {
  tx_fill_ += encodePacket(packet, tx_.data() + tx_fill_, tx_.size() - tx_fill_);
}

void BplBackend::queueRequest(std::uint8_t device) {
  queue(makeBytePacket(packet_id::kRequest, device, kStateIds, 2));
}

bool BplBackend::flush() {
  const bool ok = tx_fill_ == 0 || sendLocked(tx_.data(), tx_fill_);
  tx_fill_ = 0;
  return ok;
}

void BplBackend::sendSafeStop() {
  watchdog_armed_.store(false);
  tx_fill_ = 0;
  for (std::uint8_t d : options_.device_ids) {
    queue(makeFloatPacket(packet_id::kCurrent, d, 0.0f));
    queue(makeModePacket(d, Mode::Disable));
    const std::uint8_t off = 0;
    queue(makeBytePacket(packet_id::kHeartbeatFrequency, d, &off, 1));
  }
  flush();
}

bool BplBackend::failIo(const char* what) {
  std::snprintf(error_text_.data(), error_text_.size(), "bpl %s: %s", endpoint_.c_str(), what);
  setError(error_text_.data());
  sendSafeStop();
  return false;
}

bool BplBackend::waitForState(std::uint64_t after, double deadline_s, double poll_s, Snapshot& out) {
  double next_poll = now();
  int spins = 0;
  while (true) {
    if (shared_.count.load(std::memory_order_acquire) > after) {
      out = snapshot();
      return true;
    }
    const double t = now();
    if (t > deadline_s) return false;
    if (poll_s > 0.0 && t >= next_poll) {
      for (std::uint8_t d : options_.device_ids) queueRequest(d);
      flush();
      next_poll = t + poll_s;
    }
    if (++spins < 2000) {
      std::this_thread::yield();
    } else {
      std::this_thread::sleep_for(std::chrono::microseconds(20));
    }
  }
}

void BplBackend::onActivate() {
  if (!transport_) throw std::runtime_error("bpl: not configured");
  startReceiver();
  tx_fill_ = 0;
  for (std::uint8_t d : options_.device_ids) {
    if (options_.state == StateSource::Heartbeat) {
      queue(makeBytePacket(packet_id::kHeartbeatSet, d, kStateIds, 2));
      const auto hz = static_cast<std::uint8_t>(options_.heartbeat_hz);
      queue(makeBytePacket(packet_id::kHeartbeatFrequency, d, &hz, 1));
    } else {
      const std::uint8_t off = 0;
      queue(makeBytePacket(packet_id::kHeartbeatFrequency, d, &off, 1));
    }
  }
  if (!flush()) throw std::runtime_error(transport_->describe() + ": send failed: " + transport_->errorText());
  Snapshot s;
  if (!waitForState(0, now() + options_.activate_timeout_s, 0.05, s)) {
    stopReceiver();
    throw std::runtime_error("no state (POSITION and VELOCITY of every device) from " + transport_->describe() +
                             " within activate_timeout_s = " + std::to_string(options_.activate_timeout_s) + " s");
  }
  consumed_count_ = s.count;
}

void BplBackend::onDeactivate() {
  sendSafeStop();
  stopReceiver();
}

void BplBackend::onStartTrial(const Eigen::VectorXd& q_start, double period_s) {
  const int n = joints();
  if (q_start.size() != n) {
    throw std::invalid_argument("startTrial: q_start has " + std::to_string(q_start.size()) + " entries, the arm " +
                                std::to_string(n) + " joints");
  }
  if (!(period_s > 0.0)) throw std::invalid_argument("startTrial: period must be > 0");
  if (!q_start.allFinite()) throw std::invalid_argument("startTrial: non-finite q_start (never sent to the arm)");
  watchdog_armed_.store(false);
  watchdog_fired_.store(false);
  tx_fill_ = 0;
  if (options_.sync == SyncMode::Lockstep) {
    std::uint8_t key[8];
    for (int b = 0; b < 8; ++b) key[b] = static_cast<std::uint8_t>(trial_key_ >> (8 * b));
    queue(makeBytePacket(packet_id::kEmulatorTrialKey, options_.device_ids.front(), key, sizeof key));
  }
  for (int j = 0; j < n; ++j) {
    const std::uint8_t d = options_.device_ids[static_cast<std::size_t>(j)];
    queue(makeModePacket(d, Mode::Position));
    queue(makeFloatPacket(packet_id::kPosition, d, static_cast<float>(q_start(j))));
  }
  if (!flush()) {
    sendSafeStop();
    throw std::runtime_error(transport_->describe() + ": send failed: " + transport_->errorText());
  }
  const double deadline = now() + options_.settle_timeout_s;
  double settled_since = -1.0;
  Snapshot s;
  std::uint64_t seen = shared_.count.load(std::memory_order_acquire);
  double worst_q = 0.0, worst_qd = 0.0;
  while (true) {
    const double wait_until = std::min(deadline, now() + options_.state_timeout_s * 4.0 + 0.05);
    if (!waitForState(seen, wait_until, 0.01, s)) {
      sendSafeStop();
      if (now() >= deadline) {
        throw std::runtime_error("arm did not settle at the trial start within settle_timeout_s = " +
                                 std::to_string(options_.settle_timeout_s) + " s (worst position error " +
                                 std::to_string(worst_q) + " rad, speed " + std::to_string(worst_qd) + " rad/s)");
      }
      throw std::runtime_error("arm silent while moving to the trial start");
    }
    seen = s.count;
    if (const int bad = firstNonFinite(s.q, s.qd, n); bad >= 0) {
      sendSafeStop();
      throw std::runtime_error("arm reported a non-finite position or velocity of joint " + std::to_string(bad) +
                               " while moving to the trial start");
    }
    worst_q = worst_qd = 0.0;
    for (int j = 0; j < n; ++j) {
      worst_q = std::max(worst_q, std::abs(s.q[static_cast<std::size_t>(j)] - q_start(j)));
      worst_qd = std::max(worst_qd, std::abs(s.qd[static_cast<std::size_t>(j)]));
    }
    const bool inside = worst_q <= options_.position_tolerance_rad && worst_qd <= options_.velocity_tolerance_rad_s;
    if (!inside) {
      settled_since = -1.0;
    } else if (settled_since < 0.0) {
      settled_since = s.time_s;
    }
    if (inside && s.time_s - settled_since >= options_.settle_time_s) break;
  }
  if (options_.sync == SyncMode::Lockstep) {
    // Let answers to the settle polls still in flight arrive now: in lock-step
    // every state after this point must be the answer to a demand.
    for (int quiet = 0; quiet < 100; ++quiet) {
      const std::uint64_t c = shared_.count.load(std::memory_order_acquire);
      std::this_thread::sleep_for(std::chrono::milliseconds(3));
      if (shared_.count.load(std::memory_order_acquire) == c) break;
    }
    s = snapshot();
  }
  for (std::uint8_t d : options_.device_ids) queue(makeModePacket(d, Mode::Current));
  if (!flush()) {
    sendSafeStop();
    throw std::runtime_error(transport_->describe() + ": send failed: " + transport_->errorText());
  }
  consumed_count_ = s.count;
  awaiting_state_ = false;
  const double armed = now();
  armed_s_.store(armed, std::memory_order_relaxed);
  last_demand_s_.store(armed, std::memory_order_relaxed);
  watchdog_armed_.store(true, std::memory_order_release);
}

bool BplBackend::onRead(gateway::JointMeasurement& out) {
  const int n = joints();
  if (out.q.size() != n || out.qd.size() != n) {
    return failIo("read: measurement not sized for the arm's joints (call resize(joints()))");
  }
  Snapshot s;
  if (options_.sync == SyncMode::Lockstep && awaiting_state_) {
    if (!waitForState(consumed_count_, now() + options_.state_timeout_s, 0.0, s)) {
      countRejected(Rejection::MissingState);
      return failIo("arm silent: no state within state_timeout_s after a current demand");
    }
  } else {
    s = snapshot();
    if (s.count == 0 || now() - s.time_s > options_.state_timeout_s) {
      countRejected(Rejection::StaleState);
      return failIo("arm silent: newest state older than state_timeout_s");
    }
  }
  if (firstNonFinite(s.q, s.qd, n) >= 0) return failIo("read: the arm reported a non-finite position or velocity");
  if (options_.sync == SyncMode::Lockstep && s.count > consumed_count_ + 1) {
    // One state per demand: another one means a demand set or a reply was
    // duplicated or injected, and the lock-step plant may have moved on.
    countRejected(Rejection::UnrequestedState, s.count - consumed_count_ - 1);
    return failIo("read: lock-step state no demand asked for (a duplicated or injected demand or reply)");
  }
  for (int j = 0; j < n; ++j) {
    out.q(j) = s.q[static_cast<std::size_t>(j)];
    out.qd(j) = s.qd[static_cast<std::size_t>(j)];
  }
  out.time_s = s.time_s;
  out.has_truth = false;
  consumed_count_ = s.count;
  awaiting_state_ = false;
  return true;
}

bool BplBackend::onWrite(const Eigen::VectorXd& current_A) {
  const int n = joints();
  if (watchdog_fired_.load(std::memory_order_acquire)) {
    return failIo("write: the demand watchdog had put the arm on position hold (no current demand for demand_timeout_s)");
  }
  if (current_A.size() != n) return failIo("write: current vector size is not the arm's joint count");
  tx_fill_ = 0;
  for (int j = 0; j < n; ++j) {
    const double mA = current_A(j) * 1000.0;
    if (!std::isfinite(mA)) {
      countRejected(Rejection::NonFiniteDemand);
      return failIo("write: non-finite current demand (not sent)");
    }
    if (std::abs(mA) > options_.max_current_mA) {
      countRejected(Rejection::DemandOverLimit);
      return failIo("write: current demand beyond max_current_mA (not sent)");
    }
    const std::uint8_t d = options_.device_ids[static_cast<std::size_t>(j)];
    queue(makeFloatPacket(packet_id::kCurrent, d, static_cast<float>(mA)));
  }
  if (options_.state == StateSource::Request) {
    for (std::uint8_t d : options_.device_ids) queueRequest(d);
  }
  last_demand_s_.store(now(), std::memory_order_relaxed);
  if (!flush()) return failIo("write: send failed");
  awaiting_state_ = true;
  return true;
}

std::vector<gateway::HardwareBackend::InputRejection> BplBackend::inputRejections() const {
  static const char* const kNames[] = {"non_finite_state", "frame_cobs", "frame_length", "frame_crc",
                                       "frame_overflow", "frame_unterminated", "datagram_truncated",
                                       "unknown_device", "unrequested_state", "stale_state", "missing_state",
                                       "non_finite_demand", "demand_over_limit"};
  static_assert(sizeof kNames / sizeof kNames[0] == static_cast<std::size_t>(Rejection::Count), "one name per reason");
  std::vector<InputRejection> out;
  for (std::size_t r = 0; r < rejected_.size(); ++r) out.push_back({kNames[r], rejected_[r].load(std::memory_order_relaxed)});
  return out;
}

std::uint64_t BplBackend::malformedReceived() const {
  return rejected(Rejection::FrameCobs) + rejected(Rejection::FrameLength) + rejected(Rejection::FrameCrc) +
         rejected(Rejection::FrameOverflow) + rejected(Rejection::FrameUnterminated);
}

void registerBplBackend() {
  gateway::registerBackendFactory("bpl", [] { return std::unique_ptr<gateway::HardwareBackend>(std::make_unique<BplBackend>()); });
}

}  // namespace undertow::bpl
