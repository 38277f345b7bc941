#include "undertow/bpl/transport.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <stdexcept>

namespace undertow::bpl {

namespace {

sockaddr_in makeAddress(const std::string& host, int port, const std::string& what) {
  if (port < 0 || port > 65535) throw std::runtime_error(what + ": port " + std::to_string(port) + " out of range 0..65535");
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port));
  if (inet_pton(AF_INET, host.c_str(), &a.sin_addr) != 1) {
    throw std::runtime_error(what + ": '" + host + "' is not an IPv4 address");
  }
  return a;
}

bool waitReadable(int fd, long timeout_us) {
  pollfd p{fd, POLLIN, 0};
  timespec ts{timeout_us / 1000000, (timeout_us % 1000000) * 1000};
  const int r = ppoll(&p, 1, &ts, nullptr);
  return r > 0 && (p.revents & (POLLIN | POLLERR | POLLHUP));
}

speed_t baudConstant(int baud) {
  switch (baud) {
    case 9600: return B9600;
    case 19200: return B19200;
    case 38400: return B38400;
    case 57600: return B57600;
    case 115200: return B115200;
    case 230400: return B230400;
    case 460800: return B460800;
    case 921600: return B921600;
    default: return 0;
  }
}

void setRaw(int fd, int baud, const std::string& name) {
  const speed_t speed = baudConstant(baud);
  if (speed == 0) throw std::runtime_error("serial " + name + ": unsupported baud rate " + std::to_string(baud));
  termios t{};
  if (tcgetattr(fd, &t) != 0) throw std::runtime_error("serial " + name + ": tcgetattr: " + std::strerror(errno));
  cfmakeraw(&t);
  t.c_cflag &= ~static_cast<tcflag_t>(CSTOPB | PARENB | CRTSCTS | CSIZE);
  t.c_cflag |= CS8 | CLOCAL | CREAD;
  t.c_cc[VMIN] = 0;
  t.c_cc[VTIME] = 0;
  cfsetispeed(&t, speed);
  cfsetospeed(&t, speed);
  if (tcsetattr(fd, TCSANOW, &t) != 0) throw std::runtime_error("serial " + name + ": tcsetattr: " + std::strerror(errno));
}

}  // namespace

Transport::~Transport() = default;

void Transport::setErrno(const char* what) {
  error_ = std::string(what) + ": " + std::strerror(errno);
}

UdpTransport UdpTransport::connect(const std::string& host, int port) {
  const std::string name = "udp " + host + ":" + std::to_string(port);
  const sockaddr_in peer = makeAddress(host, port, name);
  UdpTransport t;
  t.name_ = name;
  t.fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (t.fd_ < 0) throw std::runtime_error(name + ": socket: " + std::strerror(errno));
  // connect() filters datagrams to this peer and lets send() use write().
  if (::connect(t.fd_, reinterpret_cast<const sockaddr*>(&peer), sizeof peer) != 0) {
    throw std::runtime_error(name + ": connect: " + std::strerror(errno));
  }
  std::memcpy(t.peer_, &peer, sizeof peer);
  t.has_peer_ = true;
  return t;
}

UdpTransport UdpTransport::bind(const std::string& host, int port) {
  const std::string name = "udp " + host + ":" + std::to_string(port);
  const sockaddr_in local = makeAddress(host, port, name);
  UdpTransport t;
  t.name_ = name;
  t.server_ = true;
  t.fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (t.fd_ < 0) throw std::runtime_error(name + ": socket: " + std::strerror(errno));
  const int one = 1;
  ::setsockopt(t.fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (::bind(t.fd_, reinterpret_cast<const sockaddr*>(&local), sizeof local) != 0) {
    throw std::runtime_error(name + ": bind: " + std::strerror(errno));
  }
  return t;
}

UdpTransport::UdpTransport(UdpTransport&& o) noexcept { *this = std::move(o); }

UdpTransport& UdpTransport::operator=(UdpTransport&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = o.fd_;
    o.fd_ = -1;
    server_ = o.server_;
    has_peer_ = o.has_peer_;
    std::memcpy(peer_, o.peer_, sizeof peer_);
    name_ = std::move(o.name_);
    truncated_.store(o.truncated_.load());
  }
  return *this;
}

