#pragma once
// The supervisor's decisions on the status of the services it watches
// (service_status.hpp), without DDS: the DDS supervisor feeds them the
// heartbeats its HealthMonitor received; tests feed them fakes.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "undertow/campaign/service_status.hpp"

namespace undertow::campaign {

/// Why a campaign cannot go on with these services, or nullopt:
///  - "interface version mismatch: <service> speaks interface <v>, this
///    supervisor <mine>" for an alive watched service of another interface
///    version (a build of another IDL: its samples would not be understood);
///  - "<service> reports error <kind>: <detail>" for an alive watched
///    service whose error endsCampaign().
/// Services not in `watched` are ignored; the first problem in `statuses`
/// order is returned.
std::optional<std::string> peerProblem(const std::vector<ServiceStatus>& statuses,
                                       const std::vector<std::string>& watched, std::uint32_t interface_version);

/// True if the service named `learner` is alive and idle: a START sent
/// before it (re)started was lost, so the supervisor sends it again.
bool learnerIdle(const std::vector<ServiceStatus>& statuses, const std::string& learner = "learning");

}  // namespace undertow::campaign
