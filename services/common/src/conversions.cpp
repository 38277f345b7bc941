#include "undertow/dds_runtime/conversions.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <tuple>
#include <stdexcept>

namespace undertow::dds {

namespace {
void throwIf(const std::string& why) {
  if (!why.empty()) throw std::invalid_argument(why);
}
std::string firstNonEmpty(std::initializer_list<std::string> l) {
  for (const auto& s : l) {
    if (!s.empty()) return s;
  }
  return {};
}
}  // namespace

idl::Matrix toIdl(const Eigen::MatrixXd& m) {
  idl::Matrix out;
  out.rows(static_cast<uint32_t>(m.rows()));
  out.cols(static_cast<uint32_t>(m.cols()));
  out.data().assign(m.data(), m.data() + m.size());
  return out;
}

std::string checkMatrix(const idl::Matrix& m, const std::string& field, long expected_rows, long expected_cols) {
  const unsigned long long need = static_cast<unsigned long long>(m.rows()) * m.cols();
  if (need != m.data().size()) {
    return field + ": " + std::to_string(m.rows()) + " x " + std::to_string(m.cols()) + " needs " +
           std::to_string(need) + " values, got " + std::to_string(m.data().size());
  }
  if (expected_rows >= 0 && static_cast<long>(m.rows()) != expected_rows) {
    return field + ": expected " + std::to_string(expected_rows) + " rows (joints), got " + std::to_string(m.rows());
  }
  if (expected_cols >= 0 && static_cast<long>(m.cols()) != expected_cols) {
    return field + ": expected " + std::to_string(expected_cols) + " columns (samples), got " +
           std::to_string(m.cols());
  }
  for (std::size_t i = 0; i < m.data().size(); ++i) {
    if (!std::isfinite(m.data()[i])) {
      const std::size_t rows = m.rows() == 0 ? 1 : m.rows();
      return field + ": non-finite value at joint " + std::to_string(i % rows) + ", sample " +
             std::to_string(i / rows);
    }
  }
  return {};
}

std::string checkVector(const std::vector<double>& v, const std::string& field, long expected_size) {
  if (expected_size >= 0 && static_cast<long>(v.size()) != expected_size) {
    return field + ": expected " + std::to_string(expected_size) + " values, got " + std::to_string(v.size());
  }
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (!std::isfinite(v[i])) return field + ": non-finite value at index " + std::to_string(i);
  }
  return {};
}

Eigen::MatrixXd toEigen(const idl::Matrix& m, const std::string& field) {
  throwIf(checkMatrix(m, field));
  return Eigen::Map<const Eigen::MatrixXd>(m.data().data(), m.rows(), m.cols());
}

