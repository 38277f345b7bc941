// The DDS runtime: large samples, validation counters, strict QoS profiles,
// transient-local late joiners. Domains 110..129 (each test its own).

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

#include "dds_test_support.hpp"
#include "undertow/dds_runtime/runtime.hpp"
#include "undertow/dds_runtime/topics.hpp"

namespace undertow::dds {
namespace {

using namespace std::chrono_literals;

RuntimeOptions opts(const std::string& name, int domain, const std::string& qos = test::qosFile()) {
  RuntimeOptions o;
  o.service = name;
  o.domain_id = domain;
  o.qos_file = qos;
  return o;
}

idl::Matrix matrix(uint32_t rows, uint32_t cols, double seed) {
  idl::Matrix m;
  m.rows(rows);
  m.cols(cols);
  m.data().resize(static_cast<std::size_t>(rows) * cols);
  for (std::size_t i = 0; i < m.data().size(); ++i) m.data()[i] = std::sin(seed + 0.001 * static_cast<double>(i));
  return m;
}

// The validator the services use for matrices: consistent sizes, finite values.
std::string checkResult(const idl::TrialResult& r) {
  for (const idl::Matrix* m : {&r.q_rad(), &r.qd_rad_s(), &r.u_A()}) {
    if (static_cast<std::size_t>(m->rows()) * m->cols() != m->data().size()) return "size mismatch";
    for (double v : m->data()) {
      if (!std::isfinite(v)) return "non-finite";
    }
  }
  return {};
}

TEST(DdsRuntime, LargestTrialResultRoundTripsIntact) {
  // 5.4 s at 1 kHz, 3 joints: 5401 samples, three matrices = 389 KB of doubles.
  Runtime a(opts("a", 110)), b(opts("b", 110));
  auto& writer = a.makeWriter<idl::TrialResult>(topics::kTrialResult, topics::kProfileTrial);
  auto& reader = b.makeReader<idl::TrialResult>(topics::kTrialResult, topics::kProfileTrial, checkResult);
  ASSERT_TRUE(writer.waitForReaders(1, 10s));
  idl::TrialResult r;
  r.trial_id(42);
  r.q_rad(matrix(3, 5401, 0.1));
  r.qd_rad_s(matrix(3, 5401, 0.2));
  r.u_A(matrix(3, 5401, 0.3));
  r.saturation_counts({1, 2, 3});
  ASSERT_TRUE(writer.write(r));
  auto got = reader.take(10s);
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->trial_id(), 42u);
  EXPECT_EQ(got->u_A().cols(), 5401u);
  EXPECT_EQ(got->q_rad().data(), r.q_rad().data());
  EXPECT_EQ(got->u_A().data(), r.u_A().data());
  EXPECT_EQ(got->saturation_counts(), r.saturation_counts());
  EXPECT_EQ(writer.counters().sent, 1u);
  EXPECT_EQ(reader.counters().received, 1u);
  EXPECT_EQ(reader.counters().rejected, 0u);
}

TEST(DdsRuntime, SampleOfWrongSizeIsCountedAndDropped) {
  Runtime a(opts("a", 111)), b(opts("b", 111));
  auto& writer = a.makeWriter<idl::TrialResult>(topics::kTrialResult, topics::kProfileTrial);
  auto& reader = b.makeReader<idl::TrialResult>(topics::kTrialResult, topics::kProfileTrial, checkResult);
  std::string last_reason;
  reader.onRejected([&](const std::string& why) { last_reason = why; });
  ASSERT_TRUE(writer.waitForReaders(1, 10s));
  idl::TrialResult bad;
  bad.trial_id(1);
  bad.q_rad(matrix(3, 100, 0.0));
  bad.q_rad().data().pop_back();  // 299 values for 3 x 100
  idl::TrialResult nan = bad;
  nan.trial_id(2);
  nan.q_rad(matrix(3, 100, 0.0));
  nan.q_rad().data()[17] = std::nan("");
  idl::TrialResult good;
  good.trial_id(3);
  good.q_rad(matrix(3, 100, 0.0));
  ASSERT_TRUE(writer.write(bad));
  ASSERT_TRUE(writer.write(nan));
  ASSERT_TRUE(writer.write(good));
  auto got = reader.take(10s);
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->trial_id(), 3u);  // the two bad ones never reached the queue
  EXPECT_EQ(reader.counters().rejected, 2u);
  EXPECT_EQ(reader.counters().received, 1u);
  EXPECT_FALSE(reader.take(200ms).has_value());
  EXPECT_EQ(last_reason, "non-finite");

  // The same validator on the writer side refuses before sending.
  auto& checked = a.makeWriter<idl::TrialResult>(topics::kTrialResult, topics::kProfileTrial, checkResult);
  std::string why;
  EXPECT_FALSE(checked.write(bad, &why));
  EXPECT_NE(why.find("size mismatch"), std::string::npos);
  EXPECT_EQ(checked.counters().rejected, 1u);
  EXPECT_EQ(checked.counters().sent, 0u);
  auto snap = a.counterSnapshot();
  ASSERT_EQ(snap.size(), 2u);
  EXPECT_EQ(snap[0].topic, topics::kTrialResult);
  EXPECT_EQ(snap[0].sent, 3u);
  EXPECT_EQ(snap[1].rejected, 1u);
}

