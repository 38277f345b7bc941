#pragma once
// The metrics facade: a registry that hands out cheap update handles.
//
//   auto registry = std::make_shared<metrics::AtomicRegistry>(metrics::Labels{{"service", "gateway"}});
//   metrics::Counter started = registry->counter(catalog::gatewayTrialsStarted());
//   metrics::Histogram period = registry->histogram(catalog::gatewayControlPeriod());
//   ... in the control loop:  started.inc();  period.observe(dt_s);
//
// Registration (counter()/gauge()/histogram()) validates the spec (see
// metric_spec.hpp), takes a mutex and may allocate: do it at start-up.
// Updates through a handle are lock-free atomics on a cell of their own (one
// cache line per cell), never allocate and never wait for a scrape, so a
// control loop can call them. Registering the same spec with the same labels
// again returns a handle to the same cell; the same name with a different
// spec is an error.
//
// Handles are plain pointers to cells owned by the registry: they stay valid
// as long as the registry lives. A default-constructed handle (and every
// handle of NullRegistry) is a no-op, for cores and tests that do not export.
//
// No Prometheus here: undertow::metrics_prometheus (services/metrics) reads
// AtomicRegistry::snapshot() on every scrape.

#include <atomic>
#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "undertow/metrics/metric_spec.hpp"

namespace undertow::metrics {

namespace detail {

static_assert(std::atomic<double>::is_always_lock_free, "metrics need lock-free atomic<double>");
static_assert(std::atomic<std::uint64_t>::is_always_lock_free, "metrics need lock-free atomic<uint64_t>");

inline void atomicAdd(std::atomic<double>& target, double amount) {
  double expected = target.load(std::memory_order_relaxed);
  while (!target.compare_exchange_weak(expected, expected + amount, std::memory_order_relaxed,
                                       std::memory_order_relaxed)) {
  }
}

struct alignas(64) ScalarCell {
  std::atomic<double> value{0.0};
  const std::string* metric_name = nullptr;
};

struct alignas(64) HistogramCell {
  explicit HistogramCell(const std::vector<double>& bounds, const std::string& name);
  const std::vector<double>* upper_bounds;  ///< finite bounds; bucket_counts has one more (+Inf)
  std::unique_ptr<std::atomic<std::uint64_t>[]> bucket_counts;  ///< per bucket, not cumulative
  std::atomic<double> sum{0.0};
  const std::string* metric_name;
};

[[noreturn]] void throwBadIncrement(const std::string& metric_name, double amount);
[[noreturn]] void throwBadObservation(const std::string& metric_name, double value);

}  // namespace detail

/// Monotonic count. inc(amount) with amount finite and >= 0.
class Counter {
 public:
  Counter() = default;
  explicit Counter(detail::ScalarCell* cell) : cell_(cell) {}
  /// Adds `amount` (default 1). Throws MetricsError if amount is negative or not finite.
  void inc(double amount = 1.0) const {
    if (cell_ == nullptr) return;
    if (!(amount >= 0.0 && std::isfinite(amount))) detail::throwBadIncrement(*cell_->metric_name, amount);
    detail::atomicAdd(cell_->value, amount);
  }
  /// Current value (0 for a null handle).
  double value() const { return cell_ ? cell_->value.load(std::memory_order_relaxed) : 0.0; }
  /// Raises the value to `total` when below it, never lowers it: a counter
  /// that mirrors a count kept elsewhere (copied in a collect hook). Not for
  /// concurrent use with inc() on the same counter.
  void raiseTo(double total) const {
    const double delta = total - value();
    if (delta > 0.0) inc(delta);
  }
  bool isNull() const { return cell_ == nullptr; }

 private:
  detail::ScalarCell* cell_ = nullptr;
};

/// A value that goes up and down. Any double, NaN included (NaN reads as
/// "unknown" on a dashboard).
class Gauge {
 public:
  Gauge() = default;
  explicit Gauge(detail::ScalarCell* cell) : cell_(cell) {}
  void set(double value) const {
    if (cell_ != nullptr) cell_->value.store(value, std::memory_order_relaxed);
  }
  void add(double amount) const {
    if (cell_ != nullptr) detail::atomicAdd(cell_->value, amount);
  }
  void inc() const { add(1.0); }
  void dec() const { add(-1.0); }
  double value() const { return cell_ ? cell_->value.load(std::memory_order_relaxed) : 0.0; }
  bool isNull() const { return cell_ == nullptr; }

