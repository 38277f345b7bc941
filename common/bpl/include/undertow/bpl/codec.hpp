#pragma once
// Reach Robotics BPL packet codec (Alpha 5 / Bravo 7 arms). Pure: no I/O, no
// allocation, no exceptions on the decode path.
//
// A packet before encoding (the "frame"):
//
//   [data: N bytes][packet_id][device_id][length = N + 4][crc8]
//
// crc8 covers every byte before it (data, packet_id, device_id, length). The
// frame is COBS-encoded (consistent overhead byte stuffing: no 0x00 inside)
// and a single 0x00 ends it on the wire. Several packets may follow each
// other in one UDP datagram or serial stream.
//
// CRC-8: polynomial 0x4D (x^8 + x^6 + x^3 + x^2 + 1), reflected input and
// output, register initialised to 0x00, final XOR 0xFF (crc8()).
//
// Payload encodings used here: floats are IEEE-754 32-bit little-endian;
// MODE, REQUEST, HEARTBEAT_SET and HEARTBEAT_FREQUENCY carry bytes.
// N is at most kMaxDataBytes (the length byte counts N + 4 <= 255).

#include <array>
#include <cstddef>
#include <cstdint>

namespace undertow::bpl {

/// Packet ids (the subset this project uses).
namespace packet_id {
constexpr std::uint8_t kMode = 0x01;                ///< 1 byte, see Mode
constexpr std::uint8_t kVelocity = 0x02;            ///< float [rad/s]
constexpr std::uint8_t kPosition = 0x03;            ///< float [rad]
constexpr std::uint8_t kCurrent = 0x05;             ///< float [mA]
constexpr std::uint8_t kPositionLimits = 0x10;      ///< 2 floats: max, min [rad]
constexpr std::uint8_t kVelocityLimits = 0x11;      ///< 2 floats: max, min [rad/s]
constexpr std::uint8_t kCurrentLimits = 0x12;       ///< 2 floats: max, min [mA]
constexpr std::uint8_t kRequest = 0x60;             ///< list of packet ids to report once
constexpr std::uint8_t kHeartbeatSet = 0x91;        ///< list of packet ids to report periodically
constexpr std::uint8_t kHeartbeatFrequency = 0x92;  ///< 1 byte [Hz], 0 = off
/// Not BPL: this project's emulator extension, sent only in `sync: lockstep`
/// (the emulator's mode, never used on an arm): 8 bytes, the trial's content
/// key (HardwareBackend::setTrialKey, little-endian), so the emulator draws
/// the trial's noise from its seed and that key like the direct MuJoCo backend.
constexpr std::uint8_t kEmulatorTrialKey = 0xEE;
}  // namespace packet_id

/// MODE values.
enum class Mode : std::uint8_t { Standby = 0, Disable = 1, Position = 2, Velocity = 3, Current = 4 };
const char* toString(Mode mode);

constexpr std::uint8_t kBroadcastDevice = 0xFF;  ///< all devices (responses less reliable)
constexpr std::size_t kMaxDataBytes = 251;       ///< N + 4 must fit the length byte
constexpr std::size_t kMaxFrameBytes = kMaxDataBytes + 4;
/// COBS adds one byte per 254 plus one; one more for the 0x00 delimiter.
constexpr std::size_t kMaxEncodedBytes = kMaxFrameBytes + kMaxFrameBytes / 254 + 2;

/// One decoded (or to-be-encoded) packet.
struct Packet {
  std::uint8_t packet_id = 0;
  std::uint8_t device_id = 0;
  std::uint8_t size = 0;  ///< N, data bytes used
  std::array<std::uint8_t, kMaxDataBytes> data{};

