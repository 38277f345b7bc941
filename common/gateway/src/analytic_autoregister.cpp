#include "undertow/gateway/analytic_backend.hpp"

namespace {
const bool kAnalyticRegistered = (undertow::gateway::registerAnalyticBackend(), true);
}  // namespace
