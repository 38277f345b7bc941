#pragma once
// HardwareBackend on the simulated underwater arm (undertow::plant) with sensor
// and actuator realism, each configurable and seeded, all ON by default:
//
//   - Encoder: position quantised to `counts_per_rev` counts per joint
//     revolution (default 2^16 at the joint), with Gaussian noise of
//     `noise_counts` counts (std dev) added before rounding.
//   - Velocity: NOT the simulator's exact qd, but the difference of successive
//     quantised positions over the control period, through a first-order
//     low-pass of cutoff `velocity_cutoff_hz` (alpha = exp(-2 pi fc T)).
//   - Current noise: the current reaching each motor is the command plus
//     Gaussian noise `current_noise_A` (std dev, drawn once per period).
//   - Command delay: a write() takes effect `command_delay_periods` periods
//     later (default 1); before that, the current is the trial's first
//     command (the handover: the controller that brought the arm to the start
//     held it there with that current, as a real arm's position loop would;
//     with zero instead, every trial would start with a drop under gravity
//     that no feedforward can prevent).
// The simulation advances by one control period in write() (period / plant
// timestep integrator steps; the period must be a multiple of the step).
// Deterministic. noise_stream: per_trial (default): every trial's noise is
// drawn from a stream seeded by `seed` and the trial's content key
// (HardwareBackend::setTrialKey), so a trial executed again (a retry after a
// tether cut, a re-sent request after a gateway restart, a resumed campaign)
// gives the bit-identical result whatever ran before it. continuous: one
// stream from `seed` since configure() (or reseed()), through every trial.
// A campaign's `seed` (campaign.seed, HardwareBackend::setNoiseSeed) replaces
// this section's: the campaign file holds the seed of its run.
//
// Config section (`gateway.mujoco`, see config/gateway/gateway.yaml):
//   plant_config: ../arm/paper_arm.yaml   # relative to the gateway YAML
//   seed: 1
//   noise_stream: per_trial              # per_trial | continuous
//   encoder: {enabled: true, counts_per_rev: 65536, noise_counts: 0.3}
//   velocity_cutoff_hz: 100
//   current_noise: {enabled: true, stddev_A: 0.002}
//   command_delay_periods: 1

#include <cstdint>
#include <memory>
#include <random>
#include <string>

#include "undertow/gateway/hardware_backend.hpp"

namespace undertow::plant {
class UnderwaterArmPlant;
}

namespace undertow::gateway {

struct MujocoBackendOptions {
  std::string plant_config;            ///< path of the plant YAML (resolved)
  std::uint64_t seed = 1;
  bool noise_per_trial = true;         ///< noise_stream: per_trial (true) | continuous
  bool encoder_enabled = true;         ///< false: exact q, exact-difference velocity
  double encoder_counts_per_rev = 65536.0;
  double encoder_noise_counts = 0.3;   ///< std dev [counts], 0 = none
  double velocity_cutoff_hz = 100.0;   ///< <= 0: unfiltered difference
  bool current_noise_enabled = true;
  double current_noise_A = 0.002;      ///< std dev [A]
  int command_delay_periods = 1;       ///< 0 .. 10

  /// Reads a `gateway.mujoco` node (schema above). Throws config::ConfigError.
  static MujocoBackendOptions fromConfig(const config::Node& node);
};

class MujocoBackend final : public HardwareBackend {
 public:
  MujocoBackend();
  ~MujocoBackend() override;

  /// Configures from options directly (tests); same as configure() with a node.
  bool configure(const MujocoBackendOptions& options);
  using HardwareBackend::configure;

  std::string kind() const override { return "mujoco"; }
  int joints() const override;
  /// plant::checkTipFollowsPath on the simulated plant (plant/tip_path_check.hpp).
  ArmModelCheck checkArmModel(const Eigen::MatrixXd& q, const Eigen::MatrixXd& p,
                              const std::vector<Eigen::Matrix3d>& orientations, double dt) const override;
  /// Restarts the noise streams (deterministic runs from the same seed).
  void reseed(std::uint64_t seed);
  const MujocoBackendOptions& options() const { return options_; }
  /// The simulated plant (valid after configure; ground truth for tests/reports).
  const plant::UnderwaterArmPlant& plant() const;

 protected:
  void onConfigure(const config::Node& node) override;
  void onStartTrial(const Eigen::VectorXd& q_start, double period_s) override;
  void onTrialKey(std::uint64_t key) override;
  bool onNoiseSeed(std::uint64_t seed) override;
  bool onRead(JointMeasurement& out) override;
  bool onWrite(const Eigen::VectorXd& current_A) override;

 private:
  void setUp(const MujocoBackendOptions& options);
  void measurePosition(Eigen::VectorXd& q_meas);

  MujocoBackendOptions options_;
  std::unique_ptr<MujocoBackendOptions> direct_options_;  ///< set only inside configure(options)
  std::unique_ptr<plant::UnderwaterArmPlant> plant_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  double period_s_ = 0.0;
  int substeps_ = 0;
  double velocity_alpha_ = 0.0;
  bool first_read_ = true;
  bool first_write_ = true;
  Eigen::VectorXd q_meas_, q_meas_prev_, qd_filtered_;
  Eigen::MatrixXd delay_line_;  ///< joints x (delay + 1), ring buffer
  int delay_head_ = 0;
  Eigen::VectorXd applied_;
};

/// Registers kind "mujoco" with the gateway's backend factory (idempotent).
/// Linking undertow::mujoco_autoregister does it at static initialisation.
void registerMujocoBackend();

}  // namespace undertow::gateway
