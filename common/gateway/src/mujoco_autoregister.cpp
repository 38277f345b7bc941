#include "undertow/gateway/mujoco_backend.hpp"

namespace {
const bool kMujocoRegistered = (undertow::gateway::registerMujocoBackend(), true);
}  // namespace
