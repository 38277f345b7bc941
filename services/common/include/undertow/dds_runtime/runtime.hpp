#pragma once
// The DDS runtime of one service process: a DomainParticipant (localhost-only
// by default), QoS profiles loaded strictly from a Fast DDS XML file, and typed
// writers/readers that validate every sample and count what they send,
// receive and reject (CounterSource).
//
// Besides the generated code (undertow::idl) and the service adapters, this is
// the only place that knows Fast DDS.
//
// Localhost-only participant (the default; RuntimeOptions::participant_profile
// empty): builtin transports off; a UDPv4 transport whose interface whitelist
// is 127.0.0.1 (4 MiB socket buffers) plus the shared-memory transport (so
// large samples between processes of one host go through /dev/shm);
// discovery by unicast only: metatraffic unicast on 127.0.0.1, no multicast
// locators, initial peers 127.0.0.1 for participant ids 0..max_initial_peers-1.
// Nothing binds or sends on the host's real interfaces.
//
// Types: every IDL type is registered on the participant while it is still
// disabled; the participant is enabled (discovery starts) afterwards.
//
// Discovery: Fast DDS 2.9.1 announces a participant (SPDP DATA(p)) 5 times at
// start, then every 3 s; it does not answer a newcomer it has discovered, so
// the newcomer (a fresh `undertow estop`) learnt of this participant only at
// its next periodic announcement: 0-3 s (measured 7 ms .. 3.0 s, bimodal).
// With RuntimeOptions::announce_to_newcomers (default) each participant
// announces itself again when it discovers another one, at once and 10, 30,
// 70 and 150 ms later (the first reaches the newcomer before its endpoint
// discovery is ready often enough that one announcement alone left 2 of 6
// fresh CLIs waiting 2-3 s), by changing one byte of its user_data (Fast DDS
// sends a changed DATA(p) at once), on a thread of its own. Cost: 5 extra
// DATA(p) per participant and newcomer. Measured (loaded host): a fresh
// CLI's command writer matched the gateway's reader 7-160 ms after its
// participant was enabled, once 515 ms (before: 7 ms .. 3 s, bimodal).
//
// Arms (idl/undertow_types.idl, "Several arms on one domain"): with
// RuntimeOptions::arm set, every writer of a type with an `arm` field stamps
// that arm into a sample whose arm is empty, and every reader of such a type
// drops a sample of another non-empty arm before its validator, callback or
// queue (counted in TopicCounters::other_arm, nowhere else). With arm empty
// (the operator CLI, tests) samples are written as given and every arm's are read.
//
// Discovery trace (env UNDERTOW_DDS_TRACE=1, for latency figures such as
// tests/bench/bench_ops estop): one line on stderr per event, "dds-trace:
// EVENT self=PREFIX remote=PREFIX [topic=T] unix_ns=NS" (CLOCK_REALTIME):
// a remote participant discovered / changed / removed, authenticated or
// refused (DDS-Security), and every endpoint match ("writer matched",
// "reader matched", "writer unmatched", "reader unmatched"; self "-").
// PREFIX: the GUID prefix in hex (with DDS-Security its first 6 bytes come
// from the certificate subject's hash, so they name the identity).
//
// Lifetime: the Runtime owns every endpoint it makes. Call shutdown() (or
// destroy the Runtime) BEFORE destroying objects that reader callbacks touch;
// shutdown() deletes all readers, writers, topics, publisher, subscriber and
// the participant (which removes this process's /dev/shm segments).

#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <type_traits>
#include <utility>
#include <string>
#include <vector>

#include <fastdds/dds/core/status/PublicationMatchedStatus.hpp>
#include <fastdds/dds/core/status/SubscriptionMatchedStatus.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/DataWriterListener.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

#include "undertow/dds_runtime/counters.hpp"
#include "undertow/dds_runtime/security.hpp"
#include "undertow/dds_runtime/type_traits.hpp"

