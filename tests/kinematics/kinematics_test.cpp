// The generic kinematics (common/kinematics) against independent references:
// the paper arm's closed form (common/math), central finite differences, KDL
// built from the same URDF, and FK round trips of IK along paths.

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <random>
#include <string>
#include <type_traits>

#include <gtest/gtest.h>
#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>
#include <urdf_parser/urdf_parser.h>

#include "../support/test_support.hpp"
#include "undertow/kinematics/arm.hpp"
#include "undertow/kinematics/chain_paths.hpp"
#include "undertow/kinematics/inverse_kinematics.hpp"
#include "undertow/kinematics/model_file.hpp"
#include "undertow/kinematics/yaw_pitch_pitch.hpp"
#include "undertow/math/arm_kinematics.hpp"
#include "undertow/math/cartesian_path.hpp"

namespace undertow::kinematics {
namespace {

std::string armFile(const std::string& name) {
  return undertow::test::sourcePath("config/arm/" + name);
}

Eigen::VectorXd randomQ(const SerialChain& c, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.2, 1.2);
  Eigen::VectorXd q(c.joints());
  for (int i = 0; i < c.joints(); ++i) q[i] = u(rng);
  return q;
}

// The path's positions every dt from 0 to its end, as IK targets.
std::vector<Eigen::Isometry3d> positionTargets(const CartesianPath& path, double dt) {
  std::vector<Eigen::Isometry3d> targets;
  const int n = static_cast<int>(std::lround(path.duration() / dt));
  for (int k = 0; k <= n; ++k) {
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.translation() = path.position(std::min(dt * k, path.duration()));
    targets.push_back(t);
  }
  return targets;
}

std::vector<std::string> allModels() {
  return {"paper_arm.xml", "compact4.xml", "compact4.urdf", "six_joint.urdf", "seven_joint.xml"};
}

// -------------------------------------------------------------- paper arm ----

TEST(PaperArmFromMjcf, MatchesClosedFormForwardAndJacobian) {
  const SerialChain chain = loadArmChain(armFile("paper_arm.xml"));
  const YawPitchPitchArm arm;  // Table I defaults = the MJCF's bodies
  ASSERT_EQ(chain.joints(), 3);
  std::mt19937 rng(1);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::VectorXd q = randomQ(chain, rng);
    EXPECT_LE((chain.tipPosition(q) - arm.forward(q)).norm(), 1e-12);
    EXPECT_LE((chain.jacobian(q).topRows(3) - arm.jacobian(q)).norm(), 1e-12);
    const Eigen::Vector3d qd(0.3, -0.7, 1.1);
    EXPECT_LE((chain.jacobianDotTimesVelocity(q, qd).head<3>() - arm.jacobianDotTimesVelocity(q, qd)).norm(), 1e-12);
  }
}

TEST(PaperArmFromMjcf, GeometryIsReadOffTheModelBitExactly) {
  const ArmGeometry g = yawPitchPitchGeometry(loadArmChain(armFile("paper_arm.xml")));
  const ArmGeometry table1;  // the hand-typed Table I values
  EXPECT_EQ(g.l1, table1.l1);
  EXPECT_EQ(g.l2, table1.l2);
  EXPECT_EQ(g.l3, table1.l3);
  EXPECT_TRUE(test::sameBits(g.base, table1.base));
  EXPECT_FALSE(yawPitchPitchGeometry(loadArmChain(armFile("paper_arm.xml")), false).elbow_up);
  // Not that structure: an offset arm, and the paper arm with a flipped pitch axis.
  EXPECT_THROW(yawPitchPitchGeometry(loadArmChain(armFile("compact4.xml"))), std::invalid_argument);
  const test::TempDir dir("undertow-kin");
  std::ifstream in(armFile("paper_arm.xml"));
  std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  xml.replace(xml.find("<joint name=\"j3\" axis=\"0 -1 0\"/>"), 32, "<joint name=\"j3\" axis=\"0 1 0\"/>");
  std::ofstream(dir.path() + "/flipped.xml") << xml;
  try {
    yawPitchPitchGeometry(loadArmChain(dir.path() + "/flipped.xml"));
    ADD_FAILURE() << "a flipped elbow axis was taken for the paper arm";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("'j3'"), std::string::npos) << e.what();
  }
}

