// The synthesis service as a separate process over DDS: its answer to a
// synthesis request waits for the requester's answer reader to match (the
// topics are volatile and discovery is not symmetric in time, as for the
// gateway's trial results); without a signature the answer says so. Domain 107.

#include <gtest/gtest.h>

#include <csignal>
#include <cstdlib>
#include <string>
#include <thread>

#include "child_process.hpp"
#include "dds_test_support.hpp"
#include "undertow/dds_runtime/runtime.hpp"
#include "undertow/dds_runtime/topics.hpp"

namespace undertow::dds {
namespace {

using namespace std::chrono_literals;

const std::string kSynthesis = UNDERTOW_SYNTHESIS_EXE;

// The reader is created 300 ms after the request, which the service answers
// at once (no signature yet): without the wait the answer is written with no
// reader matched and never arrives.
TEST(SynthesisService, AnAnswerWaitsForTheRequestersReaderToMatch) {
  const int domain = 107;
  ::setenv("UNDERTOW_METRICS_PORT_BASE", "0", 1);  // an ephemeral metrics port
  test::ChildProcess synthesis(kSynthesis,
                               {"--config", test::sourceDir() + "/config/services/synthesis.yaml", "--domain",
                                std::to_string(domain)},
                               ::testing::TempDir() + "/synthesis_107.log");
  ASSERT_GT(synthesis.pid(), 0);
  Runtime client(test::clientOptions(domain));
  auto& requests = client.makeWriter<idl::SynthesisRequest>(topics::kSynthesisRequest, topics::kProfileTrial);
  ASSERT_TRUE(requests.waitForReaders(1, 20s)) << synthesis.output();
  idl::SynthesisRequest request;
  request.request_id(41);
  request.period_s(0.01);
  idl::TimeScale scale;
  scale.kind(idl::TIME_SCALE_UNIFORM);
  scale.r_coefficients({0.0, 0.5});
  request.time_scale(scale);
  ASSERT_TRUE(requests.write(request));
  std::this_thread::sleep_for(300ms);
  auto& answers = client.makeReader<idl::TorquePattern>(topics::kTorquePattern, topics::kProfileTrial);
  auto answer = answers.takeIf([](const idl::TorquePattern& p) { return p.request_id() == 41; }, 5s);
  ASSERT_TRUE(answer.has_value()) << synthesis.output();
  EXPECT_FALSE(answer->ok());
  EXPECT_NE(answer->reason().find("no signature yet"), std::string::npos) << answer->reason();
  synthesis.signal(SIGTERM);
  EXPECT_EQ(synthesis.wait(20s), 0) << synthesis.output();
  EXPECT_EQ(synthesis.output().find("synthesis answer published with no reader matched"), std::string::npos)
      << synthesis.output();
}

}  // namespace
}  // namespace undertow::dds
