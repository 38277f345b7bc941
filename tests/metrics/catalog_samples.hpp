#pragma once
// Test helper: registers every catalog metric of one service on a registry,
// with a small fixed set of label values, and feeds them sample values, so
// that an exposition carries every name, label and kind the services will.
#include <cstddef>
#include <string>
#include <vector>

#include "undertow/metrics/catalog.hpp"
#include "undertow/metrics/registry.hpp"

namespace undertow::metrics::testing {

/// Label values used for each label name (service comes from the registry).
inline std::vector<std::string> sampleValues(const std::string& label, const std::string& service) {
  if (label == catalog::kLabelMotion) return {"1", "2", "3", "4"};
  if (label == catalog::kLabelJoint) return {"1", "2", "3"};
  if (label == catalog::kLabelTopic) return {"undertow/trial_request", "undertow/trial_result"};
  if (label == catalog::kLabelReason) return {"wrong_size", "current_limit"};
  if (label == catalog::kLabelState) return {"idle", "running"};
  if (label == catalog::kLabelIteration) return {"0", "1", "2"};
  if (label == catalog::kLabelCampaign) return {"1765950000000000000"};
  if (label == catalog::kLabelStage) return {"learning", "total"};
  // The figures the dashboards select (campaign_metrics.hpp); each family
  // gets all of them here, which is harmless for the panel check.
  if (label == catalog::kLabelFigure) {
    return {"t_base", "t_opt", "t_star", "first", "final", "ff_fb", "fb_only", "plan_peak", "applied_ff_fb",
            "applied_fb_only", "t_opt_over_t_star", "tracking_fb_only_over_ff_fb", "ok", "trials",
            "signature_condition_number"};
  }
  if (label == catalog::kLabelPeer) {
    std::vector<std::string> peers;
    for (const auto& s : catalog::kServices) {
      if (s != service) peers.push_back(s);
    }
    return peers;
  }
  return {"x"};
}

/// Handles of one service's sample series; step() moves every value.
class CatalogSamples {
 public:
  CatalogSamples(MetricsRegistry& registry, const std::string& service) {
    for (const MetricSpec* spec : catalog::forService(service)) {
      if (spec->name.rfind("undertow_process_", 0) == 0) continue;  // the exporter owns these
      std::vector<Labels> combos{Labels{}};
      for (const std::string& label : spec->label_names) {
        if (label == catalog::kLabelService) continue;
        std::vector<Labels> next;
        for (const Labels& partial : combos) {
          for (const std::string& value : sampleValues(label, service)) {
            Labels l = partial;
            l[label] = value;
            next.push_back(l);
          }
        }
        combos = next;
      }
      for (const Labels& labels : combos) {
        const bool is_state = labels.count(catalog::kLabelState) != 0;
        const bool active_state = is_state && labels.at(catalog::kLabelState) == "running";
        switch (spec->kind) {
          case MetricKind::counter: counters_.push_back(registry.counter(*spec, labels)); break;
          case MetricKind::gauge:
            if (is_state) {
              registry.gauge(*spec, labels).set(active_state ? 1.0 : 0.0);
            } else {
              gauges_.push_back(registry.gauge(*spec, labels));
            }
            break;
          case MetricKind::histogram:
            histograms_.emplace_back(registry.histogram(*spec, labels), spec->bucket_upper_bounds);
            break;
        }
      }
    }
  }

  /// One update of every series: counters +1, gauges to a value that depends
  /// on `step` and the series, histograms observe a value inside their range.
  void step(std::size_t step) {
    for (const Counter& c : counters_) c.inc();
    for (std::size_t i = 0; i < gauges_.size(); ++i) {
      gauges_[i].set(1.0 + 0.1 * static_cast<double>(i) + 1.0 / static_cast<double>(step + 1));
    }
    for (auto& [h, bounds] : histograms_) {
      const std::size_t b = step % bounds.size();
      h.observe(0.999 * bounds[b]);
    }
  }

  std::size_t seriesCount() const { return counters_.size() + gauges_.size() + histograms_.size(); }

 private:
  std::vector<Counter> counters_;
  std::vector<Gauge> gauges_;
  std::vector<std::pair<Histogram, std::vector<double>>> histograms_;
};

}  // namespace undertow::metrics::testing
