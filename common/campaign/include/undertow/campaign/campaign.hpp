#pragma once
// The whole experiment of the paper's section IV on any TrialExecutor:
//
//   1. learn the basic motions by ILC (learning.hpp);
//   2. recover the dynamics signature f1..f4 from the learned patterns
//      (docs/maths.md section 3);
//   3. plan the minimum-time speed pattern under the current (and velocity)
//      limits (section 5), and synthesise its pattern u_opt (section 4);
//   3b. refinement rounds (refinement.hpp, optional): learn slowed copies of
//      the plan where the optimum runs, recover the signature again with local
//      weights, re-plan, until T settles;
//   4. execute the optimal motion with FF + FB and with FB only, and compare
//      the end-effector error (18).
//
// Model-based truth (T*, from a signature the caller computes from the plant's
// exact inverse dynamics) is optional and used for comparison only: nothing in
// steps 1-4 sees it.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "undertow/campaign/learning.hpp"
#include "undertow/campaign/refinement.hpp"
#include "undertow/campaign/service_status.hpp"
#include "undertow/kinematics/arm.hpp"
#include "undertow/math/dynamics_signature.hpp"
#include "undertow/campaign/truth_coulomb.hpp"
#include "undertow/math/inertia_term_smoothing.hpp"
#include "undertow/math/rest_model.hpp"
#include "undertow/planner/planner.hpp"

namespace undertow::config {
class Node;
}

namespace undertow::campaign {

/// Everything the campaign needs, from config/campaign/*.yaml (top-level key
/// `campaign`; see config/campaign/paper.yaml for every key with its unit).
struct CampaignSettings {
  std::string source_file;           ///< the YAML it came from ("" if built in code)
  /// `arm_name`: the arm the campaign runs on, the gateway's
  /// gateway_service.arm_name (gateway/arm_claim.hpp isArmName). Every DDS
  /// sample of the campaign carries it; services of another arm ignore them.
  std::string arm_name = "arm";
  /// Kinematics used for IK along the path and (18), any joint count 3..7
  /// (kinematics/arm.hpp). From `arm.model` (the arm's MJCF or URDF, with
  /// optional `tip`, `elbow_up`, `q_start` and `posture` [rad]); the paper arm's
  /// closed form when the model has its structure. Older files: typed as
  /// l1, l2, l3, base (the yaw-pitch-pitch arm).
  kinematics::Arm arm;
  std::string arm_model;             ///< resolved path of `arm.model` ("" if typed)
  std::string path_kind = "paper";   ///< "paper" (16), "polyline", "pose_line" or "joint_waypoints"
  double path_duration_s = 1.8;      ///< T1 [s]
  std::vector<Eigen::Vector3d> waypoints;  ///< polyline only [m]
  /// joint_waypoints only: the waypoints' joint angles [rad], one per joint of
  /// the arm, inside trial.q_min .. q_max (sampleJointWaypointPath,
  /// math/cartesian_path.hpp: no IK; the tip path is their forward kinematics).
  std::vector<Eigen::VectorXd> joint_waypoints;
  /// pose_line only: tip pose at the start and the end (kinematics::LinePosePath),
  /// from `from` / `to` = {position_m: [x, y, z], rpy_rad: [roll, pitch, yaw]}
  /// (R = Rz(yaw) Ry(pitch) Rx(roll), world frame). Needs an arm of >= 6 joints.
  Eigen::Isometry3d pose_from = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d pose_to = Eigen::Isometry3d::Identity();
  double base_dt_s = 0.0025;         ///< base grid step [s] (the paper's dt)
  std::vector<BasicMotion> motions = paperBasicMotions();
  TrialSettings trial;               ///< gains and limits of every trial
  LearningSettings learning;
  PlannerLimits planner_limits;      ///< u_min/u_max [A] (+ optional velocity limits)
  /// Reachability solver options (check grid, binding tolerance). Without
  /// bend passes unless planner.bend_passes asks (the campaign default is
  /// the plain first-order hold; the planner library's is one pass).
  PlannerOptions planner_options = [] {
    PlannerOptions o;
    o.bend_passes = 0;
    return o;
  }();
  std::string solver = "reachability";  ///< "reachability" or "grid"
  double max_condition = 1e6;        ///< refuse worse-conditioned signature designs
  /// `synthesis.rest_model` (math/rest_model.hpp): f2..f4 next to the base
  /// motion's rests from the path's kinematics; absent = the paper's recovery.
  std::optional<RestModelSettings> rest_model;
  /// `synthesis.viscous`: "per_sample" (the paper: f2 is an unknown at every
  /// sample) or "joint" (f2 = B q1' with one B per joint:
  /// recoverSignatureJointViscous, math/signature.hpp).
  bool joint_viscous = false;
  /// `synthesis.feedforward_delay_s` [s]: the arm acts on a current command
  /// this long after it is written (command delay + half a period of hold).
  /// The learned patterns are referred back by it before the recovery
  /// (delayedPattern, math/signature.hpp) and the executed optimum's
  /// feedforward is commanded this much early (optimumFeedforward). 0 = the
  /// paper (patterns taken as the arm's current). 0 .. 0.05 s; refused
  /// together with refinement rounds.
  double feedforward_delay_s = 0.0;
  /// `synthesis.f4_smoothing_s` [s]: half-width of the local cubic that
  /// smooths the learned f4 along the base time between rests
  /// (smoothInertiaTerm, math/inertia_term_smoothing.hpp). 0 = off (the
  /// paper); else at least three base grid steps.
  double f4_smoothing_s = 0.0;
  RefinementSettings refinement;     ///< `refinement:` (absent = rounds: 0, the paper's method)
  std::string gateway_config;        ///< gateway YAML for in-process runs (resolved path)
  /// campaign.seed: the simulated arm's noise seed for this campaign, given to
  /// the backend (HardwareBackend::setNoiseSeed) by whoever runs the trials
  /// (InProcessTrialExecutor::fromCampaign, the gateway service); absent =
  /// the gateway file's own (`gateway.mujoco.seed`). A real arm has no noise.
  std::optional<std::uint64_t> noise_seed;

