// The MuJoCo underwater arm: kinematic convention, inverse dynamics, water terms,
// time-scale structure (S) of the ground truth, calibration of the current input.
#include <mujoco/mujoco.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include <unistd.h>

#include <gtest/gtest.h>

#include "base_path.hpp"
#include "undertow/config/node.hpp"
#include "undertow/plant/ground_truth.hpp"
#include "undertow/plant/underwater_arm_plant.hpp"
#include "../support/test_support.hpp"

namespace undertow::plant {
namespace {

std::string configPath() {
  return undertow::test::sourcePath("config/arm/paper_arm.yaml");
}

const UnderwaterArmPlant& paperPlant() {
  static UnderwaterArmPlant plant = UnderwaterArmPlant::fromConfig(configPath());
  return plant;
}

Eigen::VectorXd randomVector(std::mt19937& rng, int n, double lo, double hi) {
  std::uniform_real_distribution<double> u(lo, hi);
  Eigen::VectorXd v(n);
  for (int i = 0; i < n; ++i) v[i] = u(rng);
  return v;
}

TEST(Plant, LoadsThePaperArm) {
  const auto& plant = paperPlant();
  EXPECT_EQ(plant.joints(), 3);
  EXPECT_DOUBLE_EQ(plant.timestep(), 0.001);
  EXPECT_EQ(plant.model()->opt.integrator, mjINT_RK4);
  // Table I masses survive (added mass is on top, recomputed below).
  const double rigid_total = 1.69 + 1.56 + 1.56;
  const double added_total = 1000.0 * 0.0025 * (0.328 + 0.216 + 0.200);
  EXPECT_NEAR(plant.model()->body_subtreemass[0], rigid_total + added_total, 1e-12);
}

TEST(Plant, TipSiteMatchesTheKinematicConvention) {
  const auto& plant = paperPlant();
  std::mt19937 rng(7);
  const test::ArmDims dims;
  double worst = 0.0;
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::VectorXd q = randomVector(rng, 3, -M_PI, M_PI);
    const Eigen::Vector3d expected = test::fk(dims, q);
    worst = std::max(worst, (plant.tipPositionAt(q) - expected).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-12);
  // Positive pitch lifts: q2 = +0.3 raises the tip above the straight-out pose.
  EXPECT_GT(plant.tipPositionAt(Eigen::Vector3d(0, 0.3, 0)).z(), plant.tipPositionAt(Eigen::Vector3d(0, 0, 0)).z());
}

TEST(Plant, ForwardThenInverseReproducesTheCurrent) {
  const auto& plant = paperPlant();
  mjData* d = mj_makeData(plant.model());
  std::mt19937 rng(11);
  double worst = 0.0;
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::VectorXd q = randomVector(rng, 3, -2.0, 2.0);
    const Eigen::VectorXd qd = randomVector(rng, 3, -1.5, 1.5);
    const Eigen::VectorXd u = randomVector(rng, 3, -1.0, 1.0);
    for (int i = 0; i < 3; ++i) {
      d->qpos[i] = q[i];
      d->qvel[i] = qd[i];
      d->ctrl[i] = u[i];
    }
    mj_forward(plant.model(), d);
    const Eigen::VectorXd qdd = Eigen::Map<const Eigen::VectorXd>(d->qacc, 3);
    worst = std::max(worst, (plant.inverseDynamicsCurrent(q, qd, qdd) - u).cwiseAbs().maxCoeff());
  }
  mj_deleteData(d);
  std::printf("forward->inverse worst current error: %.3g A\n", worst);
  EXPECT_LT(worst, 1e-12);
}

// Buoyancy: at rest, the current with and without buoyancy differs by
// -J^T (rho V g) / c. Hand calculation at (q1, q2, q3): upward forces
// F2 = rho V2 g at the middle of link 2, F3 = rho V3 g at the middle of link 3.
TEST(Plant, BuoyancyLiftsTheLinksByRhoVg) {
  const auto& plant = paperPlant();
  const double rho = 1000.0, g = 9.81, A = 0.05 * 0.05, l2 = 0.216, l3 = 0.200;
  const double F2 = rho * A * l2 * g, F3 = rho * A * l3 * g;
  const Eigen::VectorXd c = plant.currentToTorque();
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(3);
  InverseDynamicsTerms no_buoyancy;
  no_buoyancy.buoyancy = false;
  std::mt19937 rng(3);
  for (int trial = 0; trial < 20; ++trial) {
    const Eigen::VectorXd q = randomVector(rng, 3, -1.5, 1.5);
    const Eigen::VectorXd diff =
        plant.inverseDynamicsCurrent(q, zero, zero) - plant.inverseDynamicsCurrent(q, zero, zero, no_buoyancy);
    const double c2 = std::cos(q[1]), c23 = std::cos(q[1] + q[2]);
    const Eigen::Vector3d hand(0.0, -(F2 * l2 / 2 * c2 + F3 * (l2 * c2 + l3 / 2 * c23)), -F3 * l3 / 2 * c23);
    for (int j = 0; j < 3; ++j) EXPECT_NEAR(diff[j], hand[j] / c[j], 1e-12) << "joint " << j;
  }
  // Against the dry arm at rest the only difference is buoyancy (the added mass must not weigh).
  const Eigen::Vector3d q(0.2, 0.0, 0.0);
  const Eigen::VectorXd wet_minus_dry =
      plant.inverseDynamicsCurrent(q, zero, zero) - plant.inverseDynamicsCurrentDry(q, zero, zero);
  EXPECT_NEAR(wet_minus_dry[1], -(F2 * l2 / 2 + F3 * (l2 + l3 / 2)) / c[1], 1e-12);
  EXPECT_LT(wet_minus_dry[1], 0.0);  // buoyancy helps hold the arm up
}

// Added inertia: at rest, with zero velocity, the current difference for a unit
// acceleration of joint 3 (others zero) is the added inertia seen by joint 3:
// link 3's added mass m_a3 = rho V3 at l3/2 plus m_a3 l3^2/12 about its centre.
TEST(Plant, AddedInertiaMatchesTheStripTheoryHandCalculation) {
  const auto& plant = paperPlant();
  const double rho = 1000.0, A = 0.05 * 0.05, l2 = 0.216, l3 = 0.200;
  const double ma2 = rho * A * l2, ma3 = rho * A * l3;
  const Eigen::VectorXd c = plant.currentToTorque();
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(3);
  InverseDynamicsTerms rigid;
  rigid.added_inertia = false;
  rigid.fluid = false;  // fluid forces are velocity-only; off to isolate inertia
  InverseDynamicsTerms wet = rigid;
  wet.added_inertia = true;
  // Unit acceleration of joint 3 at q = 0: dM(:,3).
  const Eigen::Vector3d q(0.0, 0.0, 0.0);
  const Eigen::VectorXd e3 = Eigen::Vector3d(0, 0, 1);
  const Eigen::VectorXd d3 = (plant.inverseDynamicsCurrent(q, zero, e3, wet) -
                              plant.inverseDynamicsCurrent(q, zero, e3, rigid)).cwiseProduct(c);
  EXPECT_NEAR(d3[2], ma3 * l3 * l3 / 3.0, 1e-12);
  // dM23 = m_a3 (l3/2)(l2 + l3/2) + m_a3 l3^2/12 (stretched arm).
  EXPECT_NEAR(d3[1], ma3 * (l3 / 2) * (l2 + l3 / 2) + ma3 * l3 * l3 / 12.0, 1e-12);
  // Unit acceleration of joint 2: dM22 = m_a2 l2^2/3 + m_a3 (l2 + l3/2)^2 + m_a3 l3^2/12.
  const Eigen::VectorXd e2 = Eigen::Vector3d(0, 1, 0);
  const Eigen::VectorXd d2 = (plant.inverseDynamicsCurrent(q, zero, e2, wet) -
                              plant.inverseDynamicsCurrent(q, zero, e2, rigid)).cwiseProduct(c);
  EXPECT_NEAR(d2[1], ma2 * l2 * l2 / 3.0 + ma3 * std::pow(l2 + l3 / 2, 2) + ma3 * l3 * l3 / 12.0, 1e-12);
  // Unit yaw acceleration, stretched arm: links 2, 3 sweep horizontally like joint 2's
  // vertical sweep; link 1 spins about its own long axis (no added inertia, on the axis).
  const Eigen::VectorXd e1 = Eigen::Vector3d(1, 0, 0);
  const Eigen::VectorXd d1 = (plant.inverseDynamicsCurrent(q, zero, e1, wet) -
                              plant.inverseDynamicsCurrent(q, zero, e1, rigid)).cwiseProduct(c);
  EXPECT_NEAR(d1[0], d2[1], 1e-12);
  // The added mass does not weigh: at rest with no acceleration nothing changes.
  const Eigen::Vector3d bent(0.3, 0.5, -1.2);
  EXPECT_LT((plant.inverseDynamicsCurrent(bent, zero, zero, wet) -
             plant.inverseDynamicsCurrent(bent, zero, zero, rigid)).cwiseAbs().maxCoeff(), 1e-13);
}

TEST(Plant, ReportsConfigErrorsWithFileAndKey) {
  const std::string yaml =
      "plant:\n  mjcf: paper_arm.xml\n  timestep_s: -1\n";
  try {
    PlantParameters::fromConfig(config::Node::loadString(yaml, "bad.yaml").child("plant"));
    FAIL() << "negative timestep accepted";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("timestep_s"), std::string::npos) << e.what();
  }
  PlantParameters p = PlantParameters::fromConfig(config::Node::loadFile(configPath()).child("plant"));
  p.joints.pop_back();  // two joints listed for a three-joint MJCF
  EXPECT_THROW(UnderwaterArmPlant{p}, std::runtime_error);
  p = PlantParameters::fromConfig(config::Node::loadFile(configPath()).child("plant"));
  p.mjcf_path = "/nonexistent/arm.xml";
  EXPECT_THROW(UnderwaterArmPlant{p}, std::runtime_error);
}

