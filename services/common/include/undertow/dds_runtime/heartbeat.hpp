#pragma once
// Service health over DDS (topic ut/heartbeat, profile "heartbeat": deadline
// 1 s, liveliness lease 1 s).
//
// HeartbeatPublisher: a thread that publishes this service's Heartbeat every
// period, with this build's idl::UNDERTOW_INTERFACE_VERSION, its health state, what it
// is doing (activity) and the error it reports (error; SERVICE_ERROR_NONE
// unless DEGRADED). `detail` is text for people: no decision reads it.
// Each beat carries the Runtime's arm (stamped, runtime.hpp) and the
// campaign the service works for (setCampaign; renews the gateway's claim,
// gateway/arm_claim.hpp).
// HealthMonitor: keeps, per service and arm, the last heartbeat and when it arrived,
// so a supervisor can tell which services are alive and whether they speak
// its interface version (campaign/supervisor.hpp decides).

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "undertow/dds_runtime/runtime.hpp"

namespace undertow::dds {

class HeartbeatPublisher {
 public:
  HeartbeatPublisher(Runtime& runtime, std::string service, std::chrono::milliseconds period);
  ~HeartbeatPublisher();  ///< stops the thread and publishes a final STOPPING beat
  void setState(idl::HealthState state, idl::ServiceActivity activity, std::string detail = {},
                idl::ServiceError error = idl::SERVICE_ERROR_NONE);
  /// The campaign this service works for (0 = none), carried from the next beat on.
  void setCampaign(std::uint64_t campaign_id);
  void stop();

 private:
  void run();
  std::uint64_t campaign_id_ = 0;
  Writer<idl::Heartbeat>& writer_;
  std::string service_;
  std::chrono::milliseconds period_;
  std::chrono::steady_clock::time_point start_;
  std::mutex mutex_;
  std::condition_variable cv_;
  idl::HealthState state_ = idl::HEALTH_STARTING;
  idl::ServiceActivity activity_ = idl::ACTIVITY_IDLE;
  idl::ServiceError error_ = idl::SERVICE_ERROR_NONE;
  std::string detail_;
  bool stopping_ = false;
  unsigned long long seq_ = 0;
  std::thread thread_;
};

struct ServiceHealth {
  std::string service;
  std::string arm;                      ///< the arm it serves ("" = none)
  std::uint64_t campaign_id = 0;        ///< the campaign it works for (0 = none)
  std::uint32_t interface_version = 0;  ///< the sender's idl::UNDERTOW_INTERFACE_VERSION
  idl::HealthState state = idl::HEALTH_STARTING;
  idl::ServiceActivity activity = idl::ACTIVITY_IDLE;
  idl::ServiceError error = idl::SERVICE_ERROR_NONE;
  std::string detail;
  double age_s = 0.0;  ///< time since its last heartbeat arrived [s]
  bool alive = false;  ///< age_s <= the monitor's max age
};

class HealthMonitor {
 public:
  HealthMonitor(Runtime& runtime, std::chrono::milliseconds max_age);
  std::vector<ServiceHealth> snapshot() const;
  /// True if `service` (of any arm the Runtime reads) beat within max_age and is not STOPPING.
  bool alive(const std::string& service) const;
  /// Waits until every listed service is alive.
  bool waitAlive(const std::vector<std::string>& services, std::chrono::milliseconds timeout) const;

 private:
  struct Entry {
    idl::Heartbeat last;
    std::chrono::steady_clock::time_point at;
  };
  std::chrono::milliseconds max_age_;
  mutable std::mutex mutex_;
  std::map<std::pair<std::string, std::string>, Entry> entries_;  ///< by (service, arm)
};

}  // namespace undertow::dds
