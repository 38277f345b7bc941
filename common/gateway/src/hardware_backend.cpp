#include "undertow/gateway/hardware_backend.hpp"

#include <algorithm>
#include <map>
#include <mutex>
#include <stdexcept>

#include "undertow/config/node.hpp"

namespace undertow::gateway {

void JointMeasurement::resize(int joints) {
  q = Eigen::VectorXd::Zero(joints);
  qd = Eigen::VectorXd::Zero(joints);
  q_true = Eigen::VectorXd::Zero(joints);
  qd_true = Eigen::VectorXd::Zero(joints);
  time_s = 0.0;
  has_truth = false;
}

const char* toString(BackendState state) {
  switch (state) {
    case BackendState::Unconfigured: return "unconfigured";
    case BackendState::Inactive: return "inactive";
    case BackendState::Active: return "active";
    case BackendState::Error: return "error";
  }
  return "?";
}

HardwareBackend::~HardwareBackend() = default;

bool HardwareBackend::fail(const std::string& message) {
  last_error_ = message;
  state_ = BackendState::Error;
  return false;
}

void HardwareBackend::setError(const char* message) { last_error_ = message; }

bool HardwareBackend::configure(const config::Node& node) {
  if (state_ == BackendState::Active) return fail(kind() + ": configure() while active; deactivate first");
  was_active_ = false;
  config_error_ = nullptr;
  try {
    onConfigure(node);
  } catch (const config::ConfigError& e) {
    config_error_ = std::current_exception();
    return fail(kind() + ": configure failed: " + e.what());
  } catch (const std::exception& e) {
    return fail(kind() + ": configure failed: " + e.what());
  }
  last_error_.clear();
  state_ = BackendState::Inactive;
  was_active_ = false;
  return true;
}

bool HardwareBackend::activate() {
  if (state_ != BackendState::Inactive) {
    return fail(kind() + ": activate() needs state inactive, was " + toString(state_));
  }
  try {
    onActivate();
  } catch (const std::exception& e) {
    return fail(kind() + ": activate failed: " + e.what());
  }
  state_ = BackendState::Active;
  was_active_ = true;
  return true;
}

bool HardwareBackend::recover() {
  if (!canRecover()) return fail(kind() + ": recover() needs state error after an activation, was " + toString(state_));
  try {
    onDeactivate();
  } catch (const std::exception&) {
  }
  try {
    onActivate();
  } catch (const std::exception& e) {
    return fail(kind() + ": recover failed: " + e.what());
  }
  last_error_.clear();
  state_ = BackendState::Active;
  return true;
}

bool HardwareBackend::deactivate() {
  if (state_ != BackendState::Active) {
    return fail(kind() + ": deactivate() needs state active, was " + toString(state_));
  }
  try {
    onDeactivate();
  } catch (const std::exception& e) {
    return fail(kind() + ": deactivate failed: " + e.what());
  }
  state_ = BackendState::Inactive;
  return true;
}

bool HardwareBackend::startTrial(const Eigen::VectorXd& q_start, double period_s) {
  if (state_ != BackendState::Active) {
    last_error_ = kind() + ": startTrial() needs state active, was " + toString(state_);
    return false;  // not a hardware fault: the state stays as it is
  }
  try {
    onStartTrial(q_start, period_s);
  } catch (const std::invalid_argument& e) {
    last_error_ = kind() + ": " + e.what();
    return false;  // a request the backend cannot serve; still active
  } catch (const std::exception& e) {
    return fail(kind() + ": startTrial failed: " + e.what());
  }
  return true;
}

bool HardwareBackend::read(JointMeasurement& out) {
  if (state_ != BackendState::Active) return false;
  if (!onRead(out)) {
    state_ = BackendState::Error;
    return false;
  }
  return true;
}

bool HardwareBackend::write(const Eigen::VectorXd& current_A) {
  if (state_ != BackendState::Active) return false;
  if (!onWrite(current_A)) {
    state_ = BackendState::Error;
    return false;
  }
  return true;
}

namespace {
std::mutex& factoryMutex() {
  static std::mutex m;
  return m;
}
std::map<std::string, BackendFactory>& factories() {
  static std::map<std::string, BackendFactory> f;
  return f;
}
}  // namespace

void registerBackendFactory(const std::string& kind, BackendFactory factory) {
  std::lock_guard<std::mutex> lock(factoryMutex());
  factories()[kind] = std::move(factory);
}

std::vector<std::string> backendKinds() {
  std::lock_guard<std::mutex> lock(factoryMutex());
  std::vector<std::string> kinds;
  for (const auto& entry : factories()) kinds.push_back(entry.first);
  return kinds;
}

std::unique_ptr<HardwareBackend> createBackend(const std::string& kind) {
  BackendFactory factory;
  {
    std::lock_guard<std::mutex> lock(factoryMutex());
    auto it = factories().find(kind);
    if (it != factories().end()) factory = it->second;
  }
  if (!factory) {
    std::string known;
    for (const auto& k : backendKinds()) known += (known.empty() ? "" : ", ") + k;
    throw std::invalid_argument("unknown hardware backend '" + kind + "' (known: " + known + ")");
  }
  return factory();
}

std::unique_ptr<HardwareBackend> createConfiguredBackend(const config::Node& gateway_node) {
  const std::string kind = gateway_node.get<std::string>("backend");
  std::unique_ptr<HardwareBackend> backend;
  try {
    backend = createBackend(kind);
  } catch (const std::invalid_argument& e) {
    gateway_node.fail("backend", e.what());
  }
  if (!backend->configure(gateway_node.child(kind))) {
    if (backend->configError()) std::rethrow_exception(backend->configError());  // exit code 2 in the services
    throw std::runtime_error(backend->lastError());
  }
  return backend;
}

}  // namespace undertow::gateway
