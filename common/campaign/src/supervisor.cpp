#include "undertow/campaign/supervisor.hpp"

#include <algorithm>

namespace undertow::campaign {

std::optional<std::string> peerProblem(const std::vector<ServiceStatus>& statuses,
                                       const std::vector<std::string>& watched, std::uint32_t interface_version) {
  for (const ServiceStatus& s : statuses) {
    if (!s.alive || std::find(watched.begin(), watched.end(), s.service) == watched.end()) continue;
    if (s.interface_version != interface_version) {
      return "interface version mismatch: " + s.service + " speaks interface " + std::to_string(s.interface_version) +
             ", this supervisor " + std::to_string(interface_version);
    }
    if (s.state == HealthState::Degraded && endsCampaign(s.error)) {
      return s.service + " reports error " + toString(s.error) + ": " + s.detail;
    }
  }
  return std::nullopt;
}

bool learnerIdle(const std::vector<ServiceStatus>& statuses, const std::string& learner) {
  for (const ServiceStatus& s : statuses) {
    if (s.service == learner && s.alive && s.activity == ServiceActivity::Idle) return true;
  }
  return false;
}

}  // namespace undertow::campaign
