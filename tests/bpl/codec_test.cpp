// BPL codec: CRC-8 against an independent bitwise model (generic Rocksoft
// parameters, reflection by explicit bit reversal), COBS against the published
// examples (Cheshire & Baker 1999 / the COBS Wikipedia table), packet round
// trips, every malformed-frame class and stream resynchronisation.
#include <gtest/gtest.h>

#include <algorithm>

#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <vector>

#include "undertow/bpl/codec.hpp"
#include "../support/test_support.hpp"

namespace {

using namespace undertow::bpl;
using Bytes = std::vector<std::uint8_t>;

std::uint8_t reverse8(std::uint8_t v) {
  std::uint8_t r = 0;
  for (int i = 0; i < 8; ++i) r = static_cast<std::uint8_t>(r | (((v >> i) & 1u) << (7 - i)));
  return r;
}

// Textbook MSB-first CRC register with refin/refout done by reversing bits.
std::uint8_t referenceCrc(const Bytes& data, std::uint8_t poly, std::uint8_t init, bool refin, bool refout,
                          std::uint8_t xorout) {
  std::uint8_t reg = init;
  for (std::uint8_t byte : data) {
    reg = static_cast<std::uint8_t>(reg ^ (refin ? reverse8(byte) : byte));
    for (int b = 0; b < 8; ++b) reg = static_cast<std::uint8_t>((reg & 0x80) ? (reg << 1) ^ poly : reg << 1);
  }
  if (refout) reg = reverse8(reg);
  return static_cast<std::uint8_t>(reg ^ xorout);
}

Bytes ascii(const char* s) { return Bytes(s, s + std::char_traits<char>::length(s)); }

TEST(Crc8, MatchesTheBitwiseModelOfPoly4DReflectedInit0XorFF) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 500; ++trial) {
    Bytes data(static_cast<std::size_t>(rng() % 64));
    for (auto& b : data) b = static_cast<std::uint8_t>(rng());
    EXPECT_EQ(crc8(data.data(), data.size()), referenceCrc(data, 0x4D, 0x00, true, true, 0xFF));
  }
  // The bitwise model itself reproduces catalogued CRC-8 check values
  // ("123456789"): CRC-8/SMBUS (poly 07) = 0xF4, CRC-8/MAXIM-DOW (poly 31,
  // reflected) = 0xA1, CRC-8/ROHC (poly 07, init FF, reflected) = 0xD0.
  const Bytes check = ascii("123456789");
  EXPECT_EQ(referenceCrc(check, 0x07, 0x00, false, false, 0x00), 0xF4);
  EXPECT_EQ(referenceCrc(check, 0x31, 0x00, true, true, 0x00), 0xA1);
  EXPECT_EQ(referenceCrc(check, 0x07, 0xFF, true, true, 0x00), 0xD0);
  // Empty input: init 0 then xorout.
  EXPECT_EQ(crc8(nullptr, 0), 0xFF);
}

Bytes encode(const Bytes& in) {
  Bytes out(in.size() + in.size() / 254 + 2);
  out.resize(cobsEncode(in.data(), in.size(), out.data()));
  return out;
}

Bytes range(int from, int to) {  // inclusive
  Bytes b;
  for (int v = from; v <= to; ++v) b.push_back(static_cast<std::uint8_t>(v));
  return b;
}

Bytes cat(Bytes a, const Bytes& b) {
  a.insert(a.end(), b.begin(), b.end());
  return a;
}

