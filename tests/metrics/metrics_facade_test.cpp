// Unit tests of the metrics facade: naming rules, labels, registration,
// concurrent updates, histogram buckets, the catalog.
#include <gtest/gtest.h>

#include <thread>

#include "undertow/metrics/catalog.hpp"
#include "undertow/metrics/registry.hpp"

namespace m = undertow::metrics;

namespace {

m::MetricSpec gaugeSpec(std::string name, std::string unit = "", std::vector<std::string> labels = {}) {
  return m::MetricSpec{std::move(name), "help", m::MetricKind::gauge, std::move(unit), std::move(labels), {}};
}

m::MetricSpec counterSpec(std::string name, std::string unit = "", std::vector<std::string> labels = {}) {
  return m::MetricSpec{std::move(name), "help", m::MetricKind::counter, std::move(unit), std::move(labels), {}};
}

m::MetricSpec histogramSpec(std::string name, std::vector<double> buckets) {
  return m::MetricSpec{std::move(name), "help", m::MetricKind::histogram, "seconds", {}, std::move(buckets)};
}

// The message must name the metric and contain `fragment`.
void expectRejected(const m::MetricSpec& spec, const std::string& fragment) {
  try {
    m::validateSpec(spec);
    FAIL() << "accepted " << spec.name;
  } catch (const m::MetricsError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(spec.name), std::string::npos) << msg;
    EXPECT_NE(msg.find(fragment), std::string::npos) << "expected '" << fragment << "' in: " << msg;
  }
}

}  // namespace

TEST(MetricNaming, AcceptsConventionalNames) {
  EXPECT_NO_THROW(m::validateSpec(gaugeSpec("undertow_planner_optimal_duration_seconds", "seconds")));
  EXPECT_NO_THROW(m::validateSpec(counterSpec("undertow_process_cpu_seconds_total", "seconds")));
  EXPECT_NO_THROW(m::validateSpec(counterSpec("undertow_gateway_trials_started_total")));
  EXPECT_NO_THROW(m::validateSpec(gaugeSpec("undertow_gateway_peak_current_ratio", "ratio", {"joint"})));
  EXPECT_NO_THROW(m::validateSpec(histogramSpec("undertow_x_duration_seconds", {0.1, 1.0})));
}

TEST(MetricNaming, RejectsBrokenConventions) {
  expectRejected(gaugeSpec("undertowPlannerTime"), "snake_case");
  expectRejected(gaugeSpec("undertow_planner__time"), "snake_case");
  expectRejected(gaugeSpec("undertow_planner_"), "snake_case");
  expectRejected(gaugeSpec("planner_solve_duration_seconds", "seconds"), "undertow_");
  expectRejected(counterSpec("undertow_trials_started"), "_total");
  expectRejected(gaugeSpec("undertow_trials_total"), "only counters");
  expectRejected(gaugeSpec("undertow_solve_ms"), "'ms'");
  expectRejected(gaugeSpec("undertow_solve_time_milliseconds"), "milliseconds");
  expectRejected(gaugeSpec("undertow_error_mm"), "'mm'");
  expectRejected(gaugeSpec("undertow_load_percent"), "percent");
  expectRejected(gaugeSpec("undertow_error_millimeters", "millimeters"), "millimeters");
  expectRejected(gaugeSpec("undertow_duration", "seconds"), "_seconds");
  expectRejected(counterSpec("undertow_cpu_total", "seconds"), "_seconds_total");
  expectRejected(gaugeSpec("undertow_duration_seconds"), "declares no unit");
  expectRejected(gaugeSpec("undertow_force_pounds", "pounds"), "not a base unit");
  expectRejected(histogramSpec("undertow_x_count", {1.0}), "reserved");
  auto no_help = gaugeSpec("undertow_x");
  no_help.help.clear();
  expectRejected(no_help, "help");
}

TEST(MetricNaming, RejectsBadLabelsAndBuckets) {
  expectRejected(gaugeSpec("undertow_x", "", {"Joint"}), "label name 'Joint'");
  expectRejected(gaugeSpec("undertow_x", "", {"le"}), "reserved");
  expectRejected(gaugeSpec("undertow_x", "", {"joint", "joint"}), "twice");
  expectRejected(histogramSpec("undertow_x_seconds", {}), "at least one");
  expectRejected(histogramSpec("undertow_x_seconds", {1.0, 1.0}), "strictly increasing");
  expectRejected(histogramSpec("undertow_x_seconds", {1.0, std::numeric_limits<double>::infinity()}), "finite");
  auto gauge_with_buckets = gaugeSpec("undertow_x");
  gauge_with_buckets.bucket_upper_bounds = {1.0};
  expectRejected(gauge_with_buckets, "only histograms");
}