std::vector<double> toStd(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

Eigen::VectorXd toEigen(const std::vector<double>& v, const std::string& field) {
  throwIf(checkVector(v, field));
  return Eigen::Map<const Eigen::VectorXd>(v.data(), static_cast<Eigen::Index>(v.size()));
}

idl::BaseGrid toIdl(const BaseGrid& g) {
  idl::BaseGrid out;
  out.dt_s(g.dt);
  out.samples(static_cast<uint32_t>(g.samples));
  return out;
}

namespace {
std::string checkGrid(const idl::BaseGrid& g, const std::string& field) {
  if (!(std::isfinite(g.dt_s()) && g.dt_s() > 0.0)) return field + ".dt_s: expected a finite step > 0";
  if (g.samples() < 2) return field + ".samples: expected >= 2";
  return {};
}
}  // namespace

BaseGrid toCore(const idl::BaseGrid& g, const std::string& field) {
  throwIf(checkGrid(g, field));
  BaseGrid out;
  out.dt = g.dt_s();
  out.samples = static_cast<int>(g.samples());
  return out;
}

idl::TimeScale polynomialTimeScale(const std::vector<double>& r_coefficients) {
  idl::TimeScale ts;
  ts.kind(idl::TIME_SCALE_POLYNOMIAL);
  ts.r_coefficients(r_coefficients);
  return ts;
}

idl::TimeScale sampledTimeScale(const BaseGrid& grid, const Eigen::VectorXd& lambda, const Eigen::VectorXd& dlambda) {
  idl::TimeScale ts;
  ts.kind(idl::TIME_SCALE_SAMPLED);
  ts.grid(toIdl(grid));
  ts.lambda_samples(toStd(lambda));
  ts.dlambda_samples(toStd(dlambda));
  return ts;
}

idl::TimeScale squaredSpeedTimeScale(const TimeScale& scale) {
  if (scale.kind() != TimeScale::Kind::SquaredSpeed) {
    throw std::invalid_argument("squaredSpeedTimeScale: " + scale.describe() + " is not a squared-speed scale");
  }
  idl::TimeScale ts;
  ts.kind(idl::TIME_SCALE_SQUARED_SPEED);
  ts.grid(toIdl(scale.grid()));
  ts.squared_speed_samples(toStd(scale.squaredSpeedSamples()));
  ts.squared_speed_bend(toStd(scale.squaredSpeedBend()));  // empty = x linear
  return ts;
}

idl::TimeScale toIdl(const TimeScale& scale, const BaseGrid& grid) {
  switch (scale.kind()) {
    case TimeScale::Kind::Uniform: {
      idl::TimeScale ts = polynomialTimeScale(scale.polynomialCoefficients());
      ts.kind(idl::TIME_SCALE_UNIFORM);
      return ts;
    }
    case TimeScale::Kind::Polynomial: return polynomialTimeScale(scale.polynomialCoefficients());
    case TimeScale::Kind::SquaredSpeed: return squaredSpeedTimeScale(scale);
    case TimeScale::Kind::Sampled: break;
  }
  Eigen::VectorXd lambda(grid.samples), dlambda(grid.samples);
  for (int k = 0; k < grid.samples; ++k) {
    lambda[k] = scale.lambda(grid.time(k));
    dlambda[k] = scale.dlambda(grid.time(k));
  }
  return sampledTimeScale(grid, lambda, dlambda);
}

namespace {
std::string checkTimeScaleShape(const idl::TimeScale& ts, const std::string& field) {
  if (ts.kind() == idl::TIME_SCALE_UNIFORM) {
    const auto& c = ts.r_coefficients();
    if (c.size() != 2 || c[0] != 0.0 || !(std::isfinite(c[1]) && c[1] > 0.0)) {
      return field + ".r_coefficients: UNIFORM expects [0, k] with k finite and > 0";
    }
    return {};
  }
  if (ts.kind() == idl::TIME_SCALE_POLYNOMIAL) {
    if (ts.r_coefficients().empty()) return field + ".r_coefficients: empty";
    return checkVector(ts.r_coefficients(), field + ".r_coefficients");
  }
  if (ts.kind() == idl::TIME_SCALE_SQUARED_SPEED) {
    return firstNonEmpty({checkGrid(ts.grid(), field + ".grid"),
                          checkVector(ts.squared_speed_samples(), field + ".squared_speed_samples",
                                      ts.grid().samples()),
                          ts.squared_speed_bend().empty()
                              ? std::string()
                              : checkVector(ts.squared_speed_bend(), field + ".squared_speed_bend (one per interval)",
                                            static_cast<long>(ts.grid().samples()) - 1)});
  }
  if (ts.kind() != idl::TIME_SCALE_SAMPLED) return field + ".kind: unknown";
  return firstNonEmpty({checkGrid(ts.grid(), field + ".grid"),
                        checkVector(ts.lambda_samples(), field + ".lambda_samples", ts.grid().samples()),
                        ts.dlambda_samples().empty()
                            ? std::string()
                            : checkVector(ts.dlambda_samples(), field + ".dlambda_samples", ts.grid().samples())});
}

// The core time scale of a well-shaped sample; throws std::invalid_argument
// for one the core refuses (e.g. a polynomial with r(0) != 0).
TimeScale buildTimeScale(const idl::TimeScale& ts, const std::string& field) {
  if (ts.kind() == idl::TIME_SCALE_UNIFORM) return TimeScale::uniform(ts.r_coefficients()[1]);
  if (ts.kind() == idl::TIME_SCALE_POLYNOMIAL) return TimeScale::polynomial(ts.r_coefficients());
  const BaseGrid grid = toCore(ts.grid(), field + ".grid");
  if (ts.kind() == idl::TIME_SCALE_SQUARED_SPEED) {
    const Eigen::VectorXd x = toEigen(ts.squared_speed_samples(), field + ".squared_speed_samples");
    if (ts.squared_speed_bend().empty()) return TimeScale::fromSquaredSpeedSamples(grid, x);
    return TimeScale::fromSquaredSpeedSamples(grid, x, toEigen(ts.squared_speed_bend(), field + ".squared_speed_bend"));
  }
  const Eigen::VectorXd lambda = toEigen(ts.lambda_samples(), field + ".lambda_samples");
  if (ts.dlambda_samples().empty()) return TimeScale::fromLambdaSamples(grid, lambda);
  return TimeScale::fromLambdaSamples(grid, lambda, toEigen(ts.dlambda_samples(), field + ".dlambda_samples"));
}

// Everything toCore refuses: a sample check() accepts always converts.
std::string checkTimeScale(const idl::TimeScale& ts, const std::string& field) {
  std::string why = checkTimeScaleShape(ts, field);
  if (!why.empty()) return why;
  try {
    (void)buildTimeScale(ts, field);
  } catch (const std::invalid_argument& e) {
    return field + ": " + e.what();
  }
  return {};
}
}  // namespace

TimeScale toCore(const idl::TimeScale& ts, const std::string& field) {
  throwIf(checkTimeScaleShape(ts, field));
  try {
    return buildTimeScale(ts, field);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(field + ": " + e.what());
  }
}

idl::DynamicsSignature toIdl(const DynamicsSignature& s, const std::string& path_id) {
  idl::DynamicsSignature out;
  out.path_id(path_id);
  out.grid(toIdl(s.grid));
  out.f1_A(toIdl(s.f1));
  out.f2_A(toIdl(s.f2));
  out.f3_A(toIdl(s.f3));
  out.f4_A(toIdl(s.f4));
  out.condition_number(s.condition_number);
  return out;
}

std::string check(const idl::DynamicsSignature& s) {
  if (!s.failure().empty()) {  // a failed recovery carries no matrices
    return firstNonEmpty({checkMatrix(s.f1_A(), "DynamicsSignature.f1_A"), checkMatrix(s.f2_A(), "DynamicsSignature.f2_A"),
                          checkMatrix(s.f3_A(), "DynamicsSignature.f3_A"), checkMatrix(s.f4_A(), "DynamicsSignature.f4_A")});
  }
  const long rows = s.f1_A().rows();
  const long cols = s.grid().samples();
  if (rows < 1) return "DynamicsSignature.f1_A: no joints";
  return firstNonEmpty({checkGrid(s.grid(), "DynamicsSignature.grid"),
                        checkMatrix(s.f1_A(), "DynamicsSignature.f1_A", rows, cols),
                        checkMatrix(s.f2_A(), "DynamicsSignature.f2_A", rows, cols),
                        checkMatrix(s.f3_A(), "DynamicsSignature.f3_A", rows, cols),
                        checkMatrix(s.f4_A(), "DynamicsSignature.f4_A", rows, cols),
                        s.lambda_min_samples().empty()
                            ? std::string()
                            : checkVector(s.lambda_min_samples(), "DynamicsSignature.lambda_min_samples", cols),
                        std::isfinite(s.condition_number()) ? std::string()
                                                            : std::string("DynamicsSignature.condition_number: non-finite")});
}

DynamicsSignature toCore(const idl::DynamicsSignature& s) {
  throwIf(check(s));
  if (!s.failure().empty()) throw std::invalid_argument("DynamicsSignature: recovery failed: " + s.failure());
  DynamicsSignature out;
  out.grid = toCore(s.grid(), "DynamicsSignature.grid");
  out.f1 = toEigen(s.f1_A(), "DynamicsSignature.f1_A");
  out.f2 = toEigen(s.f2_A(), "DynamicsSignature.f2_A");
  out.f3 = toEigen(s.f3_A(), "DynamicsSignature.f3_A");
  out.f4 = toEigen(s.f4_A(), "DynamicsSignature.f4_A");
  out.condition_number = s.condition_number();
  return out;
}

std::string check(const idl::LearnedPattern& p) {
  if (p.motion_id().empty()) return "LearnedPattern.motion_id: empty";
  if (!(std::isfinite(p.period_s()) && p.period_s() > 0.0)) return "LearnedPattern.period_s: expected > 0";
  if (p.pattern_A().rows() < 1 || p.pattern_A().cols() < 2) return "LearnedPattern.pattern_A: expected joints x (>= 2) samples";
  return firstNonEmpty({checkTimeScale(p.time_scale(), "LearnedPattern.time_scale"),
                        checkMatrix(p.pattern_A(), "LearnedPattern.pattern_A"),
                        checkVector(p.learning_curve_rms_mm(), "LearnedPattern.learning_curve_rms_mm"),
                        checkVector(p.learning_curve_rms_rad(), "LearnedPattern.learning_curve_rms_rad")});
}

LearnedPattern toCore(const idl::LearnedPattern& p) {
  throwIf(check(p));
  LearnedPattern out;
  out.scale = toCore(p.time_scale(), "LearnedPattern.time_scale");
  out.period = p.period_s();
  out.u = toEigen(p.pattern_A(), "LearnedPattern.pattern_A");
  return out;
}

std::string check(const idl::PlanRequest& r) {
  const long n = static_cast<long>(r.current_min_A().size());
  if (n < 1) return "PlanRequest.current_min_A: empty";
  std::string why = firstNonEmpty({checkVector(r.current_min_A(), "PlanRequest.current_min_A"),
                                   checkVector(r.current_max_A(), "PlanRequest.current_max_A", n),
                                   r.velocity_max_rad_s().empty()
                                       ? std::string()
                                       : checkVector(r.velocity_max_rad_s(), "PlanRequest.velocity_max_rad_s", n)});
  if (!why.empty()) return why;
  for (long j = 0; j < n; ++j) {
    if (!(r.current_min_A()[j] < r.current_max_A()[j])) {
      return "PlanRequest: joint " + std::to_string(j) + " needs current_min_A < current_max_A";
    }
  }
  if (!(std::isfinite(r.lambda_min()) && r.lambda_min() >= 0.0)) return "PlanRequest.lambda_min: expected >= 0";
  if (!(std::isfinite(r.lambda_max()) && r.lambda_max() > r.lambda_min())) {
    return "PlanRequest.lambda_max: expected finite and > lambda_min";
  }
  for (const auto* m : {&r.current_min_path_A(), &r.current_max_path_A()}) {
    const std::string field = m == &r.current_min_path_A() ? "PlanRequest.current_min_path_A" : "PlanRequest.current_max_path_A";
    if (m->rows() == 0 && m->cols() == 0) continue;
    if (static_cast<long>(m->rows()) != n) return field + ": expected " + std::to_string(n) + " rows (joints) or 0 x 0";
    why = checkMatrix(*m, field);
    if (!why.empty()) return why;
  }
  for (const auto& [lo, hi, name] : {std::tuple{r.x_start_min(), r.x_start_max(), "x_start"},
                                     std::tuple{r.x_end_min(), r.x_end_max(), "x_end"}}) {
    if (!(std::isfinite(lo) && lo >= 0.0 && std::isfinite(hi) && (hi == 0.0 || hi >= lo))) {
      return std::string("PlanRequest.") + name + "_min / " + name +
             "_max: expected 0 <= min, max = 0 (none) or max >= min";
    }
  }
  if (r.subdivision() > 64) {
    return "PlanRequest.subdivision: expected 1..64 knots of x per base interval (0 = the campaign config's), got " +
           std::to_string(r.subdivision());
  }
  if (!(std::isfinite(r.current_rate_max_A_s()) && r.current_rate_max_A_s() >= 0.0)) {
    return "PlanRequest.current_rate_max_A_s: expected a current-rate limit > 0 [A/s] or 0 (none)";
  }
  if (r.bend_passes() < -1 || r.bend_passes() > 4) {
    return "PlanRequest.bend_passes: expected 0..4 bend passes (0 = the plain first-order hold) or -1 (the "
           "campaign config's), got " + std::to_string(r.bend_passes());
  }
  // The rate limit's rounds plan without bends (PlannerOptions::bend_passes,
  // planner.hpp): refused rather than ignored, as the campaign config does.
  if (r.current_rate_max_A_s() > 0.0 && r.bend_passes() > 0) {
    return "PlanRequest.bend_passes: expected 0 with current_rate_max_A_s > 0 (the rate limit plans without "
           "bends, planner.hpp), got " + std::to_string(r.bend_passes());
  }
  return {};
}

namespace {
// The request's options over base, unchecked.
PlannerOptions mergeOptions(const idl::PlanRequest& r, PlannerOptions base) {
  if (r.subdivision() != 0) base.subdivision = static_cast<int>(r.subdivision());
  base.current_rate_max = r.current_rate_max_A_s() > 0.0 ? r.current_rate_max_A_s()
                                                         : std::numeric_limits<double>::infinity();
  if (r.bend_passes() >= 0) base.bend_passes = static_cast<int>(r.bend_passes());
  return base;
}
}  // namespace

std::string check(const idl::PlanRequest& r, const PlannerOptions& base) {
  std::string why = check(r);
  if (!why.empty()) return why;
  const PlannerOptions o = mergeOptions(r, base);
  if (!std::isinf(o.current_rate_max) && o.bend_passes > 0) {
    return "PlanRequest.bend_passes: -1 keeps the campaign config's planner.bend_passes = " +
           std::to_string(o.bend_passes) + ", but current_rate_max_A_s > 0 plans without bends (planner.hpp): "
           "send bend_passes 0";
  }
  return {};
}

PlannerOptions toCore(const idl::PlanRequest& r, PlannerOptions base) {
  throwIf(check(r, base));
  return mergeOptions(r, base);
}

PlannerLimits toCore(const idl::PlanRequest& r) {
  throwIf(check(r));
  PlannerLimits l;
  l.u_min = toEigen(r.current_min_A(), "PlanRequest.current_min_A");
  l.u_max = toEigen(r.current_max_A(), "PlanRequest.current_max_A");
  if (!r.velocity_max_rad_s().empty()) l.joint_velocity_max = toEigen(r.velocity_max_rad_s(), "PlanRequest.velocity_max_rad_s");
  l.lambda_min = r.lambda_min();
  l.lambda_max = r.lambda_max();
  if (r.current_min_path_A().rows() != 0) l.u_min_path = toEigen(r.current_min_path_A(), "PlanRequest.current_min_path_A");
  if (r.current_max_path_A().rows() != 0) l.u_max_path = toEigen(r.current_max_path_A(), "PlanRequest.current_max_path_A");
  const double none = std::numeric_limits<double>::infinity();
  l.x_start_min = r.x_start_min();
  l.x_start_max = r.x_start_max() == 0.0 ? none : r.x_start_max();
  l.x_end_min = r.x_end_min();
  l.x_end_max = r.x_end_max() == 0.0 ? none : r.x_end_max();
  return l;
}

idl::Plan toIdl(const Plan& p, unsigned long long request_id) {
  idl::Plan out;
  out.request_id(request_id);
  out.status(toIdl(p.status));
  out.reason(p.message);
  out.grid(toIdl(p.grid));
  out.lambda_opt(toStd(p.lambda));
  out.dlambda_opt_per_s(toStd(p.dlambda));
  out.t_opt_s(std::isfinite(p.duration_s) ? p.duration_s : -1.0);
  out.x_bend(toStd(p.bend));  // empty = none (planner.hpp "Bend correction")
  out.u_opt_A(toIdl(p.u));
  out.infeasible_joint(p.infeasible_joint);
  out.infeasible_time_s(p.status == PlanStatus::Optimal ? -1.0 : p.infeasible_time_s);
  out.worst_margin_A(p.worst_margin_fine);
  out.worst_margin_grid_A(p.worst_margin);
  out.binding_joint(p.binding_joint);
  out.binding_fraction(p.binding_fraction);
  out.solve_time_ms(p.solve_time_ms);
  return out;
}

idl::PlanStatus toIdl(PlanStatus status) {
  switch (status) {
    case PlanStatus::Optimal: return idl::PLAN_OPTIMAL;
    case PlanStatus::Infeasible: return idl::PLAN_INFEASIBLE;
    case PlanStatus::Unbounded: return idl::PLAN_UNBOUNDED;
  }
  return idl::PLAN_ERROR;
}

PlanStatus toCore(idl::PlanStatus status) {
  switch (status) {
    case idl::PLAN_OPTIMAL: return PlanStatus::Optimal;
    case idl::PLAN_INFEASIBLE: return PlanStatus::Infeasible;
    case idl::PLAN_UNBOUNDED: return PlanStatus::Unbounded;
    case idl::PLAN_ERROR: return PlanStatus::Infeasible;
  }
  return PlanStatus::Infeasible;
}

std::string check(const idl::Plan& p) {
  if (p.status() != idl::PLAN_OPTIMAL) {
    return checkMatrix(p.u_opt_A(), "Plan.u_opt_A");  // failed plans carry no pattern
  }
  const long n = p.grid().samples();
  std::string why = firstNonEmpty(
      {checkGrid(p.grid(), "Plan.grid"), checkVector(p.lambda_opt(), "Plan.lambda_opt", n),
       checkVector(p.dlambda_opt_per_s(), "Plan.dlambda_opt_per_s", n), checkMatrix(p.u_opt_A(), "Plan.u_opt_A", -1, n),
       p.x_bend().empty() ? std::string() : checkVector(p.x_bend(), "Plan.x_bend (one per interval)", n - 1),
       std::isfinite(p.t_opt_s()) && p.t_opt_s() > 0 ? std::string() : std::string("Plan.t_opt_s: expected > 0")});
  if (!why.empty()) return why;
  for (long k = 0; k < n; ++k) {
    if (!(p.lambda_opt()[static_cast<std::size_t>(k)] > 0.0)) {
      return "Plan.lambda_opt: expected > 0, got " + std::to_string(p.lambda_opt()[static_cast<std::size_t>(k)]) +
             " at sample " + std::to_string(k);
    }
  }
  // The executed time scale's model (TimeScale::fromSquaredSpeedSamples): x > 0 on every bent interval.
  for (std::size_t k = 0; k < p.x_bend().size(); ++k) {
    const double l0 = p.lambda_opt()[k], l1 = p.lambda_opt()[k + 1];
    if (!(std::min(1.0 / (l0 * l0), 1.0 / (l1 * l1)) + 0.25 * std::min(p.x_bend()[k], 0.0) > 0.0)) {
      return "Plan.x_bend: bend " + std::to_string(p.x_bend()[k]) + " of interval " + std::to_string(k) +
             " makes x = 1/lambda^2 <= 0 inside it";
    }
  }
  return {};
}

Plan toCore(const idl::Plan& p) {
  throwIf(check(p));
  Plan out;
  out.status = toCore(p.status());
  out.message = p.reason();
  if (p.status() == idl::PLAN_OPTIMAL) out.grid = toCore(p.grid(), "Plan.grid");
  out.lambda = toEigen(p.lambda_opt(), "Plan.lambda_opt");
  out.dlambda = toEigen(p.dlambda_opt_per_s(), "Plan.dlambda_opt_per_s");
  out.duration_s = p.status() == idl::PLAN_OPTIMAL ? p.t_opt_s() : std::nan("");
  if (!p.x_bend().empty()) out.bend = toEigen(p.x_bend(), "Plan.x_bend");
  out.u = toEigen(p.u_opt_A(), "Plan.u_opt_A");
  out.infeasible_joint = p.infeasible_joint();
  out.infeasible_time_s = p.infeasible_time_s();
  out.worst_margin_fine = p.worst_margin_A();
  out.worst_margin = p.worst_margin_grid_A();
  out.binding_joint = static_cast<int>(p.binding_joint());
  out.binding_fraction = p.binding_fraction();
  out.solve_time_ms = p.solve_time_ms();
  return out;
}

std::string check(const idl::SynthesisRequest& r) {
  if (!(std::isfinite(r.period_s()) && r.period_s() > 0.0)) return "SynthesisRequest.period_s: expected > 0";
  return checkTimeScale(r.time_scale(), "SynthesisRequest.time_scale");
}

std::string check(const idl::TorquePattern& p) { return checkMatrix(p.u_A(), "TorquePattern.u_A"); }

std::string check(const idl::TrialRequest& r) {
  const long n = r.reference_q_rad().rows();
  const long m = r.reference_q_rad().cols();
  return firstNonEmpty({checkMatrix(r.reference_q_rad(), "TrialRequest.reference_q_rad"),
                        checkMatrix(r.reference_qd_rad_s(), "TrialRequest.reference_qd_rad_s", n, m),
                        checkMatrix(r.feedforward_A(), "TrialRequest.feedforward_A", n, m),
                        checkVector(r.kp_A_per_rad(), "TrialRequest.kp_A_per_rad", n),
                        checkVector(r.kd_A_s_per_rad(), "TrialRequest.kd_A_s_per_rad", n),
                        checkVector(r.current_min_A(), "TrialRequest.current_min_A", n),
                        checkVector(r.current_max_A(), "TrialRequest.current_max_A", n),
                        checkVector(r.position_min_rad(), "TrialRequest.position_min_rad", n),
                        checkVector(r.position_max_rad(), "TrialRequest.position_max_rad", n),
                        checkVector(r.velocity_max_rad_s(), "TrialRequest.velocity_max_rad_s", n),
                        std::isfinite(r.control_period_s()) && r.control_period_s() > 0
                            ? std::string()
                            : std::string("TrialRequest.control_period_s: expected a finite period > 0")});
}

std::string check(const idl::TrialResult& r) {
  const auto status = static_cast<int>(r.status());
  if (status < static_cast<int>(idl::TRIAL_COMPLETED) || status > static_cast<int>(idl::TRIAL_FAILED)) {
    return "TrialResult.status: unknown (" + std::to_string(status) + ")";
  }
  const auto hold = static_cast<int>(r.operator_hold());
  if (hold < static_cast<int>(idl::OPERATOR_HOLD_NONE) || hold > static_cast<int>(idl::OPERATOR_HOLD_ESTOP)) {
    return "TrialResult.operator_hold: unknown (" + std::to_string(hold) + ")";
  }
  const auto refusal = static_cast<int>(r.claim_refusal());
  if (refusal < static_cast<int>(idl::CLAIM_REFUSAL_NONE) || refusal > static_cast<int>(idl::CLAIM_REFUSAL_NO_CAMPAIGN)) {
    return "TrialResult.claim_refusal: unknown (" + std::to_string(refusal) + ")";
  }
  const long n = r.q_rad().rows();
  const long m = r.q_rad().cols();
  return firstNonEmpty({checkMatrix(r.q_rad(), "TrialResult.q_rad"),
                        checkMatrix(r.qd_rad_s(), "TrialResult.qd_rad_s", n, m),
                        checkMatrix(r.u_A(), "TrialResult.u_A", n, m),
                        r.q_true_rad().data().empty() ? std::string()
                                                      : checkMatrix(r.q_true_rad(), "TrialResult.q_true_rad", n, m),
                        r.saturation_counts().size() == static_cast<std::size_t>(n) || m == 0
                            ? std::string()
                            : std::string("TrialResult.saturation_counts: expected one per joint")});
}

namespace {
std::string checkText(const std::string& s, const char* field, bool required = false) {
  if (required && s.empty()) return std::string(field) + ": empty";
  if (s.size() > kMaxTextBytes) return std::string(field) + ": longer than " + std::to_string(kMaxTextBytes) + " bytes";
  return {};
}
std::string checkFigure(double v, const char* field) {
  if (std::isnan(v)) return {};
  return std::isfinite(v) && v >= 0.0 ? std::string() : std::string(field) + ": expected finite and >= 0 (or NaN: unknown)";
}
}  // namespace

std::string check(const idl::CampaignCommand& c) {
  const auto kind = static_cast<int>(c.kind());
  if (kind < static_cast<int>(idl::CAMPAIGN_START) || kind > static_cast<int>(idl::CAMPAIGN_RELEASE)) {
    return "CampaignCommand.kind: unknown (" + std::to_string(kind) + ")";
  }
  return firstNonEmpty({checkText(c.issuer(), "CampaignCommand.issuer"), checkText(c.note(), "CampaignCommand.note")});
}

std::string check(const idl::CampaignReport& r) {
  const auto stage = static_cast<int>(r.stage());
  if (stage < static_cast<int>(idl::STAGE_INIT) || stage > static_cast<int>(idl::STAGE_REFUSED)) {
    return "CampaignReport.stage: unknown (" + std::to_string(stage) + ")";
  }
  const auto failed = static_cast<int>(r.failed_stage());
  if (failed < static_cast<int>(idl::STAGE_INIT) || failed > static_cast<int>(idl::STAGE_REFUSED)) {
    return "CampaignReport.failed_stage: unknown (" + std::to_string(failed) + ")";
  }
  const auto failure = static_cast<int>(r.failure());
  if (failure < static_cast<int>(idl::CAMPAIGN_FAILURE_NONE) || failure > static_cast<int>(idl::CAMPAIGN_FAILURE_STOPPED)) {
    return "CampaignReport.failure: unknown (" + std::to_string(failure) + ")";
  }
  return firstNonEmpty({checkText(r.detail(), "CampaignReport.detail"), checkFigure(r.t_base_s(), "CampaignReport.t_base_s"),
                        checkFigure(r.t_opt_s(), "CampaignReport.t_opt_s"),
                        checkFigure(r.tracking_rms_ff_fb_mm(), "CampaignReport.tracking_rms_ff_fb_mm"),
                        checkFigure(r.tracking_rms_fb_only_mm(), "CampaignReport.tracking_rms_fb_only_mm"),
                        checkFigure(r.planner_solve_ms(), "CampaignReport.planner_solve_ms"),
                        checkFigure(r.campaign_wall_s(), "CampaignReport.campaign_wall_s")});
}

std::string check(const idl::Heartbeat& h) {
  const auto state = static_cast<int>(h.state());
  if (state < static_cast<int>(idl::HEALTH_STARTING) || state > static_cast<int>(idl::HEALTH_STOPPING)) {
    return "Heartbeat.state: unknown (" + std::to_string(state) + ")";
  }
  const auto activity = static_cast<int>(h.activity());
  if (activity < static_cast<int>(idl::ACTIVITY_IDLE) || activity > static_cast<int>(idl::ACTIVITY_WORKING)) {
    return "Heartbeat.activity: unknown (" + std::to_string(activity) + ")";
  }
  const auto error = static_cast<int>(h.error());
  if (error < static_cast<int>(idl::SERVICE_ERROR_NONE) || error > static_cast<int>(idl::SERVICE_ERROR_PEERS_SILENT)) {
    return "Heartbeat.error: unknown (" + std::to_string(error) + ")";
  }
  return firstNonEmpty({checkText(h.service(), "Heartbeat.service", true), checkText(h.detail(), "Heartbeat.detail")});
}

std::string check(const idl::JointState& s) {
  const long n = static_cast<long>(s.q_rad().size());
  return firstNonEmpty({checkVector(s.q_rad(), "JointState.q_rad"), checkVector(s.qd_rad_s(), "JointState.qd_rad_s", n),
                        checkVector(s.u_A(), "JointState.u_A", n)});
}

}  // namespace undertow::dds
