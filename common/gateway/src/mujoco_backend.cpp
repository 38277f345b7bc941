#include "undertow/gateway/mujoco_backend.hpp"

#include <cmath>
#include <iostream>
#include <stdexcept>
#include <string>

#include "undertow/config/node.hpp"
#include "undertow/plant/tip_path_check.hpp"
#include "undertow/plant/underwater_arm_plant.hpp"

namespace undertow::gateway {

MujocoBackendOptions MujocoBackendOptions::fromConfig(const config::Node& n) {
  n.rejectUnknownKeys({"plant_config", "seed", "noise_stream", "encoder", "velocity_cutoff_hz", "current_noise",
                       "command_delay_periods"});
  MujocoBackendOptions o;
  o.plant_config = n.resolvePath(n.get<std::string>("plant_config"));
  const long seed = n.get<long>("seed", 1);
  if (seed < 0) n.fail("seed", "a non-negative integer");
  o.seed = static_cast<std::uint64_t>(seed);
  const std::string stream = n.get<std::string>("noise_stream", "per_trial");
  if (stream != "per_trial" && stream != "continuous") n.fail("noise_stream", "per_trial or continuous");
  o.noise_per_trial = stream == "per_trial";
  if (n.has("encoder")) {
    const config::Node e = n.child("encoder");
    e.rejectUnknownKeys({"enabled", "counts_per_rev", "noise_counts"});
    o.encoder_enabled = e.get<bool>("enabled", o.encoder_enabled);
    if (e.has("counts_per_rev")) o.encoder_counts_per_rev = e.getPositive("counts_per_rev");
    if (e.has("noise_counts")) o.encoder_noise_counts = e.getPositive("noise_counts", true);
  }
  if (n.has("velocity_cutoff_hz")) o.velocity_cutoff_hz = n.getPositive("velocity_cutoff_hz", true);
  if (n.has("current_noise")) {
    const config::Node c = n.child("current_noise");
    c.rejectUnknownKeys({"enabled", "stddev_A"});
    o.current_noise_enabled = c.get<bool>("enabled", o.current_noise_enabled);
    if (c.has("stddev_A")) o.current_noise_A = c.getPositive("stddev_A", true);
  }
  o.command_delay_periods = n.get<int>("command_delay_periods", o.command_delay_periods);
  if (o.command_delay_periods < 0 || o.command_delay_periods > 10) {
    n.fail("command_delay_periods", "an integer in 0 .. 10");
  }
  return o;
}

MujocoBackend::MujocoBackend() = default;
MujocoBackend::~MujocoBackend() = default;

int MujocoBackend::joints() const { return plant_ ? plant_->joints() : 0; }

const plant::UnderwaterArmPlant& MujocoBackend::plant() const {
  if (!plant_) throw std::logic_error("MujocoBackend::plant(): not configured");
  return *plant_;
}

void MujocoBackend::reseed(std::uint64_t seed) {
  rng_.seed(seed);
  normal_.reset();
}

void MujocoBackend::onTrialKey(std::uint64_t key) {
  if (!options_.noise_per_trial) return;
  // splitmix64 of seed and key: neighbouring keys give unrelated streams.
  std::uint64_t z = options_.seed ^ (key + 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  reseed(z ^ (z >> 31));
}

bool MujocoBackend::onNoiseSeed(std::uint64_t seed) {
  options_.seed = seed;
  reseed(seed);
  return true;
}

ArmModelCheck MujocoBackend::checkArmModel(const Eigen::MatrixXd& q, const Eigen::MatrixXd& p,
                                           const std::vector<Eigen::Matrix3d>& orientations, double dt) const {
  const plant::TipPathCheck c = plant::checkTipFollowsPath(plant(), q, p, orientations, dt);
  return {c.max_deviation_m, c.orientation_checked ? c.max_orientation_deviation_rad : -1.0};
}

void MujocoBackend::setUp(const MujocoBackendOptions& options) {
  if (!(options.encoder_counts_per_rev > 0.0)) throw std::invalid_argument("encoder counts_per_rev must be > 0");
  if (options.command_delay_periods < 0 || options.command_delay_periods > 10) {
    throw std::invalid_argument("command_delay_periods must be in 0 .. 10");
  }
  plant_ = std::make_unique<plant::UnderwaterArmPlant>(plant::UnderwaterArmPlant::fromConfig(options.plant_config));
  for (const std::string& line : plant_->overrides()) {
    std::clog << "undertow gateway: plant YAML '" << options.plant_config << "' overrides the MJCF: " << line << "\n";
  }
  options_ = options;
  reseed(options.seed);
  const int n = plant_->joints();
  q_meas_ = Eigen::VectorXd::Zero(n);
  q_meas_prev_ = Eigen::VectorXd::Zero(n);
  qd_filtered_ = Eigen::VectorXd::Zero(n);
  applied_ = Eigen::VectorXd::Zero(n);
  delay_line_ = Eigen::MatrixXd::Zero(n, options.command_delay_periods + 1);
  delay_head_ = 0;
  period_s_ = 0.0;
  substeps_ = 0;
}

bool MujocoBackend::configure(const MujocoBackendOptions& options) {
  // Through the base-class lifecycle (state, error handling), with the options
  // handed to onConfigure() instead of a YAML node.
  direct_options_ = std::make_unique<MujocoBackendOptions>(options);
  const bool ok = HardwareBackend::configure(config::Node::loadString("{}", "<MujocoBackendOptions>"));
  direct_options_.reset();
  return ok;
}

void MujocoBackend::onConfigure(const config::Node& node) {
  if (direct_options_) {
    setUp(*direct_options_);
  } else {
    setUp(MujocoBackendOptions::fromConfig(node));
  }
}

void MujocoBackend::onStartTrial(const Eigen::VectorXd& q_start, double period_s) {
  const int n = plant_->joints();
  if (q_start.size() != n) throw std::invalid_argument("start position needs " + std::to_string(n) + " joints");
  const double ratio = period_s / plant_->timestep();
  const double steps = std::round(ratio);
  if (!(period_s > 0.0) || steps < 1.0 || std::abs(ratio - steps) > 1e-9 * steps) {
    throw std::invalid_argument("control period " + std::to_string(period_s) +
                                " s is not a positive multiple of the plant step " +
                                std::to_string(plant_->timestep()) + " s");
  }
  period_s_ = period_s;
  substeps_ = static_cast<int>(steps);
  velocity_alpha_ = options_.velocity_cutoff_hz > 0.0 ? std::exp(-2.0 * M_PI * options_.velocity_cutoff_hz * period_s) : 0.0;
  qd_filtered_.setZero();
  plant_->reset(q_start, qd_filtered_);
  delay_line_.setZero();
  delay_head_ = 0;
  qd_filtered_.setZero();
  first_read_ = true;
  first_write_ = true;
}

void MujocoBackend::measurePosition(Eigen::VectorXd& q_meas) {
  const Eigen::VectorXd& q = plant_->state().q;
  if (!options_.encoder_enabled) {
    q_meas = q;
    return;
  }
  const double counts_per_rad = options_.encoder_counts_per_rev / (2.0 * M_PI);
  for (Eigen::Index j = 0; j < q.size(); ++j) {
    double counts = q[j] * counts_per_rad;
    if (options_.encoder_noise_counts > 0.0) counts += options_.encoder_noise_counts * normal_(rng_);
    q_meas[j] = std::round(counts) / counts_per_rad;
  }
}

bool MujocoBackend::onRead(JointMeasurement& out) {
  const int n = plant_->joints();
  if (out.q.size() != n || out.qd.size() != n || out.q_true.size() != n || out.qd_true.size() != n) {
    setError("mujoco: read(): measurement not sized (call JointMeasurement::resize(joints()) first)");
    return false;
  }
  if (substeps_ == 0) {
    setError("mujoco: read() before startTrial()");
    return false;
  }
  measurePosition(q_meas_);
  if (first_read_) {
    q_meas_prev_ = q_meas_;
    qd_filtered_.setZero();
    first_read_ = false;
  } else {
    const double a = velocity_alpha_;
    for (int j = 0; j < n; ++j) {
      const double raw = (q_meas_[j] - q_meas_prev_[j]) / period_s_;
      qd_filtered_[j] = a * qd_filtered_[j] + (1.0 - a) * raw;
    }
    q_meas_prev_ = q_meas_;
  }
  out.q = q_meas_;
  out.qd = qd_filtered_;
  out.time_s = plant_->state().time;
  out.has_truth = true;
  out.q_true = plant_->state().q;
  out.qd_true = plant_->state().qd;
  return true;
}

bool MujocoBackend::onWrite(const Eigen::VectorXd& current_A) {
  const int n = plant_->joints();
  if (current_A.size() != n) {
    setError("mujoco: write(): current vector has the wrong size");
    return false;
  }
  if (substeps_ == 0) {
    setError("mujoco: write() before startTrial()");
    return false;
  }
  // Ring buffer: slot delay_head_ holds the command written `delay` periods ago.
  const int slots = static_cast<int>(delay_line_.cols());
  if (first_write_) {
    for (int c = 0; c < slots; ++c) delay_line_.col(c) = current_A;  // handover (see header)
    first_write_ = false;
  }
  delay_line_.col((delay_head_ + slots - 1) % slots) = current_A;  // newest
  applied_ = delay_line_.col(delay_head_);
  delay_head_ = (delay_head_ + 1) % slots;
  if (options_.current_noise_enabled && options_.current_noise_A > 0.0) {
    for (int j = 0; j < n; ++j) applied_[j] += options_.current_noise_A * normal_(rng_);
  }
  for (int s = 0; s < substeps_; ++s) plant_->step(applied_);
  return true;
}

void registerMujocoBackend() {
  registerBackendFactory("mujoco", [] { return std::unique_ptr<HardwareBackend>(std::make_unique<MujocoBackend>()); });
}

}  // namespace undertow::gateway