namespace eprosima::fastdds::dds {
class DomainParticipant;
class Topic;
}  // namespace eprosima::fastdds::dds

namespace undertow::dds {

namespace detail {
template <typename T, typename = void>
struct HasArm : std::false_type {};
template <typename T>
struct HasArm<T, std::void_t<decltype(std::declval<const T&>().arm())>> : std::true_type {};
}  // namespace detail

/// UNDERTOW_DDS_TRACE set (see the file header); read once.
bool traceEnabled();
/// One trace line on stderr (see the file header).
void traceLine(const char* event, const std::string& self, const std::string& remote, const std::string& topic);
/// A match event of a local endpoint on `topic` with the remote endpoint `remote`.
void traceMatch(const char* event, const eprosima::fastrtps::rtps::InstanceHandle_t& remote, const std::string& topic);

/// True for the IDL types that carry an `arm` field.
template <typename T>
inline constexpr bool kHasArm = detail::HasArm<T>::value;

/// A QoS profile problem: missing/unreadable file, XML parse failure, profile
/// not found. The message names the file and the profile.
class QosError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct RuntimeOptions {
  std::string service;          ///< participant name, e.g. "gateway"
  /// The arm this participant serves (see the file header), "" = none: every arm's samples.
  std::string arm;
  int domain_id = 0;            ///< DDS domain id [0, 232]
  std::string qos_file;         ///< Fast DDS XML with the endpoint profiles (required)
  /// Empty: the built-in localhost-only participant described above. Otherwise a
  /// <participant profile_name=...> in qos_file (e.g. tether deployments).
  std::string participant_profile;
  /// Optional second Fast DDS XML holding the participant profile (and its
  /// transports), loaded as strictly as qos_file: deployments keep addresses
  /// there and share qos_file's endpoint profiles (made from the template
  /// deploy/tether/tether.xml by deploy/tether/fill_addresses.sh). A file that
  /// still has the template's VEHICLE_TETHER_IP or TOPSIDE_TETHER_IP where an
  /// address belongs is a QosError naming the file and the placeholder.
  std::string participant_file;
  int max_initial_peers = 32;   ///< participant ids probed on 127.0.0.1 during discovery
  std::uint32_t udp_buffer_bytes = 4u << 20;   ///< UDP socket send/receive buffer [B]
  std::uint32_t shm_segment_bytes = 8u << 20;  ///< shared-memory segment per participant [B]
  /// Localhost participant only: false = UDPv4 on 127.0.0.1 alone. Fast DDS
  /// 2.9.1's shared-memory transport does not always recover the traffic of a
  /// process restarted after kill -9 (eProsima/Fast-DDS#4728: a restarted
  /// service sometimes never receives a latched sample), so a one-host
  /// deployment that restarts and resumes services should turn it off.
  bool shared_memory = true;
  /// Announce this participant again when another one is discovered (see
  /// "Discovery" above); false = Fast DDS's own schedule only.
  bool announce_to_newcomers = true;
  /// SCHED_FIFO priority (1..99) of the threads the participant starts
  /// (receive, timed events, discovery and the security handshake, reader
  /// listeners such as the gateway's e-stop) and of the announcer: the
  /// calling thread switches to it while it creates and enables the
  /// participant, and back afterwards (threads it starts later keep its own
  /// policy). 0 = inherit. Not permitted (no CAP_SYS_NICE, RLIMIT_RTPRIO
  /// lower): the participant is made anyway on the caller's policy and
  /// threadPriorityProblem() says why. Measured (tests/bench/bench_ops
  /// estop, DDS-Security, load ~9): a fresh CLI's command writer matched the
  /// gateway's reader 13-17 ms after the CLI discovered it with the gateway at
  /// SCHED_FIFO 10, 30-225 ms without.
  int thread_priority = 0;
  /// DDS-Security (security.hpp): validated, then set on the participant QoS
  /// built from the profile or the localhost default. Throws SecurityError.
  SecurityOptions security;
};

/// Returns "" when a sample is acceptable, else the reason it is not.
template <typename T>
using Validator = std::function<std::string(const T&)>;

class Runtime;

/// Base of every endpoint (lets the Runtime own them without knowing T).
class EndpointBase {
 public:
  virtual ~EndpointBase() = default;
  const std::string& topicName() const { return topic_; }
  const TopicCounters& counters() const { return *counters_; }

