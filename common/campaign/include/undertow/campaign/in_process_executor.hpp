#pragma once
// The gateway core in this process as a campaign::TrialExecutor: what
// undertow_pipeline and the in-process tests run trials on. Its own target
// (undertow::in_process_executor), so that the campaign library does not link
// the gateway's runner; the backend is created by name (gateway.backend), so
// a consumer links the backend it wants (undertow::mujoco_autoregister,
// undertow::bpl_autoregister).

#include <memory>
#include <string>

#include "undertow/campaign/campaign.hpp"
#include "undertow/campaign/trial_executor.hpp"
#include "undertow/gateway/hardware_backend.hpp"
#include "undertow/gateway/trial_runner.hpp"

namespace undertow::campaign {

/// The gateway core in this process: a configured, active backend and its
/// TrialRunner. Owns the backend.
class InProcessTrialExecutor final : public TrialExecutor {
 public:
  /// Takes a backend already configured; activates it. Throws
  /// std::runtime_error with the backend's error if activation fails.
  InProcessTrialExecutor(std::unique_ptr<gateway::HardwareBackend> backend, gateway::GatewayConfig config);
  /// Loads `gateway_yaml` (top-level key `gateway`), creates and configures the
  /// backend it names, and activates it.
  static std::unique_ptr<InProcessTrialExecutor> fromConfigFile(const std::string& gateway_yaml);
  /// What a campaign runs on: fromConfigFile(settings.gateway_config) with
  /// the campaign's noise seed (settings.noise_seed, if set) given to the
  /// backend. Throws config::ConfigError (campaign file, gateway_config) if
  /// the campaign names no gateway file.
  static std::unique_ptr<InProcessTrialExecutor> fromCampaign(const CampaignSettings& settings);

  gateway::TrialResult execute(const gateway::TrialRequest& request) override;
  gateway::HardwareBackend& backend() { return *backend_; }

 private:
  std::unique_ptr<gateway::HardwareBackend> backend_;
  gateway::TrialRunner runner_;
};

}  // namespace undertow::campaign
