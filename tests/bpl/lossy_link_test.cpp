// Property: a campaign over BPL through a lossy link gives the clean result
// or fails with a reason; it never hangs and never commands a non-finite or
// out-of-range value. A UDP proxy between the gateway's BPL backend and the
// lock-step emulator drops, duplicates, truncates or corrupts (one bit of a
// data byte: what a noisy link does) a seeded fraction of the datagrams in
// both directions. A lost or cut datagram leaves the lock-step plant waiting
// (the read times out), a duplicated one steps it twice (the backend sees a
// state no demand asked for), a flipped bit fails the CRC: each fails the
// trial, which the campaign repeats; the emulator's per-trial noise makes the
// repeat bit-identical, so the report equals the clean one. A short campaign
// (2 ILC iterations per motion), three seeds; then stray fragments alone
// (datagrams without delimiter, dropped where they end): the clean report.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <fstream>
#include <future>
#include <mutex>
#include <random>
#include <regex>
#include <sstream>
#include <thread>

#include "../support/bpl_emulator.hpp"
#include "scripted_arm.hpp"
#include "undertow/bpl/bpl_backend.hpp"
#include "undertow/campaign/campaign.hpp"
#include "undertow/campaign/in_process_executor.hpp"

namespace {

using namespace undertow;
using namespace undertow::bpl;
using namespace undertow::test;
using namespace undertow::bpl::test;  // encodeAll, decodeAll

struct Faults {
  double drop = 0.0, duplicate = 0.0, truncate = 0.0, corrupt = 0.0;  ///< probability per datagram
  double fragment = 0.0;  ///< probability of a stray 9-byte fragment (no 0x00) sent before a datagram
};

// Between the backend (client, sends to the proxy's port) and the emulator.
// Every datagram the backend sent is checked before any fault is applied.
class LossyProxy {
 public:
  LossyProxy(int emulator_port, Faults faults, std::uint64_t seed, double max_current_mA)
      : front_(UdpTransport::bind("127.0.0.1", 0)),
        back_(UdpTransport::connect("127.0.0.1", emulator_port)),
        faults_(faults),
        rng_(seed),
        max_mA_(max_current_mA) {
    up_ = std::thread([this] { pump(front_, back_, true); });
    down_ = std::thread([this] { pump(back_, front_, false); });
  }
  ~LossyProxy() {
    stop_ = true;
    up_.join();
    down_.join();
  }
  int port() const { return front_.localPort(); }
  long faults() const { return faults_applied_.load(); }
  long badDemands() const { return bad_demands_.load(); }
  long demands() const { return demands_.load(); }

 private:
  void pump(UdpTransport& from, UdpTransport& to, bool from_gateway) {
    std::vector<std::uint8_t> buffer(65536);
    while (!stop_) {
      const long got = from.receive(buffer.data(), buffer.size(), 2000);
      if (got <= 0) continue;
      std::vector<std::uint8_t> d(buffer.begin(), buffer.begin() + got);
      if (from_gateway) audit(d);
      int copies = 1;
      bool fault = true;
      {
        std::lock_guard<std::mutex> lock(mutex_);
        std::uniform_real_distribution<double> u(0.0, 1.0);
        const double x = u(rng_);
        double edge = faults_.drop;
        if (x < edge) {
          copies = 0;
        } else if (x < (edge += faults_.duplicate)) {
          copies = 2;
        } else if (x < (edge += faults_.truncate)) {
          d.resize(std::uniform_int_distribution<std::size_t>(0, d.size() - 1)(rng_));
        } else if (x < (edge += faults_.corrupt)) {
          flipDataBit(d);
        } else if (x < (edge += faults_.fragment)) {
          std::vector<std::uint8_t> stray = encodeAll({makeFloatPacket(packet_id::kCurrent, 5, 300.0f)});
          stray.pop_back();  // 9 bytes, no delimiter
          to.send(stray.data(), stray.size());
        } else {
          fault = false;
        }
        if (fault) ++faults_applied_;
      }
      for (int c = 0; c < copies; ++c) {
        if (!d.empty()) to.send(d.data(), d.size());
      }
    }
  }

  // One bit of a COBS data byte (never a code byte or a delimiter, never to 0x00).
  void flipDataBit(std::vector<std::uint8_t>& d) {
    std::vector<std::size_t> data_bytes;
    std::size_t next_code = 0;
    for (std::size_t i = 0; i < d.size(); ++i) {
      if (d[i] == 0) {
        next_code = i + 1;
      } else if (i == next_code) {
        next_code = i + d[i];
      } else {
        data_bytes.push_back(i);
      }
    }
    if (data_bytes.empty()) return;
    const std::size_t at = data_bytes[std::uniform_int_distribution<std::size_t>(0, data_bytes.size() - 1)(rng_)];
    for (int tries = 0; tries < 8; ++tries) {
      const auto bit = static_cast<std::uint8_t>(1u << std::uniform_int_distribution<int>(0, 7)(rng_));
      if ((d[at] ^ bit) != 0) {
        d[at] ^= bit;
        return;
      }
    }
  }

  void audit(const std::vector<std::uint8_t>& d) {
    for (const Packet& p : decodeAll(d.data(), static_cast<long>(d.size()))) {
      if (p.packet_id != packet_id::kCurrent && p.packet_id != packet_id::kPosition) continue;
      ++demands_;
      const double v = static_cast<double>(p.floatAt(0));
      if (!std::isfinite(v) || (p.packet_id == packet_id::kCurrent && std::abs(v) > max_mA_)) ++bad_demands_;
    }
  }

