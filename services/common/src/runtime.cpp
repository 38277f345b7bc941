#include "undertow/dds_runtime/runtime.hpp"

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <thread>
#include <set>
#include <sstream>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantFactoryQos.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <tinyxml2.h>

#include "undertow/config/realtime_priority.hpp"

namespace undertow::dds {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace {

std::string prefixHex(const eprosima::fastrtps::rtps::GuidPrefix_t& p) {
  char out[2 * eprosima::fastrtps::rtps::GuidPrefix_t::size + 1] = {};
  for (std::size_t i = 0; i < eprosima::fastrtps::rtps::GuidPrefix_t::size; ++i)
    std::snprintf(out + 2 * i, 3, "%02x", static_cast<unsigned>(p.value[i]));
  return out;
}

std::mutex& factoryMutex() {
  static std::mutex m;
  return m;
}

void registerAllTypes(fdds::DomainParticipant* p) {
  auto reg = [p](fdds::TopicDataType* t) {
    fdds::TypeSupport ts(t);
    if (p->register_type(ts) != ReturnCode_t::RETCODE_OK) {
      throw std::runtime_error("DDS: cannot register type " + ts.get_type_name());
    }
  };
  reg(new TypeTraits<idl::JointState>::PubSubType());
  reg(new TypeTraits<idl::TrialRequest>::PubSubType());
  reg(new TypeTraits<idl::TrialResult>::PubSubType());
  reg(new TypeTraits<idl::LearnedPattern>::PubSubType());
  reg(new TypeTraits<idl::RefinementRequest>::PubSubType());
  reg(new TypeTraits<idl::DynamicsSignature>::PubSubType());
  reg(new TypeTraits<idl::SignatureRequest>::PubSubType());
  reg(new TypeTraits<idl::SynthesisRequest>::PubSubType());
  reg(new TypeTraits<idl::TorquePattern>::PubSubType());
  reg(new TypeTraits<idl::PlanRequest>::PubSubType());
  reg(new TypeTraits<idl::Plan>::PubSubType());
  reg(new TypeTraits<idl::CampaignCommand>::PubSubType());
  reg(new TypeTraits<idl::CampaignReport>::PubSubType());
  reg(new TypeTraits<idl::Heartbeat>::PubSubType());
}

fdds::DomainParticipantQos localhostParticipantQos(const RuntimeOptions& o) {
  using namespace eprosima::fastdds::rtps;
  fdds::DomainParticipantQos qos = fdds::PARTICIPANT_QOS_DEFAULT;
  qos.name(o.service);
  qos.transport().use_builtin_transports = false;

  auto udp = std::make_shared<UDPv4TransportDescriptor>();
  udp->interfaceWhiteList = {"127.0.0.1"};
  udp->sendBufferSize = o.udp_buffer_bytes;
  udp->receiveBufferSize = o.udp_buffer_bytes;
  udp->maxInitialPeersRange = static_cast<std::uint32_t>(o.max_initial_peers);
  if (o.shared_memory) {
    auto shm = std::make_shared<SharedMemTransportDescriptor>();
    shm->segment_size(o.shm_segment_bytes);
    shm->maxInitialPeersRange = static_cast<std::uint32_t>(o.max_initial_peers);
    qos.transport().user_transports.push_back(shm);
  }
  qos.transport().user_transports.push_back(udp);
  qos.transport().send_socket_buffer_size = o.udp_buffer_bytes;
  qos.transport().listen_socket_buffer_size = o.udp_buffer_bytes;

  eprosima::fastrtps::rtps::Locator_t loopback;
  loopback.kind = LOCATOR_KIND_UDPv4;
  eprosima::fastrtps::rtps::IPLocator::setIPv4(loopback, 127, 0, 0, 1);
  loopback.port = 0;  // filled from domain id and participant id
  auto& builtin = qos.wire_protocol().builtin;
  builtin.metatrafficMulticastLocatorList.clear();
  builtin.metatrafficUnicastLocatorList.clear();
  builtin.metatrafficUnicastLocatorList.push_back(loopback);
  builtin.initialPeersList.clear();
  builtin.initialPeersList.push_back(loopback);
  qos.wire_protocol().default_multicast_locator_list.clear();
  qos.wire_protocol().default_unicast_locator_list.clear();
  return qos;
}

void refuseTemplatePlaceholders(const std::string& file) {
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  for (const char* placeholder : {"VEHICLE_TETHER_IP", "TOPSIDE_TETHER_IP"}) {
    if (text.str().find(std::string(">") + placeholder + "<") == std::string::npos) continue;
    throw QosError("DDS participant file '" + file + "': still holds the template's placeholder " + placeholder +
                   " where an address belongs; write this tether's addresses: deploy/tether/fill_addresses.sh "
                   "VEHICLE_IP TOPSIDE_IP > FILE");
  }
}

}  // namespace

class NewcomerAnnouncer;
namespace {
/// The announcer's entity lock (no lock without an announcer).
std::unique_lock<std::mutex> entityLock(NewcomerAnnouncer* announcer);
}  // namespace

/// RuntimeOptions::announce_to_newcomers (runtime.hpp, "Discovery").
class NewcomerAnnouncer final : public fdds::DomainParticipantListener {
 public:
  NewcomerAnnouncer() : thread_([this] { run(); }) {}
  ~NewcomerAnnouncer() override {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    cv_.notify_all();
    thread_.join();
  }
  /// From here on (the participant enabled) announcements run, a discovery
  /// made before included.
  void attach(fdds::DomainParticipant* p) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      participant_ = p;
    }
    cv_.notify_all();
  }
  /// Held around every entity creation and around the announcement: Fast DDS
  /// 2.9.1's set_qos (RTPSParticipantImpl::update_attributes) reads the
  /// participant's locators while a new endpoint may add to them; run
  /// concurrently, it asserted on a garbage locator ("Unexpected locator kind")
  /// in a gateway starting its endpoints while it discovered a peer.
  std::mutex& entities() { return entities_; }
  std::optional<std::chrono::steady_clock::time_point> firstDiscovery() {
    std::lock_guard<std::mutex> lock(mutex_);
    return first_discovery_;
  }
  /// After this, no announcement runs or starts (waits for a running one).
  void detach() {
    std::unique_lock<std::mutex> lock(mutex_);
    participant_ = nullptr;
    pending_ = false;
    cv_.wait(lock, [this] { return !busy_; });
  }
  std::optional<std::chrono::steady_clock::time_point> firstAuthentication() {
    std::lock_guard<std::mutex> lock(mutex_);
    return first_authentication_;
  }
  void on_participant_discovery(fdds::DomainParticipant* p, eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override {
    if (traceEnabled()) {
      static const char* const kStatus[] = {"discovered", "changed", "removed", "dropped", "ignored"};
      const auto s = static_cast<std::size_t>(info.status);
      trace(p, s < sizeof kStatus / sizeof kStatus[0] ? kStatus[s] : "?", info.info.m_guid.guidPrefix);
    }
    if (info.status != eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DISCOVERED_PARTICIPANT) return;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!first_discovery_) first_discovery_ = std::chrono::steady_clock::now();
      pending_ = true;
    }
    cv_.notify_all();
  }
  void onParticipantAuthentication(fdds::DomainParticipant* p, eprosima::fastrtps::rtps::ParticipantAuthenticationInfo&& info) override {
    const bool ok = info.status == eprosima::fastrtps::rtps::ParticipantAuthenticationInfo::AUTHORIZED_PARTICIPANT;
    if (traceEnabled()) trace(p, ok ? "authenticated" : "unauthorized", info.guid.guidPrefix);
    if (!ok) return;
    std::lock_guard<std::mutex> lock(mutex_);
    if (!first_authentication_) first_authentication_ = std::chrono::steady_clock::now();
  }

 private:
  static void trace(fdds::DomainParticipant* p, const char* event, const eprosima::fastrtps::rtps::GuidPrefix_t& remote) {
    traceLine(event, p != nullptr ? prefixHex(p->guid().guidPrefix) : std::string("?"), prefixHex(remote), "");
  }
  void run() {
    static constexpr std::chrono::milliseconds kRepeats[] = {std::chrono::milliseconds(10), std::chrono::milliseconds(20),
                                                             std::chrono::milliseconds(40), std::chrono::milliseconds(80)};
    std::unique_lock<std::mutex> lock(mutex_);
    int left = 0;
    while (true) {
      const auto ready = [this] { return stop_ || (pending_ && participant_ != nullptr); };
      if (left > 0) {
        cv_.wait_for(lock, kRepeats[sizeof kRepeats / sizeof kRepeats[0] - static_cast<std::size_t>(left)], ready);
      } else {
        cv_.wait(lock, ready);
      }
      if (stop_) return;
      if (pending_) {
        left = static_cast<int>(sizeof kRepeats / sizeof kRepeats[0]);
      } else if (left > 0) {
        --left;
      }
      pending_ = false;
      fdds::DomainParticipant* p = participant_;
      if (p == nullptr) {
        left = 0;
        continue;
      }
      busy_ = true;
      const unsigned generation = ++generation_;
      lock.unlock();
      {
        std::lock_guard<std::mutex> entities(entities_);
        fdds::DomainParticipantQos qos;
        if (p->get_qos(qos) == ReturnCode_t::RETCODE_OK) {
          std::vector<eprosima::fastrtps::rtps::octet> data(1, static_cast<eprosima::fastrtps::rtps::octet>(generation));
          qos.user_data().setValue(data);
          p->set_qos(qos);
        }
      }
      lock.lock();
      busy_ = false;
      cv_.notify_all();
    }
  }
  std::mutex mutex_;
  std::mutex entities_;
  std::condition_variable cv_;
  bool pending_ = false, stop_ = false, busy_ = false;
  unsigned generation_ = 0;
  std::optional<std::chrono::steady_clock::time_point> first_discovery_, first_authentication_;
  fdds::DomainParticipant* participant_ = nullptr;
  std::thread thread_;
};

