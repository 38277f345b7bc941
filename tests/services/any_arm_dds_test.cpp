// Any arm over DDS: the five services under the launcher (fast mode) run the
// shipped 4-joint (compact4) and 6-joint (six_joint, a pose path) campaigns,
// reduced to 4 ILC trials per motion, and report.json must be identical to the
// in-process `undertow_pipeline experiment` of the same configuration (every
// service is joint-count agnostic; the IDL carries n joints). And the gateway
// refuses to start when its simulated arm is not the campaign's (a 2 mm base
// error of the 6-joint plant): a named error, exit code 2. Domains 228..230.

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <regex>
#include <string>

#include "child_process.hpp"
#include "dds_test_support.hpp"
#include "launch_run.hpp"

namespace undertow::dds {
namespace {

using namespace std::chrono_literals;
using test::jsonLine;
using test::sourceDir;
using test::readFile;
using test::tail;
namespace fs = std::filesystem;

const std::string kBin = UNDERTOW_SERVICES_BIN_DIR;

std::string absolutePaths(std::string text, const std::string& dir_of_file) {
  return std::regex_replace(text, std::regex("\\.\\./"), dir_of_file + "/../");
}

std::string workDir(const std::string& name) {
  const std::string dir = ::testing::TempDir() + "/any_arm_" + name;
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

/// config/campaign/<arm>.yaml with 4 ILC trials per motion (mean of the last 2).
std::string reducedArmCampaign(const std::string& dir, const std::string& arm) {
  std::string text = absolutePaths(readFile(sourceDir() + "/config/campaign/" + arm + ".yaml"), sourceDir() + "/config/campaign");
  text = std::regex_replace(text, std::regex("iterations: 15"), "iterations: 4");
  text = std::regex_replace(text, std::regex("average_last: 5"), "average_last: 2");
  const std::string path = dir + "/campaign.yaml";
  std::ofstream(path) << text;
  return path;
}

/// The gateway service config on `core` (absolute), without arm_model (the
/// tracking metric then takes the campaign's arm).
std::string gatewayService(const std::string& dir, const std::string& core, const std::string& extra = "") {
  std::string svc = absolutePaths(readFile(sourceDir() + "/config/services/gateway.yaml"), sourceDir() + "/config/services");
  svc = std::regex_replace(svc, std::regex("core_config: [^ ]+"), "core_config: " + core);
  svc = std::regex_replace(svc, std::regex("\\n  arm_model: [^\\n]+"), "");
  svc = std::regex_replace(svc, std::regex("gateway_service:\\n"), "gateway_service:\n" + extra);
  const std::string path = dir + "/gateway.yaml";
  std::ofstream(path) << svc;
  return path;
}

void runArmOverDds(const std::string& arm, int domain) {
  const std::string dir = workDir(arm);
  const std::string campaign = reducedArmCampaign(dir, arm);
  const std::string gateway = gatewayService(dir, sourceDir() + "/config/gateway/" + arm + ".yaml");
  test::ChildProcess in_process(UNDERTOW_PIPELINE_EXE, {"experiment", "--config", campaign, "--out", dir + "/in_process", "--quiet"},
                                dir + "/in_process.log");
  ASSERT_EQ(in_process.wait(120s), 0) << tail(in_process.output());
  const std::string profile = test::profile(dir, "{policy: never}", gateway);
  test::ChildProcess launcher(kBin + "/launcher/undertow_launch",
                              {"--profile", profile, "--domain", std::to_string(domain), "--campaign", campaign, "--out",
                               dir + "/out", "--participant-file", test::udpOnlyParticipant(dir), "--participant-profile",
                               "localhost_udp_only"},
                              dir + "/launch.log");
  const int rc = launcher.wait(180s);
  ASSERT_EQ(rc, 0) << tail(launcher.output());
  EXPECT_NE(launcher.output().find("arm model checked"), std::string::npos) << tail(launcher.output());
  const std::string want = readFile(dir + "/in_process/report.json"), got = readFile(dir + "/out/report.json");
  for (const char* key : {"ok", "T_opt_s", "T_star_s", "pattern_digest", "ilc_rms_mm", "trials", "tracking_rms_mm",
                          "signature_condition_number"}) {
    EXPECT_EQ(jsonLine(got, key), jsonLine(want, key)) << key;
    EXPECT_FALSE(jsonLine(want, key).empty()) << key;
  }
  EXPECT_EQ(jsonLine(want, "ok"), "\"ok\": true,");
}

TEST(AnyArmOverDds, FourJointArmGivesTheInProcessResults) { runArmOverDds("compact4", 228); }

TEST(AnyArmOverDds, SixJointArmOnAPosePathGivesTheInProcessResults) { runArmOverDds("six_joint", 229); }

// The gateway with a six_joint plant edited (a 2 mm base error; the wrist roll
// axis flipped, which only the orientation shows) against the six_joint
// campaign: it must not start, naming the key and the model.
void expectGatewayRefuses(const std::string& name, const std::string& yaml_from, const std::string& yaml_to,
                          const std::string& mjcf_from, const std::string& mjcf_to,
                          std::initializer_list<const char*> needles) {
  const std::string dir = workDir(name);
  const std::string arm_dir = sourceDir() + "/config/arm";
  std::string mjcf = readFile(arm_dir + "/six_joint.xml");
  if (!mjcf_from.empty()) {
    ASSERT_NE(mjcf.find(mjcf_from), std::string::npos) << mjcf_from;
    mjcf.replace(mjcf.find(mjcf_from), mjcf_from.size(), mjcf_to);
  }
  std::ofstream(dir + "/six_joint.xml") << mjcf;
  std::string plant = readFile(arm_dir + "/six_joint.yaml");
  plant = std::regex_replace(plant, std::regex("mjcf: six_joint.xml"), "mjcf: " + dir + "/six_joint.xml");
  if (!yaml_from.empty()) {
    ASSERT_NE(plant.find(yaml_from), std::string::npos) << yaml_from;
    plant.replace(plant.find(yaml_from), yaml_from.size(), yaml_to);
  }
  std::ofstream(dir + "/plant.yaml") << plant;
  std::string core = readFile(sourceDir() + "/config/gateway/six_joint.yaml");
  core = std::regex_replace(core, std::regex("plant_config: [^ ]+"), "plant_config: " + dir + "/plant.yaml");
  std::ofstream(dir + "/core.yaml") << core;
  const std::string svc = gatewayService(dir, dir + "/core.yaml",
                                         "  campaign_config: " + sourceDir() + "/config/campaign/six_joint.yaml\n");
  test::ChildProcess gw(kBin + "/gateway/undertow_gateway", {"--config", svc, "--domain", "230"}, dir + "/gateway.log");
  EXPECT_EQ(gw.wait(60s), 2);
  const std::string out = gw.output();
  for (const char* needle : needles) {
    EXPECT_NE(out.find(needle), std::string::npos) << "'" << needle << "' not in: " << tail(out);
  }
}

TEST(AnyArmOverDds, TheGatewayRefusesAPlantThatIsNotTheCampaignsArm) {
  expectGatewayRefuses("mismatch", "base_position_m: [0.0, 0.0, 0.4]", "base_position_m: [0.002, 0.0, 0.4]", "", "",
                       {"gateway_service.core_config", "arm model mismatch", "by 0.002", "six_joint.xml"});
  // Domain 230 again: the first gateway has exited.
  expectGatewayRefuses("mismatch_roll", "", "", "<joint name=\"j6\" axis=\"1 0 0\"/>",
                       "<joint name=\"j6\" axis=\"-1 0 0\"/>",
                       {"gateway_service.core_config", "arm model mismatch", "the simulated tip's orientation",
                        "six_joint.xml", "tip_site 'tip'"});
}

}  // namespace
}  // namespace undertow::dds
