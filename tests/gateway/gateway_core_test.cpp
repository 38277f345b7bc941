// Gateway core on the MuJoCo backend: validation, lifecycle, sensor/actuator
// realism, determinism, limits and hold, saturation, allocation-free loop.
#include <pthread.h>
#include <sched.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "../support/test_support.hpp"
#include "../plant/base_path.hpp"
#include "undertow/config/node.hpp"
#include "undertow/gateway/gateway_config.hpp"
#include "undertow/gateway/hardware_backend.hpp"
#include "undertow/gateway/link_watchdog.hpp"
#include "undertow/gateway/mujoco_backend.hpp"
#include "undertow/gateway/trial_runner.hpp"
#include "undertow/plant/underwater_arm_plant.hpp"

// ---- allocation counter: interpose malloc & co (operator new and Eigen both end here)
#if !defined(__SANITIZE_ADDRESS__)
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
}
namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
}  // namespace
extern "C" {
void* malloc(std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, size);
}
}
#define UNDERTOW_COUNTS_ALLOCATIONS 1
#endif

namespace undertow::gateway {
namespace {

using undertow::test::sourceDir;

MujocoBackendOptions options(std::uint64_t seed = 1) {
  MujocoBackendOptions o;
  o.plant_config = sourceDir() + "/config/arm/paper_arm.yaml";
  o.seed = seed;
  return o;
}

std::unique_ptr<MujocoBackend> activeBackend(const MujocoBackendOptions& o) {
  auto b = std::make_unique<MujocoBackend>();
  EXPECT_TRUE(b->configure(o)) << b->lastError();
  EXPECT_TRUE(b->activate()) << b->lastError();
  return b;
}

// Hold still at q0 for `samples` periods with PD only.
TrialRequest holdRequest(int samples, const Eigen::Vector3d& q0 = Eigen::Vector3d(0.1, 0.2, -1.5)) {
  TrialRequest r;
  r.period_s = 0.001;
  r.q_ref = q0.replicate(1, samples);
  r.qd_ref = Eigen::MatrixXd::Zero(3, samples);
  r.u_ff = Eigen::MatrixXd::Zero(3, samples);
  r.kp = Eigen::Vector3d::Constant(5.0);
  r.kd = Eigen::Vector3d::Constant(0.3);
  r.u_min = Eigen::Vector3d::Constant(-1.0);
  r.u_max = Eigen::Vector3d::Constant(1.0);
  r.q_min = Eigen::Vector3d::Constant(-3.0);
  r.q_max = Eigen::Vector3d::Constant(3.0);
  r.qd_max = Eigen::Vector3d::Constant(5.0);
  return r;
}

// The paper's base motion with ground-truth feedforward (a tracking check).
TrialRequest baseMotionRequest(const plant::UnderwaterArmPlant& plant) {
  const test::JointPath path = test::paperBasePath(1801);
  TrialRequest r = holdRequest(1801);
  r.q_ref = path.q;
  r.qd_ref = path.qd;
  for (int k = 0; k < 1801; ++k) {
    r.u_ff.col(k) = plant.inverseDynamicsCurrent(path.q.col(k), path.qd.col(k), path.qdd.col(k));
  }
  return r;
}

TEST(Validation, AcceptsAWellFormedRequest) { EXPECT_EQ(validateTrialRequest(holdRequest(10), 3), ""); }

TEST(Validation, RejectsMalformedRequestsWithReasons) {
  struct Case {
    const char* expect;
    void (*mutate)(TrialRequest&);
  };
  const Case cases[] = {
      {"period_s", [](TrialRequest& r) { r.period_s = 0.0; }},
      {"period_s", [](TrialRequest& r) { r.period_s = std::nan(""); }},
      {"rows", [](TrialRequest& r) { r.q_ref = Eigen::MatrixXd::Zero(2, 10); }},
      {"at least 2 samples", [](TrialRequest& r) {
         r.q_ref = r.q_ref.leftCols(1).eval(); r.qd_ref = r.qd_ref.leftCols(1).eval(); r.u_ff = r.u_ff.leftCols(1).eval(); }},
      {"qd_ref", [](TrialRequest& r) { r.qd_ref = Eigen::MatrixXd::Zero(3, 9); }},
      {"u_ff", [](TrialRequest& r) { r.u_ff = Eigen::MatrixXd::Zero(3, 11); }},
      {"kp has 2", [](TrialRequest& r) { r.kp = Eigen::Vector2d(1, 1); }},
      {"q_ref has a non-finite", [](TrialRequest& r) { r.q_ref(1, 4) = std::nan(""); }},
      {"u_ff has a non-finite", [](TrialRequest& r) { r.u_ff(2, 3) = INFINITY; }},
      {"u_max has a non-finite", [](TrialRequest& r) { r.u_max[0] = INFINITY; }},
      {"kd must be >= 0", [](TrialRequest& r) { r.kd[1] = -1.0; }},
      {"u_min must be < u_max", [](TrialRequest& r) { r.u_min[2] = 1.0; }},
      {"q_min must be < q_max", [](TrialRequest& r) { r.q_min[0] = 3.0; }},
      {"qd_max must be > 0", [](TrialRequest& r) { r.qd_max[0] = 0.0; }},
      {"outside the current limits", [](TrialRequest& r) { r.u_ff(1, 7) = 1.5; }},
      {"outside the joint limits", [](TrialRequest& r) { r.q_ref(0, 2) = 3.5; }},
      {"exceeds qd_max", [](TrialRequest& r) { r.qd_ref(2, 5) = -6.0; }},
  };
  for (const Case& c : cases) {
    TrialRequest r = holdRequest(10);
    c.mutate(r);
    const std::string why = validateTrialRequest(r, 3);
    EXPECT_NE(why.find(c.expect), std::string::npos) << "expected '" << c.expect << "', got '" << why << "'";
  }
  // The runner rejects them without touching the arm.
  auto backend = activeBackend(options());
  TrialRunner runner(*backend, GatewayConfig{});
  TrialRequest bad = holdRequest(10);
  bad.u_ff(1, 7) = 1.5;
  const TrialResult res = runner.run(bad);
  EXPECT_EQ(res.status, TrialStatus::Rejected);
  EXPECT_NE(res.reason.find("sample 7"), std::string::npos) << res.reason;
  // A period the simulator cannot realise: the backend refuses to start it.
  TrialRequest odd = holdRequest(10);
  odd.period_s = 0.0015;
  const TrialResult res2 = runner.run(odd);
  EXPECT_EQ(res2.status, TrialStatus::Failed);
  EXPECT_NE(res2.reason.find("multiple"), std::string::npos) << res2.reason;
  EXPECT_EQ(backend->state(), BackendState::Active);
}

TEST(Lifecycle, FollowsTheStateMachine) {
  MujocoBackend b;
  EXPECT_EQ(b.state(), BackendState::Unconfigured);
  JointMeasurement m;
  EXPECT_FALSE(b.read(m));
  EXPECT_FALSE(b.activate());
  EXPECT_EQ(b.state(), BackendState::Error);
  EXPECT_NE(b.lastError().find("activate"), std::string::npos);
  MujocoBackendOptions bad = options();
  bad.plant_config = "/nonexistent.yaml";
  EXPECT_FALSE(b.configure(bad));
  EXPECT_EQ(b.state(), BackendState::Error);
  EXPECT_NE(b.lastError().find("nonexistent"), std::string::npos) << b.lastError();
  ASSERT_TRUE(b.configure(options()));
  EXPECT_EQ(b.state(), BackendState::Inactive);
  ASSERT_TRUE(b.activate());
  TrialRunner runner(b, GatewayConfig{});
  EXPECT_EQ(runner.run(holdRequest(5)).status, TrialStatus::Completed);
  ASSERT_TRUE(b.deactivate());
  const TrialResult res = runner.run(holdRequest(5));
  EXPECT_EQ(res.status, TrialStatus::Failed);
  EXPECT_NE(res.reason.find("not active"), std::string::npos);
}

TEST(Factory, CreatesBackendsByConfigName) {
  EXPECT_EQ(createBackend("mujoco")->kind(), "mujoco");
  try {
    createBackend("bpl_arm_v9");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("mujoco"), std::string::npos);  // lists the known ones
  }
  const std::string path = sourceDir() + "/config/gateway/gateway.yaml";
  const GatewayConfig cfg = GatewayConfig::loadFile(path);
  EXPECT_EQ(cfg.backend, "mujoco");
  EXPECT_EQ(cfg.clock, ClockMode::Fast);
  auto backend = createConfiguredBackend(config::Node::loadFile(path).child("gateway"));
  EXPECT_EQ(backend->state(), BackendState::Inactive);
  EXPECT_EQ(backend->joints(), 3);
  auto* mj = dynamic_cast<MujocoBackend*>(backend.get());
  ASSERT_NE(mj, nullptr);
  EXPECT_TRUE(mj->options().encoder_enabled);
  EXPECT_EQ(mj->options().command_delay_periods, 1);
  EXPECT_THROW(GatewayConfig::fromConfig(config::Node::loadString("clock: warp\n", "g.yaml")), config::ConfigError);
  // Trial defaults: the base motion with its ground-truth feedforward is a valid request.
  EXPECT_FALSE(cfg.has_trial_defaults);  // test-only values are not in the production file
  const GatewayConfig td = GatewayConfig::loadFile(undertow::test::sourcePath("tests/support/trial_defaults.yaml"));
  ASSERT_TRUE(td.has_trial_defaults);
  EXPECT_EQ(td.trial_defaults.joints(), 3);
  const TrialRequest base = baseMotionRequest(mj->plant());
  EXPECT_EQ(validateTrialRequest(makeTrialRequest(td.trial_defaults, base.q_ref, base.qd_ref, base.u_ff), 3), "");
  try {
    GatewayConfig::fromConfig(config::Node::loadString(
        "trial_defaults: {period_s: 0.001, kp_A_per_rad: [1, 1], kd_A_s_per_rad: [1], u_min_A: [-1, -1], "
        "u_max_A: [1, 1], q_min_rad: [-1, -1], q_max_rad: [1, 1], qd_max_rad_s: [1, 1], saturation_policy: clamp}\n",
        "g.yaml"));
    FAIL() << "kd with the wrong size accepted";
  } catch (const config::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("kd_A_s_per_rad"), std::string::npos) << e.what();
  }
}