// (S) on the plant: the current synthesised from the ground-truth signature along a
// new time scale r0 against mj_inverse along the same motion.
TEST(Plant, TimeScaleStructureHoldsOnTheGroundTruth) {
  const auto& plant = paperPlant();
  const test::JointPath path = test::paperBasePath(361);
  const BaseGrid grid{path.dt, static_cast<int>(path.q.cols())};
  const DynamicsSignature sig = groundTruthSignature(plant, grid, path.q, path.qd, path.qdd);
  InverseDynamicsTerms no_coulomb;
  no_coulomb.coulomb = false;
  double worst_smooth = 0.0, worst_full_vs_tanh = 0.0, worst_full = 0.0, scale = 0.0;
  for (int k = 0; k < grid.samples; ++k) {
    const double t = grid.time(k);
    const double lambda = 0.75 + 0.25 * std::sin(3.0 * t) + 0.1 * t;  // r0' > 0
    const double b = 0.75 * std::cos(3.0 * t) + 0.1;                 // r0''
    const double a = 1.0 / lambda;
    const Eigen::VectorXd v = a * path.qd.col(k);
    const Eigen::VectorXd acc = a * a * path.qdd.col(k) - a * a * a * b * path.qd.col(k);
    const Eigen::VectorXd truth_full = plant.inverseDynamicsCurrent(path.q.col(k), v, acc);
    const Eigen::VectorXd truth_smooth = plant.inverseDynamicsCurrent(path.q.col(k), v, acc, no_coulomb);
    const Eigen::VectorXd synth = currentFromSignature(sig, k, a, b);
    Eigen::VectorXd coulomb_base(3), coulomb_here(3);
    for (int j = 0; j < 3; ++j) {
      const JointDrive& dr = plant.parameters().joints[static_cast<std::size_t>(j)];
      coulomb_base[j] = dr.coulomb_friction * std::tanh(path.qd(j, k) / dr.coulomb_smoothing) / dr.current_to_torque;
      coulomb_here[j] = dr.coulomb_friction * std::tanh(v[j] / dr.coulomb_smoothing) / dr.current_to_torque;
    }
    scale = std::max(scale, truth_full.cwiseAbs().maxCoeff());
    worst_smooth = std::max(worst_smooth, (synth - coulomb_base - truth_smooth).cwiseAbs().maxCoeff());
    // The full plant differs only by the tanh smoothing of the Coulomb term.
    worst_full_vs_tanh =
        std::max(worst_full_vs_tanh, (synth - coulomb_base + coulomb_here - truth_full).cwiseAbs().maxCoeff());
    worst_full = std::max(worst_full, (synth - truth_full).cwiseAbs().maxCoeff());
  }
  std::printf("(S) along r0: peak |u| %.4f A; worst error without Coulomb %.3g A (relative %.3g); "
              "full plant %.3g A (relative %.3g), explained by tanh smoothing to %.3g A\n",
              scale, worst_smooth, worst_smooth / scale, worst_full, worst_full / scale, worst_full_vs_tanh);
  EXPECT_LT(worst_smooth / scale, 1e-6);
  EXPECT_LT(worst_full_vs_tanh / scale, 1e-6);
}