 protected:
  EndpointBase(std::string topic, std::shared_ptr<TopicCounters> c) : topic_(std::move(topic)), counters_(std::move(c)) {}
  friend class Runtime;
  virtual void destroy() = 0;  ///< deletes the DDS entity (called by the Runtime)
  std::string topic_;
  std::shared_ptr<TopicCounters> counters_;
  std::mutex match_mutex_;
  std::condition_variable match_cv_;
};

/// Typed writer. write() validates first: a rejected sample is counted and
/// not sent.
template <typename T>
class Writer : public EndpointBase, private eprosima::fastdds::dds::DataWriterListener {
 public:
  Writer(std::string topic, std::shared_ptr<TopicCounters> c, Validator<T> v)
      : EndpointBase(std::move(topic), std::move(c)), validator_(std::move(v)) {}
  ~Writer() override { destroy(); }

  /// Sends one sample. Returns false (and fills *reason) if the validator
  /// refused it or DDS failed to write it; both are counted.
  bool write(const T& sample, std::string* reason = nullptr) {
    if constexpr (kHasArm<T>) {
      if (!arm_.empty() && sample.arm().empty()) {
        T stamped = sample;
        stamped.arm(arm_);
        return writeAsIs(stamped, reason);
      }
    }
    return writeAsIs(sample, reason);
  }

  /// Sends an answer on a volatile request/answer topic (trial results,
  /// synthesis answers). The requester's reader can match this writer a
  /// little after its request arrived (discovery is not symmetric in time),
  /// and an answer written before that match never reaches it: with no
  /// reader matched this first waits up to `match_wait` for one (at once
  /// where one is), then writes as write() does. *unmatched: none came (the
  /// answer was written anyway; the caller logs it).
  bool writeAnswer(const T& sample, std::chrono::milliseconds match_wait, bool* unmatched,
                   std::string* reason = nullptr) {
    const bool matched = waitForReaders(1, match_wait);
    if (unmatched != nullptr) *unmatched = !matched;
    return write(sample, reason);
  }

  /// Waits until at least `readers` remote readers are matched.
  bool waitForReaders(int readers, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(match_mutex_);
    return match_cv_.wait_for(lock, timeout, [&] { return counters_->matched.load() >= readers; });
  }
  int matchedReaders() const { return counters_->matched.load(); }
  /// Reliable writers: waits until every matched reader acknowledged every
  /// sample written so far (true), or `timeout` passed (false).
  bool waitForAcknowledgments(std::chrono::milliseconds timeout) {
    if (writer_ == nullptr) return false;
    const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(timeout).count();
    return writer_->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(static_cast<std::int32_t>(ns / 1000000000),
                                                                            static_cast<std::uint32_t>(ns % 1000000000))) ==
           eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK;
  }
  /// Readers ever matched: grows when a (restarted) reader appears.
  std::uint64_t readerMatches() const { return counters_->matches_total.load(); }