TEST(Sensors, EncoderQuantisesAndVelocityIsEstimated) {
  auto backend = activeBackend(options());
  TrialRunner runner(*backend, GatewayConfig{});
  const TrialResult res = runner.run(baseMotionRequest(backend->plant()));
  ASSERT_EQ(res.status, TrialStatus::Completed) << res.reason;
  const double counts_per_rad = 65536.0 / (2 * M_PI);
  double worst_fraction = 0.0, worst_q = 0.0;
  for (int k = 0; k < res.q.cols(); ++k) {
    for (int j = 0; j < 3; ++j) {
      const double c = res.q(j, k) * counts_per_rad;
      worst_fraction = std::max(worst_fraction, std::abs(c - std::round(c)));
      worst_q = std::max(worst_q, std::abs(res.q(j, k) - res.q_true(j, k)));
    }
  }
  EXPECT_LT(worst_fraction, 1e-6);
  EXPECT_GT(worst_q, 0.0);
  EXPECT_LT(worst_q, 3.0 * 2 * M_PI / 65536.0);  // 0.5 count of rounding + ~0.3 count noise
  // Ground-truth feedforward + PD tracks the base motion closely despite noise and delay.
  std::printf("base motion FF(truth)+PD: rms joint error %.3g rad, max %.3g rad\n", res.rms_joint_error_rad,
              res.max_abs_joint_error_rad);
  EXPECT_LT(res.rms_joint_error_rad, 2e-3);
}