namespace {
std::unique_lock<std::mutex> entityLock(NewcomerAnnouncer* announcer) {
  return announcer != nullptr ? std::unique_lock<std::mutex>(announcer->entities()) : std::unique_lock<std::mutex>();
}
}  // namespace

void Runtime::loadQosFile(const std::string& file) {
  static std::mutex loaded_mutex;
  static std::set<std::string> loaded;
  std::error_code ec;
  if (file.empty()) throw QosError("DDS QoS profile file: no file given (dds.qos_file)");
  if (!std::filesystem::is_regular_file(file, ec)) {
    throw QosError("DDS QoS profile file '" + file + "': not found or not a regular file");
  }
  const std::string canonical = std::filesystem::canonical(file, ec).string();
  std::lock_guard<std::mutex> lock(loaded_mutex);
  if (loaded.count(canonical)) return;
  tinyxml2::XMLDocument doc;
  if (doc.LoadFile(file.c_str()) != tinyxml2::XML_SUCCESS) {
    throw QosError("DDS QoS profile file '" + file + "': XML parse error at line " +
                   std::to_string(doc.ErrorLineNum()) + ": " + (doc.ErrorStr() ? doc.ErrorStr() : "?"));
  }
  if (fdds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(file) != ReturnCode_t::RETCODE_OK) {
    throw QosError("DDS QoS profile file '" + file + "': rejected by Fast DDS (invalid profile XML; see its log)");
  }
  loaded.insert(canonical);
}