  /// Number of whole floats in data (size / 4).
  std::size_t floatCount() const { return size / 4; }
  /// Float `index` (little-endian); 0 if out of range (check floatCount()).
  float floatAt(std::size_t index) const;
};

/// A packet with `count` floats (count * 4 <= kMaxDataBytes, else size 0).
Packet makeFloatPacket(std::uint8_t packet_id, std::uint8_t device_id, const float* values, std::size_t count);
Packet makeFloatPacket(std::uint8_t packet_id, std::uint8_t device_id, float value);
/// A packet with `count` raw bytes (count <= kMaxDataBytes, else size 0).
Packet makeBytePacket(std::uint8_t packet_id, std::uint8_t device_id, const std::uint8_t* bytes, std::size_t count);
Packet makeModePacket(std::uint8_t device_id, Mode mode);

/// CRC-8 (poly 0x4D reflected, init 0x00, xorout 0xFF) of `n` bytes.
std::uint8_t crc8(const std::uint8_t* bytes, std::size_t n);

/// COBS-encodes `n` bytes into `out` (capacity >= n + n / 254 + 1; no
/// delimiter appended). Returns the encoded size.
std::size_t cobsEncode(const std::uint8_t* in, std::size_t n, std::uint8_t* out);
/// COBS-decodes `n` bytes (without the delimiter) into `out` (capacity >= n).
/// Returns false for a malformed input (a 0x00 byte, or a code that runs past
/// the end); `out_size` is the decoded size on success.
bool cobsDecode(const std::uint8_t* in, std::size_t n, std::uint8_t* out, std::size_t& out_size);

/// Encodes `packet` (frame + CRC + COBS + 0x00) into `out`. Returns the bytes
/// written, or 0 if `capacity` is too small or packet.size > kMaxDataBytes.
/// kMaxEncodedBytes always suffices.
std::size_t encodePacket(const Packet& packet, std::uint8_t* out, std::size_t capacity);

/// Why a frame was dropped.
enum class DecodeError : std::uint8_t {
  None = 0,
  Cobs,      ///< malformed COBS (a code byte pointing past the frame end)
  Length,    ///< decoded frame shorter than 4 bytes or length byte != frame size
  Crc,       ///< CRC mismatch
  Overflow,  ///< more bytes than any valid frame before a delimiter
  Unterminated,  ///< a datagram ended inside a frame (no 0x00 delimiter): dropped at the boundary
};
const char* toString(DecodeError error);

/// Decodes one COBS frame (bytes between delimiters, no 0x00) into `out`.
DecodeError decodeFrame(const std::uint8_t* encoded, std::size_t n, Packet& out);

/// Streaming decoder: feed bytes as they arrive (any split); it returns each
/// complete valid packet and resynchronises on the next 0x00 after garbage.
/// Empty frames (0x00 0x00) are skipped without counting as errors.
/// On a datagram transport (UDP) every datagram holds whole packets: call
/// endDatagram() after the last byte of each datagram, so a fragment without
/// its delimiter (one stray datagram) is counted and dropped there instead of
/// swallowing the first packet of the next datagram. A serial stream never
/// calls it (packets may span reads).
/// No allocation; fixed buffer of kMaxEncodedBytes.
class StreamDecoder {
 public:
  /// Pushes one byte. Returns true when `out` holds a new valid packet
  /// (completed by this byte, a 0x00).
  bool push(std::uint8_t byte, Packet& out);
  /// Drops a partial frame (e.g. after a transport reconnect).
  void reset();
  /// Datagram boundary: a partial frame left over is counted as
  /// DecodeError::Unterminated and dropped. Returns true if one was.
  bool endDatagram();

  std::uint64_t packets() const { return packets_; }
  std::uint64_t errors() const {
    return errors_cobs_ + errors_length_ + errors_crc_ + errors_overflow_ + errors_unterminated_;
  }
  std::uint64_t errors(DecodeError kind) const;
  DecodeError lastError() const { return last_error_; }

 private:
  std::array<std::uint8_t, kMaxEncodedBytes> buffer_{};
  std::size_t fill_ = 0;
  bool overflowed_ = false;
  std::uint64_t packets_ = 0;
  std::uint64_t errors_cobs_ = 0, errors_length_ = 0, errors_crc_ = 0, errors_overflow_ = 0, errors_unterminated_ = 0;
  DecodeError last_error_ = DecodeError::None;
};

}  // namespace undertow::bpl
