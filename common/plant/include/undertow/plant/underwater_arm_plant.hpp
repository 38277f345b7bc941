#pragma once
// The simulated underwater arm: a MuJoCo 2.2.2 model plus the water effects this
// MuJoCo version lacks, driven by motor current.
//
// Model (config/arm/paper_arm.xml + config/arm/paper_arm.yaml, see the YAML for
// every constant and its unit):
//   - Rigid links of the paper's Table I, kinematics as in
//     undertow/math/arm_kinematics.hpp (world z up, yaw-pitch-pitch, tip site).
//   - MuJoCo's ellipsoid fluid model (density, viscosity, per-geom fluidcoef =
//     blunt drag, slender drag, angular drag, Kutta lift, Magnus lift). The lift
//     coefficients default to 0: MuJoCo's Kutta/Magnus terms are not exactly
//     quadratic in speed and break the time-scale structure (S) by ~1.4e-3 N m
//     (docs/maths.md section 7); without them (S) holds to ~1e-10 N m, so the ground
//     truth stays a meaningful reference. They can be switched on in the YAML.
//   - Buoyancy (absent in MuJoCo 2.2.2): a force -rho V g at each fluid geom's
//     centre of volume (geom_xpos), V the geom's volume, applied in the global
//     passive-force callback `mjcb_passive`, so it acts in mj_step and mj_inverse.
//   - Added inertia (MuJoCo 2.2.2's fluid added mass is velocity-only):
//     APPROXIMATION: each link body gets an isotropic added mass
//     m_a = C_a rho V (C_a = `added_mass_coefficient`) at its centre of mass and
//     added rotational inertia m_a L^2 / 12 about its two transverse principal
//     axes (L the geom's longest extent; 0 about the long axis), the strip-theory
//     value for transverse motion of a slender prism. Real added mass is
//     anisotropic (nearly zero along the link axis) and has its own
//     Coriolis-like terms; here axial added mass is over-estimated and the
//     velocity terms are those of a rigid body of the increased inertia. The
//     added mass must not weigh: its weight m_a g is cancelled by an upward force
//     in the same callback. All of this is acceleration-linear and speed-squared,
//     so (S) still holds exactly.
//   - Joint viscous damping B (MuJoCo dof_damping), motor armature
//     rotor_inertia * gear_ratio^2 (dof_armature).
//   - Coulomb friction as a smooth passive torque -Fc tanh(qd / eps) (callback).
//     NOT MuJoCo's frictionloss: that is a soft constraint whose inverse dynamics
//     depend on the acceleration, which breaks (S) by ~0.7 N m. The smooth law
//     sticks (as a stiff viscous region |qd| < eps) and slips like a geared
//     joint, and its only deviation from (S) is Fc (tanh(a q1'/eps) -
//     tanh(q1'/eps)), confined to the instants where |q1'| is within a few eps
//     of zero (start and end of a rest-to-rest path). See ground_truth.hpp.
//   - Input: motor current [A] per joint; joint torque = current_to_torque_j *
//     current_j (current_to_torque = gear ratio x motor torque constant, a
//     MuJoCo motor actuator with that gear). Its value in the YAML is chosen so
//     that the paper's base motion (path (16), T1 = 1.8 s) peaks at ~0.7 A on
//     its busiest joint (measured by tests/plant/plant_test.cpp).
//   - Integrator RK4 at 1 ms (configurable).
//
// Thread safety: an UnderwaterArmPlant is not thread-safe (one thread per
// plant, including the const ground-truth queries, which use a scratch
// mjData). Different plants may be used from different threads: the global
// `mjcb_passive` callback finds each model's extras in a registry keyed by the
// mjModel pointer, guarded by a mutex (registration at construction, removal at
// destruction). The plant refuses to load if some other code has installed a
// different `mjcb_passive`.

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

struct mjModel_;
struct mjData_;

namespace undertow::config {
class Node;
}

namespace undertow::plant {

/// Per-joint drive and friction constants (joint side unless noted).
struct JointDrive {
  std::string name;                    ///< MJCF joint name
  double current_to_torque = 1.0;      ///< [N m / A] joint torque per motor current
  double gear_ratio = 50.0;            ///< motor turns per joint turn
  double rotor_inertia = 0.0;          ///< [kg m^2] motor side; armature = rotor_inertia * gear_ratio^2
  double viscous_damping = 0.0;        ///< B [N m s / rad]
  double coulomb_friction = 0.0;       ///< Fc [N m]
  double coulomb_smoothing = 0.01;     ///< eps [rad/s] of Fc tanh(qd / eps)
  double current_limit = 0.0;          ///< [A] informative (the gateway enforces limits); 0 = none
};

/// Everything read from the plant YAML (units in the names' comments).
struct PlantParameters {
  std::string mjcf_path;               ///< resolved absolute/relative path of the MJCF file
  double timestep = 0.001;             ///< [s]
  std::string integrator = "RK4";      ///< RK4 | Euler | implicit
  Eigen::Vector3d gravity{0.0, 0.0, -9.81};  ///< [m/s^2] world frame
  std::string base_body = "link1";     ///< body placed at base_position
  Eigen::Vector3d base_position{0.12, 0.0, 0.472};  ///< [m] world frame
  std::string tip_site = "tip";        ///< end-effector site
  double water_density = 1000.0;       ///< rho [kg/m^3]
  double water_viscosity = 0.0009;     ///< [Pa s]
  Eigen::Matrix<double, 5, 1> fluidcoef{0.5, 0.25, 1.5, 0.0, 0.0};  ///< blunt, slender, angular, Kutta, Magnus
  bool buoyancy = true;
  double added_mass_coefficient = 1.0; ///< C_a in m_a = C_a rho V (0 disables added inertia)
  std::vector<JointDrive> joints;      ///< one per actuated joint, in MJCF order