 private:
  friend class Runtime;
  bool writeAsIs(const T& sample, std::string* reason) {
    if (validator_) {
      std::string why = validator_(sample);
      if (!why.empty()) {
        counters_->rejected++;
        if (reason) *reason = "rejected before sending on " + topic_ + ": " + why;
        return false;
      }
    }
    if (writer_ == nullptr) {
      counters_->send_failed++;
      if (reason) *reason = "writer for " + topic_ + " is shut down";
      return false;
    }
    auto rc = writer_->write(const_cast<T*>(&sample));
    if (!rc) {
      counters_->send_failed++;
      if (reason) *reason = "DDS write failed on " + topic_;
      return false;
    }
    counters_->sent++;
    return true;
  }
  void destroy() override;
  void on_publication_matched(eprosima::fastdds::dds::DataWriter*,
                              const eprosima::fastdds::dds::PublicationMatchedStatus& info) override {
    if (traceEnabled()) traceMatch(info.current_count_change > 0 ? "writer matched" : "writer unmatched", info.last_subscription_handle, topic_);
    {
      std::lock_guard<std::mutex> lock(match_mutex_);
      counters_->matched = info.current_count;
      if (info.current_count_change > 0) counters_->matches_total += static_cast<std::uint64_t>(info.current_count_change);
    }
    match_cv_.notify_all();
  }
  eprosima::fastdds::dds::DataWriterListener* listener() { return this; }

  Validator<T> validator_;
  std::string arm_;  ///< stamped into samples without one (RuntimeOptions::arm)
  eprosima::fastdds::dds::DataWriter* writer_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
};

/// Typed reader. Every received sample is validated: a rejected sample is
/// counted and dropped. Accepted samples go to the callback (called on the
/// DDS listener thread: keep it short) or, without a callback, to a bounded
/// queue (oldest dropped beyond queue_depth) read with take()/takeIf().
template <typename T>
class Reader : public EndpointBase, private eprosima::fastdds::dds::DataReaderListener {
 public:
  using Callback = std::function<void(const T&)>;
  /// Called when a sample is rejected (topic validator reason); optional.
  using RejectCallback = std::function<void(const std::string& reason)>;

  Reader(std::string topic, std::shared_ptr<TopicCounters> c, Validator<T> v, Callback cb, std::size_t queue_depth)
      : EndpointBase(std::move(topic), std::move(c)), validator_(std::move(v)), callback_(std::move(cb)),
        queue_depth_(queue_depth) {}
  ~Reader() override { destroy(); }

  void onRejected(RejectCallback cb) { reject_cb_ = std::move(cb); }
  /// Called on deadline missed / liveliness changes (for watchdogs).
  void onDeadlineMissed(std::function<void()> cb) { deadline_cb_ = std::move(cb); }

  /// Waits up to `timeout` for a queued sample (FIFO).
  std::optional<T> take(std::chrono::milliseconds timeout) {
    return takeIf([](const T&) { return true; }, timeout);
  }
  /// Waits up to `timeout` for the first queued sample satisfying `pred` and
  /// removes it; others stay queued.
  std::optional<T> takeIf(const std::function<bool(const T&)>& pred, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(queue_mutex_);
    std::optional<T> out;
    queue_cv_.wait_for(lock, timeout, [&] {
      for (auto it = queue_.begin(); it != queue_.end(); ++it) {
        if (pred(*it)) {
          out = std::move(*it);
          queue_.erase(it);
          return true;
        }
      }
      return false;
    });
    return out;
  }
  /// Last accepted sample (also kept when a callback is set).
  std::optional<T> latest() const {
    std::lock_guard<std::mutex> lock(queue_mutex_);
    return latest_;
  }

  bool waitForWriters(int writers, std::chrono::milliseconds timeout) {
    std::unique_lock<std::mutex> lock(match_mutex_);
    return match_cv_.wait_for(lock, timeout, [&] { return counters_->matched.load() >= writers; });
  }
  int matchedWriters() const { return counters_->matched.load(); }
  /// Counts a sample the application refused after taking it (e.g. the
  /// gateway answering a malformed trial request with a rejection).
  void countRejected() { counters_->rejected++; }

 private:
  friend class Runtime;
  void destroy() override;
  eprosima::fastdds::dds::DataReaderListener* listener() { return this; }

