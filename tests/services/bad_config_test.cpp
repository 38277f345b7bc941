// Broken configuration is refused before anything starts, by every service
// binary and the launcher: exit code 2 and a message naming file and key.
// Cases: an unknown top-level key (`metricz:`) in each service's file,
// learning_service.trial_timeout_ms <= 0, gateway.mujoco.seed not a number
// (the core file behind the gateway service), launcher stop_timeout_s < 0 and
// `--only` naming no service of the profile, a planner current limit of 0 in
// the campaign every topside service reads, a profile's metrics_bind_address
// that is not IPv4, the shipped tether template (deploy/tether/tether.xml)
// given as the participant file before its addresses are filled in. No case
// gets as far as DDS.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "child_process.hpp"

namespace {

using namespace std::chrono_literals;
using undertow::dds::test::ChildProcess;

const std::string kSrc = UNDERTOW_TEST_SOURCE_DIR;
const std::string kBin = UNDERTOW_SERVICES_BIN_DIR;

std::string readText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// `text` with every "../" made absolute against `dir` (a file of the tree copied elsewhere).
std::string absolutise(std::string text, const std::string& dir) {
  for (std::size_t at = text.find("../"); at != std::string::npos; at = text.find("../", at + dir.size() + 4)) {
    text.replace(at, 3, dir + "/../");
  }
  return text;
}

std::string writeTemp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "/badcfg_" + name;
  std::ofstream(path) << text;
  return path;
}

// Runs `exe args`, expects exit code 2 and every `needles` entry in the output.
void expectRefused(const std::string& exe, const std::vector<std::string>& args, const std::string& log,
                   const std::vector<std::string>& needles) {
  ChildProcess p(exe, args, ::testing::TempDir() + "/badcfg_" + log + ".log");
  EXPECT_EQ(p.wait(30s), 2) << exe;
  const std::string out = p.output();
  for (const std::string& n : needles) EXPECT_NE(out.find(n), std::string::npos) << "'" << n << "' not in: " << out;
}

TEST(BadConfig, AnUnknownTopLevelKeyIsRefusedByEveryService) {
  for (const char* s : {"gateway", "learning", "planner", "synthesis", "supervisor"}) {
    const std::string dir = kSrc + "/config/services";
    const std::string path =
        writeTemp(std::string(s) + "_metricz.yaml", absolutise(readText(dir + "/" + s + ".yaml"), dir) + "metricz: {}\n");
    expectRefused(kBin + "/" + s + "/undertow_" + s, {"--config", path}, s, {path, "metricz", "no such key"});
  }
}

TEST(BadConfig, ANonPositiveTrialTimeoutIsRefused) {
  const std::string dir = kSrc + "/config/services";
  std::string text = absolutise(readText(dir + "/learning.yaml"), dir);
  const std::size_t at = text.find("trial_timeout_ms: 30000");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 23, "trial_timeout_ms: -5");
  const std::string path = writeTemp("learning_timeout.yaml", text);
  expectRefused(kBin + "/learning/undertow_learning", {"--config", path}, "timeout",
                {path, "learning_service.trial_timeout_ms"});
}

TEST(BadConfig, ASeedThatIsNotANumberExitsWithTwoLikeEveryConfigError) {
  const std::string gdir = kSrc + "/config/gateway";
  std::string core = absolutise(readText(gdir + "/gateway.yaml"), gdir);
  const std::size_t at = core.find("seed:");
  ASSERT_NE(at, std::string::npos);
  core.replace(at, core.find('\n', at) - at, "seed: one");
  const std::string core_path = writeTemp("gateway_core_seed.yaml", core);
  const std::string sdir = kSrc + "/config/services";
  std::string svc = absolutise(readText(sdir + "/gateway.yaml"), sdir);
  const std::size_t c = svc.find("core_config:");
  ASSERT_NE(c, std::string::npos);
  svc.replace(c, svc.find('\n', c) - c, "core_config: " + core_path);
  const std::string path = writeTemp("gateway_seed.yaml", svc);
  expectRefused(kBin + "/gateway/undertow_gateway", {"--config", path}, "seed", {core_path, "gateway.mujoco.seed"});
}