Runtime::Runtime(RuntimeOptions options) : options_(std::move(options)) {
  if (options_.domain_id < 0 || options_.domain_id > 232) {
    throw std::invalid_argument("DDS domain id " + std::to_string(options_.domain_id) + " outside [0, 232]");
  }
  // No implicit profile file from the working directory: only ours counts.
  ::setenv("SKIP_DEFAULT_XML_FILE", "1", 1);
  loadQosFile(options_.qos_file);
  if (!options_.participant_file.empty()) {
    refuseTemplatePlaceholders(options_.participant_file);
    loadQosFile(options_.participant_file);
  }

  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantQos pqos;
  if (options_.participant_profile.empty()) {
    pqos = localhostParticipantQos(options_);
  } else if (factory->get_participant_qos_from_profile(options_.participant_profile, pqos) != ReturnCode_t::RETCODE_OK) {
    throw QosError("DDS QoS profile file '" +
                   (options_.participant_file.empty() ? options_.qos_file : options_.participant_file) +
                   "': participant profile '" + options_.participant_profile + "' not found");
  } else {
    pqos.name(options_.service);
  }
  validateSecurityFiles(options_.security, options_.domain_id);
  applySecurity(pqos, options_.security);
  checkHandshakeFits(pqos, options_.security,
                     options_.participant_file.empty() ? options_.qos_file : options_.participant_file);
  // Every thread the participant (and the announcer) starts inherits it.
  const config::ScopedRealtimePriority fifo(options_.thread_priority, "the DDS threads");
  if (!fifo.error().empty()) {
    thread_priority_problem_ = fifo.error() + " (needs root, CAP_SYS_NICE or RLIMIT_RTPRIO >= " +
                               std::to_string(options_.thread_priority) + ")";
  }
  {
    // Create disabled, register every type, then enable (discovery starts).
    std::lock_guard<std::mutex> lock(factoryMutex());
    fdds::DomainParticipantFactoryQos fq;
    factory->get_qos(fq);
    fq.entity_factory().autoenable_created_entities = false;
    factory->set_qos(fq);
    if (options_.announce_to_newcomers) announcer_ = std::make_unique<NewcomerAnnouncer>();
    participant_ = factory->create_participant(static_cast<fdds::DomainId_t>(options_.domain_id), pqos, announcer_.get(),
                                               fdds::StatusMask::none());
    fq.entity_factory().autoenable_created_entities = true;
    factory->set_qos(fq);
  }
  if (participant_ == nullptr && options_.security.enabled) {
    throw SecurityError("DDS security: Fast DDS refused the security configuration of '" + options_.service +
                        "' (certificate '" + options_.security.certificate + "'; see its log)");
  }
  if (participant_ == nullptr) {
    throw std::runtime_error("DDS: cannot create participant for '" + options_.service + "' on domain " +
                             std::to_string(options_.domain_id));
  }
  try {
    registerAllTypes(participant_);
    if (participant_->enable() != ReturnCode_t::RETCODE_OK) {
      if (options_.security.enabled) {
        throw SecurityError("DDS security: Fast DDS refused the security configuration of '" + options_.service +
                            "' (certificate '" + options_.security.certificate + "', permissions '" +
                            options_.security.permissions + "'; see its log)");
      }
      throw std::runtime_error("DDS: cannot enable participant");
    }
    if (announcer_) announcer_->attach(participant_);
  } catch (...) {
    shutdown();
    throw;
  }
}