  void on_data_available(eprosima::fastdds::dds::DataReader* reader) override {
    eprosima::fastdds::dds::SampleInfo info;
    T sample;
    while (reader->take_next_sample(&sample, &info) == ReturnCodeOk()) {
      if (!info.valid_data) continue;
      if constexpr (kHasArm<T>) {
        if (!arm_.empty() && !sample.arm().empty() && sample.arm() != arm_) {
          counters_->other_arm++;
          continue;
        }
      }
      if (validator_) {
        std::string why = validator_(sample);
        if (!why.empty()) {
          counters_->rejected++;
          if (reject_cb_) reject_cb_(why);
          continue;
        }
      }
      counters_->received++;
      {
        std::lock_guard<std::mutex> lock(queue_mutex_);
        latest_ = sample;
        if (!callback_) {
          queue_.push_back(sample);
          while (queue_.size() > queue_depth_) queue_.pop_front();
        }
      }
      if (callback_) {
        callback_(sample);
      } else {
        queue_cv_.notify_all();
      }
    }
  }
  void on_subscription_matched(eprosima::fastdds::dds::DataReader*,
                               const eprosima::fastdds::dds::SubscriptionMatchedStatus& info) override {
    if (traceEnabled()) traceMatch(info.current_count_change > 0 ? "reader matched" : "reader unmatched", info.last_publication_handle, topic_);
    {
      std::lock_guard<std::mutex> lock(match_mutex_);
      counters_->matched = info.current_count;
    }
    match_cv_.notify_all();
  }
  void on_requested_deadline_missed(eprosima::fastdds::dds::DataReader*,
                                    const eprosima::fastdds::dds::RequestedDeadlineMissedStatus&) override {
    counters_->deadline_missed++;
    if (deadline_cb_) deadline_cb_();
  }
  void on_liveliness_changed(eprosima::fastdds::dds::DataReader*,
                             const eprosima::fastdds::dds::LivelinessChangedStatus& status) override {
    if (status.not_alive_count_change > 0) counters_->liveliness_lost += static_cast<std::uint64_t>(status.not_alive_count_change);
  }
  static eprosima::fastrtps::types::ReturnCode_t ReturnCodeOk() { return eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK; }

  Validator<T> validator_;
  Callback callback_;
  RejectCallback reject_cb_;
  std::function<void()> deadline_cb_;
  std::string arm_;  ///< samples of another non-empty arm are dropped (RuntimeOptions::arm)
  std::size_t queue_depth_;
  mutable std::mutex queue_mutex_;
  std::condition_variable queue_cv_;
  std::deque<T> queue_;
  std::optional<T> latest_;
  eprosima::fastdds::dds::DataReader* reader_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
};

class Runtime : public CounterSource {
 public:
  /// Creates and enables the participant, loads the QoS file strictly.
  /// Throws QosError (file/profile problems) or std::runtime_error (DDS).
  explicit Runtime(RuntimeOptions options);
  ~Runtime() override;
  Runtime(const Runtime&) = delete;
  Runtime& operator=(const Runtime&) = delete;

  /// A writer on `topic` with QoS profile "<profile>_writer". Owned by the Runtime.
  template <typename T>
  Writer<T>& makeWriter(const std::string& topic, const std::string& profile, Validator<T> validator = {}) {
    auto counters = newCounters(topic, "writer");
    auto w = std::make_unique<Writer<T>>(topic, counters, std::move(validator));
    w->arm_ = options_.arm;
    w->publisher_ = publisher();
    w->writer_ = createWriter(topic, TypeTraits<T>::typeName(), profile, w->listener());
    Writer<T>& ref = *w;
    own(std::move(w));
    return ref;
  }

