#pragma once
// The hardware abstraction under the gateway's control loop, in the spirit of
// ros2_control's hardware interface lifecycle:
//
//   Unconfigured --configure--> Inactive --activate--> Active --deactivate--> Inactive
//        any failing transition or I/O call --> Error (lastError() says why);
//        configure() from Error starts over.
//
// Units: joint positions [rad] (or [m] for slide joints), velocities [rad/s],
// commands are motor currents [A], one entry per joint, in the arm's joint order.
//
// Real-time contract: read() and write() are called once per control period by
// the TrialRunner and must not allocate, block or throw (errors are reported by
// returning false; the message is stored for lastError()). configure/activate/
// startTrial may allocate.

#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace undertow::config {
class Node;
}

namespace undertow::gateway {

/// One sample of the arm's sensors as the controller sees them.
struct JointMeasurement {
  Eigen::VectorXd q;   ///< measured joint positions (e.g. quantised encoder) [rad]
  Eigen::VectorXd qd;  ///< estimated joint velocities (e.g. filtered encoder difference) [rad/s]
  double time_s = 0.0; ///< backend time of the sample [s] (simulation time for simulators)
  /// Simulators only: the exact state behind the measurement, for evaluation
  /// (never for control). has_truth is false on real hardware.
  bool has_truth = false;
  Eigen::VectorXd q_true;
  Eigen::VectorXd qd_true;

  /// Sizes every vector for `joints` (zeros); call before a loop, not in it.
  void resize(int joints);
};

enum class BackendState { Unconfigured, Inactive, Active, Error };

const char* toString(BackendState state);

/// What HardwareBackend::checkArmModel measured; negative = not checked.
struct ArmModelCheck {
  double position_m = -1.0;       ///< max |tip - p| along the path [m]
  double orientation_rad = -1.0;  ///< max rotation angle tip -> path [rad] (pose paths only)
};

class HardwareBackend {
 public:
  virtual ~HardwareBackend();

  /// Backend kind as used in config (`backend: mujoco`).
  virtual std::string kind() const = 0;
  /// Number of joints (valid after configure()).
  virtual int joints() const = 0;
  /// A backend that simulates a model of the arm (MuJoCo) checks at start-up
  /// that its tip at the configurations q (joints x samples [rad]) lies on the
  /// path points p (3 x samples [m, world]; base-grid step dt [s]) to 1e-6 m
  /// and, for a position + orientation path, that its tip frame carries the
  /// path's orientations (one world-frame rotation per sample; empty for a
  /// position path) to 1e-6 rad; it returns the largest deviations. It throws
  /// (an error whose message starts "arm model mismatch", naming its model file
  /// and the worst sample) when they do not, or std::invalid_argument for a
  /// joint-count mismatch. A real arm has no model to check: the default
  /// returns ArmModelCheck{} (not checked).
  virtual ArmModelCheck checkArmModel(const Eigen::MatrixXd& /*q*/, const Eigen::MatrixXd& /*p*/,
                                      const std::vector<Eigen::Matrix3d>& /*orientations*/, double /*dt*/) const {
    return {};
  }

  /// Reads the backend's own config section (e.g. `gateway.mujoco`).
  /// Unconfigured/Inactive/Error -> Inactive. Returns false (state Error) with
  /// lastError() naming the problem (config errors carry file and key).
  bool configure(const config::Node& node);
  /// Inactive -> Active (hardware: enable drives; simulator: nothing to do).
  bool activate();
  /// Active only. Fills `out` (sized with out.resize(joints())). No allocation.
  bool read(JointMeasurement& out);
  /// Active only. Commands motor currents [A] for the next control period
  /// (simulators advance their physics by one period here). No allocation.
  bool write(const Eigen::VectorXd& current_A);
  /// Active -> Inactive (hardware: zero currents, engage brakes).
  bool deactivate();
  /// Error -> Active for a backend that had been active (an I/O fault such
  /// as a demand-watchdog hold or a lost state): onDeactivate() (the safe
  /// stop; its failure is ignored), then onActivate(). False (state Error,
  /// lastError() says why) if it cannot; see canRecover().
  bool recover();
  /// True in state Error if the backend had been activated since its last configure().
  bool canRecover() const { return state_ == BackendState::Error && was_active_; }