Runtime::~Runtime() { shutdown(); }

std::optional<std::chrono::steady_clock::time_point> Runtime::firstParticipantDiscovered() const {
  return announcer_ ? announcer_->firstDiscovery() : std::nullopt;
}

std::optional<std::chrono::steady_clock::time_point> Runtime::firstParticipantAuthenticated() const {
  return announcer_ ? announcer_->firstAuthentication() : std::nullopt;
}

std::string Runtime::guidPrefix() const { return participant_ != nullptr ? prefixHex(participant_->guid().guidPrefix) : std::string(); }

bool traceEnabled() {
  static const bool on = [] {
    const char* v = std::getenv("UNDERTOW_DDS_TRACE");
    return v != nullptr && *v != '\0' && std::string(v) != "0";
  }();
  return on;
}

void traceLine(const char* event, const std::string& self, const std::string& remote, const std::string& topic) {
  const long long ns = std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::system_clock::now().time_since_epoch()).count();
  std::fprintf(stderr, "dds-trace: %s self=%s remote=%s%s%s unix_ns=%lld\n", event, self.c_str(), remote.c_str(),
               topic.empty() ? "" : " topic=", topic.c_str(), ns);
}

void traceMatch(const char* event, const eprosima::fastrtps::rtps::InstanceHandle_t& remote, const std::string& topic) {
  eprosima::fastrtps::rtps::GuidPrefix_t prefix;
  for (std::size_t i = 0; i < eprosima::fastrtps::rtps::GuidPrefix_t::size; ++i) prefix.value[i] = remote.value[i];
  traceLine(event, "-", prefixHex(prefix), topic);
}

void Runtime::shutdown() {
  if (announcer_) announcer_->detach();
  for (auto it = endpoints_.rbegin(); it != endpoints_.rend(); ++it) (*it)->destroy();
  endpoints_.clear();
  if (participant_ == nullptr) return;
  for (auto& t : topics_) participant_->delete_topic(t.second);
  topics_.clear();
  if (publisher_) participant_->delete_publisher(publisher_);
  if (subscriber_) participant_->delete_subscriber(subscriber_);
  publisher_ = nullptr;
  subscriber_ = nullptr;
  participant_->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
  participant_ = nullptr;
}

std::shared_ptr<TopicCounters> Runtime::newCounters(const std::string& topic, const std::string& direction) {
  auto c = std::make_shared<TopicCounters>();
  std::lock_guard<std::mutex> lock(counters_mutex_);
  counter_entries_.push_back({topic, direction, c});
  return c;
}

