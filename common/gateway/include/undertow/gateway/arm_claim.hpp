#pragma once
// One campaign at a time on an arm: the gateway's claim with a lease.
//
// The gateway serves one campaign at a time. The first trial request that
// carries a campaign id (TrialRequest.campaign_id) while nobody holds the claim,
// or after the holder's lease ran out, claims the arm for that campaign. The
// lease (lease_ns) is renewed by every request of the holder and by every
// heartbeat of a service of this arm that works for it (Heartbeat.campaign_id;
// the supervisor and learning beat every 200 ms), so it expires only when the
// whole campaign went silent: a crashed topside does not lock the arm for
// ever, and a resumed campaign (same id) claims it again, even before its
// lease ran out. The holder's CAMPAIGN_RELEASE (its campaign finished: done
// or failed) frees the arm at once.
//
// While a lease runs, a request of another campaign is refused
// (ClaimRefusal::OtherCampaign, with the holder's id), and so is a request
// without a campaign id (ClaimRefusal::NoCampaign: a test client, a tool);
// without a holder such a request is served and claims nothing. The gateway
// service honours a CAMPAIGN_START (which clears its stop and e-stop) only
// from the holder or while the arm is free; STOP and E-STOP from anyone.
// Not thread-safe: the gateway service calls it under its own lock. Times
// are CLOCK_MONOTONIC [ns] (gateway::monotonicNowNs()).
//
// Arm names (gateway_service.arm_name, campaign.arm_name): isArmName.

#include <cstdint>
#include <string>

#include "undertow/gateway/trial.hpp"

namespace undertow::gateway {

/// A valid arm name: 1..32 characters of [a-z0-9_-].
bool isArmName(const std::string& name);
/// The expectation isArmName checks, for config errors.
inline constexpr const char* kArmNameExpectation = "an arm name: 1 to 32 characters of a-z, 0-9, '_' and '-'";

struct ClaimDecision {
  bool accepted = false;
  ClaimRefusal refusal = ClaimRefusal::None;
  std::uint64_t holder = 0;  ///< the holder after the decision (0 = none)
  bool claimed = false;      ///< this request took the claim (it was free or expired)
};

class ArmClaim {
 public:
  explicit ArmClaim(std::int64_t lease_ns);

  /// A trial request of `campaign_id` (0 = none) at `now_ns`.
  ClaimDecision request(std::uint64_t campaign_id, std::int64_t now_ns);
  /// A heartbeat of a service working for `campaign_id`: renews the holder's lease.
  void renew(std::uint64_t campaign_id, std::int64_t now_ns);
  /// The holder's campaign finished: the arm is free.
  bool release(std::uint64_t campaign_id);
  /// The campaign whose lease runs at `now_ns`, 0 = none.
  std::uint64_t holder(std::int64_t now_ns) const;
  std::int64_t leaseNs() const { return lease_ns_; }

 private:
  std::int64_t lease_ns_;
  std::uint64_t holder_ = 0;
  std::int64_t expires_ns_ = 0;
};

}  // namespace undertow::gateway
