#pragma once
// The typed status of a service and of a campaign, as the supervisor's
// decisions read them (the IDL's Heartbeat and CampaignReport carry the
// same enums; services/common/conversions.hpp converts them by explicit
// switches, tested per enumerator). No DDS here.
//
// Decisions never read a status's `detail`: it is text for people.

#include <cstdint>
#include <string>

namespace undertow::campaign {

/// Liveness of a service (idl::HealthState, same order).
enum class HealthState { Starting, Ok, Degraded, Stopping };

/// What a service is doing (idl::ServiceActivity, same order).
///   Idle:    nothing in hand (learning runs no campaign: a supervisor re-sends
///            its START; the gateway runs no trial);
///   Waiting: waiting for its input (synthesis: patterns, planner: a signature);
///   Working: learning or refining a motion, running a trial or a campaign.
enum class ServiceActivity { Idle, Waiting, Working };

/// The error a Degraded service reports (idl::ServiceError, same order).
///   Estop:       gateway, an e-stop is latched (trials refused until the next START);
///   Plan:        planner, the last plan is not optimal (its Plan says why);
///   Signature:   synthesis, the signature could not be recovered;
///   PeersSilent: supervisor, a watched service is silent.
enum class ServiceError { None, Estop, Plan, Signature, PeersSilent };

/// The supervisor's stage of a campaign (idl::CampaignStage, same order).
/// Stopped: paused by an operator's STOP/E-STOP until the resume.
/// Refused: never started, another campaign owns the arm (supervisor exit 4).
enum class CampaignStage { Init, WaitServices, Learning, Signature, Plan, Refine, Execute, Report, Done, Failed, Stopped, Refused };

/// Why a campaign failed (idl::CampaignFailure, same order): a stage beyond its
/// timeout (with the stage), the whole campaign beyond campaign_timeout_s,
/// start-up (services not alive in time), a service's error or interface
/// version, a stage's result (learning, signature, plan, execution), stopped
/// by a signal (resumable). In the report file as "failure_kind".
enum class CampaignFailure { None, StageTimeout, CampaignTimeout, Startup, Service, Result, Stopped };

const char* toString(HealthState state);
const char* toString(ServiceActivity activity);
const char* toString(ServiceError error);
/// "init", "wait_services", "learning", "signature", "plan", "refine",
/// "execute", "report", "done", "failed", "stopped", "refused" (metrics labels, journal stages).
const char* toString(CampaignStage stage);
/// "none", "stage_timeout", "campaign_timeout", "startup", "service", "result", "stopped".
const char* toString(CampaignFailure failure);

/// True for the errors a service cannot recover from by itself and that end
/// a running campaign (Signature); an e-stop, a non-optimal plan or silent
/// peers are handled where they show (refused trials, the Plan's status).
bool endsCampaign(ServiceError error);

/// One service's last heartbeat as a supervisor sees it.
struct ServiceStatus {
  std::string service;
  std::uint32_t interface_version = 0;  ///< the sender's interface version (idl::UNDERTOW_INTERFACE_VERSION)
  HealthState state = HealthState::Starting;
  ServiceActivity activity = ServiceActivity::Idle;
  ServiceError error = ServiceError::None;
  std::string detail;   ///< for people only
  double age_s = 0.0;   ///< time since its last heartbeat arrived [s]
  bool alive = false;   ///< beat within the monitor's max age and not Stopping
};

}  // namespace undertow::campaign
