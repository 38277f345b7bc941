// undertow_tether: a lossy, slow tether for packets routed to an NFQUEUE.
//
// Meant to run INSIDE a network namespace (the kernel here has no netem qdisc),
// with rules such as
//     iptables -A OUTPUT -o <veth> -j NFQUEUE --queue-num <queue>
// Every packet handed to the queue is dropped with probability loss/100
// (independent Bernoulli draws from a seeded mt19937_64, so a run is
// reproducible for the same packet sequence) or released after delay-ms
// (a FIFO: constant delay keeps the packet order). One instance per direction:
// in each namespace it delays that namespace's outgoing traffic, so a round
// trip sees 2 x delay and (1 - loss)^2 delivery.
//
// Usage:
//   undertow_tether --queue N [--loss PCT] [--delay-ms MS] [--seed S]
//                   [--ready-file PATH] [--stats-file PATH]
// --ready-file is created once the queue is bound (add the iptables rule after
// it exists: without a listener the kernel drops queued packets). On SIGTERM or
// SIGINT it accepts every held packet, prints "received R dropped D accepted A"
// to stderr and into --stats-file, and exits 0. SIGUSR1 writes the stats file
// without stopping.
#include <arpa/inet.h>
#include <libnetfilter_queue/libnetfilter_queue.h>
#include <linux/netfilter.h>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <fstream>
#include <random>
#include <string>

namespace {

using Clock = std::chrono::steady_clock;

volatile sig_atomic_t stop_requested = 0;
volatile sig_atomic_t stats_requested = 0;

void onStop(int) { stop_requested = 1; }
void onStats(int) { stats_requested = 1; }

struct Options {
  int queue = -1;
  double loss_percent = 0.0;
  double delay_ms = 0.0;
  std::uint64_t seed = 1;
  std::string ready_file;
  std::string stats_file;
};

struct Held {
  std::uint32_t id;
  Clock::time_point due;
};

struct State {
  Options options;
  std::mt19937_64 rng;
  std::bernoulli_distribution drop{0.0};
  std::deque<Held> held;
  nfq_q_handle* queue = nullptr;
  std::uint64_t received = 0, dropped = 0, accepted = 0;
};

[[noreturn]] void usage(const char* why) {
  std::fprintf(stderr,
               "undertow_tether: %s\n"
               "usage: undertow_tether --queue N [--loss PCT] [--delay-ms MS] [--seed S]\n"
               "                       [--ready-file PATH] [--stats-file PATH]\n",
               why);
  std::exit(2);
}

double parseNumber(const char* flag, const char* text, double lo, double hi) {
  char* end = nullptr;
  errno = 0;
  const double v = std::strtod(text, &end);
  if (errno != 0 || end == text || *end != '\0' || !(v >= lo && v <= hi)) {
    char msg[256];
    std::snprintf(msg, sizeof msg, "%s must be a number in [%g, %g], got '%s'", flag, lo, hi, text);
    usage(msg);
  }
  return v;
}

Options parse(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (flag == "--help" || flag == "-h") usage("help");
    if (i + 1 >= argc) usage(("missing value after " + flag).c_str());
    const char* value = argv[++i];
    if (flag == "--queue") o.queue = static_cast<int>(parseNumber("--queue", value, 0, 65535));
    else if (flag == "--loss") o.loss_percent = parseNumber("--loss", value, 0, 100);
    else if (flag == "--delay-ms") o.delay_ms = parseNumber("--delay-ms", value, 0, 60000);
    else if (flag == "--seed") o.seed = static_cast<std::uint64_t>(parseNumber("--seed", value, 0, 9007199254740992.0));
    else if (flag == "--ready-file") o.ready_file = value;
    else if (flag == "--stats-file") o.stats_file = value;
    else usage(("unknown option " + flag).c_str());
  }
  if (o.queue < 0) usage("--queue is required");
  return o;
}

void verdict(State& s, std::uint32_t id, std::uint32_t what) {
  if (nfq_set_verdict(s.queue, id, what, 0, nullptr) < 0)
    std::fprintf(stderr, "undertow_tether: verdict for packet %u failed: %s\n", id, std::strerror(errno));
}

int onPacket(nfq_q_handle*, nfgenmsg*, nfq_data* nfa, void* data) {
  State& s = *static_cast<State*>(data);
  const nfqnl_msg_packet_hdr* ph = nfq_get_msg_packet_hdr(nfa);
  if (ph == nullptr) return 0;
  const std::uint32_t id = ntohl(ph->packet_id);
  ++s.received;
  if (s.drop(s.rng)) {
    ++s.dropped;
    verdict(s, id, NF_DROP);
  } else if (s.options.delay_ms <= 0.0) {
    ++s.accepted;
    verdict(s, id, NF_ACCEPT);
  } else {
    const auto delay = std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double, std::milli>(s.options.delay_ms));
    s.held.push_back({id, Clock::now() + delay});
  }
  return 0;
}