void Runtime::own(std::unique_ptr<EndpointBase> endpoint) { endpoints_.push_back(std::move(endpoint)); }

std::vector<TopicCounterSnapshot> Runtime::counterSnapshot() const {
  std::lock_guard<std::mutex> lock(counters_mutex_);
  std::vector<TopicCounterSnapshot> out;
  for (const auto& e : counter_entries_) {
    TopicCounterSnapshot s;
    s.topic = e.topic;
    s.direction = e.direction;
    s.sent = e.counters->sent;
    s.send_failed = e.counters->send_failed;
    s.received = e.counters->received;
    s.rejected = e.counters->rejected;
    s.other_arm = e.counters->other_arm;
    s.deadline_missed = e.counters->deadline_missed;
    s.liveliness_lost = e.counters->liveliness_lost;
    s.matched = e.counters->matched;
    out.push_back(std::move(s));
  }
  return out;
}

fdds::Publisher* Runtime::publisher() {
  if (participant_ == nullptr) throw std::runtime_error("DDS runtime is shut down");
  if (publisher_ == nullptr) {
    auto lock = entityLock(announcer_.get());
    publisher_ = participant_->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
    if (publisher_ == nullptr) throw std::runtime_error("DDS: cannot create publisher");
  }
  return publisher_;
}

fdds::Subscriber* Runtime::subscriber() {
  if (participant_ == nullptr) throw std::runtime_error("DDS runtime is shut down");
  if (subscriber_ == nullptr) {
    auto lock = entityLock(announcer_.get());
    subscriber_ = participant_->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
    if (subscriber_ == nullptr) throw std::runtime_error("DDS: cannot create subscriber");
  }
  return subscriber_;
}

fdds::Topic* Runtime::topic(const std::string& name, const std::string& type_name) {
  for (auto& t : topics_) {
    if (t.first == name) {
      if (t.second->get_type_name() != type_name) {
        throw std::runtime_error("DDS topic '" + name + "' already used with type " + t.second->get_type_name());
      }
      return t.second;
    }
  }
  fdds::Topic* t = nullptr;
  {
    auto lock = entityLock(announcer_.get());
    t = participant_->create_topic(name, type_name, fdds::TOPIC_QOS_DEFAULT);
  }
  if (t == nullptr) throw std::runtime_error("DDS: cannot create topic '" + name + "' of type " + type_name);
  topics_.emplace_back(name, t);
  return t;
}

fdds::DataWriter* Runtime::createWriter(const std::string& topic_name, const std::string& type_name,
                                        const std::string& profile, fdds::DataWriterListener* listener) {
  fdds::Publisher* pub = publisher();
  fdds::DataWriterQos qos;
  const std::string full = profile + "_writer";
  if (pub->get_datawriter_qos_from_profile(full, qos) != ReturnCode_t::RETCODE_OK) {
    throw QosError("DDS QoS profile file '" + options_.qos_file + "': data_writer profile '" + full +
                   "' not found (topic " + topic_name + ")");
  }
  fdds::Topic* t = topic(topic_name, type_name);
  fdds::DataWriter* w = nullptr;
  {
    auto lock = entityLock(announcer_.get());
    w = pub->create_datawriter(t, qos, listener);
  }
  if (w == nullptr) {
    throw std::runtime_error("DDS: cannot create writer on '" + topic_name + "' with profile '" + full +
                             "' (inconsistent QoS?)");
  }
  return w;
}

fdds::DataReader* Runtime::createReader(const std::string& topic_name, const std::string& type_name,
                                        const std::string& profile, fdds::DataReaderListener* listener) {
  fdds::Subscriber* sub = subscriber();
  fdds::DataReaderQos qos;
  const std::string full = profile + "_reader";
  if (sub->get_datareader_qos_from_profile(full, qos) != ReturnCode_t::RETCODE_OK) {
    throw QosError("DDS QoS profile file '" + options_.qos_file + "': data_reader profile '" + full +
                   "' not found (topic " + topic_name + ")");
  }
  fdds::Topic* t = topic(topic_name, type_name);
  fdds::DataReader* r = nullptr;
  {
    auto lock = entityLock(announcer_.get());
    r = sub->create_datareader(t, qos, listener);
  }
  if (r == nullptr) {
    throw std::runtime_error("DDS: cannot create reader on '" + topic_name + "' with profile '" + full +
                             "' (inconsistent QoS?)");
  }
  return r;
}

}  // namespace undertow::dds