TEST(BadConfig, TheLauncherRefusesANegativeStopTimeoutAndAnUnknownOnlyName) {
  const std::string ddir = kSrc + "/deploy";
  const std::string profile = absolutise(readText(ddir + "/local.yaml"), ddir);
  std::string bad = profile;
  const std::size_t at = bad.find("stop_timeout_s: 5");
  ASSERT_NE(at, std::string::npos);
  bad.replace(at, 17, "stop_timeout_s: -1");
  const std::string negative = writeTemp("profile_stop.yaml", bad);
  expectRefused(kBin + "/launcher/undertow_launch", {"--profile", negative, "--bin-dir", kBin}, "stop",
                {negative, "stop_timeout_s"});
  const std::string ok = writeTemp("profile_ok.yaml", profile);
  expectRefused(kBin + "/launcher/undertow_launch", {"--profile", ok, "--bin-dir", kBin, "--only", "gateway,nosuch"},
                "only", {ok, "nosuch"});
}

TEST(BadConfig, TheLauncherRefusesAMetricsBindAddressThatIsNotIPv4) {
  const std::string ddir = kSrc + "/deploy";
  std::string text = absolutise(readText(ddir + "/vehicle.yaml"), ddir);
  const std::string key = "metrics_bind_address: 0.0.0.0";
  const std::size_t at = text.find(key);
  ASSERT_NE(at, std::string::npos) << "vehicle.yaml has no metrics_bind_address";
  text.replace(at, key.size(), "metrics_bind_address: vehicle.local");
  const std::string path = writeTemp("profile_bind.yaml", text);
  expectRefused(kBin + "/launcher/undertow_launch", {"--profile", path, "--bin-dir", kBin}, "bind",
                {path, "metrics_bind_address", "IPv4"});
  const std::string ok = writeTemp("profile_bind_ok.yaml", absolutise(readText(ddir + "/local.yaml"), ddir));
  expectRefused(kBin + "/launcher/undertow_launch", {"--profile", ok, "--bin-dir", kBin, "--metrics-bind-address", "10.1.2"},
                "bind_flag", {"--metrics-bind-address", "10.1.2"});
}

TEST(BadConfig, TheTetherTemplateIsRefusedUntilItsAddressesAreFilledIn) {
  const std::string tether = kSrc + "/deploy/tether/tether.xml";
  ::setenv("UNDERTOW_DDS_PARTICIPANT_FILE", tether.c_str(), 1);
  ::setenv("UNDERTOW_DDS_PARTICIPANT_PROFILE", "tether_vehicle", 1);
  expectRefused(kBin + "/planner/undertow_planner", {"--config", kSrc + "/config/services/planner.yaml", "--domain", "150"},
                "tether_template", {tether, "VEHICLE_TETHER_IP", "fill_addresses.sh"});
  ::unsetenv("UNDERTOW_DDS_PARTICIPANT_FILE");
  ::unsetenv("UNDERTOW_DDS_PARTICIPANT_PROFILE");
}

TEST(BadConfig, APlannerCurrentLimitOfZeroIsRefusedAtStartByEveryServiceReadingTheCampaign) {
  // The campaign would only fail at planning, after every learning trial on the arm.
  const std::string cdir = kSrc + "/config/campaign";
  std::string campaign = absolutise(readText(cdir + "/paper.yaml"), cdir);
  const std::string key = "current_limit_A: [1.0, 1.0, 1.0]";
  const std::size_t at = campaign.find(key);
  ASSERT_NE(at, std::string::npos);
  campaign.replace(at, key.size(), "current_limit_A: [1.0, 0.0, 1.0]");
  const std::string campaign_path = writeTemp("campaign_zero_limit.yaml", campaign);
  const std::string dir = kSrc + "/config/services";
  for (const char* s : {"learning", "planner", "synthesis", "supervisor"}) {
    std::string svc = absolutise(readText(dir + "/" + s + ".yaml"), dir);
    const std::string from = "campaign_config: " + dir + "/../campaign/paper.yaml";
    const std::size_t c = svc.find(from);
    ASSERT_NE(c, std::string::npos) << s;
    svc.replace(c, from.size(), "campaign_config: " + campaign_path);
    const std::string path = writeTemp(std::string(s) + "_zero_limit.yaml", svc);
    expectRefused(kBin + "/" + s + "/undertow_" + s, {"--config", path}, std::string(s) + "_zero_limit",
                  {campaign_path, "campaign.planner.current_limit_A"});
  }
}

}  // namespace
