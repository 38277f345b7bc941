#pragma once
// Where a trial runs. The campaign logic (learning, execution of the optimum)
// only sees this interface: in one process it is the gateway core itself
// (InProcessTrialExecutor, in_process_executor.hpp, its own target
// undertow::in_process_executor); across processes it is a DDS client that sends a
// trial request to the gateway service and waits for its result
// (services/common). Either way the real-time loop stays in the gateway.

#include <memory>

#include "undertow/gateway/trial.hpp"

namespace undertow::campaign {

class TrialExecutor {
 public:
  virtual ~TrialExecutor() = default;
  /// Runs `request` to completion (or abort/rejection) and returns its result.
  /// Implementations report transport failures as a Failed result whose
  /// reason says so; they do not throw for a failed trial.
  virtual gateway::TrialResult execute(const gateway::TrialRequest& request) = 0;
};

}  // namespace undertow::campaign
