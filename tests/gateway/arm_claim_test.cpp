// The gateway's claim (gateway/arm_claim.hpp) on explicit CLOCK_MONOTONIC
// times: first come first served, refused with the holder's id, renewed by
// the holder's requests and heartbeats, free after the lease or a release,
// re-claimed by a resumed campaign.

#include <gtest/gtest.h>

#include "undertow/gateway/arm_claim.hpp"

namespace undertow::gateway {
namespace {

constexpr std::int64_t kMs = 1000000;

TEST(ArmClaim, TheFirstCampaignClaimsTheArmAndAnotherIsRefusedWithTheHolder) {
  ArmClaim claim(3000 * kMs);
  const ClaimDecision a = claim.request(11, 0);
  EXPECT_TRUE(a.accepted);
  EXPECT_TRUE(a.claimed);
  EXPECT_EQ(a.holder, 11u);
  const ClaimDecision again = claim.request(11, 100 * kMs);
  EXPECT_TRUE(again.accepted);
  EXPECT_FALSE(again.claimed);
  const ClaimDecision b = claim.request(22, 200 * kMs);
  EXPECT_FALSE(b.accepted);
  EXPECT_EQ(b.refusal, ClaimRefusal::OtherCampaign);
  EXPECT_EQ(b.holder, 11u);
  const ClaimDecision none = claim.request(0, 200 * kMs);
  EXPECT_FALSE(none.accepted);
  EXPECT_EQ(none.refusal, ClaimRefusal::NoCampaign);
  EXPECT_EQ(claim.holder(200 * kMs), 11u);
}

TEST(ArmClaim, TheLeaseExpiresWhenTheHolderIsSilentAndHeartbeatsRenewIt) {
  ArmClaim claim(3000 * kMs);
  ASSERT_TRUE(claim.request(11, 0).accepted);
  // Renewed by the holder's heartbeats (another campaign's beats do not count).
  for (std::int64_t t = 200; t <= 5000; t += 200) {
    claim.renew(11, t * kMs);
    claim.renew(22, t * kMs);
  }
  EXPECT_EQ(claim.holder(7999 * kMs), 11u);   // last renewal at 5000 ms + 3000 ms lease
  EXPECT_FALSE(claim.request(22, 7999 * kMs).accepted);
  EXPECT_EQ(claim.holder(8000 * kMs), 0u);    // silent for the lease: expired
  const ClaimDecision b = claim.request(22, 8000 * kMs);
  EXPECT_TRUE(b.accepted);
  EXPECT_TRUE(b.claimed);
  // The old holder, resumed later, is now refused (the arm is 22's) ...
  EXPECT_EQ(claim.request(11, 8100 * kMs).refusal, ClaimRefusal::OtherCampaign);
  // ... and a renewal of a campaign that does not hold the claim takes nothing.
  claim.renew(11, 8200 * kMs);
  EXPECT_EQ(claim.holder(8200 * kMs), 22u);
}

TEST(ArmClaim, AResumedCampaignReclaimsAndAReleaseFreesTheArmAtOnce) {
  ArmClaim claim(1000 * kMs);
  ASSERT_TRUE(claim.request(11, 0).accepted);
  // Its supervisor crashed and was restarted with the same campaign id: within the lease ...
  EXPECT_TRUE(claim.request(11, 900 * kMs).accepted);
  // ... and after it (nobody else claimed meanwhile).
  const ClaimDecision late = claim.request(11, 5000 * kMs);
  EXPECT_TRUE(late.accepted);
  EXPECT_TRUE(late.claimed);
  EXPECT_FALSE(claim.release(22));  // only the holder releases
  EXPECT_EQ(claim.holder(5001 * kMs), 11u);
  EXPECT_TRUE(claim.release(11));
  EXPECT_EQ(claim.holder(5001 * kMs), 0u);
  EXPECT_TRUE(claim.request(0, 5002 * kMs).accepted);  // a tool's request, free arm: served, claims nothing
  EXPECT_EQ(claim.holder(5002 * kMs), 0u);
  EXPECT_TRUE(claim.request(22, 5003 * kMs).claimed);
}

TEST(ArmName, OnlyShortLowerCaseNames) {
  EXPECT_TRUE(isArmName("arm"));
  EXPECT_TRUE(isArmName("left-arm_2"));
  EXPECT_FALSE(isArmName(""));
  EXPECT_FALSE(isArmName("Left"));
  EXPECT_FALSE(isArmName("a b"));
  EXPECT_FALSE(isArmName(std::string(33, 'a')));
}

}  // namespace
}  // namespace undertow::gateway
