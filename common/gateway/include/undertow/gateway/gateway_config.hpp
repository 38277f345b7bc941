#pragma once
// Plain configuration of the gateway core (TrialRunner), with defaults.
// YAML: config/gateway/gateway.yaml, top-level key `gateway`:
//
//   gateway:
//     backend: mujoco          # factory name (hardware_backend.hpp)
//     clock: fast              # fast | realtime
//     hold_time_s: 0.5         # safe hold after an abort
//     realtime_priority: 0     # SCHED_FIFO priority of the loop in realtime mode (0 = normal scheduler)
//     lock_memory: false       # mlockall(MCL_CURRENT | MCL_FUTURE) before a realtime trial
//     trial_defaults: {...}    # optional: gains/limits for requests (TrialDefaults); only
//                              # tests use them (tests/support/trial_defaults.yaml): a campaign
//                              # sends its own `trial:` section
//     mujoco: {...}            # the backend's own section (mujoco_backend.hpp)

#include <string>

#include <Eigen/Core>

#include "undertow/gateway/trial.hpp"

namespace undertow::config {
class Node;
}

namespace undertow::gateway {

enum class ClockMode {
  Fast,      ///< no waiting: as fast as the CPU allows, deterministic for a seed
  RealTime,  ///< paced by CLOCK_MONOTONIC absolute deadlines (as on hardware)
};

const char* toString(ClockMode mode);

/// Per-arm gains and limits a client may start its TrialRequests from
/// (`gateway.trial_defaults`; every vector has one entry per joint).
struct TrialDefaults {
  double period_s = 0.001;
  Eigen::VectorXd kp;      ///< kp_A_per_rad
  Eigen::VectorXd kd;      ///< kd_A_s_per_rad
  Eigen::VectorXd u_min;   ///< u_min_A
  Eigen::VectorXd u_max;   ///< u_max_A
  Eigen::VectorXd q_min;   ///< q_min_rad
  Eigen::VectorXd q_max;   ///< q_max_rad
  Eigen::VectorXd qd_max;  ///< qd_max_rad_s
  SaturationPolicy policy = SaturationPolicy::Clamp;  ///< saturation_policy: clamp | abort

  int joints() const { return static_cast<int>(kp.size()); }
};

/// A request with the defaults' period, gains and limits and the given
/// trajectories (joints x samples). Validate it with validateTrialRequest.
TrialRequest makeTrialRequest(const TrialDefaults& defaults, const Eigen::MatrixXd& q_ref,
                              const Eigen::MatrixXd& qd_ref, const Eigen::MatrixXd& u_ff);

struct GatewayConfig {
  std::string backend = "mujoco";
  ClockMode clock = ClockMode::Fast;
  double hold_time_s = 0.5;  ///< [s] >= 0
  /// Real-time mode only: SCHED_FIFO priority (1..99) for the calling thread
  /// during run() (restored afterwards); 0 keeps the normal scheduler. If the
  /// switch fails (no permission), the trial is Rejected with the reason.
  int realtime_priority = 0;
  /// Real-time mode only: lock all pages before the loop (no page faults); a
  /// failure rejects the trial. Process-wide and never undone (a gateway
  /// process that asks for it keeps it).
  bool lock_memory = false;
  bool has_trial_defaults = false;
  TrialDefaults trial_defaults;  ///< valid when has_trial_defaults

  /// Reads the `gateway` node (unknown keys other than backend sections are
  /// rejected). Throws config::ConfigError naming file and key.
  static GatewayConfig fromConfig(const config::Node& gateway_node);
  /// Loads a YAML file with top-level key `gateway`.
  static GatewayConfig loadFile(const std::string& path);
};

}  // namespace undertow::gateway