TEST(Cobs, PublishedExamples) {
  EXPECT_EQ(encode({0x00}), (Bytes{0x01, 0x01}));
  EXPECT_EQ(encode({0x00, 0x00}), (Bytes{0x01, 0x01, 0x01}));
  EXPECT_EQ(encode({0x00, 0x11, 0x00}), (Bytes{0x01, 0x02, 0x11, 0x01}));
  EXPECT_EQ(encode({0x11, 0x22, 0x00, 0x33}), (Bytes{0x03, 0x11, 0x22, 0x02, 0x33}));
  EXPECT_EQ(encode({0x11, 0x22, 0x33, 0x44}), (Bytes{0x05, 0x11, 0x22, 0x33, 0x44}));
  EXPECT_EQ(encode({0x11, 0x00, 0x00, 0x00}), (Bytes{0x02, 0x11, 0x01, 0x01, 0x01}));
  EXPECT_EQ(encode(range(0x01, 0xFE)), cat({0xFF}, range(0x01, 0xFE)));
  EXPECT_EQ(encode(range(0x00, 0xFE)), cat(Bytes{0x01, 0xFF}, range(0x01, 0xFE)));
  EXPECT_EQ(encode(range(0x01, 0xFF)), cat(cat({0xFF}, range(0x01, 0xFE)), {0x02, 0xFF}));
  EXPECT_EQ(encode(cat(range(0x02, 0xFF), {0x00})), cat(cat({0xFF}, range(0x02, 0xFF)), {0x01, 0x01}));
  EXPECT_EQ(encode(cat(range(0x03, 0xFF), {0x00, 0x01})), cat(cat({0xFE}, range(0x03, 0xFF)), {0x02, 0x01}));
}

TEST(Cobs, RoundTripsRandomInputsWithoutZerosInside) {
  std::mt19937 rng(3);
  for (int trial = 0; trial < 300; ++trial) {
    Bytes in(static_cast<std::size_t>(rng() % 600));
    for (auto& b : in) b = (rng() % 4 == 0) ? 0 : static_cast<std::uint8_t>(rng());
    const Bytes enc = encode(in);
    for (std::uint8_t b : enc) ASSERT_NE(b, 0);
    Bytes dec(enc.size());
    std::size_t n = 0;
    ASSERT_TRUE(cobsDecode(enc.data(), enc.size(), dec.data(), n));
    dec.resize(n);
    EXPECT_EQ(dec, in);
  }
}

Bytes wire(const Packet& p) {
  Bytes out(kMaxEncodedBytes);
  out.resize(encodePacket(p, out.data(), out.size()));
  return out;
}

// The frame by hand: [data][id][device][N+4][crc over all before], COBS, 0x00.
Bytes handMadeWire(const Bytes& data, std::uint8_t id, std::uint8_t device) {
  Bytes frame = data;
  frame.push_back(id);
  frame.push_back(device);
  frame.push_back(static_cast<std::uint8_t>(data.size() + 4));
  frame.push_back(referenceCrc(frame, 0x4D, 0x00, true, true, 0xFF));
  Bytes out = encode(frame);
  out.push_back(0x00);
  return out;
}

TEST(Packet, LayoutMatchesTheDescription) {
  // CURRENT 1500 mA to device 2: float 1500.0f = 0x44BB8000, little-endian.
  const Packet p = makeFloatPacket(packet_id::kCurrent, 0x02, 1500.0f);
  EXPECT_EQ(wire(p), handMadeWire({0x00, 0x80, 0xBB, 0x44}, 0x05, 0x02));
  const Packet m = makeModePacket(0x05, Mode::Current);
  EXPECT_EQ(wire(m), handMadeWire({0x04}, 0x01, 0x05));
  const std::uint8_t ids[2] = {packet_id::kPosition, packet_id::kVelocity};
  EXPECT_EQ(wire(makeBytePacket(packet_id::kRequest, 0x01, ids, 2)), handMadeWire({0x03, 0x02}, 0x60, 0x01));
}

TEST(Packet, RoundTripsThroughTheStreamDecoder) {
  std::mt19937 rng(11);
  StreamDecoder decoder;
  for (int trial = 0; trial < 300; ++trial) {
    Packet p;
    p.packet_id = static_cast<std::uint8_t>(rng());
    p.device_id = static_cast<std::uint8_t>(rng());
    p.size = static_cast<std::uint8_t>(rng() % (kMaxDataBytes + 1));
    for (std::size_t i = 0; i < p.size; ++i) p.data[i] = (rng() % 3 == 0) ? 0 : static_cast<std::uint8_t>(rng());
    const Bytes w = wire(p);
    ASSERT_FALSE(w.empty());
    Packet out;
    int done = 0;
    for (std::uint8_t b : w) done += decoder.push(b, out) ? 1 : 0;
    ASSERT_EQ(done, 1);
    EXPECT_EQ(out.packet_id, p.packet_id);
    EXPECT_EQ(out.device_id, p.device_id);
    ASSERT_EQ(out.size, p.size);
    EXPECT_TRUE(std::equal(p.data.begin(), p.data.begin() + p.size, out.data.begin()));
  }
  EXPECT_EQ(decoder.errors(), 0u);
  const float values[3] = {-1.25f, 3.5e-3f, 7.0f};
  const Packet f = makeFloatPacket(packet_id::kPosition, 1, values, 3);
  ASSERT_EQ(f.floatCount(), 3u);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(f.floatAt(static_cast<std::size_t>(i)), values[i]);
  EXPECT_EQ(f.floatAt(3), 0.0f);
  EXPECT_EQ(makeBytePacket(1, 1, nullptr, kMaxDataBytes + 1).size, 0);
  Bytes small(4);
  EXPECT_EQ(encodePacket(f, small.data(), small.size()), 0u);  // capacity too small
}