TEST(MetricsRegistry, LabelsMustMatchTheSpec) {
  m::AtomicRegistry registry(m::Labels{{"service", "gateway"}});
  const auto spec = counterSpec("undertow_samples_total", "", {"service", "joint"});
  EXPECT_THROW(registry.counter(spec), m::MetricsError);                               // joint missing
  EXPECT_THROW(registry.counter(spec, {{"joint", "1"}, {"topic", "x"}}), m::MetricsError);  // unknown label
  EXPECT_THROW(registry.counter(spec, {{"joint", "1"}, {"service", "other"}}), m::MetricsError);  // constant
  EXPECT_THROW(registry.gauge(spec, {{"joint", "1"}}), m::MetricsError);               // kind mismatch
  try {
    registry.counter(spec, {{"jiont", "1"}});
    FAIL();
  } catch (const m::MetricsError& e) {
    EXPECT_NE(std::string(e.what()).find("unknown label 'jiont'"), std::string::npos) << e.what();
  }

  const m::Counter j1 = registry.counter(spec, {{"joint", "1"}});
  const m::Counter j2 = registry.counter(spec, {{"joint", "2"}});
  const m::Counter j1_again = registry.counter(spec, {{"joint", "1"}});
  j1.inc();
  j1_again.inc(2.0);
  j2.inc(0.5);
  EXPECT_DOUBLE_EQ(j1.value(), 3.0);
  EXPECT_DOUBLE_EQ(j2.value(), 0.5);

  const auto snap = registry.snapshot();
  ASSERT_EQ(snap.size(), 1u);
  ASSERT_EQ(snap[0].series.size(), 2u);
  EXPECT_EQ(snap[0].series[0].labels, (m::Labels{{"joint", "1"}, {"service", "gateway"}}));
  EXPECT_DOUBLE_EQ(snap[0].series[0].value, 3.0);
  EXPECT_EQ(snap[0].series[1].labels, (m::Labels{{"joint", "2"}, {"service", "gateway"}}));
}

TEST(MetricsRegistry, SameNameDifferentSpecIsAnError) {
  m::AtomicRegistry registry;
  registry.gauge(gaugeSpec("undertow_x"));
  auto other = gaugeSpec("undertow_x");
  other.help = "different";
  EXPECT_THROW(registry.gauge(other), m::MetricsError);
}

TEST(MetricsRegistry, CounterRejectsNegativeAndNonFiniteIncrements) {
  m::AtomicRegistry registry;
  const m::Counter c = registry.counter(counterSpec("undertow_c_total"));
  EXPECT_THROW(c.inc(-1.0), m::MetricsError);
  EXPECT_THROW(c.inc(std::nan("")), m::MetricsError);
  EXPECT_THROW(c.inc(std::numeric_limits<double>::infinity()), m::MetricsError);
  EXPECT_DOUBLE_EQ(c.value(), 0.0);
}

TEST(MetricsRegistry, GaugeSetAddAndNullHandles) {
  m::AtomicRegistry registry;
  const m::Gauge g = registry.gauge(gaugeSpec("undertow_g"));
  g.set(4.0);
  g.add(-1.5);
  g.inc();
  g.dec();
  g.dec();
  EXPECT_DOUBLE_EQ(g.value(), 1.5);

  const m::Counter null_counter;
  const m::Histogram null_histogram;
  EXPECT_TRUE(null_counter.isNull());
  EXPECT_NO_THROW(null_counter.inc());
  EXPECT_NO_THROW(null_histogram.observe(1.0));
  EXPECT_DOUBLE_EQ(null_counter.value(), 0.0);
}

TEST(MetricsRegistry, NullRegistryValidatesButStoresNothing) {
  m::NullRegistry registry(m::Labels{{"service", "planner"}});
  EXPECT_THROW(registry.counter(counterSpec("undertow_bad")), m::MetricsError);
  EXPECT_THROW(registry.counter(m::catalog::ddsSamplesSent()), m::MetricsError);  // topic missing
  const m::Counter c = registry.counter(m::catalog::ddsSamplesSent(), {{"topic", "plan"}});
  EXPECT_TRUE(c.isNull());
  c.inc(5.0);
  EXPECT_DOUBLE_EQ(c.value(), 0.0);
}

TEST(MetricsRegistry, HistogramBucketsUseLessOrEqualBounds) {
  m::AtomicRegistry registry;
  const m::Histogram h = registry.histogram(histogramSpec("undertow_h_seconds", {1.0, 2.0, 4.0}));
  // Reference: counts per bucket by hand, le semantics (v <= bound).
  for (double v : {0.5, 1.0, 1.0001, 2.0, 3.0, 4.0, 4.5, 100.0, -1.0}) h.observe(v);
  EXPECT_THROW(h.observe(std::nan("")), m::MetricsError);
  const auto snap = registry.snapshot();
  ASSERT_EQ(snap.size(), 1u);
  ASSERT_EQ(snap[0].series.size(), 1u);
  const m::SeriesSnapshot& s = snap[0].series[0];
  // <=1: 0.5, 1.0, -1.0 -> 3; <=2: + 1.0001, 2.0 -> 5; <=4: + 3.0, 4.0 -> 7; +Inf: 9.
  EXPECT_EQ(s.cumulative_counts, (std::vector<std::uint64_t>{3, 5, 7, 9}));
  EXPECT_EQ(s.count, 9u);
  EXPECT_DOUBLE_EQ(s.sum, 0.5 + 1.0 + 1.0001 + 2.0 + 3.0 + 4.0 + 4.5 + 100.0 - 1.0);
}

