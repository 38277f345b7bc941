#include "undertow/config/environment.hpp"
#include "undertow/dds_runtime/campaign_conversions.hpp"

#include <cmath>
#include <cstdlib>
#include <stdexcept>

#include "undertow/dds_runtime/conversions.hpp"
#include "undertow/dds_runtime/heartbeat.hpp"

namespace undertow::dds {

idl::LearnedPattern toIdl(const campaign::LearningOutcome& o, const campaign::BasicMotion& motion,
                          unsigned long long campaign_id, const BaseGrid& base) {
  idl::LearnedPattern p;
  p.motion_id(motion.id);
  p.campaign_id(campaign_id);
  p.time_scale(toIdl(motion.scale, base));
  p.period_s(o.pattern.period);
  p.pattern_A(toIdl(o.pattern.u));
  p.learning_curve_rms_mm(o.rms_mm);
  p.trial_wall_s(o.trial_wall_s);
  p.clamped_feedforward_samples(static_cast<uint32_t>(std::max(o.clamped_feedforward_samples, 0)));
  p.failure(o.failure);
  p.iterations(static_cast<uint32_t>(std::max(o.trials, 0)));
  p.converged(o.converged);
  return p;
}

campaign::LearningOutcome toOutcome(const idl::LearnedPattern& p) {
  campaign::LearningOutcome o;
  o.motion_id = p.motion_id();
  o.pattern = toCore(p);
  o.rms_mm = p.learning_curve_rms_mm();
  o.trial_wall_s = p.trial_wall_s();
  o.trials = static_cast<int>(p.iterations());
  o.clamped_feedforward_samples = static_cast<int>(p.clamped_feedforward_samples());
  o.converged = p.converged();
  o.failure = p.failure();
  return o;
}

idl::RefinementRequest toIdl(const std::vector<campaign::RefinementCopy>& copies, int round,
                             unsigned long long campaign_id, const BaseGrid& grid,
                             const campaign::RefinementSettings& refinement) {
  idl::RefinementRequest r;
  r.campaign_id(campaign_id);
  r.round(static_cast<uint32_t>(round));
  for (std::size_t i = 0; i < copies.size(); ++i) {
    idl::RefinementMotion m;
    m.motion_id(copies[i].motion.id);
    m.slowdown(copies[i].slowdown);
    m.time_scale(toIdl(copies[i].motion.scale, grid));
    m.initial_feedforward_A(toIdl(copies[i].u0));
    m.rest_feedforward_A(toIdl(copies[i].u0_rest));
    r.motions().push_back(std::move(m));
  }
  r.iterations(static_cast<uint32_t>(refinement.iterations));
  r.average_last(static_cast<uint32_t>(refinement.average_last));
  r.q_cutoff_hz(refinement.q_cutoff_hz);
  return r;
}

std::string check(const idl::RefinementRequest& r) {
  if (r.round() < 1) return "RefinementRequest.round: expected >= 1";
  if (r.motions().empty()) return "RefinementRequest.motions: empty";
  if (r.iterations() < 1) return "RefinementRequest.iterations: expected >= 1";
  if (r.average_last() < 1 || r.average_last() > r.iterations()) {
    return "RefinementRequest.average_last: expected 1 .. iterations";
  }
  if (!(std::isfinite(r.q_cutoff_hz()) && r.q_cutoff_hz() >= 0.0)) return "RefinementRequest.q_cutoff_hz: expected >= 0";
  for (std::size_t i = 0; i < r.motions().size(); ++i) {
    const idl::RefinementMotion& m = r.motions()[i];
    const std::string field = "RefinementRequest.motions[" + std::to_string(i) + "]";
    if (m.motion_id().empty()) return field + ".motion_id: empty";
    if (!(std::isfinite(m.slowdown()) && m.slowdown() >= 1.0)) return field + ".slowdown: expected finite and >= 1";
    if (m.time_scale().kind() != idl::TIME_SCALE_SQUARED_SPEED) return field + ".time_scale: expected SQUARED_SPEED";
    const idl::Matrix& u0 = m.initial_feedforward_A();
    if (u0.rows() < 1 || u0.cols() < 2) return field + ".initial_feedforward_A: expected joints x (>= 2) samples";
    std::string why = checkMatrix(u0, field + ".initial_feedforward_A");
    if (why.empty()) why = checkMatrix(m.rest_feedforward_A(), field + ".rest_feedforward_A", u0.rows(), 2);
    if (why.empty()) {
      try {
        toCore(m.time_scale(), field + ".time_scale");
      } catch (const std::invalid_argument& e) {
        why = e.what();
      }
    }
    if (!why.empty()) return why;
  }
  return {};
}

std::vector<campaign::RefinementCopy> toCore(const idl::RefinementRequest& r) {
  if (const std::string why = check(r); !why.empty()) throw std::invalid_argument(why);
  std::vector<campaign::RefinementCopy> copies;
  for (std::size_t i = 0; i < r.motions().size(); ++i) {
    const idl::RefinementMotion& m = r.motions()[i];
    const std::string field = "RefinementRequest.motions[" + std::to_string(i) + "]";
    campaign::RefinementCopy c;
    c.motion = {m.motion_id(), toCore(m.time_scale(), field + ".time_scale")};
    c.slowdown = m.slowdown();
    c.u0 = toEigen(m.initial_feedforward_A(), field + ".initial_feedforward_A");
    c.u0_rest = toEigen(m.rest_feedforward_A(), field + ".rest_feedforward_A");
    copies.push_back(std::move(c));
  }
  return copies;
}

campaign::RefinementSettings toCore(const idl::RefinementRequest& r, campaign::RefinementSettings refinement) {
  refinement.iterations = static_cast<int>(r.iterations());
  refinement.average_last = static_cast<int>(r.average_last());
  refinement.q_cutoff_hz = r.q_cutoff_hz();
  return refinement;
}

idl::SignatureRequest basicSignatureRequest(const std::vector<std::string>& motion_ids, unsigned long long campaign_id) {
  idl::SignatureRequest r;
  r.campaign_id(campaign_id);
  r.round(0);
  r.motion_ids(motion_ids);
  return r;
}

idl::SignatureRequest toIdl(const std::vector<campaign::RefinementCopy>& copies, int round,
                            unsigned long long campaign_id, const DynamicsSignature& previous,
                            const Eigen::VectorXd& lambda_min_samples) {
  idl::SignatureRequest r;
  r.campaign_id(campaign_id);
  r.round(static_cast<uint32_t>(round));
  for (const campaign::RefinementCopy& c : copies) {
    r.motion_ids().push_back(c.motion.id);
    r.slowdowns().push_back(c.slowdown);
  }
  r.previous(toIdl(previous, "previous"));
  r.lambda_min_samples(toStd(lambda_min_samples));
  return r;
}

std::string check(const idl::SignatureRequest& r) {
  if (r.motion_ids().empty()) return "SignatureRequest.motion_ids: empty";
  for (const std::string& n : r.motion_ids()) {
    if (n.empty()) return "SignatureRequest.motion_ids: an empty id";
  }
  if (r.round() == 0) return {};
  if (r.slowdowns().size() != r.motion_ids().size()) {
    return "SignatureRequest.slowdowns: expected one per motion id (" + std::to_string(r.motion_ids().size()) + ")";
  }
  for (double c : r.slowdowns()) {
    if (!(std::isfinite(c) && c >= 1.0)) return "SignatureRequest.slowdowns: expected finite factors >= 1";
  }
  if (!r.previous().failure().empty()) return "SignatureRequest.previous: a failed signature";
  if (const std::string why = check(r.previous()); !why.empty()) return "SignatureRequest.previous: " + why;
  if (r.lambda_min_samples().empty()) return {};
  const std::string why = checkVector(r.lambda_min_samples(), "SignatureRequest.lambda_min_samples",
                                      static_cast<long>(r.previous().grid().samples()));
  if (!why.empty()) return why;
  for (double l : r.lambda_min_samples()) {
    if (!(l > 0.0)) return "SignatureRequest.lambda_min_samples: expected > 0";
  }
  return {};
}

campaign::CampaignSettings loadCampaignSettings(const config::Node& service_node) {
  std::string file = service_node.resolvePath(service_node.get<std::string>("campaign_config"));
  if (const char* env = undertow::config::envValue("UNDERTOW_CAMPAIGN_CONFIG"); env != nullptr && *env != '\0') file = env;
  return campaign::CampaignSettings::loadFile(file);
}

idl::HealthState toIdl(campaign::HealthState state) {
  switch (state) {
    case campaign::HealthState::Starting: return idl::HEALTH_STARTING;
    case campaign::HealthState::Ok: return idl::HEALTH_OK;
    case campaign::HealthState::Degraded: return idl::HEALTH_DEGRADED;
    case campaign::HealthState::Stopping: return idl::HEALTH_STOPPING;
  }
  return idl::HEALTH_DEGRADED;
}

campaign::HealthState toCore(idl::HealthState state) {
  switch (state) {
    case idl::HEALTH_STARTING: return campaign::HealthState::Starting;
    case idl::HEALTH_OK: return campaign::HealthState::Ok;
    case idl::HEALTH_DEGRADED: return campaign::HealthState::Degraded;
    case idl::HEALTH_STOPPING: return campaign::HealthState::Stopping;
  }
  return campaign::HealthState::Degraded;
}

idl::ServiceActivity toIdl(campaign::ServiceActivity activity) {
  switch (activity) {
    case campaign::ServiceActivity::Idle: return idl::ACTIVITY_IDLE;
    case campaign::ServiceActivity::Waiting: return idl::ACTIVITY_WAITING;
    case campaign::ServiceActivity::Working: return idl::ACTIVITY_WORKING;
  }
  return idl::ACTIVITY_WORKING;
}

campaign::ServiceActivity toCore(idl::ServiceActivity activity) {
  switch (activity) {
    case idl::ACTIVITY_IDLE: return campaign::ServiceActivity::Idle;
    case idl::ACTIVITY_WAITING: return campaign::ServiceActivity::Waiting;
    case idl::ACTIVITY_WORKING: return campaign::ServiceActivity::Working;
  }
  return campaign::ServiceActivity::Working;
}

idl::ServiceError toIdl(campaign::ServiceError error) {
  switch (error) {
    case campaign::ServiceError::None: return idl::SERVICE_ERROR_NONE;
    case campaign::ServiceError::Estop: return idl::SERVICE_ERROR_ESTOP;
    case campaign::ServiceError::Plan: return idl::SERVICE_ERROR_PLAN;
    case campaign::ServiceError::Signature: return idl::SERVICE_ERROR_SIGNATURE;
    case campaign::ServiceError::PeersSilent: return idl::SERVICE_ERROR_PEERS_SILENT;
  }
  return idl::SERVICE_ERROR_NONE;
}

campaign::ServiceError toCore(idl::ServiceError error) {
  switch (error) {
    case idl::SERVICE_ERROR_NONE: return campaign::ServiceError::None;
    case idl::SERVICE_ERROR_ESTOP: return campaign::ServiceError::Estop;
    case idl::SERVICE_ERROR_PLAN: return campaign::ServiceError::Plan;
    case idl::SERVICE_ERROR_SIGNATURE: return campaign::ServiceError::Signature;
    case idl::SERVICE_ERROR_PEERS_SILENT: return campaign::ServiceError::PeersSilent;
  }
  return campaign::ServiceError::None;
}

idl::CampaignStage toIdl(campaign::CampaignStage stage) {
  using S = campaign::CampaignStage;
  switch (stage) {
    case S::Init: return idl::STAGE_INIT;
    case S::WaitServices: return idl::STAGE_WAIT_SERVICES;
    case S::Learning: return idl::STAGE_LEARNING;
    case S::Signature: return idl::STAGE_SIGNATURE;
    case S::Plan: return idl::STAGE_PLAN;
    case S::Refine: return idl::STAGE_REFINE;
    case S::Execute: return idl::STAGE_EXECUTE;
    case S::Report: return idl::STAGE_REPORT;
    case S::Done: return idl::STAGE_DONE;
    case S::Failed: return idl::STAGE_FAILED;
    case S::Stopped: return idl::STAGE_STOPPED;
    case S::Refused: return idl::STAGE_REFUSED;
  }
  return idl::STAGE_FAILED;
}

campaign::CampaignStage toCore(idl::CampaignStage stage) {
  using S = campaign::CampaignStage;
  switch (stage) {
    case idl::STAGE_INIT: return S::Init;
    case idl::STAGE_WAIT_SERVICES: return S::WaitServices;
    case idl::STAGE_LEARNING: return S::Learning;
    case idl::STAGE_SIGNATURE: return S::Signature;
    case idl::STAGE_PLAN: return S::Plan;
    case idl::STAGE_REFINE: return S::Refine;
    case idl::STAGE_EXECUTE: return S::Execute;
    case idl::STAGE_REPORT: return S::Report;
    case idl::STAGE_DONE: return S::Done;
    case idl::STAGE_FAILED: return S::Failed;
    case idl::STAGE_STOPPED: return S::Stopped;
    case idl::STAGE_REFUSED: return S::Refused;
  }
  return S::Failed;
}

idl::CampaignFailure toIdl(campaign::CampaignFailure failure) {
  using F = campaign::CampaignFailure;
  switch (failure) {
    case F::None: return idl::CAMPAIGN_FAILURE_NONE;
    case F::StageTimeout: return idl::CAMPAIGN_FAILURE_STAGE_TIMEOUT;
    case F::CampaignTimeout: return idl::CAMPAIGN_FAILURE_CAMPAIGN_TIMEOUT;
    case F::Startup: return idl::CAMPAIGN_FAILURE_STARTUP;
    case F::Service: return idl::CAMPAIGN_FAILURE_SERVICE;
    case F::Result: return idl::CAMPAIGN_FAILURE_RESULT;
    case F::Stopped: return idl::CAMPAIGN_FAILURE_STOPPED;
  }
  return idl::CAMPAIGN_FAILURE_NONE;
}

campaign::CampaignFailure toCore(idl::CampaignFailure failure) {
  using F = campaign::CampaignFailure;
  switch (failure) {
    case idl::CAMPAIGN_FAILURE_NONE: return F::None;
    case idl::CAMPAIGN_FAILURE_STAGE_TIMEOUT: return F::StageTimeout;
    case idl::CAMPAIGN_FAILURE_CAMPAIGN_TIMEOUT: return F::CampaignTimeout;
    case idl::CAMPAIGN_FAILURE_STARTUP: return F::Startup;
    case idl::CAMPAIGN_FAILURE_SERVICE: return F::Service;
    case idl::CAMPAIGN_FAILURE_RESULT: return F::Result;
    case idl::CAMPAIGN_FAILURE_STOPPED: return F::Stopped;
  }
  return F::Result;
}

campaign::ServiceStatus toCore(const ServiceHealth& health) {
  campaign::ServiceStatus s;
  s.service = health.service;
  s.interface_version = health.interface_version;
  s.state = toCore(health.state);
  s.activity = toCore(health.activity);
  s.error = toCore(health.error);
  s.detail = health.detail;
  s.age_s = health.age_s;
  s.alive = health.alive;
  return s;
}

}  // namespace undertow::dds