// Several arms on one domain: a reader of arm "left" drops arm "right"'s
// samples before its validator and queue and counts them as other_arm (the
// metric undertow_dds_samples_other_arm_total); a sample without an arm
// and its own arm's are read.
TEST(DdsRuntime, AnotherArmsSampleIsCountedAsOtherArmAndNeverRead) {
  RuntimeOptions left = opts("left", 119);
  left.arm = "left";
  Runtime a(opts("writer", 119)), b(left);
  auto& writer = a.makeWriter<idl::TrialResult>(topics::kTrialResult, topics::kProfileTrial);
  auto& reader = b.makeReader<idl::TrialResult>(topics::kTrialResult, topics::kProfileTrial, checkResult);
  ASSERT_TRUE(writer.waitForReaders(1, 10s));
  for (unsigned long long id = 1; id <= 3; ++id) {
    idl::TrialResult r;
    r.trial_id(id);
    r.arm("right");
    ASSERT_TRUE(writer.write(r));
  }
  idl::TrialResult own;
  own.trial_id(4);
  own.arm("left");
  ASSERT_TRUE(writer.write(own));
  idl::TrialResult any;
  any.trial_id(5);
  ASSERT_TRUE(writer.write(any));
  auto first = reader.take(10s);
  ASSERT_TRUE(first.has_value());
  EXPECT_EQ(first->trial_id(), 4u);
  auto second = reader.take(10s);
  ASSERT_TRUE(second.has_value());
  EXPECT_EQ(second->trial_id(), 5u);
  EXPECT_FALSE(reader.take(200ms).has_value());
  EXPECT_EQ(reader.counters().other_arm, 3u);
  EXPECT_EQ(reader.counters().received, 2u);
  EXPECT_EQ(reader.counters().rejected, 0u);
  const auto snap = b.counterSnapshot();
  ASSERT_EQ(snap.size(), 1u);
  EXPECT_EQ(snap[0].other_arm, 3u);
}

TEST(DdsRuntime, LateJoiningReaderGetsLatchedSignatureAndPlan) {
  Runtime a(opts("publisher", 112));
  auto& sig_writer = a.makeWriter<idl::DynamicsSignature>(topics::kSignature, topics::kProfileLatched);
  auto& plan_writer = a.makeWriter<idl::Plan>(topics::kPlan, topics::kProfileLatched);
  idl::DynamicsSignature s;
  s.path_id("paper");
  s.f1_A(matrix(3, 721, 1.0));
  s.condition_number(7.0);
  ASSERT_TRUE(sig_writer.write(s));
  s.condition_number(8.0);  // the latest one is what a late joiner gets
  ASSERT_TRUE(sig_writer.write(s));
  idl::Plan p;
  p.request_id(5);
  p.t_opt_s(1.28);
  p.lambda_opt(std::vector<double>(721, 0.7));
  ASSERT_TRUE(plan_writer.write(p));

  std::this_thread::sleep_for(100ms);
  Runtime late(opts("late", 112));  // created after the samples were written
  auto& sig_reader = late.makeReader<idl::DynamicsSignature>(topics::kSignature, topics::kProfileLatched);
  auto& plan_reader = late.makeReader<idl::Plan>(topics::kPlan, topics::kProfileLatched);
  auto sig = sig_reader.take(10s);
  ASSERT_TRUE(sig.has_value());
  EXPECT_EQ(sig->condition_number(), 8.0);
  EXPECT_EQ(sig->f1_A().data(), s.f1_A().data());
  EXPECT_FALSE(sig_reader.take(300ms).has_value());  // keep last 1: only the latest
  auto plan = plan_reader.take(10s);
  ASSERT_TRUE(plan.has_value());
  EXPECT_EQ(plan->t_opt_s(), 1.28);
  EXPECT_EQ(plan->lambda_opt().size(), 721u);
}

// Local addresses (hex "AABBCCDD:PORT" as in /proc/net/udp*) of this
// process's UDP sockets.
std::vector<std::string> ownUdpAddresses() {
  std::set<std::string> inodes;
  for (const auto& e : std::filesystem::directory_iterator("/proc/self/fd")) {
    std::error_code ec;
    const std::string target = std::filesystem::read_symlink(e.path(), ec).string();
    if (target.rfind("socket:[", 0) == 0) inodes.insert(target.substr(8, target.size() - 9));
  }
  std::vector<std::string> out;
  for (const char* table : {"/proc/net/udp", "/proc/net/udp6"}) {
    std::ifstream in(table);
    std::string line;
    std::getline(in, line);  // header
    while (std::getline(in, line)) {
      std::istringstream fields(line);
      std::string sl, local, remote, st, queues, tr, retr, uid, timeout, inode;
      fields >> sl >> local >> remote >> st >> queues >> tr >> retr >> uid >> timeout >> inode;
      if (inodes.count(inode)) out.push_back(local);
    }
  }
  return out;
}

