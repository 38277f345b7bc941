#include "undertow/campaign/campaign.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "undertow/config/node.hpp"
#include "undertow/gateway/arm_claim.hpp"
#include "undertow/kinematics/model_file.hpp"
#include "undertow/math/resampling.hpp"
#include "undertow/math/signature.hpp"
#include "undertow/planner/current_limit_table.hpp"

namespace undertow::campaign {
namespace {

Eigen::VectorXd toVector(const std::vector<double>& v) {
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

TimeScale scaleFromConfig(const config::Node& m) {
  const std::string kind = m.getEnum("scale", {"uniform", "polynomial"});
  try {
    if (kind == "uniform") return TimeScale::uniform(m.getPositive("k"));
    return TimeScale::polynomial(m.getVector("coeffs"));
  } catch (const std::invalid_argument& e) {
    m.fail("scale", std::string("a valid time scale (") + e.what() + ")");
  }
}

double seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

}  // namespace

CampaignSettings CampaignSettings::fromConfig(const config::Node& c) {
  c.rejectUnknownKeys(
      {"gateway_config", "seed", "arm_name", "arm", "path", "base_dt_s", "motions", "trial", "learning", "synthesis",
       "planner", "refinement"});
  CampaignSettings s;
  s.source_file = c.file();
  s.arm_name = c.get<std::string>("arm_name", s.arm_name);
  if (!gateway::isArmName(s.arm_name)) c.fail("arm_name", gateway::kArmNameExpectation);
  if (c.has("gateway_config")) s.gateway_config = c.resolvePath(c.get<std::string>("gateway_config"));
  if (c.has("seed")) {
    const long seed = c.get<long>("seed");
    if (seed < 0) c.fail("seed", "a non-negative integer (the simulated arm's noise seed)");
    s.noise_seed = static_cast<std::uint64_t>(seed);
  }

  const config::Node arm = c.child("arm");
  if (arm.has("model")) {
    arm.rejectUnknownKeys({"model", "tip", "elbow_up", "q_start", "posture"});
    s.arm_model = arm.resolvePath(arm.get<std::string>("model"));
    kinematics::SerialChain chain = [&] {
      try {
        return kinematics::loadArmChain(s.arm_model, arm.get<std::string>("tip", "tip"));
      } catch (const std::exception& e) {  // ModelFileError
        arm.fail("model", std::string("the arm's MJCF or URDF with 3 to 7 revolute joints (") + e.what() + ")");
      }
    }();
    const auto n_arm = static_cast<std::size_t>(chain.joints());
    kinematics::IkOptions ik;
    if (arm.has("posture")) ik.posture = toVector(arm.getVector("posture", n_arm));
    const Eigen::VectorXd q_start = arm.has("q_start") ? toVector(arm.getVector("q_start", n_arm)) : Eigen::VectorXd();
    if (!q_start.allFinite() || !ik.posture.allFinite()) arm.fail("q_start", "finite joint angles [rad]");
    s.arm = kinematics::Arm(std::move(chain), arm.get<bool>("elbow_up", true), ik, q_start);
  } else {
    arm.rejectUnknownKeys({"l1", "l2", "l3", "base", "elbow_up"});
    ArmGeometry g;
    g.l1 = arm.getPositive("l1");
    g.l2 = arm.getPositive("l2");
    g.l3 = arm.getPositive("l3");
    const auto base = arm.getVector("base", 3);
    g.base = Eigen::Vector3d(base[0], base[1], base[2]);
    g.elbow_up = arm.get<bool>("elbow_up", true);
    s.arm = kinematics::Arm(g);
  }

  const config::Node path = c.child("path");
  path.rejectUnknownKeys({"kind", "duration_s", "waypoints", "from", "to"});
  s.path_kind = path.getEnum("kind", {"paper", "polyline", "pose_line", "joint_waypoints"});
  s.path_duration_s = path.getPositive("duration_s");
  if (s.path_kind == "polyline") {
    const config::Node wp = path.child("waypoints");
    if (!wp.isSequence() || wp.size() < 2) path.fail("waypoints", "a sequence of at least 2 [x, y, z] points");
    for (std::size_t i = 0; i < wp.size(); ++i) {
      const config::Node p = wp.at(i);
      if (!p.isSequence() || p.size() != 3) path.fail("waypoints", "[x, y, z] points of 3 numbers each");
      s.waypoints.emplace_back(p.at(0).as<double>(), p.at(1).as<double>(), p.at(2).as<double>());
    }
  }
  if (s.path_kind == "joint_waypoints") {
    const config::Node wp = path.child("waypoints");
    const std::size_t n = static_cast<std::size_t>(s.arm.joints());
    if (!wp.isSequence() || wp.size() < 2) {
      path.fail("waypoints", "a sequence of at least 2 joint vectors of " + std::to_string(n) + " angles [rad]");
    }
    for (std::size_t i = 0; i < wp.size(); ++i) {
      const config::Node q = wp.at(i);
      if (!q.isSequence() || q.size() != n) {
        path.fail("waypoints", "joint vectors of " + std::to_string(n) + " angles [rad] each (the arm's joints)");
      }
      Eigen::VectorXd v(static_cast<Eigen::Index>(n));
      for (std::size_t j = 0; j < n; ++j) v[static_cast<Eigen::Index>(j)] = q.at(j).as<double>();
      if (!v.allFinite()) path.fail("waypoints", "finite joint angles [rad]");
      if (i > 0 && !((v - s.joint_waypoints.back()).cwiseAbs().maxCoeff() > 1e-12)) {
        path.fail("waypoints", "consecutive waypoints that move at least one joint (waypoint " + std::to_string(i) +
                                   " repeats the one before)");
      }
      s.joint_waypoints.push_back(v);
    }
  }
  if (s.path_kind == "pose_line") {
    if (s.arm.joints() < 6) path.fail("kind", "a position path (paper, polyline) for an arm of fewer than 6 joints");
    for (const char* key : {"from", "to"}) {
      const config::Node end = path.child(key);
      end.rejectUnknownKeys({"position_m", "rpy_rad"});
      const auto p = end.getVector("position_m", 3);
      const auto rpy = end.getVector("rpy_rad", 3);
      Eigen::Isometry3d& pose = key[0] == 'f' ? s.pose_from : s.pose_to;
      pose = Eigen::Isometry3d::Identity();
      pose.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
      pose.linear() = (Eigen::AngleAxisd(rpy[2], Eigen::Vector3d::UnitZ()) *
                       Eigen::AngleAxisd(rpy[1], Eigen::Vector3d::UnitY()) *
                       Eigen::AngleAxisd(rpy[0], Eigen::Vector3d::UnitX())).toRotationMatrix();
    }
  }
  s.base_dt_s = c.getPositive("base_dt_s");

  const config::Node motions = c.child("motions");
  if (!motions.isSequence() || motions.size() < 4) {
    c.fail("motions", "a sequence of at least 4 basic motions (the signature has 4 unknowns per sample)");
  }
  s.motions.clear();
  for (std::size_t i = 0; i < motions.size(); ++i) {
    const config::Node m = motions.at(i);
    m.rejectUnknownKeys({"id", "scale", "k", "coeffs"});
    const std::string id = m.get<std::string>("id");
    if (const std::string why = motionIdProblem(id); !why.empty()) m.fail("id", why);
    for (const BasicMotion& other : s.motions) {
      if (other.id == id) m.fail("id", "a motion id unique in the campaign ('" + id + "' is given twice)");
    }
    s.motions.push_back({id, scaleFromConfig(m)});
  }

  const config::Node trial = c.child("trial");
  trial.rejectUnknownKeys({"period_s", "kp", "kd", "current_limit_A", "q_min", "q_max", "qd_max", "saturation"});
  s.trial.period_s = trial.getPositive("period_s");
  const std::size_t n = static_cast<std::size_t>(s.arm.joints());
  const auto kp = trial.getVector("kp", n);  // one per joint of the arm model
  s.trial.kp = toVector(kp);
  s.trial.kd = toVector(trial.getVector("kd", n));
  s.trial.u_max = toVector(trial.getVector("current_limit_A", n));
  s.trial.u_min = -s.trial.u_max;
  s.trial.q_min = toVector(trial.getVector("q_min", n));
  s.trial.q_max = toVector(trial.getVector("q_max", n));
  s.trial.qd_max = toVector(trial.getVector("qd_max", n));
  s.trial.policy = trial.getEnum("saturation", {"clamp", "abort"}) == "clamp" ? gateway::SaturationPolicy::Clamp
                                                                             : gateway::SaturationPolicy::Abort;
  for (std::size_t j = 0; j < n; ++j) {
    if (s.trial.u_max(static_cast<Eigen::Index>(j)) <= 0) trial.fail("current_limit_A", "positive limits [A]");
  }
  for (std::size_t i = 0; i < s.joint_waypoints.size(); ++i) {
    const Eigen::VectorXd& q = s.joint_waypoints[i];
    for (Eigen::Index j = 0; j < q.size(); ++j) {
      if (!(q[j] > s.trial.q_min[j] && q[j] < s.trial.q_max[j])) {
        c.child("path").fail("waypoints", "joint angles inside trial.q_min .. q_max (waypoint " + std::to_string(i) +
                                              ", joint " + std::to_string(j + 1) + ": " + std::to_string(q[j]) + " rad)");
      }
    }
  }

  const config::Node learning = c.child("learning");
  learning.rejectUnknownKeys({"iterations", "tolerance_mm", "max_retries", "dwell_s", "average_last", "ilc"});
  s.learning.average_last = learning.get<int>("average_last", 1);
  if (s.learning.average_last < 1 || s.learning.average_last > s.learning.iterations) {
    learning.fail("average_last", "an integer in 1 .. iterations");
  }
  s.learning.dwell_s = learning.get<double>("dwell_s", 0.0);
  if (s.learning.dwell_s < 0) learning.fail("dwell_s", "a duration >= 0 [s]");
  s.learning.iterations = learning.get<int>("iterations");
  if (s.learning.iterations < 1) learning.fail("iterations", "an integer >= 1");
  s.learning.tolerance_mm = learning.get<double>("tolerance_mm", 0.0);
  s.learning.max_retries = learning.get<int>("max_retries", 2);
  const config::Node ilc = learning.child("ilc");
  ilc.rejectUnknownKeys({"phi", "gamma", "shift_samples", "q_cutoff_hz", "q_order", "q_segments"});
  s.learning.gains.phi = toVector(ilc.getVector("phi", n));
  s.learning.gains.gamma = toVector(ilc.getVector("gamma", n));
  s.learning.gains.shift = ilc.get<int>("shift_samples", 0);
  if (s.learning.gains.shift < 0) ilc.fail("shift_samples", "an integer >= 0");
  s.learning.gains.q_cutoff_hz = ilc.get<double>("q_cutoff_hz", 0.0);
  s.learning.gains.q_order = ilc.get<int>("q_order", 2);
  if (s.learning.gains.q_order != 1 && s.learning.gains.q_order != 2) ilc.fail("q_order", "1 or 2");
  s.learning.q_segments_at_rest = ilc.has("q_segments") && ilc.getEnum("q_segments", {"none", "rest"}) == "rest";
  if (s.learning.q_segments_at_rest && !(s.learning.dwell_s > 0.0)) {
    ilc.fail("q_segments", "rest needs learning.dwell_s > 0 (the segments are the rests and the motion)");
  }

  const config::Node planner = c.child("planner");
  planner.rejectUnknownKeys({"current_limit_A", "current_min_A", "solver", "joint_velocity_max",
                             "max_condition", "fine_grid_tightening", "x_start", "x_end", "lambda_min",
                             "current_limit_path_csv", "subdivision", "current_rate_max_A_s", "bend_passes"});
  // fine_grid_tightening: accepted for old files, unnecessary (planner.hpp).
  if (planner.get<int>("fine_grid_tightening", 0) < 0) planner.fail("fine_grid_tightening", "an integer >= 0");
  s.planner_limits.u_max = toVector(planner.getVector("current_limit_A", n));
  for (Eigen::Index j = 0; j < s.planner_limits.u_max.size(); ++j) {
    if (!(s.planner_limits.u_max(j) > 0)) planner.fail("current_limit_A", "limits > 0 [A], one per joint");
  }
  s.planner_limits.u_min = planner.has("current_min_A") ? toVector(planner.getVector("current_min_A", n))
                                                        : Eigen::VectorXd(-s.planner_limits.u_max);
  for (Eigen::Index j = 0; j < s.planner_limits.u_max.size(); ++j) {
    if (!(s.planner_limits.u_min(j) < s.planner_limits.u_max(j))) {
      planner.fail("current_min_A", "lower limits [A] below current_limit_A, joint by joint");
    }
  }
  for (const char* key : {"x_start", "x_end"}) {  // [min, max] of x = 1/lambda^2 (planner.hpp)
    if (!planner.has(key)) continue;
    const std::vector<double> b = planner.getVector(key, 2);
    if (!(b[0] >= 0 && b[1] >= b[0] && b[1] > 0)) planner.fail(key, "[min, max] with 0 <= min <= max, max > 0");
    (key[2] == 's' ? s.planner_limits.x_start_min : s.planner_limits.x_end_min) = b[0];
    (key[2] == 's' ? s.planner_limits.x_start_max : s.planner_limits.x_end_max) = b[1];
  }
  s.solver = planner.getEnum("solver", {"reachability", "grid"});
  // Knots of x per base interval (PlannerOptions::subdivision, planner.hpp).
  s.planner_options.subdivision = planner.get<int>("subdivision", 1);
  if (s.planner_options.subdivision < 1 || s.planner_options.subdivision > 64) {
    planner.fail("subdivision", "an integer 1..64 (knots of x per base interval; 1 = the base grid)");
  }
  // Bend passes (PlannerOptions::bend_passes, planner.hpp): 0 (the plain
  // first-order hold) unless asked for. The bends cross DDS (idl::Plan.x_bend,
  // TimeScale.squared_speed_bend) and the journal (records.hpp), so the
  // planner service and the in-process pipeline plan the same.
  s.planner_options.bend_passes = planner.get<int>("bend_passes", 0);
  if (s.planner_options.bend_passes < 0 || s.planner_options.bend_passes > 4) {
    planner.fail("bend_passes", "an integer 0..4 (bend passes; 0 = the plain first-order hold)");
  }
  if (s.planner_options.bend_passes > 0 && s.solver != "reachability") {
    planner.fail("bend_passes", "solver: reachability (the grid search has no bend passes), or 0");
  }
  // Optional |du/dt| <= R [A/s] (PlannerOptions::current_rate_max, planner.hpp); absent = none.
  if (planner.has("current_rate_max_A_s")) {
    const double rate = planner.get<double>("current_rate_max_A_s");
    if (!(rate > 0.0) || !std::isfinite(rate)) {
      planner.fail("current_rate_max_A_s", "a current-rate limit > 0 [A/s] (omit the key for none)");
    }
    if (s.solver != "reachability") planner.fail("current_rate_max_A_s", "solver: reachability (the grid search has no rate limit)");
    s.planner_options.current_rate_max = rate;
    if (s.planner_options.bend_passes > 0) {
      planner.fail("bend_passes", "0 with current_rate_max_A_s (the rate limit's rounds plan without bends, planner.hpp)");
    }
  }
  if (planner.has("joint_velocity_max")) {
    s.planner_limits.joint_velocity_max = toVector(planner.getVector("joint_velocity_max", n));
  }
  s.max_condition = planner.get<double>("max_condition", 1e6);
  s.planner_limits.lambda_min = planner.get<double>("lambda_min", 0.0);
  if (!(s.planner_limits.lambda_min >= 0.0 && s.planner_limits.lambda_min < 1.0)) {
    planner.fail("lambda_min", "a speed cap 0 <= lambda_min < 1 (0 = none)");
  }
  if (planner.has("current_limit_path_csv")) {  // per-sample limits (planner/current_limit_table.hpp)
    const std::string file = planner.resolvePath(planner.get<std::string>("current_limit_path_csv"));
    PlannerLimits& l = s.planner_limits;
    try {
      sampleCurrentLimits(readCurrentLimitTable(file, static_cast<int>(n)), paperGrid(s.base_dt_s, s.path_duration_s),
                          l.u_min_path, l.u_max_path);
    } catch (const std::exception& e) {
      planner.fail("current_limit_path_csv", std::string("a current limit table covering the path (") + e.what() + ")");
    }
    for (int k = 0; k < l.u_max_path.cols(); ++k) {
      for (int j = 0; j < l.u_max_path.rows(); ++j) {
        if (!(detail::uMinAt(l, j, k) < detail::uMaxAt(l, j, k))) {
          planner.fail("current_limit_path_csv", "limits with u_min < u_max together with current_limit_A / "
                                                 "current_min_A; joint " + std::to_string(j) + " at t = " +
                                                 std::to_string(k * s.base_dt_s) + " s has none");
        }
      }
    }
  }
  if (c.has("synthesis")) {
    const config::Node synthesis = c.child("synthesis");
    synthesis.rejectUnknownKeys({"rest_model", "viscous", "feedforward_delay_s", "f4_smoothing_s"});
    s.f4_smoothing_s = synthesis.get<double>("f4_smoothing_s", 0.0);
    if (!(s.f4_smoothing_s == 0.0 || (s.f4_smoothing_s >= 3.0 * s.base_dt_s && std::isfinite(s.f4_smoothing_s)))) {
      synthesis.fail("f4_smoothing_s", "0 (off) or a half-width of at least three base grid steps (" +
                                           std::to_string(3.0 * s.base_dt_s) + " s)");
    }
    s.feedforward_delay_s = synthesis.get<double>("feedforward_delay_s", 0.0);
    if (!(s.feedforward_delay_s >= 0.0 && s.feedforward_delay_s <= 0.05)) {
      synthesis.fail("feedforward_delay_s", "a delay in [0, 0.05] s");
    }
    const std::string viscous = synthesis.get<std::string>("viscous", "per_sample");
    if (viscous != "per_sample" && viscous != "joint") synthesis.fail("viscous", "per_sample or joint");
    s.joint_viscous = viscous == "joint";
    if (synthesis.has("rest_model")) {
      const config::Node rm = synthesis.child("rest_model");
      rm.rejectUnknownKeys({"model_fraction", "fit_fraction", "approach_model_fraction", "approach_fit_fraction",
                            "rank_tolerance", "friction_onset"});
      const std::string onset = rm.get<std::string>("friction_onset", "learned");
      if (onset != "learned" && onset != "immediate") rm.fail("friction_onset", "learned or immediate");
      RestModelSettings r;
      r.model_fraction = rm.get<double>("model_fraction", r.model_fraction);
      r.fit_fraction = rm.get<double>("fit_fraction", r.fit_fraction);
      r.approach_model_fraction = rm.get<double>("approach_model_fraction", r.model_fraction);
      r.approach_fit_fraction = rm.get<double>("approach_fit_fraction", r.fit_fraction);
      if (!(r.approach_model_fraction > 0.0 && r.approach_model_fraction < 1.0)) {
        rm.fail("approach_model_fraction", "a fraction in (0, 1)");
      }
      if (!(r.approach_fit_fraction > 0.0 && r.approach_model_fraction + r.approach_fit_fraction <= 1.0)) {
        rm.fail("approach_fit_fraction", "a fraction > 0 with approach_model_fraction + approach_fit_fraction <= 1");
      }
      r.rank_tolerance = rm.get<double>("rank_tolerance", r.rank_tolerance);
      if (!(r.rank_tolerance >= 0.0 && r.rank_tolerance < 0.5)) rm.fail("rank_tolerance", "a fraction in [0, 0.5)");
      if (!(r.model_fraction > 0.0 && r.model_fraction < 1.0)) rm.fail("model_fraction", "a fraction in (0, 1)");
      if (!(r.fit_fraction > 0.0 && r.model_fraction + r.fit_fraction <= 1.0)) {
        rm.fail("fit_fraction", "a fraction > 0 with model_fraction + fit_fraction <= 1");
      }
      r.friction_onset_immediate = onset == "immediate";
      s.rest_model = r;
    }
  }
  if (c.has("refinement")) {
    s.refinement = RefinementSettings::fromConfig(c.child("refinement"));
    if (s.refinement.rounds() > 0 && s.learning.dwell_s <= 0.0) {
      c.child("refinement").fail("slowdowns", "learning.dwell_s > 0 (copies start from a non-zero current at rest)");
    }
    if (s.refinement.rounds() > 0 && s.feedforward_delay_s > 0.0) {
      c.child("synthesis").fail("feedforward_delay_s", "0 with refinement rounds (the copies' patterns are not "
                                                       "delayed: not built)");
    }
  }
  return s;
}

CampaignSettings CampaignSettings::loadFile(const std::string& path) {
  return fromConfig(config::Node::loadFile(path).child("campaign"));
}

std::unique_ptr<CartesianPath> makeCartesianPath(const CampaignSettings& s) {
  if (s.path_kind == "pose_line" || s.path_kind == "joint_waypoints") return nullptr;
  if (s.path_kind == "polyline") return std::make_unique<PolylinePath>(s.waypoints, s.path_duration_s);
  return std::make_unique<PaperPath>(s.path_duration_s);
}

std::unique_ptr<kinematics::PosePath> makePosePath(const CampaignSettings& s) {
  if (s.path_kind != "pose_line") return nullptr;
  return std::make_unique<kinematics::LinePosePath>(s.pose_from, s.pose_to, s.path_duration_s);
}

JointPath makeBasePath(const CampaignSettings& s) {
  const BaseGrid grid = paperGrid(s.base_dt_s, s.path_duration_s);
  if (s.path_kind == "joint_waypoints") return sampleJointWaypointPath(s.joint_waypoints, s.path_duration_s, grid);
  if (const auto pose = makePosePath(s)) return s.arm.sample(*pose, grid);
  return s.arm.sample(*makeCartesianPath(s), grid);
}

Eigen::MatrixXd basePathPoints(const CampaignSettings& s) {
  const BaseGrid grid = paperGrid(s.base_dt_s, s.path_duration_s);
  const auto path = makeCartesianPath(s);
  const auto pose = makePosePath(s);
  Eigen::MatrixXd p(3, grid.samples);
  if (!path && !pose) {  // joint_waypoints: the tip path is the base motion's forward kinematics
    const JointPath base = makeBasePath(s);
    for (int k = 0; k < grid.samples; ++k) p.col(k) = s.arm.tipPosition(base.q.col(k));
    return p;
  }
  for (int k = 0; k < grid.samples; ++k) {
    const double t = std::min(grid.time(k), s.path_duration_s);
    p.col(k) = path ? path->position(t) : pose->pose(t).translation();
  }
  return p;
}

std::vector<Eigen::Matrix3d> basePathOrientations(const CampaignSettings& s) {
  const auto pose = makePosePath(s);
  if (!pose) return {};
  const BaseGrid grid = paperGrid(s.base_dt_s, s.path_duration_s);
  std::vector<Eigen::Matrix3d> r;
  r.reserve(static_cast<std::size_t>(grid.samples));
  for (int k = 0; k < grid.samples; ++k) r.push_back(pose->pose(std::min(grid.time(k), s.path_duration_s)).linear());
  return r;
}

Plan planWith(const CampaignSettings& settings, const DynamicsSignature& signature, const JointPath& base) {
  return planWith(settings, signature, base, Eigen::VectorXd());
}

Plan planWith(const CampaignSettings& settings, const DynamicsSignature& signature, const JointPath& base,
              const Eigen::VectorXd& lambda_min_samples) {
  PlannerLimits limits = settings.planner_limits;
  limits.lambda_min_samples = lambda_min_samples;
  if (limits.joint_velocity_max) limits.base_joint_velocity = base.qd;
  return settings.solver == "grid" ? planGridReference(signature, limits)
                                   : planTimeOptimal(signature, limits, settings.planner_options);
}

DynamicsSignature recoverCampaignSignature(const std::vector<LearnedPattern>& patterns, const JointPath& base,
                                           const CampaignSettings& settings) {
  std::vector<LearnedPattern> delayed;
  if (settings.feedforward_delay_s > 0.0) {
    delayed.reserve(patterns.size());
    for (const LearnedPattern& p : patterns) delayed.push_back(delayedPattern(p, settings.feedforward_delay_s));
  }
  const std::vector<LearnedPattern>& at_arm = delayed.empty() ? patterns : delayed;
  DynamicsSignature s = settings.joint_viscous
                            ? recoverSignatureJointViscous(at_arm, base, settings.max_condition)
                            : recoverSignature(at_arm, base.grid, settings.max_condition);
  if (settings.f4_smoothing_s > 0.0) s = smoothInertiaTerm(s, base, settings.f4_smoothing_s);
  if (settings.rest_model) s = withRestModel(s, base, *settings.rest_model);
  return s;
}

Eigen::MatrixXd optimumFeedforward(const Plan& plan, double period, double lead_s, bool in_motion_time) {
  const TimeScale scale = planTimeScale(plan);
  const BaseGrid& grid = plan.grid;
  const int m_count = motionSampleCount(scale, grid.duration(), period);
  const double motion_end = period * (m_count - 1);
  Eigen::VectorXd r_nodes;  // in_motion_time: the samples' instants r(t_k) in the motion's time
  if (in_motion_time) {
    r_nodes.resize(grid.samples);
    for (int k = 0; k < grid.samples; ++k) r_nodes(k) = scale.r(std::min(grid.time(k), grid.duration()));
  }
  Eigen::MatrixXd out(plan.u.rows(), m_count);
  for (int m = 0; m < m_count; ++m) {
    const double s = std::min(period * m + lead_s, motion_end);
    const double t = std::min(scale.baseTime(s), grid.duration());
    const double x = t / grid.dt;
    const int k = std::min(static_cast<int>(x), grid.samples - 2);
    const double w = in_motion_time ? std::clamp((s - r_nodes(k)) / (r_nodes(k + 1) - r_nodes(k)), 0.0, 1.0)
                                    : std::clamp(x - k, 0.0, 1.0);
    out.col(m) = (1.0 - w) * plan.u.col(k) + w * plan.u.col(k + 1);
  }
  return out;
}

Eigen::MatrixXd optimumFeedforward(const Plan& plan, const CampaignSettings& settings) {
  return optimumFeedforward(plan, settings.trial.period_s, settings.feedforward_delay_s,
                            std::isfinite(settings.planner_options.current_rate_max));
}

TimeScale planTimeScale(const Plan& plan) {
  return TimeScale::fromSquaredSpeedSamples(plan.grid, plan.lambda.array().square().inverse().matrix(), plan.bend);
}

ExecutionOutcome executeMotion(TrialExecutor& executor, const JointPath& base, const kinematics::Arm& arm,
                               const TimeScale& scale, const Eigen::MatrixXd& u_ff_motion, const TrialSettings& trial,
                               const std::string& id) {
  const MotionReference ref = referenceInMotionTime(base, scale, trial.period_s);
  ExecutionOutcome out;
  out.id = id;
  out.result = executor.execute(makeTrialRequest(ref, u_ff_motion, trial));
  const int done = out.result.samples_completed;
  out.ee_error_mm = Eigen::VectorXd::Zero(ref.samples());
  for (int k = 0; k < done; ++k) {
    out.ee_error_mm(k) = 1e3 * (arm.tipPosition(ref.q.col(k)) - arm.tipPosition(out.result.q.col(k))).norm();
  }
  if (done >= 2) {
    out.rms_mm = kinematics::endEffectorRmsErrorMm(arm, ref.q.leftCols(done), out.result.q.leftCols(done), ref.period);
    out.peak_applied_A = out.result.u.leftCols(done).cwiseAbs().rowwise().maxCoeff();
  }
  return out;
}

namespace {

/// Learns the copies of one round and re-plans (the decisions are
/// refinement.hpp's); fills `round`. Appends the copies' patterns to
/// `patterns` and replaces the report's signature and plan only when the
/// round is accepted.
void refinementRound(TrialExecutor& executor, const CampaignSettings& settings, const kinematics::Arm& arm,
                     const ProgressFn& progress, std::vector<LearnedPattern>& patterns, CampaignReport& report,
                     RefinementRound& round) {
  const RefinementSettings& rs = settings.refinement;
  const std::vector<RefinementCopy> copies =
      beginRefinementRound(round, report.plan, report.signature, rs, settings.trial);
  if (copies.empty()) return;
  const LearningSettings copy_learning = copyLearningSettings(settings.learning, rs);
  std::vector<LearnedPattern> learned;
  for (const RefinementCopy& copy : copies) {
    MotionLearner learner(report.base, arm, copy.motion, settings.trial, copy_learning, copy.u0, copy.u0_rest);
    while (!learner.done()) {
      const gateway::TrialResult result = executor.execute(learner.nextRequest());
      const bool ok = learner.absorb(result);
      if (progress) {
        progress(Progress{"refine", copy.motion.id, learner.iteration(), ok ? learner.outcome().rms_mm.back() : 0.0,
                          ok ? "" : std::string(gateway::toString(result.status)) + ": " + result.reason});
      }
    }
    if (!absorbRefinementCopy(round, learner.outcome(), rs)) return;
    learned.push_back(learner.outcome().pattern);
  }
  DynamicsSignature sig;
  try {
    sig = refinedSignature(report.signature, learned, round.slowdowns, rs);
  } catch (const std::exception& e) {
    failRefinementRound(round, e.what());
    return;
  }
  Plan plan = planWith(settings, sig, report.base, refinementLambdaMin(report.plan, rs));
  if (!finishRefinementRound(round, plan)) return;
  patterns.insert(patterns.end(), learned.begin(), learned.end());
  report.signature = std::move(sig);
  report.plan = std::move(plan);
}

}  // namespace

bool applyRoundTruth(RefinementRound& round, const CampaignReport& report, const CampaignSettings& settings,
                     const TruthModel& truth) {
  if (!truth.current) return false;
  for (const LearningOutcome& o : round.learning) {
    constexpr int kSub = 8;  // the pattern is a zero-order hold: compare it with the truth's mean over each period
    const Eigen::MatrixXd u_true =
        periodMeans(truth.current(referenceInMotionTime(report.base, o.pattern.scale, settings.trial.period_s / kSub)),
                    kSub, o.pattern.u.cols());
    const Eigen::Index m = std::min(u_true.cols(), o.pattern.u.cols());
    round.copy_true_error_A.push_back((o.pattern.u.leftCols(m) - u_true.leftCols(m)).cwiseAbs().maxCoeff());
  }
  if (!round.accepted) return false;
  const Eigen::MatrixXd u =
      truth.current(referenceInMotionTime(report.base, planTimeScale(report.plan), settings.trial.period_s));
  round.true_peak_ratio = Eigen::VectorXd::Zero(u.rows());
  for (Eigen::Index j = 0; j < u.rows(); ++j) {
    round.true_peak_ratio(j) = std::max(u.row(j).maxCoeff() / settings.planner_limits.u_max(j),
                                        u.row(j).minCoeff() / settings.planner_limits.u_min(j));
  }
  return true;
}

DynamicsSignature truthSignatureAtSpeed(const DynamicsSignature& at_base_speed, const TruthCoulomb& coulomb,
                                        const JointPath& base, const Eigen::VectorXd& lambda) {
  DynamicsSignature s = at_base_speed;
  const int n = s.joints(), N = s.grid.samples;
  if (coulomb.amplitude_A.size() == 0) return s;
  if (coulomb.amplitude_A.size() != n || coulomb.smoothing_rad_s.size() != n || lambda.size() != N ||
      base.qd.rows() != n || base.qd.cols() != N) {
    throw std::invalid_argument("truthSignatureAtSpeed: Coulomb term, lambda or base path do not match the signature");
  }
  for (int k = 0; k < N; ++k) {
    for (int j = 0; j < n; ++j) {
      const double v = base.qd(j, k), eps = coulomb.smoothing_rad_s[j];
      const double at_speed = lambda[k] > 0.0 ? std::tanh(v / (lambda[k] * eps)) : (v > 0.0) - (v < 0.0);
      s.f1(j, k) += coulomb.amplitude_A[j] * (at_speed - std::tanh(v / eps));
    }
  }
  return s;
}

void applyTruth(CampaignReport& report, const CampaignSettings& settings, const TruthModel& truth) {
  if (truth.signature) {
    const TruthSignature t = truth.signature(report.base);
    report.truth_signature = t.at_base_speed;
    report.truth_plan = planWith(settings, *report.truth_signature, report.base);
    report.truth_plan_coulomb_replans = 0;
    for (int i = 0; i < 30 && t.coulomb.amplitude_A.size() > 0 && report.truth_plan->status == PlanStatus::Optimal;
         ++i) {
      const DynamicsSignature at = truthSignatureAtSpeed(t.at_base_speed, t.coulomb, report.base,
                                                         report.truth_plan->lambda);
      const Plan next = planWith(settings, at, report.base);
      ++report.truth_plan_coulomb_replans;
      if (next.status != PlanStatus::Optimal) break;
      const double change = std::abs(next.duration_s - report.truth_plan->duration_s);
      report.truth_signature = at;
      report.truth_plan = next;
      if (change <= 1e-9 * next.duration_s) break;
    }
  }
  if (!truth.current) return;
  if (report.plan.status == PlanStatus::Optimal) {
    report.u_true_motion =
        truth.current(referenceInMotionTime(report.base, planTimeScale(report.plan), settings.trial.period_s));
  }
  if (report.first_plan.status == PlanStatus::Optimal) {
    report.u_true_first_motion =
        truth.current(referenceInMotionTime(report.base, planTimeScale(report.first_plan), settings.trial.period_s));
  }
  if (report.truth_plan && report.truth_plan->status == PlanStatus::Optimal) {
    report.u_true_star_motion = truth.current(
        referenceInMotionTime(report.base, planTimeScale(*report.truth_plan), settings.trial.period_s));
    report.u_star_motion = optimumFeedforward(*report.truth_plan, settings);
  }
}

CampaignReport runCampaign(TrialExecutor& executor, const CampaignSettings& settings, const ProgressFn& progress,
                           const TruthModel& truth) {
  const auto start = std::chrono::steady_clock::now();
  CampaignReport report;
  const kinematics::Arm& arm = settings.arm;
  report.base = makeBasePath(settings);
  report.T_base_s = report.base.grid.duration();
  const auto say = [&](const std::string& stage, const std::string& message) {
    if (progress) progress(Progress{stage, "", 0, 0.0, message});
  };

  std::vector<LearnedPattern> patterns;
  for (const BasicMotion& motion : settings.motions) {
    LearningOutcome o = learnBasicMotion(executor, report.base, arm, motion, settings.trial, settings.learning, progress);
    report.trials += o.trials;
    const std::string failure = o.failure;
    patterns.push_back(o.pattern);
    report.learning.push_back(std::move(o));
    if (!failure.empty()) {
      report.failure = failure;
      report.failure_kind = CampaignFailure::Result;
      report.failed_stage = CampaignStage::Learning;
      report.campaign_wall_s = seconds(start);
      return report;
    }
  }

  try {
    report.signature = recoverCampaignSignature(patterns, report.base, settings);
  } catch (const std::exception& e) {
    report.failure = std::string("signature: ") + e.what();
    report.failure_kind = CampaignFailure::Result;
    report.failed_stage = CampaignStage::Signature;
    report.campaign_wall_s = seconds(start);
    return report;
  }
  say("signature", "condition number " + std::to_string(report.signature.condition_number));

  report.plan = planWith(settings, report.signature, report.base);
  if (report.plan.status != PlanStatus::Optimal) {
    report.failure = "plan: " + report.plan.message;
    report.failure_kind = CampaignFailure::Result;
    report.failed_stage = CampaignStage::Plan;
    report.campaign_wall_s = seconds(start);
    return report;
  }
  report.first_plan = report.plan;
  say("plan", "T_opt " + std::to_string(report.plan.duration_s) + " s, solve " +
                  std::to_string(report.plan.solve_time_ms) + " ms");

  for (int k = 1; k <= settings.refinement.rounds(); ++k) {
    RefinementRound round;
    round.round = k;
    refinementRound(executor, settings, arm, progress, patterns, report, round);
    report.trials += round.trials;
    const bool peaks_known = applyRoundTruth(round, report, settings, truth);
    for (std::size_t i = 0; i < round.copy_true_error_A.size(); ++i) {
      say("truth", "copy " + round.learning[i].motion_id + ": learned pattern vs true current, max error " +
                       std::to_string(round.copy_true_error_A[i]) + " A (comparison only)");
    }
    if (peaks_known) {
      std::string peaks;
      for (Eigen::Index j = 0; j < round.true_peak_ratio.size(); ++j) {
        peaks += (j ? ", " : "") + std::to_string(round.true_peak_ratio(j));
      }
      say("truth", "round " + std::to_string(k) + " plan: true peak / limit " + peaks + " (comparison only)");
    }
    say("round", refinementSummary(round));
    const bool stop = refinementStops(round, settings.refinement, &report.refinement_converged);
    report.refinement.push_back(std::move(round));
    if (stop) break;
  }

  if (truth.signature || truth.current) {
    applyTruth(report, settings, truth);
    if (report.truth_plan) say("truth", "T* " + std::to_string(report.truth_plan->duration_s) + " s (model-based, comparison only)");
  }

  const TimeScale opt = planTimeScale(report.plan);
  report.u_opt_motion = optimumFeedforward(report.plan, settings);
  for (const char* id : {"ff_fb", "fb_only"}) {
    const bool ff = std::string(id) == "ff_fb";
    ExecutionOutcome e = executeMotion(executor, report.base, arm, opt, ff ? report.u_opt_motion : Eigen::MatrixXd(),
                                       settings.trial, id);
    ++report.trials;
    // As a learning trial: one that did not complete (e.g. a transient backend fault) is repeated up to max_retries.
    for (int retry = 0; e.result.status != gateway::TrialStatus::Completed && retry < settings.learning.max_retries;
         ++retry) {
      say("execute", std::string(id) + " " + gateway::toString(e.result.status) + " (" + e.result.reason + "), repeated");
      e = executeMotion(executor, report.base, arm, opt, ff ? report.u_opt_motion : Eigen::MatrixXd(), settings.trial, id);
      ++report.trials;
    }
    if (progress) progress(Progress{"execute", id, 1, e.rms_mm, gateway::toString(e.result.status)});
    if (e.result.status != gateway::TrialStatus::Completed && report.failure.empty()) {
      report.failure = std::string("execution ") + id + ": " + e.result.reason;
      report.failure_kind = CampaignFailure::Result;
      report.failed_stage = CampaignStage::Execute;
    }
    report.executions.push_back(std::move(e));
  }
  report.ok = report.failure.empty();
  report.campaign_wall_s = seconds(start);
  return report;
}

}  // namespace undertow::campaign
