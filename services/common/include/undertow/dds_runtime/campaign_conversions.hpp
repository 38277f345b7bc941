#pragma once
// IDL <-> undertow::campaign types, and the campaign settings a service reads.

#include <string>

#include "undertow/campaign/campaign.hpp"
#include "undertow/campaign/learning.hpp"
#include "undertow/campaign/refinement.hpp"
#include "undertow/campaign/service_status.hpp"
#include "undertow/config/node.hpp"
#include "undertow_types.h"

namespace undertow::dds {

struct ServiceHealth;  // heartbeat.hpp

/// A learned motion as a LearnedPattern sample (motion_id = motion.id). The time scale is sent as
/// it is (conversions.hpp toIdl(TimeScale)): uniform and polynomial scales
/// exactly, so that the signature recovered from the samples is bit for bit
/// the in-process one; a sampled scale on the `base` grid.
idl::LearnedPattern toIdl(const campaign::LearningOutcome& o, const campaign::BasicMotion& motion,
                          unsigned long long campaign_id, const BaseGrid& base);
/// The outcome back (motion id, pattern, learning curve, trials, failure).
campaign::LearningOutcome toOutcome(const idl::LearnedPattern& p);

// ---- refinement rounds (refinement.hpp)

/// The request for a round's copies: each copy its motion id (refinementMotionId),
/// its factor, its time scale (SQUARED_SPEED, exact) and its u_0; the copies'
/// learning settings (iterations, average_last, q_cutoff_hz) from `refinement`.
idl::RefinementRequest toIdl(const std::vector<campaign::RefinementCopy>& copies, int round,
                             unsigned long long campaign_id, const BaseGrid& grid,
                             const campaign::RefinementSettings& refinement);
/// The copies of a request (motion, factor, u_0). Throws
/// std::invalid_argument naming the field (check() first).
std::vector<campaign::RefinementCopy> toCore(const idl::RefinementRequest& r);
/// `refinement` with the request's iterations, average_last and q_cutoff_hz.
campaign::RefinementSettings toCore(const idl::RefinementRequest& r, campaign::RefinementSettings refinement);
/// Validator: round >= 1, at least one motion, motion ids non-empty,
/// factors finite >= 1, SQUARED_SPEED finite time scales, finite u_0 of
/// joints x (>= 2) samples, 1 <= average_last <= iterations, q_cutoff_hz
/// finite >= 0.
std::string check(const idl::RefinementRequest& r);

/// Round 0 again (a restarted supervisor): the basic motions' recovery from
/// the named patterns.
idl::SignatureRequest basicSignatureRequest(const std::vector<std::string>& motion_ids, unsigned long long campaign_id);
/// Round `round` >= 1: `previous` corrected by the copies' patterns (by
/// name, with their factors); the re-plan's lambda_min_samples (empty = none).
idl::SignatureRequest toIdl(const std::vector<campaign::RefinementCopy>& copies, int round,
                            unsigned long long campaign_id, const DynamicsSignature& previous,
                            const Eigen::VectorXd& lambda_min_samples);
/// Validator: at least one motion id, none empty; round >= 1: one finite factor
/// >= 1 per motion, a valid (not failed) previous signature, lambda_min_samples
/// empty or one positive value per base sample.
std::string check(const idl::SignatureRequest& r);

/// service_node.campaign_config (a path relative to the service YAML) loaded
/// as campaign::CampaignSettings; env UNDERTOW_CAMPAIGN_CONFIG (set by the
/// launcher's --campaign) overrides it, so that every service of a deployment
/// runs the same experiment.
campaign::CampaignSettings loadCampaignSettings(const config::Node& service_node);

// ---- service status (service_status.hpp): explicit switches, one case per enumerator

idl::HealthState toIdl(campaign::HealthState state);
campaign::HealthState toCore(idl::HealthState state);
idl::ServiceActivity toIdl(campaign::ServiceActivity activity);
campaign::ServiceActivity toCore(idl::ServiceActivity activity);
idl::ServiceError toIdl(campaign::ServiceError error);
campaign::ServiceError toCore(idl::ServiceError error);
idl::CampaignStage toIdl(campaign::CampaignStage stage);
campaign::CampaignStage toCore(idl::CampaignStage stage);
idl::CampaignFailure toIdl(campaign::CampaignFailure failure);
campaign::CampaignFailure toCore(idl::CampaignFailure failure);
/// A HealthMonitor entry as the supervisor core sees it.
campaign::ServiceStatus toCore(const ServiceHealth& health);

}  // namespace undertow::dds
