#include "undertow/campaign/in_process_executor.hpp"

#include <stdexcept>

#include "undertow/config/node.hpp"
#include "undertow/gateway/gateway_config.hpp"

namespace undertow::campaign {

InProcessTrialExecutor::InProcessTrialExecutor(std::unique_ptr<gateway::HardwareBackend> backend,
                                               gateway::GatewayConfig config)
    : backend_(std::move(backend)), runner_(*backend_, std::move(config)) {
  if (backend_->state() != gateway::BackendState::Active && !backend_->activate()) {
    throw std::runtime_error("cannot activate the " + backend_->kind() + " backend: " + backend_->lastError());
  }
}

std::unique_ptr<InProcessTrialExecutor> InProcessTrialExecutor::fromConfigFile(const std::string& gateway_yaml) {
  const config::Node root = config::Node::loadFile(gateway_yaml);
  const config::Node node = root.child("gateway");
  gateway::GatewayConfig cfg = gateway::GatewayConfig::fromConfig(node);
  auto backend = gateway::createConfiguredBackend(node);
  return std::make_unique<InProcessTrialExecutor>(std::move(backend), std::move(cfg));
}

std::unique_ptr<InProcessTrialExecutor> InProcessTrialExecutor::fromCampaign(const CampaignSettings& settings) {
  if (settings.gateway_config.empty()) {
    throw config::ConfigError(settings.source_file, "campaign.gateway_config",
                              "the gateway YAML to run trials in this process");
  }
  auto executor = fromConfigFile(settings.gateway_config);
  if (settings.noise_seed) executor->backend().setNoiseSeed(*settings.noise_seed);
  return executor;
}

gateway::TrialResult InProcessTrialExecutor::execute(const gateway::TrialRequest& request) {
  return runner_.run(request);
}

}  // namespace undertow::campaign
