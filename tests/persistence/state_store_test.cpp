// StateStore: atomic durable writes, detection of every truncation and every
// single-bit flip, crash between temp write and rename, concurrent access.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <thread>

#include "../support/test_support.hpp"
#include "undertow/persistence/crc32.hpp"
#include "undertow/persistence/state_store.hpp"

namespace up = undertow::persistence;
namespace fs = std::filesystem;

namespace {

struct TempDir : undertow::test::TempDir {
  TempDir() : undertow::test::TempDir("undertow-persist") {}
};

up::Bytes fileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return up::Bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

void putFile(const std::string& path, const up::Bytes& bytes, std::size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(size));
}

up::Bytes pseudoRandom(std::size_t n, unsigned seed) {
  std::mt19937 gen(seed);
  up::Bytes b(n);
  for (auto& x : b) x = static_cast<std::uint8_t>(gen() & 0xFFu);
  return b;
}

}  // namespace

TEST(Crc32, MatchesTheStandardCheckValue) {
  const std::string check = "123456789";
  EXPECT_EQ(up::crc32(check.data(), check.size()), 0xCBF43926u);
  EXPECT_EQ(up::crc32(nullptr, 0), 0u);
  // Running CRC over two halves equals the CRC of the whole.
  EXPECT_EQ(up::crc32(check.data() + 4, 5, up::crc32(check.data(), 4)), 0xCBF43926u);
}

TEST(StateStore, WriteReadListRemove) {
  TempDir dir;
  up::StateStore store(dir.path() + "/nested/state");
  EXPECT_TRUE(fs::is_directory(dir.path() + "/nested/state"));
  EXPECT_TRUE(store.list().empty());
  const up::Bytes a = pseudoRandom(1000, 1), b = pseudoRandom(3, 2), empty;
  store.write("trial-r1-0001", a);
  store.write("signature", b);
  store.write("empty.record", empty);
  EXPECT_EQ(store.readOrThrow("trial-r1-0001"), a);
  EXPECT_EQ(store.readOrThrow("signature"), b);
  EXPECT_EQ(store.readOrThrow("empty.record"), empty);
  EXPECT_EQ(store.list(), (std::vector<std::string>{"empty.record", "signature", "trial-r1-0001"}));
  // File layout: header + payload, nothing else.
  EXPECT_EQ(fs::file_size(store.pathOf("trial-r1-0001")), up::kHeaderBytes + a.size());
  // Replacing a record.
  store.write("signature", a);
  EXPECT_EQ(store.readOrThrow("signature"), a);
  EXPECT_TRUE(store.remove("signature"));
  EXPECT_FALSE(store.remove("signature"));
  const up::ReadResult missing = store.read("signature");
  EXPECT_EQ(missing.status, up::ReadStatus::Missing);
  EXPECT_NE(missing.message.find(store.pathOf("signature")), std::string::npos) << missing.message;
  EXPECT_THROW(store.readOrThrow("signature"), up::StateError);
  EXPECT_TRUE(store.leftoverTempFiles().empty());
}

TEST(StateStore, RefusesBadKeys) {
  TempDir dir;
  up::StateStore store(dir.path());
  for (const std::string& key : std::vector<std::string>{"", ".hidden", "a/b", "../escape", "sp ace", std::string(201, 'k')}) {
    EXPECT_THROW(store.write(key, {1, 2}), up::StateError) << key;
    EXPECT_THROW(store.read(key), up::StateError) << key;
  }
  EXPECT_TRUE(store.list().empty());
}

TEST(StateStore, RefusesAFileAsDirectory) {
  TempDir dir;
  putFile(dir.path() + "/plain", {1}, 1);
  EXPECT_THROW(up::StateStore(dir.path() + "/plain"), up::StateError);
}

TEST(StateStore, DetectsTruncationAtEveryByteOffset) {
  TempDir dir;
  up::StateStore store(dir.path());
  const up::Bytes payload = pseudoRandom(300, 7);
  store.write("rec", payload);
  const std::string path = store.pathOf("rec");
  const up::Bytes good = fileBytes(path);
  ASSERT_EQ(good.size(), up::kHeaderBytes + payload.size());
  for (std::size_t n = 0; n < good.size(); ++n) {
    putFile(path, good, n);
    const up::ReadResult r = store.read("rec");
    ASSERT_FALSE(r.ok()) << "truncated to " << n << " bytes was accepted";
    EXPECT_TRUE(r.payload.empty());
    EXPECT_EQ(r.status, up::ReadStatus::Truncated) << n << ": " << r.message;
    EXPECT_NE(r.message.find(path), std::string::npos) << r.message;
    EXPECT_NE(r.message.find("truncated"), std::string::npos) << r.message;
  }
  // Extra bytes are reported too.
  up::Bytes longer = good;
  longer.push_back(0);
  putFile(path, longer, longer.size());
  EXPECT_EQ(store.read("rec").status, up::ReadStatus::TrailingData);
  putFile(path, good, good.size());
  EXPECT_EQ(store.readOrThrow("rec"), payload);
}

