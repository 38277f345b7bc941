// Transports: serial over a pseudo-terminal pair (posix_openpt), UDP client
// and server on loopback, and their error messages.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <stdlib.h>

#include <chrono>
#include <stdexcept>
#include <vector>

#include "undertow/bpl/codec.hpp"
#include "undertow/bpl/transport.hpp"

namespace {

using namespace undertow::bpl;

// chunk: read size; serial streams may be read in small pieces, a UDP read
// must hold the whole datagram.
std::vector<Packet> pump(Transport& from, Transport& to, const std::vector<Packet>& packets, std::size_t chunk) {
  std::vector<std::uint8_t> wire(packets.size() * kMaxEncodedBytes);
  std::size_t n = 0;
  for (const Packet& p : packets) n += encodePacket(p, wire.data() + n, wire.size() - n);
  EXPECT_TRUE(from.send(wire.data(), n)) << from.errorText();
  StreamDecoder d;
  std::vector<Packet> got;
  std::vector<std::uint8_t> buffer(chunk);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(2);
  while (got.size() < packets.size() && std::chrono::steady_clock::now() < deadline) {
    const long r = to.receive(buffer.data(), buffer.size(), 10000);
    EXPECT_GE(r, 0) << to.errorText();
    Packet p;
    for (long i = 0; i < r; ++i) {
      if (d.push(buffer[static_cast<std::size_t>(i)], p)) got.push_back(p);
    }
  }
  EXPECT_EQ(d.errors(), 0u);
  return got;
}

std::vector<Packet> someState() {
  std::vector<Packet> v;
  for (std::uint8_t dev = 1; dev <= 7; ++dev) {
    v.push_back(makeFloatPacket(packet_id::kPosition, dev, 0.1f * dev));
    v.push_back(makeFloatPacket(packet_id::kVelocity, dev, -0.2f * dev));
  }
  return v;
}

TEST(SerialTransport, CarriesPacketsBothWaysOverAPseudoTerminal) {
  const int master = posix_openpt(O_RDWR | O_NOCTTY);
  ASSERT_GE(master, 0);
  ASSERT_EQ(grantpt(master), 0);
  ASSERT_EQ(unlockpt(master), 0);
  const std::string slave_name = ptsname(master);
  SerialTransport arm = SerialTransport::adopt(master, "pty master", 115200);
  SerialTransport host = SerialTransport::open(slave_name, 115200);
  EXPECT_EQ(host.describe(), "serial " + slave_name);
  const std::vector<Packet> sent = someState();
  const std::vector<Packet> got = pump(arm, host, sent, 7);  // packets split across reads
  ASSERT_EQ(got.size(), sent.size());
  for (std::size_t i = 0; i < sent.size(); ++i) {
    EXPECT_EQ(got[i].packet_id, sent[i].packet_id);
    EXPECT_EQ(got[i].device_id, sent[i].device_id);
    EXPECT_EQ(got[i].floatAt(0), sent[i].floatAt(0));
  }
  const std::vector<Packet> back = pump(host, arm, {makeModePacket(5, Mode::Current)}, 7);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].data[0], 4);
  std::uint8_t b[8];
  EXPECT_EQ(host.receive(b, sizeof b, 1000), 0);  // nothing more: timeout, not an error
}

TEST(SerialTransport, RefusesUnknownDevicesAndBaudRates) {
  try {
    SerialTransport::open("/dev/does-not-exist-bpl", 115200);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/dev/does-not-exist-bpl"), std::string::npos) << e.what();
  }
  const int master = posix_openpt(O_RDWR | O_NOCTTY);
  ASSERT_GE(master, 0);
  try {
    SerialTransport::adopt(master, "pty", 12345);
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("12345"), std::string::npos) << e.what();
  }
}

TEST(UdpTransport, ClientAndServerOnLoopbackAndOnlyThePeerIsHeard) {
  UdpTransport server = UdpTransport::bind("127.0.0.1", 0);
  const int port = server.localPort();
  ASSERT_GT(port, 0);
  UdpTransport client = UdpTransport::connect("127.0.0.1", port);
  EXPECT_EQ(client.describe(), "udp 127.0.0.1:" + std::to_string(port));
  EXPECT_FALSE(server.hasPeer());
  const std::vector<Packet> demand = {makeFloatPacket(packet_id::kCurrent, 5, 250.0f)};
  ASSERT_EQ(pump(client, server, demand, 65536).size(), 1u);
  EXPECT_TRUE(server.hasPeer());
  const std::vector<Packet> state = someState();
  EXPECT_EQ(pump(server, client, state, 65536).size(), state.size());  // the reply goes to the last sender

  // A stranger (another socket) sending to the client is not heard.
  UdpTransport stranger = UdpTransport::connect("127.0.0.1", client.localPort());
  std::uint8_t w[kMaxEncodedBytes];
  const std::size_t n = encodePacket(demand[0], w, sizeof w);
  ASSERT_TRUE(stranger.send(w, n));
  std::uint8_t b[64];
  EXPECT_EQ(client.receive(b, sizeof b, 50000), 0);
}

// A datagram longer than the receive buffer (the backend's is 4096 bytes) is
// dropped whole and counted: no silently cut packet reaches the decoder, and
// the next datagram arrives intact.
TEST(UdpTransport, ADatagramLongerThanTheBufferIsDroppedAndCountedNotCut) {
  UdpTransport server = UdpTransport::bind("127.0.0.1", 0);
  UdpTransport client = UdpTransport::connect("127.0.0.1", server.localPort());
  EXPECT_TRUE(client.datagrams());
  std::vector<std::uint8_t> big;
  std::uint8_t w[kMaxEncodedBytes];
  while (big.size() <= 5000) {
    const std::size_t n = encodePacket(makeFloatPacket(packet_id::kCurrent, 5, 1.0f), w, sizeof w);
    big.insert(big.end(), w, w + n);
  }
  ASSERT_TRUE(client.send(big.data(), big.size()));
  const std::size_t small = encodePacket(makeFloatPacket(packet_id::kCurrent, 4, 2.0f), w, sizeof w);
  ASSERT_TRUE(client.send(w, small));
  std::vector<std::uint8_t> buffer(4096);
  EXPECT_EQ(server.receive(buffer.data(), buffer.size(), 200000), 0);  // the long one: dropped
  EXPECT_EQ(server.truncatedDatagrams(), 1u);
  EXPECT_FALSE(server.hasPeer());  // a dropped datagram's sender is not taken as the peer
  EXPECT_EQ(server.receive(buffer.data(), buffer.size(), 200000), static_cast<long>(small));
  EXPECT_EQ(server.truncatedDatagrams(), 1u);
}

TEST(UdpTransport, BadAddressesNameTheEndpoint) {
  EXPECT_THROW(UdpTransport::connect("not-an-ip", 6789), std::runtime_error);
  EXPECT_THROW(UdpTransport::connect("127.0.0.1", 70000), std::runtime_error);
  UdpTransport a = UdpTransport::bind("127.0.0.1", 0);
  try {
    UdpTransport::bind("127.0.0.1", a.localPort());
    // SO_REUSEADDR lets UDP rebind on Linux; either outcome is acceptable here.
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("udp 127.0.0.1:"), std::string::npos) << e.what();
  }
}

}  // namespace