  /// Active only. Prepares a trial with control period `period_s`: brings the
  /// arm to `q_start` at rest and clears filters and command delay lines.
  /// MuJoCo: an exact reset of the simulation. A real arm would move there
  /// slowly under its own position control, wait until it has settled
  /// (velocity below a threshold), and then hand over. Returns false with a
  /// reason if the period is unsupported (e.g. not a multiple of the
  /// simulator's step) or the start is unreachable.
  bool startTrial(const Eigen::VectorXd& q_start, double period_s);
  /// Called by TrialRunner just before startTrial() with trialContentKey() of
  /// the request. Simulators derive the trial's noise from it (so executing
  /// the same request again gives the same result, whatever ran before);
  /// real hardware ignores it (the default).
  void setTrialKey(std::uint64_t key) { onTrialKey(key); }
  /// The campaign's noise seed (campaign.seed), replacing the one of the
  /// backend's own config section; call it after configure() and before the
  /// first trial. True if the backend simulates noise and took the seed; a
  /// real arm has none and returns false (the default).
  bool setNoiseSeed(std::uint64_t seed) { return onNoiseSeed(seed); }

  /// What the backend refused on its wire, by reason (short snake_case, the
  /// `reason` label of undertow_gateway_backend_rejected_total): every reason
  /// it counts, zeros included, the same list from configure() on. Counts run
  /// from the backend's construction and never go back (a recover() or a new
  /// activate() keeps counting). Safe from any thread while the backend lives
  /// (the gateway's metrics read it on each scrape); may allocate. Default:
  /// none (the simulator has no wire).
  struct InputRejection {
    std::string reason;
    std::uint64_t count = 0;
  };
  virtual std::vector<InputRejection> inputRejections() const { return {}; }

  BackendState state() const { return state_; }
  const std::string& lastError() const { return last_error_; }
  /// The config::ConfigError (file, key, expectation) if the last configure()
  /// failed on the config itself, else null; createConfiguredBackend rethrows it.
  std::exception_ptr configError() const { return config_error_; }

 protected:
  // Implementations override these; throwing (any std::exception) or returning
  // false moves the backend to Error with the message. onRead/onWrite must
  // not allocate or throw: return false and call setError() instead.
  virtual void onConfigure(const config::Node& node) = 0;
  virtual void onActivate() {}
  virtual void onDeactivate() {}
  virtual void onStartTrial(const Eigen::VectorXd& q_start, double period_s) = 0;
  virtual void onTrialKey(std::uint64_t /*key*/) {}
  virtual bool onNoiseSeed(std::uint64_t /*seed*/) { return false; }
  virtual bool onRead(JointMeasurement& out) = 0;
  virtual bool onWrite(const Eigen::VectorXd& current_A) = 0;
  /// Stores a message for lastError() (implementations call it before returning false).
  void setError(const char* message);

 private:
  bool fail(const std::string& message);
  BackendState state_ = BackendState::Unconfigured;
  bool was_active_ = false;
  std::exception_ptr config_error_;
  std::string last_error_;
};

/// Factory of backends by config name. None is built in: each backend
/// registers itself under its own name, by linking its autoregister object
/// library (undertow::mujoco_autoregister for "mujoco",
/// undertow::bpl_autoregister for "bpl") or by calling its register function,
/// so that only a gateway that links the MuJoCo backend links MuJoCo.
using BackendFactory = std::function<std::unique_ptr<HardwareBackend>()>;
/// Adds or replaces a factory. Thread-safe.
void registerBackendFactory(const std::string& kind, BackendFactory factory);
/// Known kinds, sorted.
std::vector<std::string> backendKinds();
/// A new Unconfigured backend of `kind`. Throws std::invalid_argument naming
/// the unknown kind and the known ones.
std::unique_ptr<HardwareBackend> createBackend(const std::string& kind);
/// Reads `backend: <kind>` from a gateway config node, creates that backend
/// and configures it with the node's child of the same name (e.g. `mujoco:`).
/// Throws config::ConfigError for missing keys and std::runtime_error with
/// lastError() if configuring fails.
std::unique_ptr<HardwareBackend> createConfiguredBackend(const config::Node& gateway_node);

}  // namespace undertow::gateway