TEST(StateStore, DetectsEverySingleBitFlip) {
  TempDir dir;
  up::StateStore store(dir.path());
  const up::Bytes payload = pseudoRandom(200, 11);
  store.write("rec", payload);
  const std::string path = store.pathOf("rec");
  const up::Bytes good = fileBytes(path);
  int header_hits = 0, payload_hits = 0;
  for (std::size_t byte = 0; byte < good.size(); ++byte) {
    for (int bit = 0; bit < 8; ++bit) {
      up::Bytes bad = good;
      bad[byte] = static_cast<std::uint8_t>(bad[byte] ^ (1u << bit));
      putFile(path, bad, bad.size());
      const up::ReadResult r = store.read("rec");
      ASSERT_FALSE(r.ok()) << "bit " << bit << " of byte " << byte << " flipped was accepted";
      EXPECT_TRUE(r.payload.empty());
      EXPECT_NE(r.message.find(path), std::string::npos) << r.message;
      if (byte < up::kHeaderBytes) {
        EXPECT_TRUE(r.status == up::ReadStatus::BadMagic || r.status == up::ReadStatus::BadHeader ||
                    (byte >= 24 && byte < 28 && r.status == up::ReadStatus::BadChecksum))
            << byte << ": " << r.message;
        ++header_hits;
      } else {
        EXPECT_EQ(r.status, up::ReadStatus::BadChecksum) << byte << ": " << r.message;
        ++payload_hits;
      }
    }
  }
  EXPECT_EQ(header_hits, 8 * static_cast<int>(up::kHeaderBytes));
  EXPECT_EQ(payload_hits, 8 * static_cast<int>(payload.size()));
}

TEST(StateStore, VerifyAllReportsEveryDamagedFileAtStartUp) {
  TempDir dir;
  up::StateStore store(dir.path());
  store.write("good", pseudoRandom(64, 1));
  store.write("cut", pseudoRandom(64, 2));
  store.write("flipped", pseudoRandom(64, 3));
  const up::Bytes cut = fileBytes(store.pathOf("cut"));
  putFile(store.pathOf("cut"), cut, cut.size() - 1);
  up::Bytes flipped = fileBytes(store.pathOf("flipped"));
  flipped[40] ^= 0x10;
  putFile(store.pathOf("flipped"), flipped, flipped.size());
  const auto damaged = store.verifyAll();
  ASSERT_EQ(damaged.size(), 2u);
  EXPECT_EQ(damaged[0].key, "cut");
  EXPECT_EQ(damaged[0].status, up::ReadStatus::Truncated);
  EXPECT_NE(damaged[0].message.find(store.pathOf("cut")), std::string::npos) << damaged[0].message;
  EXPECT_EQ(damaged[1].key, "flipped");
  EXPECT_EQ(damaged[1].status, up::ReadStatus::BadChecksum);
  EXPECT_TRUE(store.read("good").ok());
}

TEST(StateStore, ReportsAForeignFile) {
  TempDir dir;
  up::StateStore store(dir.path());
  const std::string text = "this is not a state file at all, but long enough";
  putFile(store.pathOf("foreign"), up::Bytes(text.begin(), text.end()), text.size());
  const up::ReadResult r = store.read("foreign");
  EXPECT_EQ(r.status, up::ReadStatus::BadMagic) << r.message;
}

TEST(StateStore, CrashBeforeRenameLeavesThePreviousVersion) {
  TempDir dir;
  up::StateStore store(dir.path());
  const up::Bytes v1 = pseudoRandom(500, 21), v2 = pseudoRandom(800, 22);
  store.write("progress-r2", v1);
  // A writer killed after writing (part of) its temporary file, before rename:
  // the file it leaves has the name write() uses.
  const up::Bytes v2_file = up::StateStore::encodeFile(v2);
  const std::string tmp = dir.path() + "/.progress-r2.utstate.tmp.99999.0";
  putFile(tmp, v2_file, v2_file.size() / 2);
  EXPECT_EQ(store.readOrThrow("progress-r2"), v1);
  EXPECT_EQ(store.list(), std::vector<std::string>{"progress-r2"});
  EXPECT_EQ(store.leftoverTempFiles(), std::vector<std::string>{tmp});
  // Even a complete temporary file is not the record until renamed.
  putFile(tmp, v2_file, v2_file.size());
  EXPECT_EQ(store.readOrThrow("progress-r2"), v1);
  // A restarted writer proceeds normally and start-up cleanup removes the debris.
  store.write("progress-r2", v2);
  EXPECT_EQ(store.readOrThrow("progress-r2"), v2);
  EXPECT_EQ(store.removeLeftoverTempFiles(), 1);
  EXPECT_TRUE(store.leftoverTempFiles().empty());
  EXPECT_EQ(store.readOrThrow("progress-r2"), v2);
}

