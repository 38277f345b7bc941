#pragma once
// campaign::TrialExecutor over DDS: sends a TrialRequest on ut/trial_request
// and waits for the TrialResult with the same trial_id on ut/trial_result.
//
// Failures of the transport never throw: no gateway matched within
// match_timeout, or no result within result_timeout (+ the trial's own
// duration), give a Failed result whose reason says so (the campaign's
// learner then retries or stops, see learning.hpp). A result's matrices
// are padded back to the request's sample count with NaN after an abort
// (the gateway sends only the executed columns; trial.hpp's convention).
//
// Re-send: while it waits, a gateway reader that newly matches (a restarted
// gateway, or the same one rediscovered after a long tether cut) gets the
// same request again, same trial_id, and so does a request whose result is
// overdue (the trial's duration + resend_after without an answer: after a cut
// longer than the participant lease the two sides can drop each other at
// different times, and a sample in flight is then lost without any rematch
// on this side). The gateway answers duplicates from its cache instead of
// running them twice; resent() counts the re-sends.
//
// Trial ids: (pid << 32) + counter, so that a restarted requester does not
// collide with answers meant for its predecessor.

#include <chrono>
#include <string>

#include "undertow/campaign/trial_executor.hpp"
#include "undertow/dds_runtime/runtime.hpp"

namespace undertow::dds {

struct DdsTrialExecutorOptions {
  std::chrono::milliseconds match_timeout{10000};   ///< wait for a gateway reader
  std::chrono::milliseconds result_timeout{30000};  ///< beyond the trial's duration
  std::chrono::milliseconds poll_period{50};        ///< re-send check while waiting
  std::chrono::milliseconds resend_after{5000};     ///< beyond the trial's duration, then re-send
};

class DdsTrialExecutor final : public campaign::TrialExecutor {
 public:
  DdsTrialExecutor(Runtime& runtime, DdsTrialExecutorOptions options = {});
  gateway::TrialResult execute(const gateway::TrialRequest& request) override;

  /// Labels carried by the next requests (the motion's id, "" = the optimum / other; purpose).
  void setLabel(std::string motion_id, std::string purpose);
  /// The campaign the next requests belong to (TrialRequest.campaign_id: the
  /// gateway's claim, gateway/arm_claim.hpp); 0 = none. The arm is the Runtime's.
  void setCampaign(unsigned long long campaign_id) { campaign_id_ = campaign_id; }
  unsigned long long lastTrialId() const { return next_id_ - 1; }
  int executed() const { return executed_; }
  int resent() const { return resent_; }

 private:
  DdsTrialExecutorOptions options_;
  Writer<idl::TrialRequest>& requests_;
  Reader<idl::TrialResult>& results_;
  unsigned long long next_id_;
  std::string motion_id_;
  std::string purpose_ = "trial";
  unsigned long long campaign_id_ = 0;
  int executed_ = 0;
  int resent_ = 0;
};

}  // namespace undertow::dds
