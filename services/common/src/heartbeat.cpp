#include "undertow/dds_runtime/heartbeat.hpp"

#include "undertow/dds_runtime/topics.hpp"

namespace undertow::dds {

HeartbeatPublisher::HeartbeatPublisher(Runtime& runtime, std::string service, std::chrono::milliseconds period)
    : writer_(runtime.makeWriter<idl::Heartbeat>(topics::kHeartbeat, topics::kProfileHeartbeat)),
      service_(std::move(service)),
      period_(period),
      start_(std::chrono::steady_clock::now()) {
  thread_ = std::thread([this] { run(); });
}

HeartbeatPublisher::~HeartbeatPublisher() { stop(); }

void HeartbeatPublisher::setState(idl::HealthState state, idl::ServiceActivity activity, std::string detail,
                                  idl::ServiceError error) {
  std::lock_guard<std::mutex> lock(mutex_);
  state_ = state;
  activity_ = activity;
  error_ = error;
  detail_ = std::move(detail);
}

void HeartbeatPublisher::setCampaign(std::uint64_t campaign_id) {
  std::lock_guard<std::mutex> lock(mutex_);
  campaign_id_ = campaign_id;
}

void HeartbeatPublisher::stop() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    if (stopping_) {
      if (thread_.joinable()) thread_.join();
      return;
    }
    stopping_ = true;
    state_ = idl::HEALTH_STOPPING;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void HeartbeatPublisher::run() {
  std::unique_lock<std::mutex> lock(mutex_);
  for (;;) {
    idl::Heartbeat hb;
    hb.service(service_);
    hb.interface_version(idl::UNDERTOW_INTERFACE_VERSION);
    hb.sequence_number(++seq_);
    hb.uptime_ms(static_cast<unsigned long long>(
        std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - start_).count()));
    hb.state(state_);
    hb.activity(activity_);
    hb.error(error_);
    hb.detail(detail_);
    hb.campaign_id(campaign_id_);
    const bool last = stopping_;
    lock.unlock();
    writer_.write(hb);
    lock.lock();
    if (last) return;
    cv_.wait_for(lock, period_, [this] { return stopping_; });
  }
}

HealthMonitor::HealthMonitor(Runtime& runtime, std::chrono::milliseconds max_age) : max_age_(max_age) {
  runtime.makeReader<idl::Heartbeat>(
      topics::kHeartbeat, topics::kProfileHeartbeat,
      [](const idl::Heartbeat& h) { return h.service().empty() ? std::string("heartbeat without service name") : std::string(); },
      [this](const idl::Heartbeat& h) {
        std::lock_guard<std::mutex> lock(mutex_);
        entries_[{h.service(), h.arm()}] = Entry{h, std::chrono::steady_clock::now()};
      });
}

std::vector<ServiceHealth> HealthMonitor::snapshot() const {
  const auto now = std::chrono::steady_clock::now();
  std::lock_guard<std::mutex> lock(mutex_);
  std::vector<ServiceHealth> out;
  for (const auto& [key, e] : entries_) {
    ServiceHealth h;
    h.service = key.first;
    h.arm = key.second;
    h.campaign_id = e.last.campaign_id();
    h.interface_version = e.last.interface_version();
    h.state = e.last.state();
    h.activity = e.last.activity();
    h.error = e.last.error();
    h.detail = e.last.detail();
    h.age_s = std::chrono::duration<double>(now - e.at).count();
    h.alive = (now - e.at) <= max_age_ && h.state != idl::HEALTH_STOPPING;
    out.push_back(h);
  }
  return out;
}

bool HealthMonitor::alive(const std::string& service) const {
  for (const auto& h : snapshot()) {
    if (h.service == service && h.alive) return true;
  }
  return false;
}

bool HealthMonitor::waitAlive(const std::vector<std::string>& services, std::chrono::milliseconds timeout) const {
  const auto deadline = std::chrono::steady_clock::now() + timeout;
  for (;;) {
    bool all = true;
    for (const auto& s : services) all = all && alive(s);
    if (all) return true;
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

}  // namespace undertow::dds