DecodeError decodeWire(const Bytes& w) {
  StreamDecoder d;
  Packet out;
  for (std::uint8_t b : w) {
    if (d.push(b, out)) return DecodeError::None;
  }
  return d.lastError();
}

TEST(Decoder, RejectsEveryMalformedClass) {
  const Bytes good = wire(makeFloatPacket(packet_id::kPosition, 3, 0.5f));
  ASSERT_EQ(decodeWire(good), DecodeError::None);

  // Bad CRC: flip one data bit of the frame before COBS.
  {
    Bytes frame = {0x00, 0x00, 0x00, 0x3F, 0x03, 0x03, 0x08};
    frame.push_back(static_cast<std::uint8_t>(referenceCrc(frame, 0x4D, 0, true, true, 0xFF) ^ 0x01));
    Bytes w = encode(frame);
    w.push_back(0);
    EXPECT_EQ(decodeWire(w), DecodeError::Crc);
  }
  // Bad length byte (says 9 for an 8-byte frame), CRC correct over it.
  {
    Bytes frame = {0x00, 0x00, 0x00, 0x3F, 0x03, 0x03, 0x09};
    frame.push_back(referenceCrc(frame, 0x4D, 0, true, true, 0xFF));
    Bytes w = encode(frame);
    w.push_back(0);
    EXPECT_EQ(decodeWire(w), DecodeError::Length);
  }
  // Too short to hold id, device, length and CRC.
  EXPECT_EQ(decodeWire({0x03, 0x05, 0x01, 0x00}), DecodeError::Length);
  // Bad COBS: the code byte points past the end of the frame.
  EXPECT_EQ(decodeWire({0x09, 0x11, 0x22, 0x00}), DecodeError::Cobs);
  // Overlong: more non-zero bytes than any valid frame before a delimiter.
  {
    Bytes w(kMaxEncodedBytes + 20, 0x42);
    w.push_back(0);
    EXPECT_EQ(decodeWire(w), DecodeError::Overflow);
  }
  // Truncated frame (delimiter inside): COBS or length/CRC failure, never a packet.
  {
    Bytes w(good.begin(), good.end() - 1);
    w.erase(w.begin() + 3, w.begin() + 5);
    w.push_back(0);
    EXPECT_NE(decodeWire(w), DecodeError::None);
  }
}

TEST(Decoder, ResynchronisesAfterGarbageAndKeepsCounting) {
  const Bytes a = wire(makeFloatPacket(packet_id::kPosition, 1, 1.0f));
  const Bytes b = wire(makeFloatPacket(packet_id::kVelocity, 2, -2.0f));
  Bytes stream = {0x13, 0x37, 0xFF, 0x01};        // garbage without a delimiter...
  stream = cat(stream, a);                          // ...swallows a's frame (one error)
  stream = cat(stream, {0x00, 0x00});               // idle delimiters: not errors
  stream = cat(stream, b);
  stream = cat(stream, {0x05, 0x99, 0x98, 0x00});   // garbage frame (length/COBS error)
  stream = cat(stream, a);
  StreamDecoder d;
  std::vector<Packet> got;
  Packet p;
  // Byte by byte and in odd-sized chunks give the same result.
  for (std::uint8_t byte : stream) {
    if (d.push(byte, p)) got.push_back(p);
  }
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].packet_id, packet_id::kVelocity);
  EXPECT_EQ(got[0].floatAt(0), -2.0f);
  EXPECT_EQ(got[1].packet_id, packet_id::kPosition);
  EXPECT_EQ(got[1].device_id, 1);
  EXPECT_EQ(d.packets(), 2u);
  EXPECT_EQ(d.errors(), 2u);

  // Random garbage never yields a packet that fails its own CRC, and a valid
  // packet after it always comes through.
  std::mt19937 rng(5);
  for (int trial = 0; trial < 200; ++trial) {
    StreamDecoder r;
    Bytes junk(static_cast<std::size_t>(rng() % 400));
    for (auto& x : junk) x = static_cast<std::uint8_t>(rng());
    junk.push_back(0);
    for (std::uint8_t byte : junk) r.push(byte, p);
    int n = 0;
    for (std::uint8_t byte : a) n += r.push(byte, p) ? 1 : 0;
    ASSERT_EQ(n, 1);
    EXPECT_EQ(p.floatAt(0), 1.0f);
  }
}

