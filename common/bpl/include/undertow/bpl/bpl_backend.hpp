#pragma once
// HardwareBackend for Reach Robotics BPL arms (Alpha 5, Bravo 7) and the BPL
// arm emulator (tools/bpl_emulator), selected by `gateway.backend: bpl`.
//
// Call registerBplBackend() once before the gateway creates its backend (e.g.
// at the top of main): it adds the factory under kind "bpl". The call is
// explicit on purpose so that the linker cannot drop the registration.
// Alternative without code: link the OBJECT library undertow::bpl_autoregister
// (its static initializer makes the same call).
//
// Units on the wire: position [rad], velocity [rad/s], current [mA] (the
// gateway's currents [A] are multiplied by 1000). Joint j of the arm is device
// `device_ids[j]` (Alpha 5: 0x01 jaws .. 0x05 base; Bravo 7: 0x01 .. 0x07).
//
// What goes on the wire:
//   activate()   : HEARTBEAT_SET [POSITION, VELOCITY] and HEARTBEAT_FREQUENCY
//                  heartbeat_hz to every device (state: heartbeat) or
//                  HEARTBEAT_FREQUENCY 0 (state: request); REQUEST
//                  [POSITION, VELOCITY] until the first full state arrives
//                  (else Error after activate_timeout_s). No motion.
//   startTrial() : (lock-step only: the trial's content key to the emulator,
//                  packet_id::kEmulatorTrialKey, for its per-trial noise)
//                  MODE position and POSITION q_start to every device, then
//                  waits (polling with REQUEST) until every joint is within
//                  position_tolerance_rad of q_start with |qd| below
//                  velocity_tolerance_rad_s for settle_time_s (else Error
//                  after settle_timeout_s); then MODE current. The current
//                  demand starts with the first write().
//   write(u)     : CURRENT u * 1000 mA to every device in one datagram
//                  (state: request adds REQUEST [POSITION, VELOCITY]). A
//                  non-finite demand or one beyond max_current_mA is never
//                  sent: Error with the reason, safe stop.
//   read()       : the latest complete state (POSITION and VELOCITY of every
//                  joint) assembled by the receive thread. A state with a
//                  non-finite value is never passed up: Error ("non-finite
//                  state"), safe stop; it never counts as settled either.
// Hostile input (counted by reason, inputRejections(); the gateway exports it
// as undertow_gateway_backend_rejected_total): datagrams are decoded one at a
// time (a fragment without delimiter is dropped at its datagram's end),
// datagrams longer than the 4096-byte receive buffer are dropped whole,
// non-finite POSITION/VELOCITY values are counted, and in lock-step a state
// that no demand asked for (a duplicated or injected demand set or reply) is
// counted and fails read() (Error, safe stop: the trial is repeated).
// Reasons: non_finite_state (POSITION/VELOCITY NaN or Inf), frame_cobs,
// frame_length, frame_crc, frame_overflow, frame_unterminated (decoder error
// classes; unterminated = a fragment dropped at its datagram's end),
// datagram_truncated (longer than the receive buffer, dropped whole),
// unknown_device (a packet from a device id not in device_ids),
// unrequested_state (lock-step: a state no demand asked for), stale_state
// (read(): the newest state older than state_timeout_s), missing_state
// (lock-step read(): no answer within state_timeout_s), non_finite_demand and
// demand_over_limit (write() refused the demand, nothing sent).
//   deactivate(), any read/write error, destruction while active:
//                  CURRENT 0 and MODE disable to every device, then
//                  HEARTBEAT_FREQUENCY 0.
//   demand watchdog: in current mode, if no write() came for
//                  demand_timeout_s (the trial ended, or the control loop
//                  stalled), the receive thread sends MODE position and
//                  POSITION = the latest finite measured q to every device (hold
//                  where it is, as the arm's own position loop does); a later
//                  write() in that trial fails (Error, safe stop). The next
//                  startTrial() re-arms it. In lock-step the time runs from
//                  the first state after the last demand: a slow answer (the
//                  emulator descheduled on a loaded machine) is not a stall
//                  of the control loop, and the lock-step plant does not move
//                  meanwhile (a missing answer fails read() after
//                  state_timeout_s instead). TrialRunner writes nothing after a
//                  completed trial, so this is what stops the last current
//                  demand from staying in force between trials.
//
// The receive thread decodes packets and publishes complete states in a
// seqlock (atomics only), so read() never waits for it: in `sync: latest`
// read() returns the newest state and fails (arm silent -> Error) if it is
// older than state_timeout_s. In `sync: lockstep` (for the emulator's
// lock-step mode: it advances its plant by one control period per complete
// set of current demands and answers with the new state), read() after a
// write() waits up to state_timeout_s for the state that write produced
// (states carry no sequence number: startTrial() lets stray answers to its
// settle polls arrive before the trial, so that from then on the k-th state
// is the answer to the k-th demand; lock-step is for the emulator only).
// read()/write() do not allocate.
//
// Config section (`gateway.bpl`, see config/gateway/gateway_bpl.yaml):
//   transport: udp                      # udp | serial
//   udp: {host: 192.168.2.3, port: 6789}
//   serial: {device: /dev/ttyUSB0, baud: 115200}
//   device_ids: [5, 4, 3]               # one per joint, in the arm's joint order
//   state: heartbeat                    # heartbeat | request
//   heartbeat_hz: 250                   # 1 .. 255 (one byte on the wire)
//   sync: latest                        # latest | lockstep
//   state_timeout_s: 0.05               # silent arm -> Error
//   activate_timeout_s: 2.0
//   demand_timeout_s: 0.1               # current mode without demands -> position hold
//   max_current_mA: 4000                # |demand| above this is refused (Error), never sent
//   start: {position_tolerance_rad: 0.01, velocity_tolerance_rad_s: 0.02,
//           settle_time_s: 0.2, settle_timeout_s: 20.0}