  /// Reads a plant YAML (schema: config/arm/paper_arm.yaml). Throws
  /// config::ConfigError naming file, key and expectation.
  static PlantParameters fromConfig(const config::Node& plant_node);
};

/// Joint state [rad, rad/s] and simulation time [s].
struct PlantState {
  Eigen::VectorXd q;
  Eigen::VectorXd qd;
  double time = 0.0;
};

/// Which physical terms an inverse-dynamics query includes (all by default).
struct InverseDynamicsTerms {
  bool fluid = true;          ///< MuJoCo ellipsoid drag (+ lift if configured)
  bool buoyancy = true;       ///< rho V g at the centres of volume
  bool added_inertia = true;  ///< body added mass/inertia (and its weight cancellation)
  bool coulomb = true;        ///< Fc tanh(qd / eps)
  bool joint_damping = true;  ///< B qd
  /// No water at all (fluid, buoyancy, added inertia off); joint friction kept.
  static InverseDynamicsTerms dry() { return {false, false, false, true, true}; }
};

class UnderwaterArmPlant {
 public:
  /// Loads `yaml_path` (top-level key `plant`, see config/arm/paper_arm.yaml)
  /// and the MJCF it names. Throws config::ConfigError for config problems and
  /// std::runtime_error naming the file for MJCF problems (compile errors,
  /// joint/actuator layout not one motor per hinge/slide joint in order, missing
  /// base body or tip site, geoms not aligned with their body's inertia frame).
  static UnderwaterArmPlant fromConfig(const std::string& yaml_path);
  explicit UnderwaterArmPlant(const PlantParameters& parameters);

  UnderwaterArmPlant(UnderwaterArmPlant&&) noexcept;
  UnderwaterArmPlant& operator=(UnderwaterArmPlant&&) noexcept;
  UnderwaterArmPlant(const UnderwaterArmPlant&) = delete;
  UnderwaterArmPlant& operator=(const UnderwaterArmPlant&) = delete;
  ~UnderwaterArmPlant();

  int joints() const;
  double timestep() const;  ///< [s]
  const PlantParameters& parameters() const;
  /// Joint torque per ampere [N m / A], one per joint.
  const Eigen::VectorXd& currentToTorque() const;

  /// Sets q, qd (sizes joints()), time 0, zero current. Throws
  /// std::invalid_argument on wrong sizes or non-finite values.
  void reset(const Eigen::VectorXd& q, const Eigen::VectorXd& qd);
  /// One integrator step with the motor currents [A] held. Does not allocate.
  /// Throws std::invalid_argument on a wrong size (no check for finiteness: the
  /// gateway validates its commands).
  void step(const Eigen::VectorXd& current_A);
  /// The state after the last reset/step (reference stays valid).
  const PlantState& state() const;
  /// End-effector (tip site) position [m, world] at the current state.
  Eigen::Vector3d tipPosition() const;
  /// Tip site position [m, world] at configuration q (MuJoCo kinematics).
  Eigen::Vector3d tipPositionAt(const Eigen::VectorXd& q) const;
  /// Tip site pose at configuration q (MuJoCo kinematics): translation = the
  /// site position [m, world], linear() = the site frame's axes in the world
  /// (MuJoCo site_xmat). Throws std::invalid_argument on a wrong size.
  Eigen::Isometry3d tipPoseAt(const Eigen::VectorXd& q) const;

  // ---- Ground truth, for validation only (tests, reports). Nothing in
  // learning, synthesis or planning may call these.

  /// Motor current [A] that produces joint acceleration qdd at (q, qd), by
  /// mj_inverse with fluid, buoyancy, added inertia and joint friction.
  Eigen::VectorXd inverseDynamicsCurrent(const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                                         const Eigen::VectorXd& qdd) const;
  /// Same with a chosen set of terms.
  Eigen::VectorXd inverseDynamicsCurrent(const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                                         const Eigen::VectorXd& qdd,
                                         const InverseDynamicsTerms& terms) const;
  /// Joint torque [N m] version of inverseDynamicsCurrent.
  Eigen::VectorXd inverseDynamicsTorque(const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                                        const Eigen::VectorXd& qdd,
                                        const InverseDynamicsTerms& terms = {}) const;
  /// Dry arm: InverseDynamicsTerms::dry().
  Eigen::VectorXd inverseDynamicsCurrentDry(const Eigen::VectorXd& q, const Eigen::VectorXd& qd,
                                            const Eigen::VectorXd& qdd) const;

  /// Values the MJCF gives (differing from MuJoCo's built-in default) that the
  /// plant YAML replaced with a different value, one readable line each, e.g.
  ///   "joint 'j1' damping: MJCF 0.5, plant YAML viscous_damping_Nm_s_per_rad 0.2".
  /// Covered: joint damping, armature, frictionloss and stiffness (set to 0),
  /// actuator gear, base body position, geom fluidcoef, timestep, integrator,
  /// gravity, density, viscosity. Empty when the files agree. Callers log them
  /// (gateway start-up, the experiment tool).
  const std::vector<std::string>& overrides() const;

  /// The stepping model/data (read-only access for tests and viewers).
  const mjModel_* model() const;
  const mjData_* data() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace undertow::plant