TEST(MetricsRegistry, BucketHelpers) {
  EXPECT_EQ(m::exponentialBuckets(0.5, 2.0, 4), (std::vector<double>{0.5, 1.0, 2.0, 4.0}));
  EXPECT_EQ(m::linearBuckets(1.0, 0.5, 3), (std::vector<double>{1.0, 1.5, 2.0}));
  EXPECT_THROW(m::exponentialBuckets(0.0, 2.0, 3), m::MetricsError);
  EXPECT_THROW(m::exponentialBuckets(1.0, 1.0, 3), m::MetricsError);
  EXPECT_THROW(m::linearBuckets(0.0, 0.0, 3), m::MetricsError);
}

TEST(MetricsRegistry, UpdatesFromTwoThreadsAreNotLost) {
  m::AtomicRegistry registry;
  const m::Counter c = registry.counter(counterSpec("undertow_c_total"));
  const m::Gauge g = registry.gauge(gaugeSpec("undertow_g"));
  const m::Histogram h = registry.histogram(histogramSpec("undertow_h_seconds", {1.0, 2.0}));
  constexpr int kPerThread = 200000;
  auto work = [&](double value) {
    for (int i = 0; i < kPerThread; ++i) {
      c.inc();
      g.add(1.0);
      h.observe(value);
    }
  };
  std::thread a(work, 0.5);   // -> bucket le=1
  std::thread b(work, 1.5);   // -> bucket le=2
  // Concurrent scrapes must not disturb the counts either.
  std::thread scraper([&] {
    for (int i = 0; i < 50; ++i) {
      const auto snap = registry.snapshot();
      for (const auto& fam : snap) {
        for (const auto& s : fam.series) {
          if (!s.cumulative_counts.empty()) {
            EXPECT_EQ(s.cumulative_counts.back(), s.count);
          }
        }
      }
    }
  });
  a.join();
  b.join();
  scraper.join();
  EXPECT_DOUBLE_EQ(c.value(), 2.0 * kPerThread);  // integers below 2^53 add exactly
  EXPECT_DOUBLE_EQ(g.value(), 2.0 * kPerThread);
  const auto snap = registry.snapshot();
  ASSERT_EQ(snap[2].spec.name, "undertow_h_seconds");
  const m::SeriesSnapshot& hist = snap[2].series[0];
  EXPECT_EQ(hist.cumulative_counts, (std::vector<std::uint64_t>{kPerThread, 2 * kPerThread, 2 * kPerThread}));
  EXPECT_DOUBLE_EQ(hist.sum, (0.5 + 1.5) * kPerThread);  // multiples of 0.5 add exactly
}

TEST(MetricsCatalog, EveryEntryIsValidUniqueAndLabelledByService) {
  const auto& all = m::catalog::all();
  ASSERT_GE(all.size(), 25u);
  for (std::size_t i = 0; i < all.size(); ++i) {
    SCOPED_TRACE(all[i]->name);
    EXPECT_NO_THROW(m::validateSpec(*all[i]));
    ASSERT_FALSE(all[i]->label_names.empty());
    EXPECT_EQ(all[i]->label_names.front(), m::catalog::kLabelService);
    if (i > 0) {
      EXPECT_LT(all[i - 1]->name, all[i]->name);  // sorted, hence unique
    }
  }
}

TEST(MetricsCatalog, EveryServiceHasItsOwnMetricsAndTheCommonOnes) {
  std::size_t owned = 0;
  for (const std::string& service : m::catalog::kServices) {
    const auto specs = m::catalog::forService(service);
    std::size_t own = 0;
    bool has_up = false;
    for (const auto* spec : specs) {
      if (spec->name.rfind("undertow_" + service + "_", 0) == 0) ++own;
      has_up = has_up || spec->name == "undertow_process_up";
    }
    EXPECT_GT(own, 0u) << service;
    EXPECT_TRUE(has_up) << service;
    owned += own;
  }
  // Every catalog entry belongs to a service or to the common set.
  std::size_t common = 0;
  for (const auto* spec : m::catalog::all()) {
    if (spec->name.rfind("undertow_process_", 0) == 0 || spec->name.rfind("undertow_dds_", 0) == 0) ++common;
  }
  EXPECT_EQ(owned + common, m::catalog::all().size());
  EXPECT_THROW(m::catalog::forService("gatway"), m::MetricsError);
}