// Worst |(S) - mj_inverse| [A] along a new time scale, Coulomb term off.
double structureErrorWithoutCoulomb(const UnderwaterArmPlant& plant) {
  const test::JointPath path = test::paperBasePath(181);
  const BaseGrid grid{path.dt, static_cast<int>(path.q.cols())};
  const DynamicsSignature sig = groundTruthSignature(plant, grid, path.q, path.qd, path.qdd);
  InverseDynamicsTerms no_coulomb;
  no_coulomb.coulomb = false;
  double worst = 0.0;
  for (int k = 0; k < grid.samples; ++k) {
    const double t = grid.time(k);
    const double lambda = 0.6 + 0.3 * t, b = 0.3, a = 1.0 / lambda;
    Eigen::VectorXd coulomb_base(3);
    for (int j = 0; j < 3; ++j) {
      const JointDrive& dr = plant.parameters().joints[static_cast<std::size_t>(j)];
      coulomb_base[j] = dr.coulomb_friction * std::tanh(path.qd(j, k) / dr.coulomb_smoothing) / dr.current_to_torque;
    }
    const Eigen::VectorXd truth = plant.inverseDynamicsCurrent(
        path.q.col(k), a * path.qd.col(k), a * a * path.qdd.col(k) - a * a * a * b * path.qd.col(k), no_coulomb);
    worst = std::max(worst, (currentFromSignature(sig, k, a, b) - coulomb_base - truth).cwiseAbs().maxCoeff());
  }
  return worst;
}

