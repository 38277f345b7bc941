#include "undertow/bpl/codec.hpp"

#include <cstring>

namespace undertow::bpl {

namespace {

constexpr std::uint8_t kReflectedPoly = 0xB2;  // 0x4D with its bits reversed

struct CrcTable {
  std::array<std::uint8_t, 256> entries{};
  constexpr CrcTable() {
    for (unsigned i = 0; i < 256; ++i) {
      unsigned r = i;
      for (int bit = 0; bit < 8; ++bit) r = (r & 1u) ? (r >> 1) ^ kReflectedPoly : r >> 1;
      entries[i] = static_cast<std::uint8_t>(r);
    }
  }
};
constexpr CrcTable kCrcTable{};

}  // namespace

const char* toString(Mode mode) {
  switch (mode) {
    case Mode::Standby: return "standby";
    case Mode::Disable: return "disable";
    case Mode::Position: return "position";
    case Mode::Velocity: return "velocity";
    case Mode::Current: return "current";
  }
  return "?";
}

const char* toString(DecodeError error) {
  switch (error) {
    case DecodeError::None: return "none";
    case DecodeError::Cobs: return "bad COBS";
    case DecodeError::Length: return "bad length";
    case DecodeError::Crc: return "bad CRC";
    case DecodeError::Overflow: return "frame too long";
    case DecodeError::Unterminated: return "datagram ended inside a frame";
  }
  return "?";
}

float Packet::floatAt(std::size_t index) const {
  if (index >= floatCount()) return 0.0f;
  std::uint32_t bits = 0;
  for (int b = 3; b >= 0; --b) bits = (bits << 8) | data[index * 4 + static_cast<std::size_t>(b)];
  float value = 0.0f;
  std::memcpy(&value, &bits, sizeof value);
  return value;
}

Packet makeFloatPacket(std::uint8_t packet_id, std::uint8_t device_id, const float* values, std::size_t count) {
  Packet p;
  p.packet_id = packet_id;
  p.device_id = device_id;
  if (count * 4 > kMaxDataBytes) return p;
  for (std::size_t i = 0; i < count; ++i) {
    std::uint32_t bits = 0;
    std::memcpy(&bits, &values[i], sizeof bits);
    for (std::size_t b = 0; b < 4; ++b) p.data[i * 4 + b] = static_cast<std::uint8_t>(bits >> (8 * b));
  }
  p.size = static_cast<std::uint8_t>(count * 4);
  return p;
}

Packet makeFloatPacket(std::uint8_t packet_id, std::uint8_t device_id, float value) {
  return makeFloatPacket(packet_id, device_id, &value, 1);
}

Packet makeBytePacket(std::uint8_t packet_id, std::uint8_t device_id, const std::uint8_t* bytes, std::size_t count) {
  Packet p;
  p.packet_id = packet_id;
  p.device_id = device_id;
  if (count > kMaxDataBytes) return p;
  if (count > 0) std::memcpy(p.data.data(), bytes, count);
  p.size = static_cast<std::uint8_t>(count);
  return p;
}

Packet makeModePacket(std::uint8_t device_id, Mode mode) {
  const auto value = static_cast<std::uint8_t>(mode);
  return makeBytePacket(packet_id::kMode, device_id, &value, 1);
}

std::uint8_t crc8(const std::uint8_t* bytes, std::size_t n) {
  std::uint8_t crc = 0x00;
  for (std::size_t i = 0; i < n; ++i) crc = kCrcTable.entries[crc ^ bytes[i]];
  return static_cast<std::uint8_t>(crc ^ 0xFF);
}

std::size_t cobsEncode(const std::uint8_t* in, std::size_t n, std::uint8_t* out) {
  std::size_t code_at = 0;  // where the current block's code byte goes
  std::size_t w = 1;
  std::uint8_t code = 1;
  for (std::size_t i = 0; i < n; ++i) {
    if (in[i] == 0) {
      out[code_at] = code;
      code_at = w++;
      code = 1;
      continue;
    }
    out[w++] = in[i];
    if (++code == 0xFF) {
      out[code_at] = code;
      if (i + 1 == n) return w;  // a full block ends the input: no trailing code
      code_at = w++;
      code = 1;
    }
  }
  out[code_at] = code;
  return w;
}

bool cobsDecode(const std::uint8_t* in, std::size_t n, std::uint8_t* out, std::size_t& out_size) {
  std::size_t r = 0, w = 0;
  while (r < n) {
    const std::uint8_t code = in[r++];
    if (code == 0) return false;
    const std::size_t run = static_cast<std::size_t>(code) - 1;
    if (r + run > n) return false;
    for (std::size_t k = 0; k < run; ++k) {
      if (in[r] == 0) return false;
      out[w++] = in[r++];
    }
    if (code != 0xFF && r < n) out[w++] = 0;
  }
  out_size = w;
  return true;
}

std::size_t encodePacket(const Packet& packet, std::uint8_t* out, std::size_t capacity) {
  if (packet.size > kMaxDataBytes) return 0;
  std::array<std::uint8_t, kMaxFrameBytes> frame{};
  const std::size_t n = packet.size;
  if (n > 0) std::memcpy(frame.data(), packet.data.data(), n);
  frame[n] = packet.packet_id;
  frame[n + 1] = packet.device_id;
  frame[n + 2] = static_cast<std::uint8_t>(n + 4);
  frame[n + 3] = crc8(frame.data(), n + 3);
  const std::size_t frame_size = n + 4;
  if (capacity < frame_size + frame_size / 254 + 2) return 0;
  const std::size_t encoded = cobsEncode(frame.data(), frame_size, out);
  out[encoded] = 0x00;
  return encoded + 1;
}

DecodeError decodeFrame(const std::uint8_t* encoded, std::size_t n, Packet& out) {
  if (n > kMaxEncodedBytes - 1) return DecodeError::Overflow;
  std::array<std::uint8_t, kMaxEncodedBytes> frame{};
  std::size_t size = 0;
  if (!cobsDecode(encoded, n, frame.data(), size)) return DecodeError::Cobs;
  if (size < 4 || size > kMaxFrameBytes || frame[size - 2] != size) return DecodeError::Length;
  if (crc8(frame.data(), size - 1) != frame[size - 1]) return DecodeError::Crc;
  const std::size_t data_size = size - 4;
  out.packet_id = frame[data_size];
  out.device_id = frame[data_size + 1];
  out.size = static_cast<std::uint8_t>(data_size);
  if (data_size > 0) std::memcpy(out.data.data(), frame.data(), data_size);
  return DecodeError::None;
}

bool StreamDecoder::push(std::uint8_t byte, Packet& out) {
  if (byte != 0x00) {
    if (fill_ < buffer_.size()) {
      buffer_[fill_++] = byte;
    } else {
      overflowed_ = true;
    }
    return false;
  }
  const std::size_t n = fill_;
  const bool overflowed = overflowed_;
  fill_ = 0;
  overflowed_ = false;
  if (n == 0 && !overflowed) return false;  // empty frame: idle delimiter
  const DecodeError error = overflowed ? DecodeError::Overflow : decodeFrame(buffer_.data(), n, out);
  switch (error) {
    case DecodeError::None: ++packets_; return true;
    case DecodeError::Cobs: ++errors_cobs_; break;
    case DecodeError::Length: ++errors_length_; break;
    case DecodeError::Crc: ++errors_crc_; break;
    case DecodeError::Overflow: ++errors_overflow_; break;
    case DecodeError::Unterminated: ++errors_unterminated_; break;
  }
  last_error_ = error;
  return false;
}

void StreamDecoder::reset() {
  fill_ = 0;
  overflowed_ = false;
}

bool StreamDecoder::endDatagram() {
  if (fill_ == 0 && !overflowed_) return false;
  reset();
  ++errors_unterminated_;
  last_error_ = DecodeError::Unterminated;
  return true;
}

std::uint64_t StreamDecoder::errors(DecodeError kind) const {
  switch (kind) {
    case DecodeError::None: return 0;
    case DecodeError::Cobs: return errors_cobs_;
    case DecodeError::Length: return errors_length_;
    case DecodeError::Crc: return errors_crc_;
    case DecodeError::Overflow: return errors_overflow_;
    case DecodeError::Unterminated: return errors_unterminated_;
  }
  return 0;
}

}  // namespace undertow::bpl