TEST(DdsRuntime, LocalhostParticipantBindsOnlyLoopback) {
  Runtime a(opts("a", 118)), b(opts("b", 118));
  auto& w = a.makeWriter<idl::Plan>(topics::kPlan, topics::kProfileLatched);
  b.makeReader<idl::Plan>(topics::kPlan, topics::kProfileLatched);
  ASSERT_TRUE(w.waitForReaders(1, 10s));  // discovery worked over loopback
  const auto addresses = ownUdpAddresses();
  ASSERT_FALSE(addresses.empty());
  for (const auto& local : addresses) {
    // 127.0.0.1 is "0100007F" in /proc/net/udp (little-endian); no 0.0.0.0, no IPv6.
    EXPECT_EQ(local.substr(0, 9), "0100007F:") << "UDP socket bound to " << local;
  }
}

TEST(DdsRuntime, MissingQosFileIsAnErrorNamingTheFile) {
  try {
    Runtime r(opts("x", 113, "/nonexistent/undertow_qos.xml"));
    FAIL() << "no error";
  } catch (const QosError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/undertow_qos.xml"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("not found"), std::string::npos) << e.what();
  }
}

TEST(DdsRuntime, UnparsableQosFileIsAnErrorWithLine) {
  const std::string path = ::testing::TempDir() + "/broken_qos.xml";
  std::ofstream(path) << "<dds>\n  <profiles>\n    <data_writer profile_name=\"x\">\n  </profiles>\n</dds>\n";
  try {
    Runtime r(opts("x", 114, path));
    FAIL() << "no error";
  } catch (const QosError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find("XML parse error at line"), std::string::npos) << what;
  }
}

TEST(DdsRuntime, QosFileFastDdsRejectsIsAnError) {
  // Well-formed XML, but not a Fast DDS profile document.
  const std::string path = ::testing::TempDir() + "/foreign_qos.xml";
  std::ofstream(path) << "<dds><profiles><data_writer profile_name=\"w\"><qos><reliability><kind>MAYBE</kind>"
                         "</reliability></qos></data_writer></profiles></dds>\n";
  try {
    Runtime r(opts("x", 115, path));
    FAIL() << "no error";
  } catch (const QosError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}

TEST(DdsRuntime, UnknownProfileIsAnErrorNamingFileAndProfile) {
  Runtime r(opts("x", 116));
  try {
    r.makeWriter<idl::Plan>(topics::kPlan, "no_such_class");
    FAIL() << "no error";
  } catch (const QosError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("no_such_class_writer"), std::string::npos) << what;
    EXPECT_NE(what.find("undertow_qos.xml"), std::string::npos) << what;
  }
  EXPECT_THROW(r.makeReader<idl::Plan>(topics::kPlan, "no_such_class"), QosError);
}

TEST(DdsRuntime, ShutdownLeavesNoSharedMemoryOfItsOwn) {
  std::set<std::string> ours;
  {
    Runtime a(opts("a", 117)), b(opts("b", 117));
    auto& w = a.makeWriter<idl::TrialResult>(topics::kTrialResult, topics::kProfileTrial);
    auto& rd = b.makeReader<idl::TrialResult>(topics::kTrialResult, topics::kProfileTrial);
    ASSERT_TRUE(w.waitForReaders(1, 10s));
    idl::TrialResult r;
    r.u_A(matrix(3, 2000, 0.0));
    ASSERT_TRUE(w.write(r));
    ASSERT_TRUE(rd.take(10s).has_value());
    ours = test::mappedShm();  // segments and port files this process uses
    EXPECT_FALSE(ours.empty());
  }
  const auto leaked = test::stillThere(ours);
  EXPECT_TRUE(leaked.empty()) << "left in /dev/shm: " << (leaked.empty() ? "" : leaked.front());
}

TEST(DdsRuntime, WithoutSharedMemoryTheLargestSampleGoesOverLoopbackUdp) {
  RuntimeOptions oa = opts("a", 121), ob = opts("b", 121);
  oa.shared_memory = ob.shared_memory = false;
  Runtime a(oa), b(ob);
  auto& writer = a.makeWriter<idl::TrialResult>(topics::kTrialResult, topics::kProfileTrial);
  auto& reader = b.makeReader<idl::TrialResult>(topics::kTrialResult, topics::kProfileTrial, checkResult);
  ASSERT_TRUE(writer.waitForReaders(1, 10s));
  idl::TrialResult r;
  r.trial_id(43);
  r.u_A(matrix(3, 5401, 0.3));
  ASSERT_TRUE(writer.write(r));
  auto got = reader.take(10s);
  ASSERT_TRUE(got.has_value());
  EXPECT_EQ(got->u_A().data(), r.u_A().data());
  EXPECT_TRUE(test::mappedShm().empty()) << "a participant without shared memory mapped " << *test::mappedShm().begin();
}

}  // namespace
}  // namespace undertow::dds