// Why the configured fluidcoef has the Kutta and Magnus lift terms off: with
// MuJoCo's defaults (1, 1) the ground truth no longer obeys (S).
TEST(Plant, LiftTermsWouldBreakTheStructure) {
  PlantParameters p = PlantParameters::fromConfig(config::Node::loadFile(configPath()).child("plant"));
  ASSERT_EQ(p.fluidcoef[3], 0.0);
  ASSERT_EQ(p.fluidcoef[4], 0.0);
  const double without_lift = structureErrorWithoutCoulomb(UnderwaterArmPlant(p));
  p.fluidcoef[3] = 1.0;
  p.fluidcoef[4] = 1.0;
  const UnderwaterArmPlant lifted(p);
  const double with_lift = structureErrorWithoutCoulomb(lifted);
  std::printf("(S) error without Coulomb: lift off %.3g A, lift on (Kutta = Magnus = 1) %.3g A = %.3g N m\n",
              without_lift, with_lift, with_lift * lifted.currentToTorque().maxCoeff());
  EXPECT_LT(without_lift, 1e-9);
  EXPECT_GT(with_lift, 1e3 * without_lift);
}

// The smooth Coulomb law sticks below its threshold and slips above it: on the
// yaw joint (no gravity) a torque of Fc/2 creeps at ~eps atanh(1/2), 2 Fc accelerates.
TEST(Plant, SmoothCoulombSticksAndSlips) {
  UnderwaterArmPlant plant = UnderwaterArmPlant::fromConfig(configPath());
  const JointDrive& d = plant.parameters().joints[0];
  const Eigen::Vector3d q0(0.0, 0.3, -1.5);
  const Eigen::VectorXd hold = plant.inverseDynamicsCurrent(q0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  Eigen::VectorXd u = hold;
  u[0] = 0.5 * d.coulomb_friction / d.current_to_torque;
  plant.reset(q0, Eigen::Vector3d::Zero());
  for (int k = 0; k < 1000; ++k) plant.step(u);
  const double creep = plant.state().qd[0];
  EXPECT_GT(creep, 0.0);
  EXPECT_LT(creep, 1.2 * d.coulomb_smoothing * std::atanh(0.5));  // viscous damping slows it further
  u[0] = 2.0 * d.coulomb_friction / d.current_to_torque;
  plant.reset(q0, Eigen::Vector3d::Zero());
  for (int k = 0; k < 1000; ++k) plant.step(u);
  EXPECT_GT(plant.state().qd[0], 20.0 * creep);
  std::printf("yaw joint: creep at Fc/2 %.3g rad/s; speed after 1 s at 2 Fc %.3g rad/s\n", creep, plant.state().qd[0]);
}

// Calibration: the base motion's busiest joint peaks at ~0.7 A with the configured
// current_to_torque (the method needs the +/-1 A limit to bind but leave room).
TEST(Plant, BaseMotionPeaksAtAboutSevenTenthsOfAnAmpere) {
  const auto& plant = paperPlant();
  const test::JointPath path = test::paperBasePath(721);
  Eigen::Vector3d peak_torque = Eigen::Vector3d::Zero(), peak_static = Eigen::Vector3d::Zero();
  for (int k = 0; k < path.q.cols(); ++k) {
    const Eigen::VectorXd tau = plant.inverseDynamicsTorque(path.q.col(k), path.qd.col(k), path.qdd.col(k));
    peak_torque = peak_torque.cwiseMax(tau.cwiseAbs());
    const Eigen::VectorXd tau_static =
        plant.inverseDynamicsTorque(path.q.col(k), Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
    peak_static = peak_static.cwiseMax(tau_static.cwiseAbs());
  }
  const Eigen::Vector3d static_current = peak_static.cwiseQuotient(plant.currentToTorque());
  std::printf("base path peak static (weight - buoyancy) current [A]: %.4f %.4f %.4f\n", static_current[0],
              static_current[1], static_current[2]);
  const Eigen::Vector3d peak_current = peak_torque.cwiseQuotient(plant.currentToTorque());
  std::printf("base motion peak |torque| [N m]: %.5f %.5f %.5f; peak |current| [A]: %.4f %.4f %.4f; "
              "current_to_torque for 0.7 A: %.5f N m/A\n",
              peak_torque[0], peak_torque[1], peak_torque[2], peak_current[0], peak_current[1], peak_current[2],
              peak_torque.maxCoeff() / 0.7);
  EXPECT_NEAR(peak_current.maxCoeff(), 0.7, 0.01);
}

// Another arm from config alone: a 2-joint pitch-pitch arm of capsules, with its
// own MJCF and YAML written here; buoyancy against the capsule-volume hand calculation.
TEST(Plant, LoadsAnotherArmWithoutRecompiling) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / ("undertow_arm2_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "arm2.xml") << R"(<mujoco model="arm2">
  <option><flag contact="disable"/></option>
  <worldbody>
    <body name="upper" pos="0 0 1">
      <joint name="a" type="hinge" axis="0 -1 0"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.03" mass="1.0" fluidshape="ellipsoid"/>
      <body name="fore" pos="0.3 0 0">
        <joint name="b" type="hinge" axis="0 -1 0"/>
        <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.02" mass="0.5" fluidshape="ellipsoid"/>
        <site name="hand" pos="0.2 0 0"/>
      </body>
    </body>
  </worldbody>
  <actuator><motor joint="a"/><motor joint="b"/></actuator>
</mujoco>)";
  std::ofstream(dir / "arm2.yaml") << R"(plant:
  mjcf: arm2.xml
  timestep_s: 0.002
  integrator: RK4
  gravity_m_s2: [0, 0, -9.81]
  base_body: upper
  base_position_m: [0, 0, 1.2]
  tip_site: hand
  water: {density_kg_m3: 1000, viscosity_Pa_s: 0.0009, fluidcoef: [0.5, 0.25, 1.5, 0, 0], buoyancy: true,
          added_mass_coefficient: 1.0}
  joints:
    - {name: a, current_to_torque_Nm_per_A: 2.0, gear_ratio: 100, rotor_inertia_kg_m2: 1.0e-7,
       viscous_damping_Nm_s_per_rad: 0.1, coulomb_friction_Nm: 0.05, coulomb_smoothing_rad_s: 0.01}
    - {name: b, current_to_torque_Nm_per_A: 1.0, gear_ratio: 100, rotor_inertia_kg_m2: 1.0e-7,
       viscous_damping_Nm_s_per_rad: 0.1, coulomb_friction_Nm: 0.05, coulomb_smoothing_rad_s: 0.01}
)";
  UnderwaterArmPlant arm = UnderwaterArmPlant::fromConfig((dir / "arm2.yaml").string());
  EXPECT_EQ(arm.joints(), 2);
  EXPECT_DOUBLE_EQ(arm.timestep(), 0.002);
  EXPECT_LT((arm.tipPositionAt(Eigen::Vector2d(0, 0)) - Eigen::Vector3d(0.5, 0, 1.2)).norm(), 1e-12);
  const auto capsule = [](double r, double len) { return M_PI * r * r * len + 4.0 / 3.0 * M_PI * r * r * r; };
  const double Fa = 1000 * capsule(0.03, 0.3) * 9.81, Fb = 1000 * capsule(0.02, 0.2) * 9.81;
  InverseDynamicsTerms no_buoyancy;
  no_buoyancy.buoyancy = false;
  const Eigen::Vector2d q(0.4, -0.7), zero(0, 0);
  const Eigen::VectorXd diff = arm.inverseDynamicsTorque(q, zero, zero) - arm.inverseDynamicsTorque(q, zero, zero, no_buoyancy);
  EXPECT_NEAR(diff[0], -(Fa * 0.15 * std::cos(q[0]) + Fb * (0.3 * std::cos(q[0]) + 0.1 * std::cos(q[0] + q[1]))), 1e-12);
  EXPECT_NEAR(diff[1], -Fb * 0.1 * std::cos(q[0] + q[1]), 1e-12);
  arm.reset(q, zero);
  for (int k = 0; k < 100; ++k) arm.step(Eigen::Vector2d(0.2, 0.1));
  EXPECT_NEAR(arm.state().time, 0.2, 1e-12);
  std::filesystem::remove_all(dir);
}

TEST(Plant, StepsAndResets) {
  UnderwaterArmPlant plant = UnderwaterArmPlant::fromConfig(configPath());
  const Eigen::Vector3d q0(0.1, 0.2, -1.5);
  plant.reset(q0, Eigen::Vector3d::Zero());
  // Hold current from the ground truth keeps the arm (nearly) still: stiction band aside.
  const Eigen::VectorXd hold = plant.inverseDynamicsCurrent(q0, Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero());
  for (int k = 0; k < 500; ++k) plant.step(hold);
  EXPECT_NEAR(plant.state().time, 0.5, 1e-9);
  EXPECT_LT((plant.state().q - q0).cwiseAbs().maxCoeff(), 1e-9);
  // Zero current: the arm sags under net weight (joint 2 falls).
  plant.reset(q0, Eigen::Vector3d::Zero());
  for (int k = 0; k < 200; ++k) plant.step(Eigen::Vector3d::Zero());
  EXPECT_LT(plant.state().q[1], q0[1] - 0.01);
  EXPECT_THROW(plant.step(Eigen::VectorXd::Zero(2)), std::invalid_argument);
  EXPECT_THROW(plant.reset(Eigen::VectorXd::Zero(2), Eigen::VectorXd::Zero(3)), std::invalid_argument);
}

}  // namespace
}  // namespace undertow::plant