// The backend's command delay and substeps against the plant driven directly.
TEST(Actuators, CommandTakesEffectOnePeriodLater) {
  MujocoBackendOptions o = options();
  o.encoder_enabled = false;
  o.current_noise_enabled = false;
  o.command_delay_periods = 1;
  auto backend = activeBackend(o);
  TrialRunner runner(*backend, GatewayConfig{});
  TrialRequest req = holdRequest(200);
  req.period_s = 0.002;  // two plant steps per period
  for (int k = 0; k < 200; ++k) req.u_ff.col(k) = Eigen::Vector3d(0.1, 0.6, 0.1) * std::sin(0.03 * k);
  const TrialResult res = runner.run(req);
  ASSERT_EQ(res.status, TrialStatus::Completed) << res.reason;
  plant::UnderwaterArmPlant reference = plant::UnderwaterArmPlant::fromConfig(o.plant_config);
  reference.reset(req.q_ref.col(0), Eigen::Vector3d::Zero());
  for (int k = 0; k < 200; ++k) {
    ASSERT_EQ(res.q_true.col(k), reference.state().q) << "sample " << k;
    ASSERT_EQ(res.q.col(k), reference.state().q) << "encoder off: exact q";
    const Eigen::VectorXd applied = k == 0 ? Eigen::VectorXd::Zero(3) : Eigen::VectorXd(res.u.col(k - 1));
    reference.step(applied);
    reference.step(applied);
  }
}

