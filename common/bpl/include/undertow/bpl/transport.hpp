#pragma once
// Byte transports for BPL packets (the codec in codec.hpp stays free of I/O).
//
//   UdpTransport   : one UDP socket. Client: sends to a fixed peer (the arm,
//                    Bravo default port 6789) from an ephemeral local port and
//                    accepts datagrams from that peer only. Server (the
//                    emulator): bound to a local port, replies to the peer that
//                    sent the last datagram.
//   SerialTransport: a tty in raw 8N1 mode at a standard baud rate (Reach
//                    arms: 115200, RS-485 half duplex through an adapter), via
//                    termios; also works on a pseudo-terminal (tests).
//
// send() writes whole encoded packets (one datagram for UDP). receive() waits
// at most `timeout_us` for bytes; on UDP each call returns one whole datagram
// (datagrams() is true: decoders call StreamDecoder::endDatagram() after it),
// and a datagram longer than the caller's buffer is dropped whole and counted
// (truncatedDatagrams()), never cut silently. Neither allocates. Both are safe to call
// from one sending thread and one receiving thread at the same time.

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <string>

namespace undertow::bpl {

class Transport {
 public:
  virtual ~Transport();
  /// Writes `n` bytes. False on failure (errorText() says why).
  virtual bool send(const std::uint8_t* bytes, std::size_t n) = 0;
  /// Receives up to `capacity` bytes, waiting at most `timeout_us` [us].
  /// Returns the byte count, 0 on timeout (or a datagram from a stranger),
  /// -1 on error.
  virtual long receive(std::uint8_t* buffer, std::size_t capacity, long timeout_us) = 0;
  /// Human-readable endpoint ("udp 127.0.0.1:6789", "serial /dev/ttyUSB0").
  virtual std::string describe() const = 0;
  /// True if each receive() returns one whole datagram (UDP), false for a byte stream.
  virtual bool datagrams() const { return false; }
  /// Datagrams dropped because they were longer than the receive buffer.
  virtual std::uint64_t truncatedDatagrams() const { return 0; }
  /// errno text of the last failure.
  const std::string& errorText() const { return error_; }

 protected:
  void setErrno(const char* what);
  std::string error_;
};

class UdpTransport final : public Transport {
 public:
  /// Client towards `host:port` (IPv4 dotted quad). Throws std::runtime_error
  /// naming the endpoint on failure.
  static UdpTransport connect(const std::string& host, int port);
  /// Server bound to `host:port` (port 0: any free port, see localPort()).
  static UdpTransport bind(const std::string& host, int port);

  UdpTransport(UdpTransport&& other) noexcept;
  UdpTransport& operator=(UdpTransport&& other) noexcept;
  UdpTransport(const UdpTransport&) = delete;
  UdpTransport& operator=(const UdpTransport&) = delete;
  ~UdpTransport() override;

  bool send(const std::uint8_t* bytes, std::size_t n) override;
  long receive(std::uint8_t* buffer, std::size_t capacity, long timeout_us) override;
  std::string describe() const override;
  bool datagrams() const override { return true; }
  std::uint64_t truncatedDatagrams() const override { return truncated_.load(std::memory_order_relaxed); }
  int localPort() const;
  /// Server: true once a datagram arrived (there is a peer to reply to).
  bool hasPeer() const { return has_peer_; }

 private:
  UdpTransport() = default;
  int fd_ = -1;
  bool server_ = false;
  bool has_peer_ = false;
  unsigned char peer_[16] = {};  // sockaddr_in
  std::string name_;
  std::atomic<std::uint64_t> truncated_{0};
};

class SerialTransport final : public Transport {
 public:
  /// Opens `device` raw 8N1 at `baud` (9600, 19200, 38400, 57600, 115200,
  /// 230400, 460800, 921600). Throws std::runtime_error naming the device.
  static SerialTransport open(const std::string& device, int baud);
  /// Wraps an open fd (e.g. a pty master), sets raw mode and `baud`, and takes ownership.
  static SerialTransport adopt(int fd, const std::string& name, int baud);

  SerialTransport(SerialTransport&& other) noexcept;
  SerialTransport& operator=(SerialTransport&& other) noexcept;
  SerialTransport(const SerialTransport&) = delete;
  SerialTransport& operator=(const SerialTransport&) = delete;
  ~SerialTransport() override;

  bool send(const std::uint8_t* bytes, std::size_t n) override;
  long receive(std::uint8_t* buffer, std::size_t capacity, long timeout_us) override;
  std::string describe() const override { return "serial " + name_; }

 private:
  SerialTransport() = default;
  int fd_ = -1;
  std::string name_;
};

}  // namespace undertow::bpl
