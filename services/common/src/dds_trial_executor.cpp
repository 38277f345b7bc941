#include "undertow/dds_runtime/dds_trial_executor.hpp"

#include <unistd.h>

#include <cmath>
#include <optional>

#include "undertow/dds_runtime/conversions_gateway.hpp"
#include "undertow/dds_runtime/topics.hpp"

namespace undertow::dds {

namespace {
gateway::TrialResult transportFailure(const std::string& why, double period) {
  gateway::TrialResult r;
  r.status = gateway::TrialStatus::Failed;
  r.reason = why;
  r.period_s = period;
  return r;
}
void padColumns(Eigen::MatrixXd& m, Eigen::Index rows, Eigen::Index cols) {
  if (m.cols() >= cols) return;
  Eigen::MatrixXd padded = Eigen::MatrixXd::Constant(rows, cols, std::nan(""));
  if (m.size() > 0) padded.leftCols(m.cols()) = m;
  m = std::move(padded);
}
}  // namespace

DdsTrialExecutor::DdsTrialExecutor(Runtime& runtime, DdsTrialExecutorOptions options)
    : options_(options),
      requests_(runtime.makeWriter<idl::TrialRequest>(topics::kTrialRequest, topics::kProfileTrial,
                                                      [](const idl::TrialRequest& r) { return check(r); })),
      results_(runtime.makeReader<idl::TrialResult>(topics::kTrialResult, topics::kProfileTrial,
                                                    [](const idl::TrialResult& r) { return check(r); })),
      next_id_((static_cast<unsigned long long>(::getpid()) << 32) + 1) {}

void DdsTrialExecutor::setLabel(std::string motion_id, std::string purpose) {
  motion_id_ = std::move(motion_id);
  purpose_ = std::move(purpose);
}

gateway::TrialResult DdsTrialExecutor::execute(const gateway::TrialRequest& request) {
  const unsigned long long id = next_id_++;
  if (!requests_.waitForReaders(1, options_.match_timeout)) {
    return transportFailure("no gateway matched on " + std::string(topics::kTrialRequest) + " within " +
                                std::to_string(options_.match_timeout.count()) + " ms",
                            request.period_s);
  }
  // Drop answers nobody waits for any more (e.g. after a timeout).
  while (results_.take(std::chrono::milliseconds(0))) {
  }
  idl::TrialRequest sample;
  try {
    sample = toIdl(request, id, motion_id_, purpose_);
    sample.campaign_id(campaign_id_);
  } catch (const std::exception& e) {
    return transportFailure(std::string("cannot convert trial request: ") + e.what(), request.period_s);
  }
  std::string why;
  if (!requests_.write(sample, &why)) return transportFailure(why, request.period_s);
  const auto trial_ms = std::chrono::milliseconds(
      static_cast<long long>(std::max(0.0, request.period_s * request.samples()) * 1000.0));
  // Wait in slices; whenever a gateway reader appears that was not there when
  // the request went out (a restarted gateway, or one rediscovered after a
  // tether cut longer than the participant lease), send the same request
  // (same trial_id) again: a gateway that already ran it answers from its
  // duplicate cache, one that never saw it runs it.
  const auto deadline = std::chrono::steady_clock::now() + options_.result_timeout + trial_ms;
  std::uint64_t matches_seen = requests_.readerMatches();
  auto last_sent = std::chrono::steady_clock::now();
  std::optional<idl::TrialResult> answer;
  while (!answer && std::chrono::steady_clock::now() < deadline) {
    answer = results_.takeIf([id](const idl::TrialResult& r) { return r.trial_id() == id; }, options_.poll_period);
    if (answer) break;
    const std::uint64_t matches = requests_.readerMatches();
    const bool rematched = matches != matches_seen && requests_.matchedReaders() > 0;
    const bool overdue = std::chrono::steady_clock::now() - last_sent >= trial_ms + options_.resend_after;
    if (rematched || overdue) {
      matches_seen = matches;
      last_sent = std::chrono::steady_clock::now();
      if (requests_.write(sample, &why)) ++resent_;
    }
  }
  if (!answer) {
    return transportFailure("no result for trial " + std::to_string(id) + " within " +
                                std::to_string((options_.result_timeout + trial_ms).count()) + " ms",
                            request.period_s);
  }
  ++executed_;
  gateway::TrialResult result = toCore(*answer);
  const Eigen::Index n = request.joints(), m = request.samples();
  if (result.samples_completed > 0 || result.status == gateway::TrialStatus::Completed ||
      result.status == gateway::TrialStatus::Aborted) {
    padColumns(result.q, n, m);
    padColumns(result.qd, n, m);
    padColumns(result.u, n, m);
    if (result.q_true.size() > 0) padColumns(result.q_true, n, m);
  }
  return result;
}

}  // namespace undertow::dds