TEST(Determinism, SameSeedSameBitsInFastMode) {
  auto a = activeBackend(options(42));
  auto b = activeBackend(options(42));
  auto c = activeBackend(options(43));
  const TrialRequest req = baseMotionRequest(a->plant());
  TrialRunner ra(*a, GatewayConfig{}), rb(*b, GatewayConfig{}), rc(*c, GatewayConfig{});
  const TrialResult x = ra.run(req), y = rb.run(req), z = rc.run(req);
  ASSERT_EQ(x.status, TrialStatus::Completed);
  auto same = [](const Eigen::MatrixXd& p, const Eigen::MatrixXd& q) {
    return p.size() == q.size() && std::memcmp(p.data(), q.data(), sizeof(double) * static_cast<std::size_t>(p.size())) == 0;
  };
  EXPECT_TRUE(same(x.q, y.q));
  EXPECT_TRUE(same(x.qd, y.qd));
  EXPECT_TRUE(same(x.u, y.u));
  EXPECT_TRUE(same(x.q_true, y.q_true));
  EXPECT_FALSE(same(x.u, z.u));  // the noise is really there
}

TEST(Limits, JointLimitViolationAbortsIntoHold) {
  auto backend = activeBackend(options());
  GatewayConfig cfg;
  cfg.hold_time_s = 1.0;
  TrialRunner runner(*backend, cfg);
  TrialRequest req = holdRequest(2000, Eigen::Vector3d(0.0, 0.0, -1.5));
  req.kp.setZero();
  req.kd.setZero();
  req.u_ff.row(1).setConstant(0.95);  // drives joint 2 up, beyond its limit
  req.q_max[1] = 0.3;
  const TrialResult res = runner.run(req);
  ASSERT_EQ(res.status, TrialStatus::Aborted);
  EXPECT_NE(res.reason.find("position"), std::string::npos) << res.reason;
  EXPECT_NE(res.reason.find("joint 1"), std::string::npos) << res.reason;
  ASSERT_GT(res.samples_completed, 0);
  ASSERT_LT(res.samples_completed, 2000);
  const int k = res.samples_completed;
  EXPECT_GT(res.q(1, k), 0.3);  // the violating measurement is recorded
  EXPECT_TRUE(std::isnan(res.u(1, k)));
  EXPECT_TRUE(std::isnan(res.q(1, std::min(k + 1, 1999))) || k == 1999);
  ASSERT_EQ(res.hold_q.cols(), 1000);
  EXPECT_LE(res.hold_u.cwiseAbs().maxCoeff(), 1.0);  // hold current limited

  // With PD gains the hold keeps the arm near the abort position and at rest.
  // Equilibrium of FF 0.95 A against weight and PD around q_ref = 0.25 is ~0.27 rad > q_max.
  TrialRequest req2 = holdRequest(3000, Eigen::Vector3d(0.0, 0.25, -1.5));
  req2.kp.setConstant(20.0);
  req2.kd.setConstant(0.5);
  req2.u_ff.row(1).setConstant(0.95);
  req2.q_max[1] = 0.26;
  const TrialResult res2 = runner.run(req2);
  ASSERT_EQ(res2.status, TrialStatus::Aborted) << res2.reason;
  const int k2 = res2.samples_completed;
  // Feedforward off in hold: the current is the PD alone (reproduced from the record).
  for (int h = 1; h < 1000; h += 97) {
    const Eigen::Vector3d pd = (req2.kp.cwiseProduct(res2.q.col(k2) - res2.hold_q.col(h)) -
                                req2.kd.cwiseProduct(res2.hold_qd.col(h))).cwiseMax(-1.0).cwiseMin(1.0);
    EXPECT_LT((pd - res2.hold_u.col(h)).cwiseAbs().maxCoeff(), 1e-12) << "hold sample " << h;
  }
  // PD without gravity compensation sags by about weight current / kp (~0.6 / 20 rad).
  EXPECT_LT(std::abs(res2.hold_q(1, 999) - res2.q(1, k2)), 0.1);
  EXPECT_LT(res2.hold_qd.col(999).cwiseAbs().maxCoeff(), 0.05);
}