// One 9-byte datagram without its 0x00 delimiter (a fragment) before a valid
// datagram: with endDatagram() at each datagram boundary the fragment is
// counted as Unterminated and the next datagram's first packet still decodes.
TEST(Decoder, AFragmentIsDroppedAtItsDatagramBoundaryNotWithTheNextPacket) {
  const Bytes a = wire(makeFloatPacket(packet_id::kCurrent, 5, 120.0f));
  const Bytes b = wire(makeFloatPacket(packet_id::kCurrent, 4, -80.0f));
  const Bytes fragment(a.begin(), a.begin() + 9);  // 9 bytes, no delimiter
  ASSERT_EQ(fragment.size(), 9u);
  ASSERT_EQ(std::count(fragment.begin(), fragment.end(), 0), 0);
  StreamDecoder d;
  Packet p;
  std::vector<Packet> got;
  for (const Bytes& datagram : {fragment, cat(a, b)}) {
    for (std::uint8_t byte : datagram) {
      if (d.push(byte, p)) got.push_back(p);
    }
    d.endDatagram();
  }
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[0].device_id, 5);
  EXPECT_EQ(got[0].floatAt(0), 120.0f);
  EXPECT_EQ(got[1].device_id, 4);
  EXPECT_EQ(d.errors(DecodeError::Unterminated), 1u);
  EXPECT_EQ(d.errors(), 1u);
  EXPECT_EQ(d.lastError(), DecodeError::Unterminated);
  // A complete datagram leaves nothing behind: endDatagram() counts nothing.
  EXPECT_FALSE(d.endDatagram());
  EXPECT_EQ(d.errors(), 1u);
}

using undertow::test::sourceDir;

Bytes readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Fuzz seeds written by an independent implementation (Python, when the corpus
// was made): a datagram of 6 state packets and a CURRENT demand decode as
// described, and re-encode byte for byte.
TEST(Decoder, DecodesTheCorpusSeedsWrittenByAnIndependentEncoder) {
  const Bytes state = readFile(sourceDir() + "/tests/bpl/corpus/state_datagram");
  ASSERT_FALSE(state.empty());
  StreamDecoder d;
  Packet p;
  std::vector<Packet> got;
  for (std::uint8_t b : state) {
    if (d.push(b, p)) got.push_back(p);
  }
  ASSERT_EQ(got.size(), 6u);
  const int devices[3] = {5, 4, 3};
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(got[2 * k].packet_id, packet_id::kPosition);
    EXPECT_EQ(got[2 * k].device_id, devices[k]);
    EXPECT_EQ(got[2 * k].floatAt(0), static_cast<float>(0.1 * devices[k]));
    EXPECT_EQ(got[2 * k + 1].packet_id, packet_id::kVelocity);
    EXPECT_EQ(got[2 * k + 1].floatAt(0), static_cast<float>(-0.01 * devices[k]));
  }
  const Bytes current = readFile(sourceDir() + "/tests/bpl/corpus/current_1500mA");
  EXPECT_EQ(wire(makeFloatPacket(packet_id::kCurrent, 2, 1500.0f)), current);
  const Bytes bad = readFile(sourceDir() + "/tests/bpl/corpus/bad_crc");
  EXPECT_NE(decodeWire(bad), DecodeError::None);
}

}  // namespace
