// The start-up check (plant/tip_path_check.hpp) and the override log, on the
// paper arm and on deliberately wrong models: pitch axes flipped in the MJCF,
// the base moved 2 mm in the plant YAML, damping given in the MJCF; on the
// 6-joint arm's position + orientation path (config/campaign/six_joint.yaml):
// its wrist roll axis flipped (an orientation-only error: the tip lies on that
// axis) and its base moved 2 mm; and every shipped campaign against its plant.

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../support/test_support.hpp"
#include "undertow/campaign/campaign.hpp"
#include "undertow/config/node.hpp"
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

// A copy of an arm's files (config/arm/<stem>.xml and .yaml) with edits, loaded as a plant.
UnderwaterArmPlant editedPlant(const test::TempDir& dir, const std::string& stem, const std::string& mjcf_from,
                               const std::string& mjcf_to, const std::string& yaml_from, const std::string& yaml_to) {
  std::string xml = readFile(armDir() + stem + ".xml"), yaml = readFile(armDir() + stem + ".yaml");
  if (!mjcf_from.empty()) replaceOnce(xml, mjcf_from, mjcf_to);
  if (!yaml_from.empty()) replaceOnce(yaml, yaml_from, yaml_to);
  std::ofstream(dir.path() + "/" + stem + ".xml") << xml;
  std::ofstream(dir.path() + "/" + stem + ".yaml") << yaml;
  return UnderwaterArmPlant::fromConfig(dir.path() + "/" + stem + ".yaml");
}