// A scripted 3-joint arm: q = q0 except a NaN in joint `nan_joint` from sample
// `nan_from` on (position or velocity); a write fails at `fail_write_at`
// (once, or always); every command written is recorded.
class ScriptedBackend final : public HardwareBackend {
 public:
  std::string kind() const override { return "scripted"; }
  int joints() const override { return 3; }
  int nan_from = -1, nan_joint = 1, fail_write_at = -1;
  bool nan_velocity = false, fail_always = false;
  int activations = 0;
  std::vector<Eigen::VectorXd> written;

 protected:
  void onConfigure(const config::Node&) override {}
  void onActivate() override { ++activations; }
  void onStartTrial(const Eigen::VectorXd& q_start, double) override {
    q0_ = q_start;
    k_ = 0;
  }
  bool onRead(JointMeasurement& out) override {
    out.q = q0_;
    out.qd.setZero();
    if (nan_from >= 0 && k_ >= nan_from) (nan_velocity ? out.qd : out.q)(nan_joint) = std::nan("");
    return true;
  }
  bool onWrite(const Eigen::VectorXd& u) override {
    written.push_back(u);
    if (k_++ == fail_write_at) {
      if (!fail_always) fail_write_at = -1;
      setError("scripted: the demand watchdog had put the arm on position hold");
      return false;
    }
    return true;
  }

 private:
  Eigen::VectorXd q0_ = Eigen::VectorXd::Zero(3);
  int k_ = 0;
};

TEST(Limits, NonFiniteMeasurementFailsTheLimitChecksAndNoNonFiniteCommandIsWritten) {
  for (const bool velocity : {false, true}) {
    ScriptedBackend backend;
    ASSERT_TRUE(backend.configure(config::Node::loadString("{}", "<test>")));
    ASSERT_TRUE(backend.activate());
    backend.nan_from = 5;
    backend.nan_velocity = velocity;
    GatewayConfig cfg;
    cfg.hold_time_s = 0.01;
    TrialRunner runner(backend, cfg);
    const TrialResult res = runner.run(holdRequest(50));
    ASSERT_EQ(res.status, TrialStatus::Aborted) << res.reason;
    EXPECT_EQ(res.samples_completed, 5);
    EXPECT_NE(res.reason.find(velocity ? "velocity" : "position"), std::string::npos) << res.reason;
    EXPECT_NE(res.reason.find("joint 1"), std::string::npos) << res.reason;
    ASSERT_FALSE(backend.written.empty());
    for (const Eigen::VectorXd& u : backend.written) EXPECT_TRUE(u.allFinite()) << u.transpose();
  }
}

TEST(Recovery, ABackendFaultCostsOneTrialAndTheNextOneRecoversTheBackend) {
  ScriptedBackend backend;
  ASSERT_TRUE(backend.configure(config::Node::loadString("{}", "<test>")));
  ASSERT_TRUE(backend.activate());
  backend.fail_write_at = 3;
  TrialRunner runner(backend, GatewayConfig{});
  const TrialResult first = runner.run(holdRequest(20));
  ASSERT_EQ(first.status, TrialStatus::Failed);
  EXPECT_NE(first.reason.find("watchdog"), std::string::npos) << first.reason;
  EXPECT_EQ(backend.state(), BackendState::Error);
  const TrialResult second = runner.run(holdRequest(20));
  EXPECT_EQ(second.status, TrialStatus::Completed) << second.reason;
  EXPECT_EQ(backend.state(), BackendState::Active);
  EXPECT_EQ(backend.activations, 2);
  EXPECT_EQ(runner.recoveries(), 1);

  // A backend that fails every trial is recovered maxRecoveries() times in a row, then left in Error.
  backend.fail_write_at = 0;
  backend.fail_always = true;
  int failed_in_loop = 0;
  TrialResult last;
  for (int t = 0; t < 6; ++t) {
    last = runner.run(holdRequest(20));
    if (last.status == TrialStatus::Failed && last.reason.find("write failed") != std::string::npos) ++failed_in_loop;
  }
  EXPECT_EQ(failed_in_loop, 1 + runner.maxRecoveries());
  EXPECT_EQ(last.status, TrialStatus::Failed);
  EXPECT_NE(last.reason.find("not active"), std::string::npos) << last.reason;
  EXPECT_EQ(runner.recoveries(), 1 + runner.maxRecoveries());
}

