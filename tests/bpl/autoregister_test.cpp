// Linking undertow::bpl_autoregister alone (no call in code) registers kind "bpl".
#include <gtest/gtest.h>

#include <algorithm>
#include <stdexcept>

#include "undertow/gateway/hardware_backend.hpp"

TEST(BplAutoregister, LinkingTheObjectLibraryRegistersKindBpl) {
  const auto kinds = undertow::gateway::backendKinds();
  EXPECT_NE(std::find(kinds.begin(), kinds.end(), "bpl"), kinds.end());
  EXPECT_EQ(undertow::gateway::createBackend("bpl")->kind(), "bpl");
}

// The simulated backend is not built in: a program that does not link
// undertow::mujoco_autoregister (or call registerMujocoBackend) cannot create it.
TEST(BplAutoregister, KindMujocoIsUnknownWithoutItsBackend) {
  const auto kinds = undertow::gateway::backendKinds();
  EXPECT_EQ(std::find(kinds.begin(), kinds.end(), "mujoco"), kinds.end());
  EXPECT_THROW(undertow::gateway::createBackend("mujoco"), std::invalid_argument);
}