  /// A reader on `topic` with QoS profile "<profile>_reader". Owned by the Runtime.
  template <typename T>
  Reader<T>& makeReader(const std::string& topic, const std::string& profile, Validator<T> validator = {},
                        typename Reader<T>::Callback callback = {}, std::size_t queue_depth = 64) {
    auto counters = newCounters(topic, "reader");
    auto r = std::make_unique<Reader<T>>(topic, counters, std::move(validator), std::move(callback), queue_depth);
    r->arm_ = options_.arm;
    r->subscriber_ = subscriber();
    Reader<T>& ref = *r;
    // Own first: the listener may fire as soon as the reader exists.
    auto* listener = r->listener();
    own(std::move(r));
    ref.reader_ = createReader(topic, TypeTraits<T>::typeName(), profile, listener);
    return ref;
  }

  /// Deletes every endpoint and DDS entity (idempotent).
  void shutdown();

  std::vector<TopicCounterSnapshot> counterSnapshot() const override;
  const RuntimeOptions& options() const { return options_; }
  /// When this participant first discovered another one (nullopt: none yet,
  /// or announce_to_newcomers off: no listener). For latency figures.
  std::optional<std::chrono::steady_clock::time_point> firstParticipantDiscovered() const;
  /// When another participant was first authenticated (DDS-Security; nullopt:
  /// none yet, security off, or announce_to_newcomers off). For latency figures.
  std::optional<std::chrono::steady_clock::time_point> firstParticipantAuthenticated() const;
  /// This participant's GUID prefix in hex (the trace's PREFIX); "" once shut down.
  std::string guidPrefix() const;
  /// "" when RuntimeOptions::thread_priority was applied (or is 0), else why not.
  const std::string& threadPriorityProblem() const { return thread_priority_problem_; }

  /// Checks that `file` exists and parses as XML and that Fast DDS accepts it;
  /// throws QosError naming the file otherwise. Idempotent per file.
  static void loadQosFile(const std::string& file);

 private:
  std::shared_ptr<TopicCounters> newCounters(const std::string& topic, const std::string& direction);
  void own(std::unique_ptr<EndpointBase> endpoint);
  eprosima::fastdds::dds::Publisher* publisher();
  eprosima::fastdds::dds::Subscriber* subscriber();
  eprosima::fastdds::dds::Topic* topic(const std::string& name, const std::string& type_name);
  eprosima::fastdds::dds::DataWriter* createWriter(const std::string& topic, const std::string& type_name,
                                                   const std::string& profile,
                                                   eprosima::fastdds::dds::DataWriterListener* listener);
  eprosima::fastdds::dds::DataReader* createReader(const std::string& topic, const std::string& type_name,
                                                   const std::string& profile,
                                                   eprosima::fastdds::dds::DataReaderListener* listener);

  RuntimeOptions options_;
  std::string thread_priority_problem_;
  /// Re-announces this participant when a new one appears (see the file header).
  std::unique_ptr<class NewcomerAnnouncer> announcer_;
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  eprosima::fastdds::dds::Publisher* publisher_ = nullptr;
  eprosima::fastdds::dds::Subscriber* subscriber_ = nullptr;
  std::vector<std::pair<std::string, eprosima::fastdds::dds::Topic*>> topics_;
  std::vector<std::unique_ptr<EndpointBase>> endpoints_;
  struct CounterEntry {
    std::string topic, direction;
    std::shared_ptr<TopicCounters> counters;
  };
  mutable std::mutex counters_mutex_;
  std::vector<CounterEntry> counter_entries_;
};

template <typename T>
void Writer<T>::destroy() {
  if (writer_ != nullptr && publisher_ != nullptr) {
    writer_->set_listener(nullptr);
    publisher_->delete_datawriter(writer_);
  }
  writer_ = nullptr;
}

template <typename T>
void Reader<T>::destroy() {
  if (reader_ != nullptr && subscriber_ != nullptr) {
    reader_->set_listener(nullptr);
    subscriber_->delete_datareader(reader_);
  }
  reader_ = nullptr;
}

}  // namespace undertow::dds
