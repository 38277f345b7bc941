#pragma once
// IDL trial samples <-> undertow::gateway::TrialRequest / TrialResult.
//
// Results: the core marks columns >= samples_completed NaN after an abort;
// the IDL result carries only the executed columns (q_rad, qd_rad_s, u_A,
// q_true_rad have samples_completed columns), so every value sent is finite.
// The safe-hold recording (hold_q/qd/u) is not sent.

#include <string>

#include "undertow/dds_runtime/conversions.hpp"
#include "undertow/gateway/trial.hpp"

namespace undertow::dds {

/// Structure check (sizes, finiteness) then copy; throws std::invalid_argument
/// naming the field. The physics (limits, monotonic time) is checked by
/// gateway::validateTrialRequest.
gateway::TrialRequest toCore(const idl::TrialRequest& r);
idl::TrialRequest toIdl(const gateway::TrialRequest& r, unsigned long long trial_id, const std::string& motion_id,
                        const std::string& purpose);

idl::TrialResult toIdl(const gateway::TrialResult& r, unsigned long long trial_id, const std::string& motion_id);
/// Matrices have samples_completed columns (see above).
gateway::TrialResult toCore(const idl::TrialResult& r);

/// A Rejected result carrying `reason` (no matrices).
idl::TrialResult rejectedResult(unsigned long long trial_id, const std::string& motion_id, const std::string& reason);

/// Explicit conversions, one case per enumerator (the orders agree too).
idl::TrialStatus toIdl(gateway::TrialStatus status);
gateway::TrialStatus toCore(idl::TrialStatus status);
idl::OperatorHold toIdl(gateway::OperatorHold hold);
gateway::OperatorHold toCore(idl::OperatorHold hold);
idl::ClaimRefusal toIdl(gateway::ClaimRefusal refusal);
gateway::ClaimRefusal toCore(idl::ClaimRefusal refusal);

}  // namespace undertow::dds