TEST(Limits, SaturationIsClampedAndCountedOrAborts) {
  auto backend = activeBackend(options());
  TrialRunner runner(*backend, GatewayConfig{});
  TrialRequest req = holdRequest(500);
  req.kp.setConstant(200.0);  // encoder noise alone pushes the PD into its limits at times
  req.q_ref.row(1).rightCols(499).array() += 0.05;  // a step at sample 1: saturates joint 2
  const TrialResult res = runner.run(req);
  ASSERT_EQ(res.status, TrialStatus::Completed) << res.reason;
  for (int j = 0; j < 3; ++j) {
    int at_limit = 0;
    for (int k = 0; k < res.u.cols(); ++k) {
      EXPECT_LE(std::abs(res.u(j, k)), 1.0);
      if (res.u(j, k) == 1.0 || res.u(j, k) == -1.0) ++at_limit;
    }
    EXPECT_EQ(res.saturation_count[j], at_limit) << "joint " << j;
  }
  EXPECT_GT(res.saturation_count[1], 0);
  req.policy = SaturationPolicy::Abort;
  const TrialResult res2 = runner.run(req);
  EXPECT_EQ(res2.status, TrialStatus::Aborted);
  EXPECT_NE(res2.reason.find("saturation"), std::string::npos) << res2.reason;
  EXPECT_LE(res2.samples_completed, 1);
  EXPECT_EQ(res2.saturation_count.sum(), 1);
}

TEST(RealTime, PacesTheLoopByTheWallClock) {
  auto backend = activeBackend(options());
  GatewayConfig cfg;
  cfg.clock = ClockMode::RealTime;
  TrialRunner runner(*backend, cfg);
  const TrialResult res = runner.run(holdRequest(100));
  ASSERT_EQ(res.status, TrialStatus::Completed) << res.reason;
  EXPECT_GE(res.wall_time_s, 0.099);  // 100 periods of 1 ms, each started at its deadline
  EXPECT_GE(res.median_period_jitter_s, 0.0);
  EXPECT_GE(res.p99_period_jitter_s, res.median_period_jitter_s);
  EXPECT_GE(res.max_period_jitter_s, res.p99_period_jitter_s);
  // The control thread's own time per period holds its hand-off (both are
  // measured, so positive: each includes a clock read).
  EXPECT_GT(res.median_handoff_s, 0.0);
  EXPECT_GE(res.p99_handoff_s, res.median_handoff_s);
  EXPECT_GT(res.median_tick_work_s, res.median_handoff_s);
  EXPECT_GE(res.p99_tick_work_s, res.median_tick_work_s);
  std::printf("real-time 100 ms: jitter median %.1f us, p99 %.1f us, max %.1f us, overruns %d; work median %.2f us, "
              "hand-off median %.0f ns\n",
              res.median_period_jitter_s * 1e6, res.p99_period_jitter_s * 1e6, res.max_period_jitter_s * 1e6,
              res.overruns, res.median_tick_work_s * 1e6, res.median_handoff_s * 1e9);
  // Fast mode measures nothing.
  GatewayConfig fast;
  TrialRunner fast_runner(*backend, fast);
  const TrialResult quick = fast_runner.run(holdRequest(100));
  ASSERT_EQ(quick.status, TrialStatus::Completed) << quick.reason;
  EXPECT_EQ(quick.median_tick_work_s, 0.0);
  EXPECT_EQ(quick.median_handoff_s, 0.0);
}

