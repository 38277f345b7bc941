#include "undertow/gateway/arm_claim.hpp"

namespace undertow::gateway {

bool isArmName(const std::string& name) {
  if (name.empty() || name.size() > 32) return false;
  for (char c : name) {
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-')) return false;
  }
  return true;
}

ArmClaim::ArmClaim(std::int64_t lease_ns) : lease_ns_(lease_ns) {}

std::uint64_t ArmClaim::holder(std::int64_t now_ns) const { return holder_ != 0 && now_ns < expires_ns_ ? holder_ : 0; }

ClaimDecision ArmClaim::request(std::uint64_t campaign_id, std::int64_t now_ns) {
  ClaimDecision d;
  const std::uint64_t current = holder(now_ns);
  if (campaign_id == 0) {
    d.accepted = current == 0;
    d.refusal = d.accepted ? ClaimRefusal::None : ClaimRefusal::NoCampaign;
    d.holder = current;
    return d;
  }
  if (current != 0 && current != campaign_id) {
    d.refusal = ClaimRefusal::OtherCampaign;
    d.holder = current;
    return d;
  }
  d.claimed = current == 0;
  holder_ = campaign_id;
  expires_ns_ = now_ns + lease_ns_;
  d.accepted = true;
  d.holder = campaign_id;
  return d;
}

void ArmClaim::renew(std::uint64_t campaign_id, std::int64_t now_ns) {
  if (campaign_id != 0 && holder(now_ns) == campaign_id) expires_ns_ = now_ns + lease_ns_;
}

bool ArmClaim::release(std::uint64_t campaign_id) {
  if (campaign_id == 0 || holder_ != campaign_id) return false;
  holder_ = 0;
  expires_ns_ = 0;
  return true;
}

}  // namespace undertow::gateway