UnderwaterArmPlant editedPaperPlant(const test::TempDir& dir, const std::string& mjcf_from, const std::string& mjcf_to,
                                    const std::string& yaml_from, const std::string& yaml_to) {
  return editedPlant(dir, "paper_arm", mjcf_from, mjcf_to, yaml_from, yaml_to);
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

// A shipped campaign's base path with its points and orientations.
struct ShippedPath {
  campaign::CampaignSettings settings;
  JointPath base;
  Eigen::MatrixXd points;
  std::vector<Eigen::Matrix3d> orientations;
  explicit ShippedPath(const std::string& name)
      : settings(campaign::CampaignSettings::loadFile(test::sourcePath("config/campaign/" + name + ".yaml"))),
        base(campaign::makeBasePath(settings)),
        points(campaign::basePathPoints(settings)),
        orientations(campaign::basePathOrientations(settings)) {}
  TipPathCheck check(const UnderwaterArmPlant& plant) const {
    return checkTipFollowsPath(plant, base.q, points, orientations, base.grid.dt);
  }
};

UnderwaterArmPlant editedSixJointPlant(const test::TempDir& dir, const std::string& mjcf_from, const std::string& mjcf_to,
                                       const std::string& yaml_from, const std::string& yaml_to) {
  return editedPlant(dir, "six_joint", mjcf_from, mjcf_to, yaml_from, yaml_to);
}

TEST(TipPathCheck, EveryShippedArmFollowsItsCampaignPathInPositionAndOrientation) {
  for (const char* name : {"paper", "compact4", "six_joint"}) {
    SCOPED_TRACE(name);
    const ShippedPath c(name);
    const auto gw = config::Node::loadFile(c.settings.gateway_config).child("gateway").child("mujoco");
    const UnderwaterArmPlant plant = UnderwaterArmPlant::fromConfig(gw.resolvePath(gw.get<std::string>("plant_config")));
    const TipPathCheck r = c.check(plant);
    EXPECT_LE(r.max_deviation_m, 1e-9);
    EXPECT_EQ(r.orientation_checked, std::string(name) == "six_joint");
    EXPECT_LE(r.max_orientation_deviation_rad, 1e-9);
  }
}

TEST(TipPathCheck, TheSixJointArmsPosePathFollowsItsPlantsTipFrame) {
  const ShippedPath c("six_joint");
  ASSERT_EQ(c.orientations.size(), static_cast<std::size_t>(c.base.grid.samples));
  const UnderwaterArmPlant plant = UnderwaterArmPlant::fromConfig(armDir() + "six_joint.yaml");
  // The tip frame turns along the path (0.7 rad yaw, 0.2 rad roll), so the
  // check compares something that moves.
  const Eigen::AngleAxisd turn(Eigen::Matrix3d(c.orientations.front().transpose() * c.orientations.back()));
  EXPECT_GT(turn.angle(), 0.5);
  // Against the plant's own MuJoCo site frame, sample by sample.
  double worst = 0.0;
  for (int k = 0; k < c.base.grid.samples; ++k) {
    const Eigen::Matrix3d r = plant.tipPoseAt(c.base.q.col(k)).linear();
    worst = std::max(worst, (r - c.orientations[static_cast<std::size_t>(k)]).cwiseAbs().maxCoeff());
  }
  EXPECT_LE(worst, 1e-9);
}

TEST(TipPathCheck, AFlippedWristRollAxisIsAnOrientationError) {
  const test::TempDir dir("undertow-tipcheck");
  const ShippedPath c("six_joint");
  // The last roll joint about -x: its axis passes through the tip, so the tip
  // stays where it is and only the tool turns the other way.
  const UnderwaterArmPlant plant =
      editedSixJointPlant(dir, "<joint name=\"j6\" axis=\"1 0 0\"/>", "<joint name=\"j6\" axis=\"-1 0 0\"/>", "", "");
  // The position check alone passes it: the error shows only in the orientation.
  EXPECT_LE(checkTipFollowsPath(plant, c.base.q, c.points, c.base.grid.dt).max_deviation_m, 1e-9);
  const double q6_peak = c.base.q.row(5).cwiseAbs().maxCoeff();
  ASSERT_GT(q6_peak, 0.01);
  try {
    c.check(plant);
    FAIL() << "a flipped roll axis passed";
  } catch (const ArmModelMismatch& e) {
    EXPECT_TRUE(e.orientation());
    // R(-q6) instead of R(q6) about the same axis: the tool is 2 |q6| off.
    EXPECT_NEAR(e.deviationRad(), 2.0 * q6_peak, 1e-9);
    const std::string what = e.what();
    EXPECT_NE(what.find("arm model mismatch: the simulated tip's orientation"), std::string::npos) << what;
    EXPECT_NE(what.find(dir.path() + "/six_joint.xml"), std::string::npos) << what;
    EXPECT_NE(what.find("tip_site 'tip'"), std::string::npos) << what;
  }
}

TEST(TipPathCheck, ATwoMillimetreBaseErrorOnThePosePathIsAPositionError) {
  const test::TempDir dir("undertow-tipcheck");
  const ShippedPath c("six_joint");
  const UnderwaterArmPlant plant =
      editedSixJointPlant(dir, "", "", "base_position_m: [0.0, 0.0, 0.4]", "base_position_m: [0.0, 0.002, 0.4]");
  try {
    c.check(plant);
    FAIL() << "a 2 mm base error passed";
  } catch (const ArmModelMismatch& e) {
    EXPECT_FALSE(e.orientation());
    EXPECT_NEAR(e.deviationM(), 0.002, 1e-9);  // a translation: the orientation is unchanged
    EXPECT_NE(std::string(e.what()).find("base_position_m [0, 0.002, 0.4]"), std::string::npos) << e.what();
  }
}

TEST(TipPathCheck, ATipSiteTurnedByAMicroradianIsCaughtHalfOfOneIsNot) {
  // The tolerance is 1e-6 rad: the site's euler pitch 0.3 -> 0.3 + 2e-6 fails,
  // 0.3 + 0.5e-6 passes with that deviation measured.
  const ShippedPath c("six_joint");
  const test::TempDir dir("undertow-tipcheck"), dir2("undertow-tipcheck");
  const std::string site = "<site name=\"tip\" pos=\"0.09 0 0\" euler=\"0 0.3 0\"";
  const UnderwaterArmPlant off = editedSixJointPlant(dir, site, "<site name=\"tip\" pos=\"0.09 0 0\" euler=\"0 0.300002 0\"", "", "");
  EXPECT_THROW(c.check(off), ArmModelMismatch);
  const UnderwaterArmPlant close =
      editedSixJointPlant(dir2, site, "<site name=\"tip\" pos=\"0.09 0 0\" euler=\"0 0.3000005 0\"", "", "");
  const TipPathCheck r = c.check(close);
  EXPECT_NEAR(r.max_orientation_deviation_rad, 5e-7, 1e-9);
}

TEST(TipPathCheck, AnOrientationCountMismatchIsRefused) {
  const ShippedPath c("six_joint");
  const UnderwaterArmPlant plant = UnderwaterArmPlant::fromConfig(armDir() + "six_joint.yaml");
  std::vector<Eigen::Matrix3d> short_r(c.orientations.begin(), c.orientations.end() - 1);
  EXPECT_THROW(checkTipFollowsPath(plant, c.base.q, c.points, short_r, c.base.grid.dt), std::invalid_argument);
}

}  // namespace
}  // namespace undertow::plant
