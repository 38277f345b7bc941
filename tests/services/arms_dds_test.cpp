// Several named arms on one domain: two campaigns on two arms ("left",
// "right") at the same time, each with its own five services, see only their
// own arm's samples (dds::Runtime's arm filter, runtime.hpp): each gateway
// runs exactly its campaign's trials and each report is identical to a lone
// run's. Domains 100..101 (ids above 232 are not valid DDS domains here).

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <regex>
#include <string>

#include "launch_run.hpp"

namespace undertow::dds {
namespace {

using namespace std::chrono_literals;

/// The value of "trials": N at the report's top level.
int reportTrials(const std::string& json) {
  std::smatch m;
  if (!std::regex_search(json, m, std::regex("\\n  \"trials\": ([0-9]+)"))) return -1;
  return std::stoi(m[1]);
}

TEST(Arms, TwoCampaignsOnTwoArmsAtOnceAreEachIdenticalToALoneRun) {
  test::LaunchRun lone("arms_lone", 100, 4);
  ASSERT_EQ(lone.wait(180s), 0) << test::tail(lone.log());

  // Both launchers on domain 101, started together: their services discover
  // each other, every sample crosses both.
  test::LaunchRun left("arms_left", 101, 4, true, "", "", "left");
  test::LaunchRun right("arms_right", 101, 4, true, "", "", "right");
  ASSERT_EQ(left.wait(240s), 0) << test::tail(left.log());
  ASSERT_EQ(right.wait(240s), 0) << test::tail(right.log());

  const std::string a = lone.report();
  for (const auto* run : {&left, &right}) {
    const std::string b = run->report();
    for (const char* key : {"T_opt_s", "pattern_digest", "tracking_rms_mm", "signature_condition_number", "peak_current_ratio"}) {
      EXPECT_FALSE(test::jsonLine(a, key).empty()) << key;
      EXPECT_EQ(test::jsonLine(a, key), test::jsonLine(b, key)) << run->work << " " << key;
    }
    // Each gateway ran its own campaign's trials, not one more.
    const int trials = reportTrials(b);
    EXPECT_GT(trials, 0) << b;
    EXPECT_EQ(static_cast<int>(test::count(run->log(), "service=gateway level=info msg=\"trial started\"")), trials)
        << test::tail(run->log());
    EXPECT_NE(run->log().find("msg=\"arm claimed\""), std::string::npos) << test::tail(run->log());
  }
  // The two campaigns overlapped (else the test proves nothing): each one's
  // first trial started before the other's last trial ended (log timestamps, ISO: ordered as text).
  auto stamp = [](const std::string& log, const std::string& msg, bool last) {
    const std::regex re("ts=([^ ]+) service=gateway level=info msg=\"" + msg + "\"");
    std::string found;
    for (auto it = std::sregex_iterator(log.begin(), log.end(), re); it != std::sregex_iterator(); ++it) {
      found = (*it)[1];
      if (!last) break;
    }
    return found;
  };
  const std::string l0 = stamp(left.log(), "trial started", false), l1 = stamp(left.log(), "trial done", true);
  const std::string r0 = stamp(right.log(), "trial started", false), r1 = stamp(right.log(), "trial done", true);
  ASSERT_FALSE(l0.empty() || l1.empty() || r0.empty() || r1.empty());
  EXPECT_LT(l0, r1);
  EXPECT_LT(r0, l1);
  std::printf("[ figure ] left trials %s .. %s, right trials %s .. %s\n", l0.c_str(), l1.c_str(), r0.c_str(), r1.c_str());
  std::printf("[ figure ] left trials %d, right trials %d, lone %d\n", reportTrials(left.report()),
              reportTrials(right.report()), reportTrials(a));
}

}  // namespace
}  // namespace undertow::dds
