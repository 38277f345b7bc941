// The report's model-based truth computed by the helper process equals the
// in-process computation bit for bit (so T* is unchanged by moving MuJoCo out
// of the supervisor), and its failures are named.
#include "undertow/campaign/model_truth.hpp"

#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#include "undertow/campaign/campaign.hpp"
#include "undertow/plant/ground_truth.hpp"
#include "undertow/plant/underwater_arm_plant.hpp"

#include "../support/test_support.hpp"

namespace uc = undertow::campaign;
using undertow::test::sameBits;

TEST(ModelTruth, TheHelperGivesTheInProcessSignatureBitForBit) {
  const auto settings = uc::CampaignSettings::loadFile(undertow::test::sourcePath("config/campaign/paper.yaml"));
  const undertow::JointPath base = uc::makeBasePath(settings);
  const std::string plant_yaml = uc::plantConfigOfGateway(settings.gateway_config);
  ASSERT_FALSE(plant_yaml.empty());
  const auto plant = undertow::plant::UnderwaterArmPlant::fromConfig(plant_yaml);
  const undertow::DynamicsSignature direct =
      undertow::plant::groundTruthSignature(plant, base.grid, base.q, base.qd, base.qdd);

  const uc::ModelTruth truth = uc::computeModelTruth(UNDERTOW_TRUTH_HELPER, plant_yaml, base);
  EXPECT_TRUE(sameBits(truth.signature.f1, direct.f1));
  EXPECT_TRUE(sameBits(truth.signature.f2, direct.f2));
  EXPECT_TRUE(sameBits(truth.signature.f3, direct.f3));
  EXPECT_TRUE(sameBits(truth.signature.f4, direct.f4));
  EXPECT_EQ(truth.signature.grid.samples, direct.grid.samples);
  EXPECT_EQ(truth.signature.grid.dt, direct.grid.dt);
  EXPECT_EQ(truth.model_file, plant.parameters().mjcf_path);
  EXPECT_TRUE(sameBits(truth.current_to_torque, plant.currentToTorque()));
}

TEST(ModelTruth, TheHelperGivesTheInProcessCurrentAlongAReferenceBitForBit) {
  const auto settings = uc::CampaignSettings::loadFile(undertow::test::sourcePath("config/campaign/paper.yaml"));
  const undertow::JointPath base = uc::makeBasePath(settings);
  const std::string plant_yaml = uc::plantConfigOfGateway(settings.gateway_config);
  const auto plant = undertow::plant::UnderwaterArmPlant::fromConfig(plant_yaml);
  const std::vector<undertow::MotionReference> refs = {
      undertow::referenceInMotionTime(base, undertow::TimeScale::uniform(1.5), 0.001),
      undertow::referenceInMotionTime(base, undertow::TimeScale::polynomial({0.0, 1.0, 0.2}), 0.002)};
  const uc::ModelTruth truth = uc::computeModelTruth(UNDERTOW_TRUTH_HELPER, plant_yaml, base, refs);
  ASSERT_EQ(truth.currents.size(), refs.size());
  for (std::size_t i = 0; i < refs.size(); ++i) {
    EXPECT_TRUE(sameBits(truth.currents[i], undertow::plant::groundTruthCurrent(plant, refs[i]))) << i;
  }
  EXPECT_TRUE(uc::computeModelTruth(UNDERTOW_TRUTH_HELPER, plant_yaml, base).currents.empty());
}

TEST(ModelTruth, FailuresAreNamed) {
  const auto settings = uc::CampaignSettings::loadFile(undertow::test::sourcePath("config/campaign/paper_bpl.yaml"));
  EXPECT_EQ(uc::plantConfigOfGateway(settings.gateway_config), "");  // a real arm: no model
  const undertow::JointPath base = uc::makeBasePath(settings);
  try {
    uc::computeModelTruth("/nonexistent/undertow_supervisor_truth", undertow::test::sourcePath("config/arm/paper_arm.yaml"),
                          base);
    FAIL() << "a missing helper was not reported";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/undertow_supervisor_truth"), std::string::npos) << e.what();
  }
  try {
    uc::computeModelTruth(UNDERTOW_TRUTH_HELPER, undertow::test::sourcePath("config/arm/missing.yaml"), base);
    FAIL() << "a missing plant file was not reported";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("failed (exit code 1)"), std::string::npos) << e.what();
  }
}