 private:
  detail::ScalarCell* cell_ = nullptr;
};

/// Distribution of observations over fixed buckets (upper bounds inclusive,
/// Prometheus `le` semantics: v <= bound).
class Histogram {
 public:
  Histogram() = default;
  explicit Histogram(detail::HistogramCell* cell) : cell_(cell) {}
  /// Records `value`. Throws MetricsError if value is NaN.
  void observe(double value) const {
    if (cell_ == nullptr) return;
    if (std::isnan(value)) detail::throwBadObservation(*cell_->metric_name, value);
    const std::vector<double>& bounds = *cell_->upper_bounds;
    std::size_t bucket = 0;
    while (bucket < bounds.size() && value > bounds[bucket]) ++bucket;
    cell_->bucket_counts[bucket].fetch_add(1, std::memory_order_relaxed);
    detail::atomicAdd(cell_->sum, value);
  }
  bool isNull() const { return cell_ == nullptr; }

 private:
  detail::HistogramCell* cell_ = nullptr;
};

/// Where services register metrics. Implementations: AtomicRegistry
/// (exportable), NullRegistry (validates, stores nothing).
class MetricsRegistry {
 public:
  virtual ~MetricsRegistry() = default;
  /// `labels` must name exactly spec.label_names, minus those the registry
  /// fills from its constant labels (e.g. `service`). Throws MetricsError on a
  /// bad spec, a kind mismatch, missing/unknown labels, or a name registered
  /// before with a different spec.
  virtual Counter counter(const MetricSpec& spec, const Labels& labels = {}) = 0;
  virtual Gauge gauge(const MetricSpec& spec, const Labels& labels = {}) = 0;
  virtual Histogram histogram(const MetricSpec& spec, const Labels& labels = {}) = 0;
};

/// Checks everything AtomicRegistry checks, returns no-op handles.
class NullRegistry final : public MetricsRegistry {
 public:
  explicit NullRegistry(Labels constant_labels = {});
  Counter counter(const MetricSpec& spec, const Labels& labels = {}) override;
  Gauge gauge(const MetricSpec& spec, const Labels& labels = {}) override;
  Histogram histogram(const MetricSpec& spec, const Labels& labels = {}) override;

 private:
  Labels constant_labels_;
};

/// One labelled series of a family at snapshot time.
struct SeriesSnapshot {
  Labels labels;
  double value = 0.0;  ///< counter/gauge
  std::vector<std::uint64_t> cumulative_counts;  ///< histogram: per bound, then +Inf (== count)
  double sum = 0.0;  ///< histogram
  std::uint64_t count = 0;  ///< histogram
};

struct FamilySnapshot {
  MetricSpec spec;
  std::vector<SeriesSnapshot> series;  ///< in label order
};

/// Registry with atomic cells, readable by an exporter at any time.
class AtomicRegistry final : public MetricsRegistry {
 public:
  /// `constant_labels` fill the labels of that name in every spec that has
  /// them (typically {"service", "<name>"}); a caller may not override them.
  explicit AtomicRegistry(Labels constant_labels = {});
  ~AtomicRegistry() override;
  AtomicRegistry(const AtomicRegistry&) = delete;
  AtomicRegistry& operator=(const AtomicRegistry&) = delete;

  Counter counter(const MetricSpec& spec, const Labels& labels = {}) override;
  Gauge gauge(const MetricSpec& spec, const Labels& labels = {}) override;
  Histogram histogram(const MetricSpec& spec, const Labels& labels = {}) override;

  /// Runs every collect hook, then copies every family (sorted by name).
  /// Concurrent updates land in this snapshot or the next one; a histogram's
  /// count is the sum of its buckets, so `_count` == `le="+Inf"` always.
  std::vector<FamilySnapshot> snapshot() const;

  /// `hook` runs at the start of every snapshot() (e.g. to refresh CPU time,
  /// or copy counters kept elsewhere), on the scraping thread, without the
  /// registry's lock: it may register metrics and update handles.
  void addCollectHook(std::function<void()> hook);

  const Labels& constantLabels() const { return constant_labels_; }

 private:
  struct Family;
  Family& familyFor(const MetricSpec& spec);
  /// The cell of a counter or gauge series (created on first use).
  detail::ScalarCell* scalarCell(const MetricSpec& spec, const Labels& labels, MetricKind kind);

  Labels constant_labels_;
  mutable std::mutex mutex_;       ///< families_, collect_hooks_
  mutable std::mutex hooks_mutex_;  ///< one snapshot's hooks at a time (they read-modify-write)
  std::vector<std::unique_ptr<Family>> families_;
  std::vector<std::function<void()>> collect_hooks_;
};

}  // namespace undertow::metrics
