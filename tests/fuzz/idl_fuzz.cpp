// libFuzzer target: the IDL sample validators (dds::check) and the
// conversions behind them, on samples built from the fuzzer's bytes
// (structured: right, off-by-one and empty sizes; NaN, Inf, huge, negative
// and ordinary values). Invariants:
//   - check() never throws or crashes, whatever the sample;
//   - a sample check() accepts converts (toCore) without an exception (a
//     DynamicsSignature carrying a failure is accepted and not converted);
//   - a TrialRequest that check() and gateway::validateTrialRequest accept
//     holds only finite values, gains >= 0, u_min < u_max, q_min < q_max,
//     qd_max > 0, a positive period and a feedforward inside the current
//     limits: nothing non-finite or out of range reaches the control loop;
//   - an accepted JointState has finite values of equal sizes.
#include <fuzzer/FuzzedDataProvider.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "undertow/dds_runtime/conversions.hpp"
#include "undertow/dds_runtime/conversions_gateway.hpp"
#include "undertow/gateway/trial.hpp"

namespace {

using namespace undertow;

void require(bool ok) {
  if (!ok) __builtin_trap();
}

double number(FuzzedDataProvider& f) {
  static const double kPool[] = {0.0, 1.0, -1.0, 0.001, 0.3, 1.2, -1.2, 2.5, 6.0, 1e30, -1e30, 1e-300,
                                 std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity(),
                                 -std::numeric_limits<double>::infinity()};
  if (f.ConsumeIntegralInRange<int>(0, 7) == 0) return f.ConsumeFloatingPoint<double>();
  const double base = kPool[f.ConsumeIntegralInRange<std::size_t>(0, sizeof kPool / sizeof kPool[0] - 1)];
  return base;
}

/// `n`, sometimes one more or less, sometimes 0.
std::size_t size(FuzzedDataProvider& f, std::size_t n) {
  switch (f.ConsumeIntegralInRange<int>(0, 15)) {
    case 0: return 0;
    case 1: return n + 1;
    case 2: return n > 0 ? n - 1 : 0;
    default: return n;
  }
}

std::vector<double> vec(FuzzedDataProvider& f, std::size_t n) {
  std::vector<double> v(size(f, n));
  const double fill = number(f);  // mostly one value per vector, a few odd ones
  for (double& x : v) x = f.ConsumeIntegralInRange<int>(0, 5) == 0 ? number(f) : fill;
  return v;
}

idl::Matrix mat(FuzzedDataProvider& f, std::size_t rows, std::size_t cols) {
  idl::Matrix m;
  m.rows(static_cast<std::uint32_t>(size(f, rows)));
  m.cols(static_cast<std::uint32_t>(size(f, cols)));
  m.data(vec(f, static_cast<std::size_t>(m.rows()) * m.cols()));
  return m;
}

idl::TimeScale timeScale(FuzzedDataProvider& f, std::size_t samples) {
  idl::TimeScale t;
  t.kind(static_cast<idl::TimeScaleKind>(f.ConsumeIntegralInRange<int>(0, 4)));
  t.r_coefficients(vec(f, f.ConsumeIntegralInRange<std::size_t>(0, 6)));
  idl::BaseGrid g;
  g.dt_s(number(f));
  g.samples(static_cast<std::uint32_t>(size(f, samples)));
  t.grid(g);
  t.lambda_samples(vec(f, samples));
  t.dlambda_samples(vec(f, f.ConsumeBool() ? samples : 0));
  t.squared_speed_samples(vec(f, samples));
  t.squared_speed_bend(vec(f, f.ConsumeBool() && samples > 0 ? samples - 1 : 0));
  return t;
}

void trialRequest(FuzzedDataProvider& f, std::size_t n, std::size_t k) {
  idl::TrialRequest r;
  r.trial_id(f.ConsumeIntegral<std::uint64_t>());
  r.motion_id(f.ConsumeRandomLengthString(8));
  r.control_period_s(number(f));
  r.reference_q_rad(mat(f, n, k));
  r.reference_qd_rad_s(mat(f, n, k));
  r.feedforward_A(mat(f, n, k));
  r.kp_A_per_rad(vec(f, n));
  r.kd_A_s_per_rad(vec(f, n));
  r.current_min_A(vec(f, n));
  r.current_max_A(vec(f, n));
  r.position_min_rad(vec(f, n));
  r.position_max_rad(vec(f, n));
  r.velocity_max_rad_s(vec(f, n));
  r.abort_on_saturation(f.ConsumeBool());
  if (!dds::check(r).empty()) return;
  const gateway::TrialRequest core = dds::toCore(r);
  if (!gateway::validateTrialRequest(core, static_cast<int>(n)).empty()) return;
  require(core.period_s > 0.0 && std::isfinite(core.period_s));
  require(core.q_ref.allFinite() && core.qd_ref.allFinite() && core.u_ff.allFinite());
  for (int j = 0; j < core.joints(); ++j) {
    require(std::isfinite(core.kp[j]) && core.kp[j] >= 0.0 && std::isfinite(core.kd[j]) && core.kd[j] >= 0.0);
    require(std::isfinite(core.u_min[j]) && std::isfinite(core.u_max[j]) && core.u_min[j] < core.u_max[j]);
    require(std::isfinite(core.q_min[j]) && std::isfinite(core.q_max[j]) && core.q_min[j] < core.q_max[j]);
    require(std::isfinite(core.qd_max[j]) && core.qd_max[j] > 0.0);
    for (int s = 0; s < core.samples(); ++s) {
      require(core.u_ff(j, s) >= core.u_min[j] && core.u_ff(j, s) <= core.u_max[j]);
    }
  }
}

void planRequest(FuzzedDataProvider& f, std::size_t n, std::size_t k) {
  idl::PlanRequest r;
  r.request_id(f.ConsumeIntegral<std::uint64_t>());
  r.current_min_A(vec(f, n));
  r.current_max_A(vec(f, n));
  r.velocity_max_rad_s(vec(f, f.ConsumeBool() ? n : 0));
  r.lambda_min(number(f));
  r.lambda_max(number(f));
  if (f.ConsumeBool()) {
    r.current_min_path_A(mat(f, n, k));
    r.current_max_path_A(mat(f, n, k));
  }
  r.x_start_min(number(f));
  r.x_start_max(number(f));
  r.x_end_min(number(f));
  r.x_end_max(number(f));
  r.subdivision(f.ConsumeIntegralInRange<std::uint32_t>(0, 80));
  r.current_rate_max_A_s(number(f));
  r.bend_passes(f.ConsumeIntegralInRange<std::int32_t>(-3, 6));
  if (dds::check(r).empty()) {
    (void)dds::toCore(r);
    const PlannerOptions base;  // bend passes 1: a rate limit with -1 is refused
    if (dds::check(r, base).empty()) {
      const PlannerOptions o = dds::toCore(r, base);
      require(o.subdivision >= 1 && o.subdivision <= 64 && o.current_rate_max > 0.0);
      require(o.bend_passes >= 0 && o.bend_passes <= 4);
      require(std::isinf(o.current_rate_max) || o.bend_passes == 0);
    }
  }
}

void signature(FuzzedDataProvider& f, std::size_t n, std::size_t k) {
  idl::DynamicsSignature s;
  s.path_id("fuzz");
  s.round(f.ConsumeIntegralInRange<std::uint32_t>(0, 3));
  if (f.ConsumeIntegralInRange<int>(0, 7) == 0) s.failure("failed");
  s.lambda_min_samples(vec(f, f.ConsumeBool() ? k : 0));
  idl::BaseGrid g;
  g.dt_s(number(f));
  g.samples(static_cast<std::uint32_t>(size(f, k)));
  s.grid(g);
  s.f1_A(mat(f, n, k));
  s.f2_A(mat(f, n, k));
  s.f3_A(mat(f, n, k));
  s.f4_A(mat(f, n, k));
  s.condition_number(number(f));
  if (dds::check(s).empty() && s.failure().empty()) (void)dds::toCore(s);  // a failed one is refused by design
}

void pattern(FuzzedDataProvider& f, std::size_t n, std::size_t k) {
  idl::LearnedPattern p;
  p.motion_id(f.ConsumeBool() ? std::string("r1") : f.ConsumeRandomLengthString(8));
  p.time_scale(timeScale(f, k));
  p.period_s(number(f));
  p.pattern_A(mat(f, n, k));
  p.learning_curve_rms_mm(vec(f, f.ConsumeIntegralInRange<std::size_t>(0, 4)));
  p.learning_curve_rms_rad(vec(f, p.learning_curve_rms_mm().size()));
  p.trial_wall_s(vec(f, p.learning_curve_rms_mm().size()));
  p.iterations(static_cast<std::uint32_t>(p.learning_curve_rms_mm().size()));
  if (dds::check(p).empty()) (void)dds::toCore(p);
}

void jointState(FuzzedDataProvider& f, std::size_t n) {
  idl::JointState s;
  s.source("gateway");
  s.time_s(number(f));
  s.q_rad(vec(f, n));
  s.qd_rad_s(vec(f, n));
  s.u_A(vec(f, n));
  if (!dds::check(s).empty()) return;
  require(s.qd_rad_s().size() == s.q_rad().size() && s.u_A().size() == s.q_rad().size());
  for (const auto* v : {&s.q_rad(), &s.qd_rad_s(), &s.u_A()}) {
    for (double x : *v) require(std::isfinite(x));
  }
}

void small(FuzzedDataProvider& f) {
  idl::CampaignCommand c;
  c.command_id(f.ConsumeIntegral<std::uint64_t>());
  c.kind(static_cast<idl::CampaignCommandKind>(f.ConsumeIntegralInRange<int>(0, 5)));
  c.issuer(f.ConsumeRandomLengthString(64));
  (void)dds::check(c);
  idl::Heartbeat h;
  h.service(f.ConsumeRandomLengthString(16));
  h.state(static_cast<idl::HealthState>(f.ConsumeIntegralInRange<int>(0, 7)));
  h.activity(static_cast<idl::ServiceActivity>(f.ConsumeIntegralInRange<int>(0, 5)));
  h.error(static_cast<idl::ServiceError>(f.ConsumeIntegralInRange<int>(0, 7)));
  h.interface_version(f.ConsumeIntegral<std::uint32_t>());
  (void)dds::check(h);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size_bytes) {
  FuzzedDataProvider f(data, size_bytes);
  const std::size_t n = f.ConsumeIntegralInRange<std::size_t>(1, 4);
  const std::size_t k = f.ConsumeIntegralInRange<std::size_t>(2, 24);
  switch (f.ConsumeIntegralInRange<int>(0, 5)) {
    case 0: trialRequest(f, n, k); break;
    case 1: planRequest(f, n, k); break;
    case 2: signature(f, n, k); break;
    case 3: pattern(f, n, k); break;
    case 4: jointState(f, n); break;
    default: small(f); break;
  }
  return 0;
}