#include <atomic>
#include <array>
#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "undertow/bpl/codec.hpp"
#include "undertow/bpl/transport.hpp"
#include "undertow/gateway/hardware_backend.hpp"

namespace undertow::bpl {

enum class StateSource { Heartbeat, Request };
enum class SyncMode { Latest, Lockstep };

struct BplBackendOptions {
  std::string transport = "udp";  ///< udp | serial
  std::string udp_host = "192.168.2.3";
  int udp_port = 6789;
  std::string serial_device = "/dev/ttyUSB0";
  int serial_baud = 115200;
  std::vector<std::uint8_t> device_ids;  ///< joint j -> device id (distinct, not 0xFF)
  StateSource state = StateSource::Heartbeat;
  int heartbeat_hz = 250;          ///< 1 .. 255
  SyncMode sync = SyncMode::Latest;
  double state_timeout_s = 0.05;   ///< > 0
  double activate_timeout_s = 2.0;
  double demand_timeout_s = 0.1;   ///< > 0, watchdog of the current demands
  double max_current_mA = 4000.0;  ///< > 0, largest |CURRENT| demand ever sent [mA]
  double position_tolerance_rad = 0.01;
  double velocity_tolerance_rad_s = 0.02;
  double settle_time_s = 0.2;
  double settle_timeout_s = 20.0;

  /// Reads a `gateway.bpl` node (schema above). Throws config::ConfigError.
  static BplBackendOptions fromConfig(const config::Node& node);
};

class BplBackend final : public gateway::HardwareBackend {
 public:
  static constexpr int kMaxJoints = 8;

  BplBackend();
  ~BplBackend() override;

  /// Configures from options directly (tests); same as configure() with a node.
  bool configure(const BplBackendOptions& options);
  using HardwareBackend::configure;

  std::string kind() const override { return "bpl"; }
  int joints() const override { return static_cast<int>(options_.device_ids.size()); }
  const BplBackendOptions& options() const { return options_; }

  /// Every reason listed at the top of this file with its count (never reset).
  std::vector<InputRejection> inputRejections() const override;

  /// Complete states (every joint's position and velocity) received so far.
  std::uint64_t statesReceived() const { return shared_.count.load(std::memory_order_acquire); }
  /// Packets the receive thread decoded / dropped as malformed (every frame_* reason).
  std::uint64_t packetsReceived() const { return packets_.load(std::memory_order_relaxed); }
  std::uint64_t malformedReceived() const;
  /// Datagrams dropped whole because longer than the receive buffer.
  std::uint64_t truncatedReceived() const { return rejected(Rejection::DatagramTruncated); }
  /// POSITION/VELOCITY packets carrying NaN or Inf.
  std::uint64_t nonFiniteReceived() const { return rejected(Rejection::NonFiniteState); }
  /// Lock-step: complete states that arrived although no demand was waiting
  /// for one (a duplicated or injected demand set stepped the emulator).
  std::uint64_t unrequestedStates() const { return rejected(Rejection::UnrequestedState); }

