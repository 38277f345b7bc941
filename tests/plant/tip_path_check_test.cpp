// The start-up check (plant/tip_path_check.hpp) and the override log, on the
// paper arm and on deliberately wrong models: pitch axes flipped in the MJCF,
// the base moved 2 mm in the plant YAML, damping given in the MJCF.

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

#include "../support/test_support.hpp"
#include "undertow/math/arm_kinematics.hpp"
#include "undertow/math/cartesian_path.hpp"
#include "undertow/plant/tip_path_check.hpp"
#include "undertow/plant/underwater_arm_plant.hpp"

namespace undertow::plant {
namespace {

std::string armDir() {
  return undertow::test::sourcePath("config/arm/");
}

std::string readFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void replaceOnce(std::string& s, const std::string& from, const std::string& to) {
  const auto at = s.find(from);
  ASSERT_NE(at, std::string::npos) << from;
  s.replace(at, from.size(), to);
}

// The campaign side: path (16) through the closed-form IK, and its points.
struct CampaignPath {
  JointPath base = sampleJointPath(PaperPath(), YawPitchPitchArm(), paperGrid());
  Eigen::MatrixXd points;
  CampaignPath() {
    const PaperPath path;
    points.resize(3, base.grid.samples);
    for (int k = 0; k < base.grid.samples; ++k) points.col(k) = path.position(std::min(base.grid.time(k), path.duration()));
  }
};

// A copy of the paper arm's files with edits, loaded as a plant.
UnderwaterArmPlant editedPaperPlant(const test::TempDir& dir, const std::string& mjcf_from, const std::string& mjcf_to,
                                    const std::string& yaml_from, const std::string& yaml_to) {
  std::string xml = readFile(armDir() + "paper_arm.xml"), yaml = readFile(armDir() + "paper_arm.yaml");
  if (!mjcf_from.empty()) replaceOnce(xml, mjcf_from, mjcf_to);
  if (!yaml_from.empty()) replaceOnce(yaml, yaml_from, yaml_to);
  std::ofstream(dir.path() + "/paper_arm.xml") << xml;
  std::ofstream(dir.path() + "/paper_arm.yaml") << yaml;
  return UnderwaterArmPlant::fromConfig(dir.path() + "/paper_arm.yaml");
}

TEST(TipPathCheck, PaperArmFollowsItsPathAndNothingIsOverridden) {
  const CampaignPath c;
  const UnderwaterArmPlant plant = UnderwaterArmPlant::fromConfig(armDir() + "paper_arm.yaml");
  const TipPathCheck r = checkTipFollowsPath(plant, c.base.q, c.points, c.base.grid.dt);
  EXPECT_LE(r.max_deviation_m, 1e-12);
  EXPECT_TRUE(plant.overrides().empty()) << plant.overrides().front();
}

TEST(TipPathCheck, AFlippedPitchAxisIsANamedError) {
  const test::TempDir dir("undertow-tipcheck");
  const CampaignPath c;
  // The shoulder pitch about +y instead of -y: positive angles lower the arm.
  const UnderwaterArmPlant plant = editedPaperPlant(dir, "<joint name=\"j2\" axis=\"0 -1 0\"/>",
                                                    "<joint name=\"j2\" axis=\"0 1 0\"/>", "", "");
  try {
    checkTipFollowsPath(plant, c.base.q, c.points, c.base.grid.dt);
    FAIL() << "a flipped axis passed";
  } catch (const ArmModelMismatch& e) {
    EXPECT_GT(e.deviationM(), 0.05);
    EXPECT_NE(std::string(e.what()).find("arm model mismatch"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find(dir.path() + "/paper_arm.xml"), std::string::npos) << e.what();
  }
}

TEST(TipPathCheck, ATwoMillimetreBaseErrorIsANamedErrorAndLogged) {
  const test::TempDir dir("undertow-tipcheck");
  const CampaignPath c;
  const UnderwaterArmPlant plant =
      editedPaperPlant(dir, "", "", "base_position_m: [0.12, 0.0, 0.472]", "base_position_m: [0.122, 0.0, 0.472]");
  try {
    checkTipFollowsPath(plant, c.base.q, c.points, c.base.grid.dt);
    FAIL() << "a 2 mm base error passed";
  } catch (const ArmModelMismatch& e) {
    EXPECT_NEAR(e.deviationM(), 0.002, 1e-12);  // a pure translation of every tip point
  }
  ASSERT_EQ(plant.overrides().size(), 1u);
  EXPECT_NE(plant.overrides()[0].find("body 'link1' pos: MJCF 0.12 0 0.472, plant YAML base_position_m 0.122 0 0.472"),
            std::string::npos)
      << plant.overrides()[0];
  // 1 um of base error is within the 1e-6 m tolerance only just: 0.5 um passes.
  const test::TempDir dir2("undertow-tipcheck");
  const UnderwaterArmPlant close =
      editedPaperPlant(dir2, "", "", "base_position_m: [0.12, 0.0, 0.472]", "base_position_m: [0.1200005, 0.0, 0.472]");
  EXPECT_NEAR(checkTipFollowsPath(close, c.base.q, c.points, c.base.grid.dt).max_deviation_m, 5e-7, 1e-12);
}

TEST(TipPathCheck, MjcfValuesTheYamlReplacesAreLogged) {
  const test::TempDir dir("undertow-tipcheck");
  const UnderwaterArmPlant plant = editedPaperPlant(
      dir, "<joint name=\"j1\" axis=\"0 0 1\"/>", "<joint name=\"j1\" axis=\"0 0 1\" damping=\"0.5\" armature=\"0.01\"/>",
      "", "");
  const auto& o = plant.overrides();
  ASSERT_EQ(o.size(), 2u);
  EXPECT_EQ(o[0], "joint 'j1' damping: MJCF 0.5, plant YAML viscous_damping_Nm_s_per_rad 0.2");
  EXPECT_EQ(o[1], "joint 'j1' armature: MJCF 0.01, plant YAML rotor_inertia_kg_m2 x gear_ratio^2 0.0025");
}

TEST(TipPathCheck, AJointCountMismatchIsRefused) {
  const CampaignPath c;
  const UnderwaterArmPlant plant = UnderwaterArmPlant::fromConfig(armDir() + "paper_arm.yaml");
  EXPECT_THROW(checkTipFollowsPath(plant, Eigen::MatrixXd::Zero(4, c.points.cols()), c.points, c.base.grid.dt),
               std::invalid_argument);
}

}  // namespace
}  // namespace undertow::plant