  UdpTransport front_, back_;
  Faults faults_;
  std::mutex mutex_;
  std::mt19937_64 rng_;
  double max_mA_;
  std::atomic<bool> stop_{false};
  std::atomic<long> faults_applied_{0}, bad_demands_{0}, demands_{0};
  std::thread up_, down_;
};

/// gateway_bpl.yaml pointed at `port`.
std::string gatewayConfigFor(int port) {
  std::ifstream in(sourceDir() + "/config/gateway/gateway_bpl.yaml");
  std::stringstream text;
  text << in.rdbuf();
  const std::string path = ::testing::TempDir() + "/lossy_gateway_" + std::to_string(port) + ".yaml";
  std::ofstream(path) << std::regex_replace(text.str(), std::regex("port: 6789"), "port: " + std::to_string(port));
  return path;
}

campaign::CampaignSettings shortCampaign() {
  campaign::CampaignSettings s = campaign::CampaignSettings::loadFile(sourceDir() + "/config/campaign/paper.yaml");
  s.learning.iterations = 2;
  s.learning.average_last = 1;
  s.learning.max_retries = 3;  // a trial fails only after four faulty attempts in a row
  return s;
}

// Runs the campaign against a fresh emulator, optionally through a proxy; a
// campaign still running after `limit` is a hang (the test ends the process).
campaign::CampaignReport runOnce(const Faults* faults, std::uint64_t seed, long* bad_demands, long* demands,
                                 long* faults_applied) {
  EmulatorProcess emulator(EmulatorTiming::Lockstep);
  std::unique_ptr<LossyProxy> proxy;
  int port = emulator.udpPort();
  if (faults != nullptr) {
    proxy = std::make_unique<LossyProxy>(port, *faults, seed, 4000.0);
    port = proxy->port();
  }
  auto executor = campaign::InProcessTrialExecutor::fromConfigFile(gatewayConfigFor(port));
  const campaign::CampaignSettings settings = shortCampaign();
  auto done = std::async(std::launch::async, [&] { return campaign::runCampaign(*executor, settings); });
  if (done.wait_for(std::chrono::seconds(150)) != std::future_status::ready) {
    ADD_FAILURE() << "campaign through the lossy link (seed " << seed << ") still running after 150 s: a hang";
    std::fflush(nullptr);
    std::_Exit(1);
  }
  campaign::CampaignReport r = done.get();
  if (proxy) {
    *bad_demands = proxy->badDemands();
    *demands = proxy->demands();
    *faults_applied = proxy->faults();
  }
  return r;
}

// The clean report, bit for bit.
void expectSameReport(const campaign::CampaignReport& r, const campaign::CampaignReport& clean, std::uint64_t seed) {
  ASSERT_EQ(r.learning.size(), clean.learning.size());
  for (std::size_t i = 0; i < clean.learning.size(); ++i) {
    EXPECT_EQ(r.learning[i].rms_mm, clean.learning[i].rms_mm) << "seed " << seed << " motion " << i;
  }
  EXPECT_EQ(r.plan.duration_s, clean.plan.duration_s) << seed;
  ASSERT_EQ(r.executions.size(), clean.executions.size());
  for (std::size_t i = 0; i < clean.executions.size(); ++i) {
    EXPECT_TRUE(r.executions[i].result.q == clean.executions[i].result.q) << "seed " << seed << " execution " << i;
  }
  EXPECT_GE(r.trials, clean.trials);
}

TEST(BplLossyLink, CampaignGivesTheCleanResultOrAReasonAndNeverANonFiniteDemand) {
  registerBplBackend();
  long unused = 0;
  const campaign::CampaignReport clean = runOnce(nullptr, 0, &unused, &unused, &unused);
  ASSERT_TRUE(clean.ok) << clean.failure;
  // 5e-5 of the datagrams each way: a few faults per campaign of about 50 000
  // datagrams, a fault fails about one trial attempt in five.
  const Faults faults{2e-5, 1e-5, 1e-5, 1e-5};
  int identical = 0;
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    long bad = 0, demands = 0, applied = 0;
    const auto t0 = std::chrono::steady_clock::now();
    const campaign::CampaignReport r = runOnce(&faults, seed, &bad, &demands, &applied);
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("seed %llu: %ld faults, %d trials (clean %d), ok %d, %.1f s%s%s\n",
                static_cast<unsigned long long>(seed), applied, r.trials, clean.trials, r.ok ? 1 : 0, wall,
                r.ok ? "" : ", failure: ", r.failure.c_str());
    EXPECT_GT(demands, 10000) << seed;
    EXPECT_EQ(bad, 0) << "non-finite or out-of-range demands sent, seed " << seed;
    if (!r.ok) {
      EXPECT_FALSE(r.failure.empty()) << "failed without a reason, seed " << seed;
      continue;
    }
    expectSameReport(r, clean, seed);
    identical += 1;
  }
  EXPECT_GE(identical, 1) << "no seed gave the clean result: the fault rate is too high for the retries";

  // Stray fragments alone (the 9-byte datagram without delimiter, here
  // about 50 in the campaign, both ways) cost nothing: dropped at their
  // datagram's end, the campaign completes with the clean report.
  Faults fragments;
  fragments.fragment = 1e-3;
  long bad = 0, demands = 0, applied = 0;
  const campaign::CampaignReport r = runOnce(&fragments, 4, &bad, &demands, &applied);
  std::printf("fragments: %ld, %d trials (clean %d), ok %d\n", applied, r.trials, clean.trials, r.ok ? 1 : 0);
  EXPECT_GT(applied, 10);
  EXPECT_EQ(bad, 0);
  ASSERT_TRUE(r.ok) << r.failure;
  expectSameReport(r, clean, 4);
}

}  // namespace
