#include "undertow/campaign/service_status.hpp"

namespace undertow::campaign {

const char* toString(HealthState state) {
  switch (state) {
    case HealthState::Starting: return "starting";
    case HealthState::Ok: return "ok";
    case HealthState::Degraded: return "degraded";
    case HealthState::Stopping: return "stopping";
  }
  return "unknown";
}

const char* toString(ServiceActivity activity) {
  switch (activity) {
    case ServiceActivity::Idle: return "idle";
    case ServiceActivity::Waiting: return "waiting";
    case ServiceActivity::Working: return "working";
  }
  return "unknown";
}

const char* toString(ServiceError error) {
  switch (error) {
    case ServiceError::None: return "none";
    case ServiceError::Estop: return "estop";
    case ServiceError::Plan: return "plan";
    case ServiceError::Signature: return "signature";
    case ServiceError::PeersSilent: return "peers_silent";
  }
  return "unknown";
}

const char* toString(CampaignStage stage) {
  switch (stage) {
    case CampaignStage::Init: return "init";
    case CampaignStage::WaitServices: return "wait_services";
    case CampaignStage::Learning: return "learning";
    case CampaignStage::Signature: return "signature";
    case CampaignStage::Plan: return "plan";
    case CampaignStage::Refine: return "refine";
    case CampaignStage::Execute: return "execute";
    case CampaignStage::Report: return "report";
    case CampaignStage::Done: return "done";
    case CampaignStage::Failed: return "failed";
    case CampaignStage::Stopped: return "stopped";
    case CampaignStage::Refused: return "refused";
  }
  return "unknown";
}

const char* toString(CampaignFailure failure) {
  switch (failure) {
    case CampaignFailure::None: return "none";
    case CampaignFailure::StageTimeout: return "stage_timeout";
    case CampaignFailure::CampaignTimeout: return "campaign_timeout";
    case CampaignFailure::Startup: return "startup";
    case CampaignFailure::Service: return "service";
    case CampaignFailure::Result: return "result";
    case CampaignFailure::Stopped: return "stopped";
  }
  return "?";
}

bool endsCampaign(ServiceError error) { return error == ServiceError::Signature; }

}  // namespace undertow::campaign