void releaseDue(State& s, Clock::time_point now) {
  while (!s.held.empty() && s.held.front().due <= now) {
    verdict(s, s.held.front().id, NF_ACCEPT);
    ++s.accepted;
    s.held.pop_front();
  }
}

void writeStats(const State& s) {
  char line[160];
  std::snprintf(line, sizeof line, "received %llu dropped %llu accepted %llu\n",
                static_cast<unsigned long long>(s.received), static_cast<unsigned long long>(s.dropped),
                static_cast<unsigned long long>(s.accepted));
  if (!s.options.stats_file.empty()) {
    const std::string tmp = s.options.stats_file + ".tmp";
    {
      std::ofstream out(tmp, std::ios::trunc);
      out << line;
    }
    std::rename(tmp.c_str(), s.options.stats_file.c_str());
  }
}

}  // namespace

int main(int argc, char** argv) {
  State s;
  s.options = parse(argc, argv);
  s.rng.seed(s.options.seed);
  s.drop = std::bernoulli_distribution(s.options.loss_percent / 100.0);

  struct sigaction sa {};
  sa.sa_handler = onStop;
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
  sa.sa_handler = onStats;
  sigaction(SIGUSR1, &sa, nullptr);

  nfq_handle* h = nfq_open();
  if (h == nullptr) {
    std::fprintf(stderr, "undertow_tether: nfq_open failed: %s (root / CAP_NET_ADMIN needed)\n", std::strerror(errno));
    return 1;
  }
  if (nfq_bind_pf(h, AF_INET) < 0) {
    std::fprintf(stderr, "undertow_tether: nfq_bind_pf(AF_INET) failed: %s\n", std::strerror(errno));
    nfq_close(h);
    return 1;
  }
  s.queue = nfq_create_queue(h, static_cast<std::uint16_t>(s.options.queue), &onPacket, &s);
  if (s.queue == nullptr) {
    std::fprintf(stderr, "undertow_tether: cannot bind queue %d: %s (already in use?)\n", s.options.queue,
                 std::strerror(errno));
    nfq_close(h);
    return 1;
  }
  if (nfq_set_mode(s.queue, NFQNL_COPY_META, 0) < 0) {
    std::fprintf(stderr, "undertow_tether: nfq_set_mode failed: %s\n", std::strerror(errno));
    nfq_destroy_queue(s.queue);
    nfq_close(h);
    return 1;
  }
  nfq_set_queue_maxlen(s.queue, 16384);
  nfnl_rcvbufsiz(nfq_nfnlh(h), 4u << 20);
  const int fd = nfq_fd(h);

  if (!s.options.ready_file.empty()) {
    std::ofstream ready(s.options.ready_file, std::ios::trunc);
    ready << getpid() << "\n";
  }
  std::fprintf(stderr, "undertow_tether: queue %d, loss %.3g %%, delay %.3g ms, seed %llu\n", s.options.queue,
               s.options.loss_percent, s.options.delay_ms, static_cast<unsigned long long>(s.options.seed));

  alignas(8) char buffer[65536];
  while (!stop_requested) {
    if (stats_requested) {
      stats_requested = 0;
      writeStats(s);
    }
    int timeout_ms = 200;
    if (!s.held.empty()) {
      const auto wait = s.held.front().due - Clock::now();
      const auto us = std::chrono::duration_cast<std::chrono::microseconds>(wait).count();
      timeout_ms = us <= 0 ? 0 : static_cast<int>(std::min<long long>(200, (us + 999) / 1000));
    }
    pollfd pfd{fd, POLLIN, 0};
    const int rc = ::poll(&pfd, 1, timeout_ms);
    if (rc < 0 && errno != EINTR) {
      std::fprintf(stderr, "undertow_tether: poll failed: %s\n", std::strerror(errno));
      break;
    }
    if (rc > 0 && (pfd.revents & POLLIN)) {
      for (;;) {
        const ssize_t n = ::recv(fd, buffer, sizeof buffer, MSG_DONTWAIT);
        if (n < 0) {
          if (errno == ENOBUFS) {
            std::fprintf(stderr, "undertow_tether: netlink overrun (kernel dropped queue messages)\n");
            continue;
          }
          break;  // EAGAIN: drained
        }
        nfq_handle_packet(h, buffer, static_cast<int>(n));
      }
    }
    releaseDue(s, Clock::now());
  }
  // Release what is held rather than losing it on shutdown.
  while (!s.held.empty()) {
    verdict(s, s.held.front().id, NF_ACCEPT);
    ++s.accepted;
    s.held.pop_front();
  }
  writeStats(s);
  std::fprintf(stderr, "undertow_tether: received %llu dropped %llu accepted %llu\n",
               static_cast<unsigned long long>(s.received), static_cast<unsigned long long>(s.dropped),
               static_cast<unsigned long long>(s.accepted));
  nfq_destroy_queue(s.queue);
  nfq_close(h);
  return 0;
}