UdpTransport::~UdpTransport() {
  if (fd_ >= 0) ::close(fd_);
}

bool UdpTransport::send(const std::uint8_t* bytes, std::size_t n) {
  ssize_t r = 0;
  if (server_) {
    if (!has_peer_) {
      error_ = "no peer yet";
      return false;
    }
    r = ::sendto(fd_, bytes, n, 0, reinterpret_cast<const sockaddr*>(peer_), sizeof(sockaddr_in));
  } else {
    r = ::send(fd_, bytes, n, 0);
  }
  if (r < 0) {
    setErrno("udp send");
    return false;
  }
  return static_cast<std::size_t>(r) == n;
}

long UdpTransport::receive(std::uint8_t* buffer, std::size_t capacity, long timeout_us) {
  if (!waitReadable(fd_, timeout_us)) return 0;
  sockaddr_in from{};
  socklen_t from_size = sizeof from;
  // MSG_TRUNC: r is the datagram's real length even when it exceeds capacity.
  const ssize_t r =
      ::recvfrom(fd_, buffer, capacity, MSG_DONTWAIT | MSG_TRUNC, reinterpret_cast<sockaddr*>(&from), &from_size);
  if (r < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return 0;
    // A client's ICMP "port unreachable" (arm not there yet) is not fatal.
    if (!server_ && errno == ECONNREFUSED) return 0;
    setErrno("udp receive");
    return -1;
  }
  if (static_cast<std::size_t>(r) > capacity) {
    truncated_.fetch_add(1, std::memory_order_relaxed);
    return 0;  // dropped whole (and its sender not taken as the peer)
  }
  if (server_) {
    std::memcpy(peer_, &from, sizeof from);
    has_peer_ = true;
  }
  return static_cast<long>(r);
}

std::string UdpTransport::describe() const { return name_; }

int UdpTransport::localPort() const {
  sockaddr_in a{};
  socklen_t size = sizeof a;
  if (::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &size) != 0) return -1;
  return ntohs(a.sin_port);
}

SerialTransport SerialTransport::open(const std::string& device, int baud) {
  const int fd = ::open(device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw std::runtime_error("serial " + device + ": open: " + std::strerror(errno));
  return adopt(fd, device, baud);
}

SerialTransport SerialTransport::adopt(int fd, const std::string& name, int baud) {
  SerialTransport t;
  t.fd_ = fd;
  t.name_ = name;
  setRaw(fd, baud, name);
  const int flags = fcntl(fd, F_GETFL);
  if (flags >= 0) fcntl(fd, F_SETFL, flags | O_NONBLOCK);
  return t;
}

SerialTransport::SerialTransport(SerialTransport&& o) noexcept { *this = std::move(o); }

SerialTransport& SerialTransport::operator=(SerialTransport&& o) noexcept {
  if (this != &o) {
    if (fd_ >= 0) ::close(fd_);
    fd_ = o.fd_;
    o.fd_ = -1;
    name_ = std::move(o.name_);
  }
  return *this;
}

SerialTransport::~SerialTransport() {
  if (fd_ >= 0) ::close(fd_);
}

bool SerialTransport::send(const std::uint8_t* bytes, std::size_t n) {
  std::size_t done = 0;
  int stalls = 0;
  while (done < n) {
    const ssize_t r = ::write(fd_, bytes + done, n - done);
    if (r > 0) {
      done += static_cast<std::size_t>(r);
      continue;
    }
    if (r < 0 && errno != EAGAIN && errno != EINTR) {
      setErrno("serial write");
      return false;
    }
    pollfd p{fd_, POLLOUT, 0};
    if (::poll(&p, 1, 10) <= 0 && ++stalls > 10) {
      error_ = "serial write: output stalled for 100 ms";
      return false;
    }
  }
  return true;
}

long SerialTransport::receive(std::uint8_t* buffer, std::size_t capacity, long timeout_us) {
  if (!waitReadable(fd_, timeout_us)) return 0;
  const ssize_t r = ::read(fd_, buffer, capacity);
  if (r < 0) {
    if (errno == EAGAIN || errno == EINTR) return 0;
    setErrno("serial read");
    return -1;
  }
  return static_cast<long>(r);
}

}  // namespace undertow::bpl