TEST(RealTime, FifoPriorityIsAppliedOrRefusedWithAReason) {
  auto backend = activeBackend(options());
  GatewayConfig cfg;
  cfg.clock = ClockMode::RealTime;
  cfg.realtime_priority = 10;
  TrialRunner runner(*backend, cfg);
  const TrialResult res = runner.run(holdRequest(20));
  if (res.status == TrialStatus::Failed) {
    EXPECT_NE(res.reason.find("SCHED_FIFO"), std::string::npos) << res.reason;  // no permission here
  } else {
    EXPECT_EQ(res.status, TrialStatus::Completed) << res.reason;
  }
  // The thread's scheduler is restored after the trial.
  int policy = -1;
  sched_param param{};
  pthread_getschedparam(pthread_self(), &policy, &param);
  EXPECT_EQ(policy, SCHED_OTHER);
  EXPECT_THROW(GatewayConfig::fromConfig(config::Node::loadString("realtime_priority: 150\n", "g.yaml")),
               config::ConfigError);
}

#ifdef UNDERTOW_COUNTS_ALLOCATIONS
TEST(RealTime, NoAllocationInTheLoop) {
  auto backend = activeBackend(options());
  TrialRunner runner(*backend, GatewayConfig{});
  const TrialRequest req = baseMotionRequest(backend->plant());
  TrialResult result;
  runner.run(req, result);  // sizes the storage
  ASSERT_EQ(result.status, TrialStatus::Completed);
  g_allocations = 0;
  g_counting = true;
  runner.run(req, result);
  g_counting = false;
  EXPECT_EQ(result.status, TrialStatus::Completed);
  EXPECT_EQ(g_allocations.load(), 0) << "heap allocations during a 1801-sample run()";
  // The counter works: a fresh result must allocate.
  g_allocations = 0;
  g_counting = true;
  TrialResult fresh;
  runner.run(req, fresh);
  g_counting = false;
  EXPECT_GT(g_allocations.load(), 0);
}
#endif

}  // namespace
}  // namespace undertow::gateway