 protected:
  void onConfigure(const config::Node& node) override;
  void onActivate() override;
  void onDeactivate() override;
  void onStartTrial(const Eigen::VectorXd& q_start, double period_s) override;
  void onTrialKey(std::uint64_t key) override { trial_key_ = key; }
  bool onRead(gateway::JointMeasurement& out) override;
  bool onWrite(const Eigen::VectorXd& current_A) override;

 private:
  struct Snapshot {
    std::array<double, kMaxJoints> q{}, qd{};
    double time_s = 0.0;
    std::uint64_t count = 0;
  };
  struct SharedState {
    std::atomic<std::uint64_t> seq{0};
    std::array<std::atomic<double>, kMaxJoints> q{}, qd{};
    std::atomic<double> time_s{0.0};
    std::atomic<std::uint64_t> count{0};
  };

  /// Index into rejected_; names in inputRejections() (same order).
  enum class Rejection : std::size_t {
    NonFiniteState, FrameCobs, FrameLength, FrameCrc, FrameOverflow, FrameUnterminated, DatagramTruncated,
    UnknownDevice, UnrequestedState, StaleState, MissingState, NonFiniteDemand, DemandOverLimit, Count
  };
  std::uint64_t rejected(Rejection r) const { return rejected_[static_cast<std::size_t>(r)].load(std::memory_order_relaxed); }
  void countRejected(Rejection r, std::uint64_t n = 1) {
    if (n > 0) rejected_[static_cast<std::size_t>(r)].fetch_add(n, std::memory_order_relaxed);
  }

  void setUp(const BplBackendOptions& options);
  void startReceiver();
  void stopReceiver();
  void receiveLoop();
  void publish(const std::array<double, kMaxJoints>& q, const std::array<double, kMaxJoints>& qd);
  Snapshot snapshot() const;
  double now() const;
  /// Sends the `count` packets queued in tx_ as one write. No allocation.
  bool flush();
  void queue(const Packet& packet);
  void queueRequest(std::uint8_t device);
  /// CURRENT 0 + MODE disable + HEARTBEAT_FREQUENCY 0 to every device (best effort).
  void sendSafeStop();
  /// Waits for a complete state newer than `after` (polling with REQUEST
  /// every `poll_s` if > 0) until `deadline_s`; false on timeout.
  bool waitForState(std::uint64_t after, double deadline_s, double poll_s, Snapshot& out);
  bool failIo(const char* what);
  bool sendLocked(const std::uint8_t* bytes, std::size_t n);
  /// `hold_q`/`finite_q`: the latest finite position of each joint (bit j set if known).
  void watchdog(std::vector<std::uint8_t>& buffer, const std::array<double, kMaxJoints>& hold_q, unsigned finite_q);

  BplBackendOptions options_;
  std::unique_ptr<BplBackendOptions> direct_options_;
  std::unique_ptr<Transport> transport_;
  std::array<int, 256> joint_of_device_{};
  std::thread receiver_;
  std::atomic<bool> running_{false};
  SharedState shared_;
  std::atomic<std::uint64_t> packets_{0};
  std::array<std::atomic<std::uint64_t>, static_cast<std::size_t>(Rejection::Count)> rejected_{};
  std::chrono::steady_clock::time_point epoch_;
  std::vector<std::uint8_t> tx_;
  std::size_t tx_fill_ = 0;
  std::uint64_t consumed_count_ = 0;
  std::uint64_t trial_key_ = 0;  ///< the next trial's content key (lock-step: sent to the emulator)
  bool awaiting_state_ = false;
  std::array<char, 256> error_text_{};
  std::string endpoint_;
  std::mutex send_mutex_;  ///< serialises the control thread's and the watchdog's writes
  std::atomic<bool> watchdog_armed_{false}, watchdog_fired_{false};
  std::atomic<double> last_demand_s_{0.0}, armed_s_{-1.0};
  double answered_demand_s_ = -1.0, answered_at_s_ = 0.0;  ///< receive thread only: first state after a demand
};

/// Registers kind "bpl" with the gateway's backend factory (idempotent).
void registerBplBackend();

}  // namespace undertow::bpl
