#include "undertow/dds_runtime/conversions_gateway.hpp"

#include <stdexcept>

namespace undertow::dds {

gateway::TrialRequest toCore(const idl::TrialRequest& r) {
  if (std::string why = check(r); !why.empty()) throw std::invalid_argument(why);
  gateway::TrialRequest out;
  out.period_s = r.control_period_s();
  out.q_ref = toEigen(r.reference_q_rad(), "TrialRequest.reference_q_rad");
  out.qd_ref = toEigen(r.reference_qd_rad_s(), "TrialRequest.reference_qd_rad_s");
  out.u_ff = toEigen(r.feedforward_A(), "TrialRequest.feedforward_A");
  out.kp = toEigen(r.kp_A_per_rad(), "TrialRequest.kp_A_per_rad");
  out.kd = toEigen(r.kd_A_s_per_rad(), "TrialRequest.kd_A_s_per_rad");
  out.u_min = toEigen(r.current_min_A(), "TrialRequest.current_min_A");
  out.u_max = toEigen(r.current_max_A(), "TrialRequest.current_max_A");
  out.q_min = toEigen(r.position_min_rad(), "TrialRequest.position_min_rad");
  out.q_max = toEigen(r.position_max_rad(), "TrialRequest.position_max_rad");
  out.qd_max = toEigen(r.velocity_max_rad_s(), "TrialRequest.velocity_max_rad_s");
  out.policy = r.abort_on_saturation() ? gateway::SaturationPolicy::Abort : gateway::SaturationPolicy::Clamp;
  return out;
}

idl::TrialRequest toIdl(const gateway::TrialRequest& r, unsigned long long trial_id, const std::string& motion_id,
                        const std::string& purpose) {
  idl::TrialRequest out;
  out.trial_id(trial_id);
  out.motion_id(motion_id);
  out.purpose(purpose);
  out.control_period_s(r.period_s);
  out.reference_q_rad(toIdl(r.q_ref));
  out.reference_qd_rad_s(toIdl(r.qd_ref));
  out.feedforward_A(toIdl(r.u_ff));
  out.kp_A_per_rad(toStd(r.kp));
  out.kd_A_s_per_rad(toStd(r.kd));
  out.current_min_A(toStd(r.u_min));
  out.current_max_A(toStd(r.u_max));
  out.position_min_rad(toStd(r.q_min));
  out.position_max_rad(toStd(r.q_max));
  out.velocity_max_rad_s(toStd(r.qd_max));
  out.abort_on_saturation(r.policy == gateway::SaturationPolicy::Abort);
  return out;
}

namespace {
idl::Matrix leftColumns(const Eigen::MatrixXd& m, int cols) {
  if (m.size() == 0) return toIdl(Eigen::MatrixXd());
  const Eigen::Index c = std::min<Eigen::Index>(std::max(cols, 0), m.cols());
  return toIdl(m.leftCols(c));
}
}  // namespace

idl::TrialResult toIdl(const gateway::TrialResult& r, unsigned long long trial_id, const std::string& motion_id) {
  idl::TrialResult out;
  out.trial_id(trial_id);
  out.motion_id(motion_id);
  out.status(toIdl(r.status));
  out.reason(r.reason);
  out.operator_hold(toIdl(r.operator_hold));
  out.claim_refusal(toIdl(r.claim_refusal));
  out.claimed_by(r.claimed_by);
  out.control_period_s(r.period_s);
  out.q_rad(leftColumns(r.q, r.samples_completed));
  out.qd_rad_s(leftColumns(r.qd, r.samples_completed));
  out.u_A(leftColumns(r.u, r.samples_completed));
  out.q_true_rad(leftColumns(r.q_true, r.samples_completed));
  out.samples_completed(static_cast<uint32_t>(std::max(r.samples_completed, 0)));
  out.rms_joint_error_rad(r.rms_joint_error_rad);
  out.max_abs_joint_error_rad(r.max_abs_joint_error_rad);
  std::vector<uint32_t> sat;
  for (Eigen::Index j = 0; j < r.saturation_count.size(); ++j) sat.push_back(static_cast<uint32_t>(r.saturation_count[j]));
  out.saturation_counts(sat);
  out.max_period_jitter_s(r.max_period_jitter_s);
  out.p99_period_jitter_s(r.p99_period_jitter_s);
  out.overruns(static_cast<uint32_t>(std::max(r.overruns, 0)));
  out.wall_time_s(r.wall_time_s);
  return out;
}

gateway::TrialResult toCore(const idl::TrialResult& r) {
  if (std::string why = check(r); !why.empty()) throw std::invalid_argument(why);
  gateway::TrialResult out;
  out.status = toCore(r.status());
  out.reason = r.reason();
  out.operator_hold = toCore(r.operator_hold());
  out.claim_refusal = toCore(r.claim_refusal());
  out.claimed_by = r.claimed_by();
  out.period_s = r.control_period_s();
  out.samples_completed = static_cast<int>(r.samples_completed());
  out.q = toEigen(r.q_rad(), "TrialResult.q_rad");
  out.qd = toEigen(r.qd_rad_s(), "TrialResult.qd_rad_s");
  out.u = toEigen(r.u_A(), "TrialResult.u_A");
  out.q_true = toEigen(r.q_true_rad(), "TrialResult.q_true_rad");
  out.saturation_count.resize(static_cast<Eigen::Index>(r.saturation_counts().size()));
  for (std::size_t j = 0; j < r.saturation_counts().size(); ++j) {
    out.saturation_count[static_cast<Eigen::Index>(j)] = static_cast<int>(r.saturation_counts()[j]);
  }
  out.rms_joint_error_rad = r.rms_joint_error_rad();
  out.max_abs_joint_error_rad = r.max_abs_joint_error_rad();
  out.max_period_jitter_s = r.max_period_jitter_s();
  out.p99_period_jitter_s = r.p99_period_jitter_s();
  out.overruns = static_cast<int>(r.overruns());
  out.wall_time_s = r.wall_time_s();
  return out;
}

idl::TrialStatus toIdl(gateway::TrialStatus status) {
  switch (status) {
    case gateway::TrialStatus::Completed: return idl::TRIAL_COMPLETED;
    case gateway::TrialStatus::Aborted: return idl::TRIAL_ABORTED;
    case gateway::TrialStatus::Rejected: return idl::TRIAL_REJECTED;
    case gateway::TrialStatus::Failed: return idl::TRIAL_FAILED;
  }
  return idl::TRIAL_FAILED;
}

gateway::TrialStatus toCore(idl::TrialStatus status) {
  switch (status) {
    case idl::TRIAL_COMPLETED: return gateway::TrialStatus::Completed;
    case idl::TRIAL_ABORTED: return gateway::TrialStatus::Aborted;
    case idl::TRIAL_REJECTED: return gateway::TrialStatus::Rejected;
    case idl::TRIAL_FAILED: return gateway::TrialStatus::Failed;
  }
  return gateway::TrialStatus::Failed;
}

idl::OperatorHold toIdl(gateway::OperatorHold hold) {
  switch (hold) {
    case gateway::OperatorHold::None: return idl::OPERATOR_HOLD_NONE;
    case gateway::OperatorHold::Stop: return idl::OPERATOR_HOLD_STOP;
    case gateway::OperatorHold::Estop: return idl::OPERATOR_HOLD_ESTOP;
  }
  return idl::OPERATOR_HOLD_NONE;
}

gateway::OperatorHold toCore(idl::OperatorHold hold) {
  switch (hold) {
    case idl::OPERATOR_HOLD_NONE: return gateway::OperatorHold::None;
    case idl::OPERATOR_HOLD_STOP: return gateway::OperatorHold::Stop;
    case idl::OPERATOR_HOLD_ESTOP: return gateway::OperatorHold::Estop;
  }
  return gateway::OperatorHold::None;
}

idl::ClaimRefusal toIdl(gateway::ClaimRefusal refusal) {
  switch (refusal) {
    case gateway::ClaimRefusal::None: return idl::CLAIM_REFUSAL_NONE;
    case gateway::ClaimRefusal::OtherCampaign: return idl::CLAIM_REFUSAL_OTHER_CAMPAIGN;
    case gateway::ClaimRefusal::NoCampaign: return idl::CLAIM_REFUSAL_NO_CAMPAIGN;
  }
  return idl::CLAIM_REFUSAL_NONE;
}

gateway::ClaimRefusal toCore(idl::ClaimRefusal refusal) {
  switch (refusal) {
    case idl::CLAIM_REFUSAL_NONE: return gateway::ClaimRefusal::None;
    case idl::CLAIM_REFUSAL_OTHER_CAMPAIGN: return gateway::ClaimRefusal::OtherCampaign;
    case idl::CLAIM_REFUSAL_NO_CAMPAIGN: return gateway::ClaimRefusal::NoCampaign;
  }
  return gateway::ClaimRefusal::None;
}

idl::TrialResult rejectedResult(unsigned long long trial_id, const std::string& motion_id, const std::string& reason) {
  idl::TrialResult out;
  out.trial_id(trial_id);
  out.motion_id(motion_id);
  out.status(idl::TRIAL_REJECTED);
  out.reason(reason);
  return out;
}

}  // namespace undertow::dds