TEST(PaperArmFromMjcf, GenericSamplingOfPath16ReproducesClosedForm) {
  const SerialChain chain = loadArmChain(armFile("paper_arm.xml"));
  const YawPitchPitchArm arm;
  const PaperPath path;
  const BaseGrid grid = paperGrid();
  const JointPath closed = undertow::sampleJointPath(path, arm, grid);
  // Warm start on the closed form's elbow-up branch, 0.1 rad off.
  const Eigen::VectorXd start = closed.q.col(0) + Eigen::Vector3d(0.1, -0.1, 0.1);
  const JointPath generic = sampleJointPath(path, chain, grid, start);
  EXPECT_LE((generic.q - closed.q).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LE((generic.qd - closed.qd).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LE((generic.qdd - closed.qdd).cwiseAbs().maxCoeff(), 1e-9);
  for (int k = 0; k < grid.samples; ++k) {
    EXPECT_LE((chain.tipPosition(generic.q.col(k)) - path.position(grid.time(k))).norm(), 1e-9);
  }
}

// --------------------------------------------- derivatives, all models ----

TEST(SerialChain, JacobianMatchesCentralDifferencesOnEveryModel) {
  std::mt19937 rng(2);
  for (const std::string& name : allModels()) {
    SCOPED_TRACE(name);
    const SerialChain c = loadArmChain(armFile(name));
    for (int trial = 0; trial < 20; ++trial) {
      const Eigen::VectorXd q = randomQ(c, rng);
      const SerialChain::Matrix6X j = c.jacobian(q);
      const Eigen::Isometry3d t0 = c.tipPose(q);
      const double h = 1e-6;
      for (int i = 0; i < c.joints(); ++i) {
        Eigen::VectorXd qp = q, qm = q;
        qp[i] += h;
        qm[i] -= h;
        const Eigen::Isometry3d tp = c.tipPose(qp), tm = c.tipPose(qm);
        const Eigen::Vector3d v = (tp.translation() - tm.translation()) / (2 * h);
        const Eigen::Vector3d w = (orientationError(tp.linear(), t0.linear()) - orientationError(tm.linear(), t0.linear())) / (2 * h);
        EXPECT_LE((j.block<3, 1>(0, i) - v).norm(), 1e-8);
        EXPECT_LE((j.block<3, 1>(3, i) - w).norm(), 1e-8);
      }
      // Jdot qd against d/dt of J(q + t qd) qd at t = 0.
      const Eigen::VectorXd qd = randomQ(c, rng);
      const Eigen::VectorXd num = (c.jacobian(q + h * qd) * qd - c.jacobian(q - h * qd) * qd) / (2 * h);
      EXPECT_LE((c.jacobianDotTimesVelocity(q, qd) - num).norm(), 1e-7);
    }
  }
}

// ------------------------------------------------- URDF vs MJCF vs KDL ----

TEST(ModelFile, MjcfInDegreesAndUrdfGiveTheSameChain) {
  const SerialChain m = loadArmChain(armFile("compact4.xml"));
  const SerialChain u = loadArmChain(armFile("compact4.urdf"));
  ASSERT_EQ(m.joints(), 4);
  ASSERT_EQ(u.joints(), 4);
  EXPECT_LE((m.lowerLimits().head(3) - u.lowerLimits().head(3)).norm(), 1e-12);  // degrees converted
  EXPECT_LE((m.upperLimits().head(3) - u.upperLimits().head(3)).norm(), 1e-12);
  EXPECT_FALSE(m.jointList()[3].limited());
  std::mt19937 rng(3);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::VectorXd q = randomQ(m, rng);
    EXPECT_LE((m.tipPose(q).matrix() - u.tipPose(q).matrix()).norm(), 1e-12);
  }
}

KDL::Frame kdlFrame(const urdf::Pose& p) {
  return KDL::Frame(KDL::Rotation::Quaternion(p.rotation.x, p.rotation.y, p.rotation.z, p.rotation.w),
                    KDL::Vector(p.position.x, p.position.y, p.position.z));
}

// The chain root -> "tip" as kdl_parser builds it (independent of model_file.cpp).
KDL::Chain kdlChain(const std::string& urdf_file) {
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDFFile(urdf_file);
  std::vector<urdf::JointConstSharedPtr> up;
  for (urdf::LinkConstSharedPtr l = model->getLink("tip"); l->parent_joint; l = l->getParent()) up.push_back(l->parent_joint);
  KDL::Chain chain;
  for (auto it = up.rbegin(); it != up.rend(); ++it) {
    const urdf::Joint& j = **it;
    const KDL::Frame f = kdlFrame(j.parent_to_joint_origin_transform);
    const KDL::Joint kj = j.type == urdf::Joint::FIXED
                              ? KDL::Joint(j.name, KDL::Joint::None)
                              : KDL::Joint(j.name, f.p, f.M * KDL::Vector(j.axis.x, j.axis.y, j.axis.z), KDL::Joint::RotAxis);
    chain.addSegment(KDL::Segment(j.child_link_name, kj, f));
  }
  return chain;
}

TEST(ModelFile, UrdfChainMatchesKdl) {
  std::mt19937 rng(4);
  for (const std::string& name : {std::string("compact4.urdf"), std::string("six_joint.urdf")}) {
    SCOPED_TRACE(name);
    const SerialChain c = loadArmChain(armFile(name));
    const KDL::Chain k = kdlChain(armFile(name));
    ASSERT_EQ(static_cast<int>(k.getNrOfJoints()), c.joints());
    KDL::ChainFkSolverPos_recursive fk(k);
    KDL::ChainJntToJacSolver jac(k);
    for (int trial = 0; trial < 50; ++trial) {
      const Eigen::VectorXd q = randomQ(c, rng);
      KDL::JntArray kq(static_cast<unsigned>(c.joints()));
      kq.data = q;
      KDL::Frame f;
      ASSERT_GE(fk.JntToCart(kq, f), 0);
      const Eigen::Isometry3d t = c.tipPose(q);
      for (int r = 0; r < 3; ++r) {
        EXPECT_NEAR(t.translation()[r], f.p(r), 1e-12);
        for (int s = 0; s < 3; ++s) EXPECT_NEAR(t.linear()(r, s), f.M(r, s), 1e-12);
      }
      KDL::Jacobian kjac(static_cast<unsigned>(c.joints()));
      ASSERT_GE(jac.JntToJac(kq, kjac), 0);
      EXPECT_LE((c.jacobian(q) - kjac.data).norm(), 1e-12);
    }
  }
}

TEST(ModelFile, EulerSequencesAndAnglesFollowMujoco) {
  const test::TempDir dir("undertow-kin");
  auto write = [&](const std::string& name, const std::string& compiler, const std::string& body) {
    const std::string file = dir.path() + "/" + name;
    std::ofstream(file) << "<mujoco><compiler " << compiler << "/><worldbody><body " << body
                        << "><joint axis='0 0 1'/><body pos='0.1 0 0'><joint axis='0 1 0'/><body pos='0.1 0 0'>"
                        << "<joint axis='1 0 0'/><site name='tip' pos='0.1 0.02 0.03'/></body></body></body>"
                        << "</worldbody></mujoco>";
    return loadMjcfChain(file);
  };
  // Rotating "xyz" 30, 45, 60 deg = Rx(30) Ry(45) Rz(60); fixed "XYZ" = Rz(60) Ry(45) Rx(30).
  const double d = M_PI / 180.0;
  const Eigen::Quaterniond rot = Eigen::AngleAxisd(30 * d, Eigen::Vector3d::UnitX()) *
                                 Eigen::AngleAxisd(45 * d, Eigen::Vector3d::UnitY()) *
                                 Eigen::AngleAxisd(60 * d, Eigen::Vector3d::UnitZ());
  const Eigen::Quaterniond fixed = Eigen::AngleAxisd(60 * d, Eigen::Vector3d::UnitZ()) *
                                   Eigen::AngleAxisd(45 * d, Eigen::Vector3d::UnitY()) *
                                   Eigen::AngleAxisd(30 * d, Eigen::Vector3d::UnitX());
  auto quatAttr = [](const Eigen::Quaterniond& q) {
    std::ostringstream os;
    os.precision(17);
    os << "quat='" << q.w() << " " << q.x() << " " << q.y() << " " << q.z() << "'";
    return os.str();
  };
  const SerialChain deg = write("deg.xml", "", "euler='30 45 60'");  // MuJoCo's default: degrees, xyz
  const SerialChain rad = write("rad.xml", "angle='radian'", "euler='" + std::to_string(30 * d) + " " +
                                                                 std::to_string(45 * d) + " " + std::to_string(60 * d) + "'");
  const SerialChain ref = write("ref.xml", "", quatAttr(rot));
  const SerialChain ext = write("ext.xml", "eulerseq='XYZ'", "euler='30 45 60'");
  const SerialChain ext_ref = write("extref.xml", "", quatAttr(fixed));
  const Eigen::Vector3d q(0.4, -0.3, 0.8);
  EXPECT_LE((deg.tipPose(q).matrix() - ref.tipPose(q).matrix()).norm(), 1e-12);
  EXPECT_LE((rad.tipPose(q).matrix() - ref.tipPose(q).matrix()).norm(), 1e-6);  // std::to_string's 6 digits
  EXPECT_LE((ext.tipPose(q).matrix() - ext_ref.tipPose(q).matrix()).norm(), 1e-12);
  EXPECT_GT((ext.tipPose(q).matrix() - ref.tipPose(q).matrix()).norm(), 1e-3);
}

TEST(ModelFile, RefusesWhatItCannotRead) {
  const test::TempDir dir("undertow-kin");
  auto expectRefused = [&](const std::string& xml, const std::string& needle) {
    const std::string file = dir.path() + "/m.xml";
    std::ofstream(file) << xml;
    try {
      loadArmChain(file);
      ADD_FAILURE() << "accepted: " << xml;
    } catch (const ModelFileError& e) {
      EXPECT_NE(std::string(e.what()).find(file), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  const std::string three = "<joint axis='0 0 1'/><body pos='0 0 0.1'><joint axis='0 1 0'/><body pos='0.1 0 0'>"
                            "<joint axis='0 1 0'/>";
  expectRefused("<mujoco><worldbody><body>" + three + "<site name='tool'/></body></body></body></worldbody></mujoco>",
                "<site name=\"tip\">");
  expectRefused("<mujoco><worldbody><body><joint type='slide'/><body pos='0 0 0.1'><joint axis='0 1 0'/>"
                "<body pos='0.1 0 0'><joint axis='0 1 0'/><site name='tip'/></body></body></body></worldbody></mujoco>",
                "type=\"hinge\"");
  expectRefused("<mujoco><worldbody><body><joint/><body pos='0.1 0 0'><joint/><site name='tip'/></body></body>"
                "</worldbody></mujoco>",
                "3 to 7 revolute joints");
  expectRefused("<mujoco><worldbody><body xyaxes='1 0 0 0 1 0'>" + three +
                    "<site name='tip'/></body></body></body></worldbody></mujoco>",
                "xyaxes");
  expectRefused("<mujoco><worldbody><body>" + three + "<site name='tip' class='nope'/></body></body></body></worldbody></mujoco>",
                "class \"nope\"");
}

// ------------------------------------------------------------------ IK ----

TEST(ChainIk, RedundantSevenJointArmTracksAPositionPathContinuouslyWithinLimits) {
  const SerialChain c = loadArmChain(armFile("seven_joint.xml"));
  ASSERT_EQ(c.joints(), 7);
  const ChainIk ik(c);
  const Eigen::VectorXd q0 = (Eigen::VectorXd(7) << 0.1, 0.5, 0.1, -1.2, 0.1, 0.6, 0.2).finished();
  const Eigen::Vector3d p0 = c.tipPosition(q0);
  const PolylinePath path({p0, p0 + Eigen::Vector3d(0.1, 0.15, -0.1), p0 + Eigen::Vector3d(-0.05, 0.25, 0.05)}, 2.0);
  const std::vector<Eigen::Isometry3d> targets = positionTargets(path, 0.005);
  const TrackedPath tp = trackPath(ik, targets, q0);
  EXPECT_LE(tp.max_position_error, 1e-9);
  EXPECT_LE(tp.max_joint_step, 0.05);  // 5 ms of a 2 s path: continuous, no branch switch
  const Eigen::VectorXd lo = c.lowerLimits(), hi = c.upperLimits();
  Eigen::VectorXd posture = (lo + hi) / 2;
  for (int k = 0; k < tp.q.cols(); ++k) {
    const Eigen::VectorXd q = tp.q.col(k);
    EXPECT_LE((c.tipPosition(q) - targets[static_cast<std::size_t>(k)].translation()).norm(), 1e-9);
    EXPECT_TRUE((q.array() >= lo.array()).all() && (q.array() <= hi.array()).all());
    // Posture criterion stationary on the self-motion manifold: N (q_posture - q) = 0.
    const Eigen::MatrixXd j = c.jacobian(q).topRows(3);
    const Eigen::MatrixXd n = Eigen::MatrixXd::Identity(7, 7) - j.completeOrthogonalDecomposition().pseudoInverse() * j;
    EXPECT_LE((n * (posture - q)).norm(), 1e-9);
  }
}

TEST(ChainIk, JointLimitHoldsAndTheRestOfTheChainReachesTheTarget) {
  const SerialChain c = loadArmChain(armFile("seven_joint.xml"));
  IkOptions o;
  o.posture = Eigen::VectorXd::Zero(7);
  o.posture[3] = 0.2;  // the elbow's posture at its upper limit: it wants to stay there
  const ChainIk ik(c, o);
  Eigen::VectorXd q = Eigen::VectorXd::Zero(7);
  q[3] = 0.1;
  const Eigen::VectorXd goal = (Eigen::VectorXd(7) << 0.3, 0.4, -0.2, -0.9, 0.3, 0.5, 0.0).finished();
  const IkResult r = ik.solve(c.tipPosition(goal), q);
  EXPECT_TRUE(r.converged);
  EXPECT_LE(r.position_error, 1e-9);
  EXPECT_TRUE((r.q.array() >= c.lowerLimits().array()).all() && (r.q.array() <= c.upperLimits().array()).all());
}

TEST(ChainIk, CompactFourJointArmWithOffsetsOnAPositionPath) {
  const SerialChain c = loadArmChain(armFile("compact4.xml"));
  const ChainIk ik(c);
  const Eigen::VectorXd q0 = (Eigen::VectorXd(4) << 0.0, 0.6, -1.4, 0.0).finished();
  const Eigen::Vector3d p0 = c.tipPosition(q0);
  const PolylinePath path({p0, p0 + Eigen::Vector3d(0.0, 0.12, 0.0), p0 + Eigen::Vector3d(0.04, 0.12, -0.05)}, 1.5);
  const std::vector<Eigen::Isometry3d> targets = positionTargets(path, 0.005);
  const TrackedPath tp = trackPath(ik, targets, q0);
  EXPECT_LE(tp.max_position_error, 1e-9);
  EXPECT_LE(tp.max_joint_step, 0.05);
  // The tip is on the roll axis: roll does not move it and stays at its posture (0).
  EXPECT_LE(tp.q.row(3).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(ChainPaths, SixJointArmOnAPoseLineRoundTripsAndRatesAreConsistent) {
  const SerialChain c = loadArmChain(armFile("six_joint.urdf"));
  const Eigen::VectorXd q0 = (Eigen::VectorXd(6) << 0.1, 0.4, -1.2, 0.2, 0.7, 0.1).finished();
  const Eigen::Isometry3d a = c.tipPose(q0);
  Eigen::Isometry3d b = a;
  b.translation() += Eigen::Vector3d(0.05, 0.2, -0.05);
  b.linear() = Eigen::AngleAxisd(0.4, Eigen::Vector3d(0.2, 1.0, 0.3).normalized()).toRotationMatrix() * a.linear();
  const LinePosePath path(a, b, 2.0);
  const BaseGrid grid = paperGrid(0.005, 2.0);
  const JointPath jp = sampleJointPath(path, c, grid, q0);
  for (int k = 0; k < grid.samples; ++k) {
    const double t = grid.time(k);
    const Eigen::Isometry3d want = path.pose(t), got = c.tipPose(jp.q.col(k));
    EXPECT_LE((want.translation() - got.translation()).norm(), 1e-9);
    EXPECT_LE(orientationError(want.linear(), got.linear()).norm(), 1e-9);
    EXPECT_LE((c.jacobian(jp.q.col(k)) * jp.qd.col(k) - path.velocity(t)).norm(), 1e-9);
  }
  // qd is the time derivative of q (IK at t +- h, h = 1e-4 s), qdd satisfies
  // [p''; w'] = J qdd + Jdot qd (Jdot qd itself is checked by differences above).
  const ChainIk ik(c, [] { IkOptions o; o.task = IkTask::Pose; return o; }());
  for (int k = 10; k < grid.samples - 10; k += 37) {
    const double t = grid.time(k), h = 1e-4;
    const Eigen::VectorXd qp = ik.solve(path.pose(t + h), jp.q.col(k)).q, qm = ik.solve(path.pose(t - h), jp.q.col(k)).q;
    EXPECT_LE(((qp - qm) / (2 * h) - jp.qd.col(k)).norm(), 1e-6);
    const Eigen::VectorXd acc = c.jacobian(jp.q.col(k)) * jp.qdd.col(k) + c.jacobianDotTimesVelocity(jp.q.col(k), jp.qd.col(k));
    EXPECT_LE((acc - path.acceleration(t)).norm(), 1e-9);
  }
  // The pose path refuses chains of fewer than 6 joints.
  EXPECT_THROW(sampleJointPath(path, loadArmChain(armFile("compact4.xml")), grid, Eigen::VectorXd::Zero(4)),
               std::invalid_argument);
}

// Redundant chains: q from the posture IK, qd and qdd from the Lagrange system
// (chain_paths.hpp), checked against FK, central differences of the sampled
// q and qd, and the posture stationarity.
template <typename Path>
void expectConsistentRedundantSampling(const SerialChain& c, const Path& path, const JointPath& jp, int task_rows,
                                       const Eigen::VectorXd& posture) {
  const BaseGrid& grid = jp.grid;
  const double dt = grid.dt;
  double worst_qd = 0.0, worst_qdd = 0.0, scale_qd = 0.0, scale_qdd = 0.0;
  for (int k = 0; k < grid.samples; ++k) {
    const double t = std::min(grid.time(k), path.duration());
    const Eigen::VectorXd q = jp.q.col(k), qd = jp.qd.col(k), qdd = jp.qdd.col(k);
    const Eigen::MatrixXd j = c.jacobian(q).topRows(task_rows);
    Eigen::VectorXd v, a, x_err(task_rows);
    if constexpr (std::is_same_v<Path, LinePosePath>) {
      v = path.velocity(t);
      a = path.acceleration(t);
      x_err << path.pose(t).translation() - c.tipPosition(q),
          orientationError(path.pose(t).linear(), c.tipPose(q).linear());
    } else {
      v = path.velocity(t);
      a = path.acceleration(t);
      x_err = path.position(t) - c.tipPosition(q);
    }
    EXPECT_LE(x_err.norm(), 1e-9) << "FK round trip at t = " << t;
    EXPECT_LE((j * qd - v).norm(), 1e-9) << "J qd = x' at t = " << t;
    EXPECT_LE((j * qdd + c.jacobianDotTimesVelocity(q, qd).topRows(task_rows) - a).norm(), 1e-9)
        << "J qdd + Jdot qd = x'' at t = " << t;
    // Stationary posture: (q - q_posture) in the row space of J.
    const Eigen::VectorXd dev = q - posture;
    const Eigen::VectorXd mu = (j * j.transpose()).ldlt().solve(j * dev);
    EXPECT_LE((dev - j.transpose() * mu).norm(), 1e-8);
    if (k == 0 || k == grid.samples - 1) continue;
    const Eigen::VectorXd qd_fd = (jp.q.col(k + 1) - jp.q.col(k - 1)) / (2 * dt);
    const Eigen::VectorXd qdd_fd = (jp.qd.col(k + 1) - jp.qd.col(k - 1)) / (2 * dt);
    worst_qd = std::max(worst_qd, (qd_fd - qd).cwiseAbs().maxCoeff());
    worst_qdd = std::max(worst_qdd, (qdd_fd - qdd).cwiseAbs().maxCoeff());
    scale_qd = std::max(scale_qd, qd.cwiseAbs().maxCoeff());
    scale_qdd = std::max(scale_qdd, qdd.cwiseAbs().maxCoeff());
  }
  // Central differences at dt = 1 ms: O(dt^2) truncation, far above the
  // IK's 1e-12 and far below an inconsistency (a wrong term is O(1)).
  EXPECT_GT(scale_qd, 0.05);
  EXPECT_LE(worst_qd, 1e-4 * scale_qd) << "qd vs central differences of q (max |qd| " << scale_qd << ")";
  EXPECT_LE(worst_qdd, 1e-3 * scale_qdd) << "qdd vs central differences of qd (max |qdd| " << scale_qdd << ")";
}

TEST(ChainPaths, RedundantChainsOnPositionPathsHaveConsistentRates) {
  struct Case { const char* model; Eigen::VectorXd q0; Eigen::Vector3d d1; };
  const std::vector<Case> cases = {
      {"seven_joint.xml", (Eigen::VectorXd(7) << 0.1, 0.5, 0.1, -1.2, 0.1, 0.6, 0.2).finished(),
       {0.1, 0.15, -0.1}},
      {"six_joint.urdf", (Eigen::VectorXd(6) << 0.1, 0.4, -1.2, 0.2, 0.7, 0.1).finished(), {0.05, 0.2, -0.05}},
      {"compact4.xml", (Eigen::VectorXd(4) << 0.0, 0.6, -1.4, 0.0).finished(), {0.04, 0.12, -0.05}},
  };
  for (const Case& cs : cases) {
    SCOPED_TRACE(cs.model);
    const SerialChain c = loadArmChain(armFile(cs.model));
    const ChainIk ik(c);
    // Start on the posture solution through the first point (the sampler warm-starts from it).
    const Eigen::Vector3d p0 = c.tipPosition(cs.q0);
    const Eigen::VectorXd q_start = ik.solve(p0, cs.q0).q;
    // One segment: smooth in time (a corner's jerk jump would dominate the differences there).
    const PolylinePath path({p0, p0 + cs.d1}, 1.0);
    const JointPath jp = sampleJointPath(path, c, paperGrid(0.001, 1.0), q_start);
    expectConsistentRedundantSampling(c, path, jp, 3, ik.posture());
  }
}

TEST(ChainPaths, SevenJointArmOnAPoseLineHasConsistentRates) {
  const SerialChain c = loadArmChain(armFile("seven_joint.xml"));
  IkOptions o;
  o.task = IkTask::Pose;
  const ChainIk ik(c, o);
  const Eigen::VectorXd q0 = (Eigen::VectorXd(7) << 0.1, 0.5, 0.1, -1.2, 0.1, 0.6, 0.2).finished();
  const Eigen::Isometry3d a = c.tipPose(ik.solve(c.tipPose(q0), q0).q);
  Eigen::Isometry3d b = a;
  b.translation() += Eigen::Vector3d(0.05, 0.1, -0.05);
  b.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d(0.2, 1.0, 0.3).normalized()).toRotationMatrix() * a.linear();
  const LinePosePath path(a, b, 1.0);
  const JointPath jp = sampleJointPath(path, c, paperGrid(0.001, 1.0), ik.solve(a, q0).q, o);
  expectConsistentRedundantSampling(c, path, jp, 6, ik.posture());
}

TEST(ChainPaths, JacobianTransposeDerivativeMatchesDifferencesOfTheJacobian) {
  std::mt19937 rng(7);
  for (const char* model : {"seven_joint.xml", "six_joint.urdf"}) {
    const SerialChain c = loadArmChain(armFile(model));
    const Eigen::VectorXd q = randomQ(c, rng), qd = randomQ(c, rng);
    const Eigen::VectorXd mu = (Eigen::VectorXd(6) << 0.3, -0.7, 0.2, 0.5, 0.1, -0.4).finished();
    const double h = 1e-6;
    // (dJ/dt)^T mu along qd by central differences of the Jacobian.
    const Eigen::MatrixXd jdot = (c.jacobian(q + h * qd) - c.jacobian(q - h * qd)) / (2 * h);
    EXPECT_LE((jacobianTransposeDerivative(c, q, mu, 6) * qd - jdot.transpose() * mu).norm(), 1e-8) << model;
    EXPECT_LE((jacobianTransposeDerivative(c, q, mu.head<3>(), 3) * qd - jdot.topRows(3).transpose() * mu.head<3>()).norm(),
              1e-8)
        << model;
  }
}

TEST(Arm, ThePaperModelKeepsItsClosedFormAndOtherChainsTheirOwnKinematics) {
  const Arm paper(loadArmChain(armFile("paper_arm.xml")), true);
  ASSERT_TRUE(paper.closedForm());
  const YawPitchPitchArm closed(*paper.closedForm());
  const Eigen::Vector3d q(0.3, 0.5, -1.4);
  EXPECT_TRUE(paper.tipPosition(q) == closed.forward(q));  // bit for bit: the closed form itself
  // The typed geometry and its chain describe the same arm.
  const Arm typed{ArmGeometry{}};
  EXPECT_LE((typed.chain().tipPosition(q) - closed.forward(q)).norm(), 1e-15);
  EXPECT_EQ(yawPitchPitchGeometry(yawPitchPitchChain(ArmGeometry{})).l2, ArmGeometry{}.l2);
  const Arm four(loadArmChain(armFile("compact4.xml")), true);
  EXPECT_FALSE(four.closedForm());
  const Eigen::VectorXd q4 = (Eigen::VectorXd(4) << 0.1, -0.7, -0.5, 0.2).finished();
  EXPECT_TRUE(four.tipPosition(q4) == four.chain().tipPosition(q4));
  EXPECT_EQ(four.qStart().size(), 4);
  EXPECT_THROW(four.tipPosition(q), std::invalid_argument);
  EXPECT_THROW(Arm(loadArmChain(armFile("compact4.xml")), true, {}, Eigen::VectorXd::Zero(3)), std::invalid_argument);
}

TEST(ChainPaths, JointWaypointPathPassesItsWaypointsAtRest) {
  const std::vector<Eigen::VectorXd> w = {Eigen::Vector4d(0, 0, 0, 0), Eigen::Vector4d(0.5, -0.2, 0.1, 1.0),
                                          Eigen::Vector4d(0.2, 0.3, -0.4, 0.5)};
  const JointWaypointPath path(w, 3.0);
  for (int i = 0; i < 3; ++i) {
    EXPECT_LE((path.position(path.waypointTime(i)) - w[static_cast<std::size_t>(i)]).norm(), 1e-15);
    EXPECT_LE(path.velocity(path.waypointTime(i)).norm(), 1e-12);
  }
  // Busiest joint moves 1.0 then 0.5 rad: segment times 2 s and 1 s.
  EXPECT_NEAR(path.waypointTime(1), 2.0, 1e-12);
  const JointPath jp = path.sample(paperGrid(0.01, 3.0));
  for (int k = 1; k + 1 < jp.grid.samples; ++k) {
    EXPECT_LE(((jp.q.col(k + 1) - jp.q.col(k - 1)) / 0.02 - jp.qd.col(k)).norm(), 1e-3);
  }
  EXPECT_THROW(JointWaypointPath({w[0], w[0]}, 1.0), std::invalid_argument);
}

}  // namespace
}  // namespace undertow::kinematics