  /// Reads the `campaign` node. Throws config::ConfigError (file, key, expectation).
  static CampaignSettings fromConfig(const config::Node& campaign_node);
  static CampaignSettings loadFile(const std::string& path);
};

/// The campaign's Cartesian path (16) or polyline, from `path` (nullptr for a
/// pose_line or joint_waypoints path).
std::unique_ptr<CartesianPath> makeCartesianPath(const CampaignSettings& settings);
/// The campaign's pose path (pose_line; nullptr for the position paths).
std::unique_ptr<kinematics::PosePath> makePosePath(const CampaignSettings& settings);
/// The base path: the Cartesian path sampled through IK on the base grid (a
/// joint_waypoints path: sampled in joint space, sampleJointWaypointPath).
JointPath makeBasePath(const CampaignSettings& settings);
/// The Cartesian path's points p(t_k) on the base grid, 3 x samples [m, world]
/// (what the plant's tip must follow: plant/tip_path_check.hpp); for a
/// joint_waypoints path the forward kinematics of the base motion.
Eigen::MatrixXd basePathPoints(const CampaignSettings& settings);
/// The pose path's orientations R(t_k) on the base grid [world frame], one per
/// sample (what the plant's tip frame must carry); empty for a position path.
std::vector<Eigen::Matrix3d> basePathOrientations(const CampaignSettings& settings);

/// The signature of the basic motions' patterns: recoverSignature (the
/// settings' max_condition; recoverSignatureJointViscous when joint_viscous), then smoothInertiaTerm when
/// f4_smoothing_s > 0, then withRestModel when `rest_model` is set.
/// The patterns are first delayed by feedforward_delay_s (delayedPattern).
/// The in-process campaign and the synthesis service both use it.
DynamicsSignature recoverCampaignSignature(const std::vector<LearnedPattern>& patterns, const JointPath& base,
                                           const CampaignSettings& settings);

/// The executed optimum (one of FF + FB, FB only).
struct ExecutionOutcome {
  std::string id;                   ///< "ff_fb" or "fb_only"
  gateway::TrialResult result;
  double rms_mm = 0.0;              ///< (18) [mm]
  Eigen::VectorXd ee_error_mm;      ///< |p_ref - p| per sample [mm]
  Eigen::VectorXd peak_applied_A;   ///< per joint, max |u| applied
};

/// Runs FF + FB (u_ff = the synthesised pattern, empty = FB only) along `scale`.
ExecutionOutcome executeMotion(TrialExecutor& executor, const JointPath& base, const kinematics::Arm& arm,
                               const TimeScale& scale, const Eigen::MatrixXd& u_ff_motion,
                               const TrialSettings& trial, const std::string& id);

struct CampaignReport {
  std::vector<LearningOutcome> learning;  ///< the basic motions
  DynamicsSignature signature;      ///< learned (model-free), after the accepted refinement rounds
  Plan plan;                        ///< on `signature`: the executed optimum
  Plan first_plan;                  ///< on the basic motions' signature (the paper's result)
  std::vector<RefinementRound> refinement;  ///< rounds run, accepted or rolled back
  bool refinement_converged = false;  ///< T changed by less than refinement.time_tolerance
  /// Ground truth along the executed plan: the plant's exact inverse-dynamics
  /// current along the optimum's reference in its own time at the control
  /// period [A], joints x samples (empty without a truth model).
  Eigen::MatrixXd u_true_motion;
  Eigen::MatrixXd u_true_first_motion;  ///< the same along first_plan
  Eigen::MatrixXd u_true_star_motion;   ///< the same along truth_plan (checks the planner's discretisation)
  /// The truth optimum's own current in its time at the control period [A]
  /// (from truth_plan; empty without a truth model), for the roughness figure.
  Eigen::MatrixXd u_star_motion;
  Eigen::MatrixXd u_opt_motion;     ///< u_opt in the optimum's own time at the control period [A]
  std::optional<Plan> truth_plan;   ///< the same planner on the model-based signature
  std::optional<DynamicsSignature> truth_signature;  ///< at truth_plan's own speed (applyTruth)
  int truth_plan_coulomb_replans = 0;  ///< re-plans of the Coulomb fixed point (applyTruth; the report.json key)
  std::vector<ExecutionOutcome> executions;  ///< ff_fb, fb_only
  JointPath base;
  double T_base_s = 0.0;
  double campaign_wall_s = 0.0;
  int trials = 0;
  bool ok = false;
  std::string failure;              ///< the first thing that stopped the campaign
  CampaignFailure failure_kind = CampaignFailure::None;  ///< its kind (Result: a stage's result failed)
  std::optional<CampaignStage> failed_stage;             ///< the stage it failed in (none when ok)
};

/// The model-based signature at the base motion's speed and its Coulomb term.
struct TruthSignature {
  DynamicsSignature at_base_speed;
  TruthCoulomb coulomb;
};

/// Model-based signature for comparison (e.g. plant::groundTruthSignature).
using TruthSignatureFn = std::function<TruthSignature(const JointPath& base)>;
/// Model-based current [A] along a reference in its own time (joints x
/// samples; e.g. the plant's inverse dynamics at (q, qd, qdd) of each sample).
using TruthCurrentFn = std::function<Eigen::MatrixXd(const MotionReference& reference)>;

/// The truth a simulated campaign is checked against (comparison only).
struct TruthModel {
  TruthSignatureFn signature;
  TruthCurrentFn current;
};

/// Steps 1-4 in this process on `executor`.
CampaignReport runCampaign(TrialExecutor& executor, const CampaignSettings& settings,
                           const ProgressFn& progress = {}, const TruthModel& truth = {});

/// Comparison only, with truth.current: round.copy_true_error_A (each learned
/// copy's pattern against the truth model's current along it, max |error|)
/// and, for an accepted round, round.true_peak_ratio (the truth model's
/// current along report.plan, the round's re-plan, over the plan limit per
/// joint). Returns whether true_peak_ratio was set.
bool applyRoundTruth(RefinementRound& round, const CampaignReport& report, const CampaignSettings& settings,
                     const TruthModel& truth);

/// `at`'s f1 with its Coulomb term moved from the base speed to a_k = 1/lambda_k:
///     f1 + Fc (tanh(a_k q1'/eps) - tanh(q1'/eps))    (lambda_k = 0: sgn q1').
DynamicsSignature truthSignatureAtSpeed(const DynamicsSignature& at_base_speed, const TruthCoulomb& coulomb,
                                        const JointPath& base, const Eigen::VectorXd& lambda);

/// Fills truth_signature, truth_plan, u_true_motion and u_star_motion of a
/// report whose plan is set (no-op parts for empty functions). truth_plan
/// (T*) is the planner's optimum on the truth signature with its Coulomb term
/// at that plan's own speed (truthSignatureAtSpeed, iterated from the base
/// speed until T changes by less than 1e-9 relative, at most 30 re-plans:
/// report.truth_plan_coulomb_replans): without it a fast plan leaving a rest finds
/// the friction of the slow base motion there, Fc tanh(q1'/eps) ~ 0, and the
/// plant's current along the T* plan was 1.07 x the limit on an arm whose
/// Coulomb friction is 11 % of it.
void applyTruth(CampaignReport& report, const CampaignSettings& settings, const TruthModel& truth);

/// Plans with the configured solver and limits (velocity limits use base.qd).
Plan planWith(const CampaignSettings& settings, const DynamicsSignature& signature, const JointPath& base);
/// The same with a per-sample speed cap (PlannerLimits::lambda_min_samples).
Plan planWith(const CampaignSettings& settings, const DynamicsSignature& signature, const JointPath& base,
              const Eigen::VectorXd& lambda_min_samples);

/// The optimum's time scale from a plan: x = 1/lambda^2 at the plan's samples,
/// linear in base time between them (TimeScale::fromSquaredSpeedSamples), the
/// planner's own model of every interval, so the executed motion is the one
/// whose current the planner checked.
TimeScale planTimeScale(const Plan& plan);

/// The feedforward of the optimum in its own time at `period`: the plan's
/// validated samples of u_opt, linearly interpolated at s = m * period (a
/// convex combination of samples inside the limits cannot leave them; a cubic
/// overshoots a bang-bang switch by ~1/8 of the jump). Every caller (in
/// process or the supervisor service) uses this, so results agree.
/// `lead_s` >= 0 (CampaignSettings::feedforward_delay_s): sample m holds the
/// plan's current at s = m * period + lead_s (the last sample past the end),
/// so that the arm, acting lead_s after the command, gets it at s.
/// Between two samples the weight is linear in base time t (the default), or
/// with `in_motion_time` linear in the motion's own time between the samples'
/// instants r(t_k): then the executed current changes exactly as fast as the
/// plan's samples, |u_{k+1} - u_k| / (r(t_{k+1}) - r(t_k)), everywhere, so a
/// plan meeting a current-rate limit R on its samples (PlannerOptions::
/// current_rate_max) meets it at every control period too. In base time the
/// rate inside interval k reaches |u_{k+1} - u_k| / dt * max sqrt(x), which
/// next to a rest end (x varying by orders of magnitude within an interval)
/// exceeds R: 1.33 / 1.40 x R at the 1 ms period for R = 100 / 60 A/s on the
/// analytic arm's paper path at a 5 ms grid (campaign_test); the paper
/// campaign at 2.5 ms stays within R either way (0.96-0.98 x R, R = 300 / 100).
Eigen::MatrixXd optimumFeedforward(const Plan& plan, double period, double lead_s = 0.0, bool in_motion_time = false);
/// The campaign's: period, CampaignSettings::feedforward_delay_s, and in the
/// motion's time exactly when planner.current_rate_max_A_s is set (so every
/// campaign without it is executed as before, bit for bit). Every caller (in
/// process, the supervisor service) uses this.
Eigen::MatrixXd optimumFeedforward(const Plan& plan, const CampaignSettings& settings);

}  // namespace undertow::campaign
