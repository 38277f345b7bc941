#pragma once
// Test helper: a scripted BPL arm on loopback UDP (devices 5, 4, 3). It
// answers every datagram holding a REQUEST with POSITION and VELOCITY of
// every device (values set by the test; with follow_position a complete
// POSITION demand set moves the arm there, an ideal position loop, unless
// the test made a joint non-finite), records
// every packet the backend sends, and puts datagrams queued by the test on
// the wire to the backend as they are (hostile input: fragments, bad CRCs,
// oversized datagrams, unknown devices).
#include <array>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <deque>
#include <mutex>
#include <thread>
#include <vector>

#include "undertow/bpl/codec.hpp"
#include "undertow/bpl/transport.hpp"

namespace undertow::bpl::test {

inline std::vector<std::uint8_t> encodeAll(const std::vector<Packet>& packets) {
  std::vector<std::uint8_t> out(packets.size() * kMaxEncodedBytes);
  std::size_t n = 0;
  for (const Packet& p : packets) n += encodePacket(p, out.data() + n, out.size() - n);
  out.resize(n);
  return out;
}

inline std::vector<Packet> decodeAll(const std::uint8_t* bytes, long n) {
  StreamDecoder d;
  std::vector<Packet> out;
  Packet p;
  for (long i = 0; i < n; ++i) {
    if (d.push(bytes[i], p)) out.push_back(p);
  }
  return out;
}

class ScriptedArm {
 public:
  static constexpr std::array<std::uint8_t, 3> kDevices = {5, 4, 3};

  explicit ScriptedArm(bool follow_position = false)
      : server_(UdpTransport::bind("127.0.0.1", 0)), follow_(follow_position) {
    q_ = {0.0f, 0.6f, -1.5f};
    thread_ = std::thread([this] { loop(); });
  }
  ~ScriptedArm() {
    stop_ = true;
    thread_.join();
  }
  int port() const { return server_.localPort(); }
  void setJoint(std::size_t j, float q) {
    std::lock_guard<std::mutex> lock(mutex_);
    q_[j] = q;
  }
  /// Joint `j` reports NaN from the `n`-th datagram holding a REQUEST after this call on.
  void nanAfterRequests(std::size_t j, long n) {
    std::lock_guard<std::mutex> lock(mutex_);
    nan_joint_ = j;
    nan_countdown_ = n;
  }
  std::vector<Packet> received() {
    std::lock_guard<std::mutex> lock(mutex_);
    return received_;
  }
  /// Sends `bytes` as one datagram to the backend (the last peer) from the arm's socket.
  void inject(std::vector<std::uint8_t> bytes) {
    std::lock_guard<std::mutex> lock(mutex_);
    injected_.push_back(std::move(bytes));
  }
  /// Datagrams queued by inject() not yet sent.
  std::size_t pendingInjections() {
    std::lock_guard<std::mutex> lock(mutex_);
    return injected_.size();
  }

 private:
  void loop() {
    std::vector<std::uint8_t> buffer(4096);
    bool have_peer = false;
    while (!stop_) {
      const long got = server_.receive(buffer.data(), buffer.size(), 2000);
      std::deque<std::vector<std::uint8_t>> out;
      if (got > 0) {
        have_peer = true;
        const std::vector<Packet> in = decodeAll(buffer.data(), got);
        bool request = false;
        std::vector<Packet> reply;
        std::lock_guard<std::mutex> lock(mutex_);
        received_.insert(received_.end(), in.begin(), in.end());
        unsigned placed = 0;
        std::array<float, 3> target = q_;
        for (const Packet& p : in) {
          request |= p.packet_id == packet_id::kRequest;
          for (std::size_t j = 0; j < kDevices.size(); ++j) {
            if (p.packet_id == packet_id::kPosition && p.device_id == kDevices[j]) {
              target[j] = p.floatAt(0);
              placed |= 1u << j;
            }
          }
        }
        const bool finite = std::isfinite(q_[0]) && std::isfinite(q_[1]) && std::isfinite(q_[2]);
        if (follow_ && placed == 7u && finite) q_ = target;  // a NaN set by the test stays
        if (request && nan_countdown_ > 0 && --nan_countdown_ == 0) q_[nan_joint_] = std::nanf("");
        for (std::size_t j = 0; j < kDevices.size() && request; ++j) {
          reply.push_back(makeFloatPacket(packet_id::kPosition, kDevices[j], q_[j]));
          reply.push_back(makeFloatPacket(packet_id::kVelocity, kDevices[j], 0.0f));
        }
        if (request) out.push_back(encodeAll(reply));
      }
      {
        std::lock_guard<std::mutex> lock(mutex_);
        if (have_peer) {
          while (!injected_.empty()) {
            out.push_back(std::move(injected_.front()));
            injected_.pop_front();
          }
        }
      }
      for (const auto& d : out) server_.send(d.data(), d.size());
    }
  }

  UdpTransport server_;
  const bool follow_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::mutex mutex_;
  std::array<float, 3> q_{};
  std::vector<Packet> received_;
  std::deque<std::vector<std::uint8_t>> injected_;
  std::size_t nan_joint_ = 0;
  long nan_countdown_ = 0;
};

}  // namespace undertow::bpl::test
