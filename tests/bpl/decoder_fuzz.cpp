// libFuzzer target for the BPL stream decoder (built with clang++ by
// tests/fuzz/CMakeLists.txt, fuzzed there for a bounded time). Invariants checked on
// arbitrary input fed in arbitrary chunks:
//   - the decoder never reads or writes out of bounds (ASan/UBSan);
//   - every packet it returns re-encodes to a frame that decodes to the same
//     packet (nothing invalid slips through, nothing valid gets mangled);
//   - COBS encode -> decode is the identity on the raw input;
//   - the datagram path (the input cut into datagrams of 1 + data[0] % 64
//     bytes, endDatagram() after each): the packets equal those of a fresh
//     decoder per datagram (nothing crosses a boundary), nothing is left
//     behind at a boundary, and at most one Unterminated per datagram.
// ctest (label fuzz) fuzzes it for 10 s from tests/bpl/corpus; longer by hand:
//   build/tests/fuzz/bpl_decoder_fuzz -max_total_time=60 work tests/bpl/corpus
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "undertow/bpl/codec.hpp"

using namespace undertow::bpl;

namespace {
bool samePacket(const Packet& a, const Packet& b) {
  return a.packet_id == b.packet_id && a.device_id == b.device_id && a.size == b.size &&
         std::memcmp(a.data.data(), b.data.data(), a.size) == 0;
}

void datagramPath(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return;
  const std::size_t stride = 1 + data[0] % 64;
  StreamDecoder scoped;
  Packet p, q;
  std::size_t datagrams = 0;
  for (std::size_t start = 1; start < size; start += stride, ++datagrams) {
    const std::size_t end = start + stride < size ? start + stride : size;
    StreamDecoder fresh;
    std::vector<Packet> expected;
    for (std::size_t i = start; i < end; ++i) {
      if (fresh.push(data[i], q)) expected.push_back(q);
    }
    std::size_t k = 0;
    for (std::size_t i = start; i < end; ++i) {
      if (!scoped.push(data[i], p)) continue;
      if (k >= expected.size() || !samePacket(p, expected[k])) __builtin_trap();
      ++k;
    }
    if (k != expected.size()) __builtin_trap();
    scoped.endDatagram();
    if (scoped.endDatagram()) __builtin_trap();  // nothing left behind at a boundary
  }
  if (scoped.errors(DecodeError::Unterminated) > datagrams) __builtin_trap();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  StreamDecoder decoder;
  Packet p;
  std::uint8_t wire[kMaxEncodedBytes];
  for (std::size_t i = 0; i < size; ++i) {
    if (!decoder.push(data[i], p)) continue;
    const std::size_t n = encodePacket(p, wire, sizeof wire);
    if (n == 0 || wire[n - 1] != 0) __builtin_trap();
    Packet again;
    if (decodeFrame(wire, n - 1, again) != DecodeError::None) __builtin_trap();
    if (again.packet_id != p.packet_id || again.device_id != p.device_id || again.size != p.size ||
        std::memcmp(again.data.data(), p.data.data(), p.size) != 0) {
      __builtin_trap();
    }
  }
  if (decoder.packets() + decoder.errors() > size) __builtin_trap();
  datagramPath(data, size);

  std::vector<std::uint8_t> enc(size + size / 254 + 2), dec(enc.size());
  const std::size_t e = cobsEncode(data, size, enc.data());
  for (std::size_t i = 0; i < e; ++i) {
    if (enc[i] == 0) __builtin_trap();
  }
  std::size_t d = 0;
  if (!cobsDecode(enc.data(), e, dec.data(), d) || d != size || (size && std::memcmp(dec.data(), data, size) != 0)) {
    __builtin_trap();
  }
  return 0;
}
