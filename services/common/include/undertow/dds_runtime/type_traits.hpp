#pragma once
// Maps each generated IDL type to its fastddsgen PubSubType and type name.

#include <string>

#include "undertow_types.h"
#include "undertow_typesPubSubTypes.h"

namespace undertow::dds {

template <typename T>
struct TypeTraits;  // specialised below for every top-level IDL struct

#define UNDERTOW_DDS_TYPE(T)                                                  \
  template <>                                                                 \
  struct TypeTraits<::undertow::idl::T> {                                     \
    using PubSubType = ::undertow::idl::T##PubSubType;                        \
    static std::string typeName() { return "undertow::idl::" #T; }            \
  };

UNDERTOW_DDS_TYPE(JointState)
UNDERTOW_DDS_TYPE(TrialRequest)
UNDERTOW_DDS_TYPE(TrialResult)
UNDERTOW_DDS_TYPE(LearnedPattern)
UNDERTOW_DDS_TYPE(RefinementRequest)
UNDERTOW_DDS_TYPE(DynamicsSignature)
UNDERTOW_DDS_TYPE(SignatureRequest)
UNDERTOW_DDS_TYPE(SynthesisRequest)
UNDERTOW_DDS_TYPE(TorquePattern)
UNDERTOW_DDS_TYPE(PlanRequest)
UNDERTOW_DDS_TYPE(Plan)
UNDERTOW_DDS_TYPE(CampaignCommand)
UNDERTOW_DDS_TYPE(CampaignReport)
UNDERTOW_DDS_TYPE(Heartbeat)

#undef UNDERTOW_DDS_TYPE

}  // namespace undertow::dds