namespace undertow::gateway {
namespace {

using undertow::test::sameBits;

TEST(Determinism, PerTrialNoiseDoesNotDependOnEarlierTrials) {
  auto a = activeBackend(options(7));
  auto b = activeBackend(options(7));
  const TrialRequest first = holdRequest(300);
  const TrialRequest second = baseMotionRequest(a->plant());
  TrialRunner ra(*a, GatewayConfig{}), rb(*b, GatewayConfig{});
  ra.run(first);
  const TrialResult x = ra.run(second);  // after another trial
  const TrialResult y = rb.run(second);  // first trial of its backend
  ASSERT_EQ(x.status, TrialStatus::Completed);
  EXPECT_TRUE(sameBits(x.q, y.q));
  EXPECT_TRUE(sameBits(x.u, y.u));
  // The continuous stream (the old behaviour) does depend on history.
  MujocoBackendOptions cont = options(7);
  cont.noise_per_trial = false;
  auto c = activeBackend(cont);
  auto d = activeBackend(cont);
  TrialRunner rc(*c, GatewayConfig{}), rd(*d, GatewayConfig{});
  rc.run(first);
  EXPECT_FALSE(sameBits(rc.run(second).u, rd.run(second).u));
}

TEST(Determinism, TrialContentKeyChangesWithAnyNumber) {
  const TrialRequest r = holdRequest(50);
  TrialRequest copy = r;
  EXPECT_EQ(trialContentKey(r), trialContentKey(copy));
  copy.u_ff(2, 49) += 1e-12;
  EXPECT_NE(trialContentKey(r), trialContentKey(copy));
  copy = r;
  copy.kd[0] = 0.31;
  EXPECT_NE(trialContentKey(r), trialContentKey(copy));
}

TEST(Abort, SignalRaisedBeforeTheTrialHoldsTheStart) {
  auto backend = activeBackend(options());
  GatewayConfig cfg;
  cfg.hold_time_s = 0.2;
  TrialRunner runner(*backend, cfg);
  AbortSignal signal;
  runner.setAbortSignal(&signal);
  signal.trigger("test: link lost");
  signal.trigger("second reason is ignored");
  const TrialResult r = runner.run(holdRequest(500));
  ASSERT_EQ(r.status, TrialStatus::Aborted);
  EXPECT_EQ(r.reason, "abort requested: test: link lost");
  EXPECT_EQ(r.samples_completed, 0);
  ASSERT_EQ(r.hold_q.cols(), 200);
  EXPECT_GT(r.abort_signal_ns, 0);
  EXPECT_GE(r.hold_start_ns, r.abort_signal_ns);
  EXPECT_LE(r.hold_u.cwiseAbs().maxCoeff(), 1.0);
  // The hold's PD targets the trial's start pose (no measurement of the trial
  // exists yet): its current is reproduced from the record.
  const TrialRequest req = holdRequest(500);
  for (int h = 0; h < 200; h += 37) {
    const Eigen::Vector3d pd = (req.kp.cwiseProduct(req.q_ref.col(0) - r.hold_q.col(h)) -
                                req.kd.cwiseProduct(r.hold_qd.col(h))).cwiseMax(req.u_min).cwiseMin(req.u_max);
    EXPECT_LT((pd - r.hold_u.col(h)).cwiseAbs().maxCoeff(), 1e-12) << "hold sample " << h;
  }
  signal.reset();
  EXPECT_FALSE(signal.triggered());
  EXPECT_EQ(runner.run(holdRequest(100)).status, TrialStatus::Completed);
}

TEST(Abort, SignalFromAnotherThreadStopsARealTimeTrialMidway) {
  auto backend = activeBackend(options());
  GatewayConfig cfg;
  cfg.clock = ClockMode::RealTime;
  cfg.hold_time_s = 0.1;
  TrialRunner runner(*backend, cfg);
  AbortSignal signal;
  runner.setAbortSignal(&signal);
  const TrialRequest req = baseMotionRequest(backend->plant());  // 1.8 s
  std::thread t([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    signal.trigger("watchdog: test");
  });
  const TrialResult r = runner.run(req);
  t.join();
  ASSERT_EQ(r.status, TrialStatus::Aborted) << r.reason;
  EXPECT_NE(r.reason.find("watchdog: test"), std::string::npos);
  EXPECT_GT(r.samples_completed, 0);
  EXPECT_LT(r.samples_completed, req.samples());
  EXPECT_TRUE(std::isnan(r.u(0, r.samples_completed)));  // nothing applied after the signal
  EXPECT_GE(r.hold_start_ns, r.abort_signal_ns);
  EXPECT_GE(r.abort_ns, r.abort_signal_ns);
  for (int j = 0; j < 3; ++j) {
    EXPECT_LE(r.hold_u.row(j).maxCoeff(), req.u_max[j]);
    EXPECT_GE(r.hold_u.row(j).minCoeff(), req.u_min[j]);
  }
}

TEST(LinkWatchdog, LostOnlyWhenEveryPeerIsSilent) {
  const std::int64_t ms = 1000000;
  LinkWatchdog w({"learning", "supervisor"}, 150);
  w.arm(1000 * ms);
  EXPECT_FALSE(w.check(1100 * ms).lost);  // armed 100 ms ago, nobody heard yet
  EXPECT_TRUE(w.check(1151 * ms).lost);
  EXPECT_TRUE(w.beat("learning", 1140 * ms));
  EXPECT_FALSE(w.beat("planner", 1300 * ms));  // not watched
  EXPECT_FALSE(w.check(1200 * ms).lost);
  w.beat("supervisor", 1250 * ms);
  EXPECT_FALSE(w.check(1399 * ms).lost);  // supervisor still recent, learning silent
  const auto s = w.check(1401 * ms);
  EXPECT_TRUE(s.lost);
  EXPECT_EQ(s.silent_ms, 151);
  EXPECT_THROW(LinkWatchdog({}, 100), std::invalid_argument);
  EXPECT_THROW(LinkWatchdog({"a", "a"}, 100), std::invalid_argument);
  EXPECT_THROW(LinkWatchdog({"a"}, 0), std::invalid_argument);
}

TEST(AbortSignal, FirstReasonWinsAndIsTruncatedSafely) {
  AbortSignal s;
  EXPECT_STREQ(s.reason(), "");
  std::string longer(1000, 'x');
  s.trigger(longer.c_str());
  EXPECT_EQ(std::strlen(s.reason()), static_cast<std::size_t>(AbortSignal::kMaxReason - 1));
  s.trigger("other");
  EXPECT_EQ(s.reason()[0], 'x');
}

}  // namespace
}  // namespace undertow::gateway