TEST(StateStore, ConcurrentWritersAndReadersSeeOnlyCompleteVersions) {
  TempDir dir;
  up::StateStore store(dir.path());
  // Version v: (v % 97 + 1) * 64 bytes, every byte == v & 0xFF, first 4 bytes v.
  auto version = [](std::uint32_t v) {
    up::Bytes b((v % 97 + 1) * 64, static_cast<std::uint8_t>(v & 0xFFu));
    for (int i = 0; i < 4; ++i) b[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(v >> (8 * i));
    return b;
  };
  constexpr std::uint32_t kVersions = 300;
  std::atomic<bool> done{false};
  std::atomic<int> bad{0}, seen{0};
  std::string first_bad;
  std::thread writer([&] {
    for (std::uint32_t v = 1; v <= kVersions; ++v) store.write("shared", version(v));
    done = true;
  });
  // A second writer on another key from another thread at the same time.
  std::thread other([&] {
    for (std::uint32_t v = 1; v <= kVersions; ++v) store.write("other", version(v));
  });
  auto reader = [&] {
    std::uint32_t last = 0;
    while (!done) {
      const up::ReadResult r = store.read("shared");
      if (r.status == up::ReadStatus::Missing) continue;
      if (!r.ok() || r.payload.size() < 4) {
        if (bad++ == 0) first_bad = r.message;
        continue;
      }
      std::uint32_t v = 0;
      for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(r.payload[static_cast<std::size_t>(i)]) << (8 * i);
      if (r.payload != version(v) || v < last) ++bad;
      last = v;
      ++seen;
    }
  };
  std::thread reader1(reader), reader2(reader);
  writer.join();
  other.join();
  reader1.join();
  reader2.join();
  EXPECT_EQ(bad.load(), 0) << first_bad;
  EXPECT_GT(seen.load(), 0);
  EXPECT_EQ(store.readOrThrow("shared"), version(kVersions));
  EXPECT_EQ(store.readOrThrow("other"), version(kVersions));
  EXPECT_TRUE(store.leftoverTempFiles().empty());
}

TEST(StateStore, KillNineDuringWritesLeavesACompleteVersion) {
  TempDir dir;
  up::StateStore store(dir.path());
  // Version v: (v % 13 + 1) * 4096 bytes of (v & 0xFF), first 4 bytes v.
  auto version = [](std::uint32_t v) {
    up::Bytes b((v % 13 + 1) * 4096, static_cast<std::uint8_t>(v & 0xFFu));
    for (int i = 0; i < 4; ++i) b[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(v >> (8 * i));
    return b;
  };
  store.write("campaign", version(0));
  std::mt19937 gen(5);
  std::uniform_int_distribution<int> delay_us(200, 30000);
  std::uint32_t last = 0;
  int with_debris = 0;
  for (int round = 0; round < 20; ++round) {
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      for (std::uint32_t v = last + 1;; ++v) store.write("campaign", version(v));
    }
    ::usleep(static_cast<useconds_t>(delay_us(gen)));
    ::kill(child, SIGKILL);
    int status = 0;
    ::waitpid(child, &status, 0);
    ASSERT_TRUE(WIFSIGNALED(status));
    const up::ReadResult r = store.read("campaign");
    ASSERT_TRUE(r.ok()) << "round " << round << ": " << r.message;
    std::uint32_t v = 0;
    for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(r.payload[static_cast<std::size_t>(i)]) << (8 * i);
    EXPECT_EQ(r.payload, version(v)) << "round " << round;
    EXPECT_GE(v, last) << "round " << round << ": an older version came back";
    last = v;
    with_debris += static_cast<int>(store.leftoverTempFiles().size());
    store.removeLeftoverTempFiles();
  }
  EXPECT_GT(last, 0u) << "the child never completed a write";
  std::printf("kill -9 rounds: 20, last version %u, rounds leaving a temp file %d\n", last, with_debris);
}
