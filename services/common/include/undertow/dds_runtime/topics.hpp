#pragma once
// Topic names and the QoS profile (config/dds/undertow_qos.xml) each uses.
// Writer profile "<profile>_writer", reader profile "<profile>_reader".

#include <chrono>

namespace undertow::dds::topics {

// name                                       QoS profile       sample type
inline constexpr const char* kJointState      = "ut/joint_state";       // state       idl::JointState
inline constexpr const char* kTrialRequest    = "ut/trial_request";     // trial       idl::TrialRequest
inline constexpr const char* kTrialResult     = "ut/trial_result";      // trial       idl::TrialResult
inline constexpr const char* kLearnedPattern  = "ut/learned_pattern";   // latched     idl::LearnedPattern
inline constexpr const char* kRefinementRequest = "ut/refinement_request"; // latched   idl::RefinementRequest
inline constexpr const char* kSignature       = "ut/signature";         // latched     idl::DynamicsSignature
inline constexpr const char* kSignatureRequest = "ut/signature_request"; // latched    idl::SignatureRequest
inline constexpr const char* kSynthesisRequest= "ut/synthesis_request"; // trial       idl::SynthesisRequest
inline constexpr const char* kTorquePattern   = "ut/torque_pattern";    // trial       idl::TorquePattern
inline constexpr const char* kPlanRequest     = "ut/plan_request";      // latched     idl::PlanRequest
inline constexpr const char* kPlan            = "ut/plan";              // latched     idl::Plan
inline constexpr const char* kCampaignCommand = "ut/campaign_command";  // command     idl::CampaignCommand
inline constexpr const char* kCampaignReport  = "ut/campaign_report";   // latched     idl::CampaignReport
inline constexpr const char* kHeartbeat       = "ut/heartbeat";         // heartbeat   idl::Heartbeat

inline constexpr const char* kProfileState = "state";
inline constexpr const char* kProfileTrial = "trial";
inline constexpr const char* kProfileLatched = "latched";
inline constexpr const char* kProfileCommand = "command";
inline constexpr const char* kProfileHeartbeat = "heartbeat";

/// How long a responder waits for the requester's reader before it answers
/// anyway (Writer::writeAnswer; docs/architecture.md, QoS table).
inline constexpr std::chrono::milliseconds kAnswerMatchWait{2000};

}  // namespace undertow::dds::topics
