#pragma once
// Moving between base time t (the base grid) and a motion's own time s = r(t)
// sampled at a control period (docs/maths.md, sections 1-4).
//
// Sample count in motion time: a motion on scale r lasts T = r(T1); it is
// sampled at s_m = m * period, m = 0 .. M-1 with
//     M = floor(T / period + 1e-9) + 1,
// so the last sample is at or just before T (within 1e-9 period after it when
// T is a whole number of periods). Use motionSampleCount().
//
// Interpolation:
//   - the base motion q1 (JointPath) is interpolated with the QUINTIC Hermite
//     polynomial through (q1, q1', q1'') at both ends of each base interval;
//     its first and second derivatives give q1', q1'' between samples
//     (errors O(dt^6), O(dt^5), O(dt^4));
//   - sampled signals (torque patterns, either grid) are interpolated with the
//     cubic Hermite polynomial whose slopes are the centred differences
//     (one-sided second-order differences at both ends), i.e. Catmull-Rom,
//     O(h^3), C^1. A query within 1e-9 of a sample returns the sample exactly.
//     Queries up to one period past the last sample use the last piece
//     (needed because r(T1) may lie up to one period after the last sample).

#include <Eigen/Core>

#include "undertow/math/cartesian_path.hpp"
#include "undertow/math/dynamics_signature.hpp"
#include "undertow/math/time_scale.hpp"

namespace undertow {

/// A joint reference in the motion's own time s_m = m * period (joints x M).
struct MotionReference {
  double period = 0.0;   ///< [s]
  Eigen::MatrixXd q;     ///< q(s_m) [rad]
  Eigen::MatrixXd qd;    ///< dq/ds [rad/s]
  Eigen::MatrixXd qdd;   ///< d2q/ds2 [rad/s^2]

  int samples() const { return static_cast<int>(q.cols()); }
  double duration() const { return period * (samples() - 1); }
};

/// M = floor(T / period + 1e-9) + 1 for T = scale.motionDuration(T1).
/// Throws std::invalid_argument for period <= 0 or an invalid scale on [0, T1].
int motionSampleCount(const TimeScale& scale, double T1, double period);

/// The base motion at an arbitrary base time t in [0, T1] (quintic Hermite,
/// see the file header). Outputs must have path.joints() rows;
/// t outside [0, T1] (beyond 1e-9 s) throws std::out_of_range.
void interpolateJointPath(const JointPath& path, double t, Eigen::Ref<Eigen::VectorXd> q,
                          Eigen::Ref<Eigen::VectorXd> qd, Eigen::Ref<Eigen::VectorXd> qdd);

/// The joint reference of the motion on `scale`: at s = m * period with
/// t = r^-1(s),
///     q(s) = q1(t),  dq/ds = a q1'(t),  d2q/ds2 = a^2 q1''(t) - a^3 b q1'(t)
/// (a = 1/lambda(t), b = lambda'(t); note, section 2).
MotionReference referenceInMotionTime(const JointPath& base, const TimeScale& scale, double period);

/// y(t_k) = u(r(t_k)) for every base sample: a pattern recorded in its own
/// time (u_motion: joints x M, column m at s = m * period) brought onto the
/// base grid (note, section 3). Throws std::invalid_argument if u_motion has
/// fewer than 2 columns or does not cover [0, r(T1) - period].
Eigen::MatrixXd resampleToBaseGrid(const Eigen::MatrixXd& u_motion, double period, const TimeScale& scale,
                                   const BaseGrid& grid);

/// The converse: u(s_m) = y(r^-1(s_m)), m = 0 .. M-1 (M as above), from a
/// pattern on the base grid (u_base: joints x grid.samples) (note, section 4).
Eigen::MatrixXd resampleToMotionTime(const Eigen::MatrixXd& u_base, const TimeScale& scale, const BaseGrid& grid,
                                     double period);

/// The mean of a signal over each of `columns` periods by the trapezoid rule:
/// `fine` (rows x samples) samples it `sub_steps` times per period, column
/// k * sub_steps at the start of period k; samples past its end read its last
/// column. The current a zero-order hold must apply over a period to move a
/// plant as the continuous current does (to first order). Throws
/// std::invalid_argument unless sub_steps >= 1, columns >= 1 and fine has a column.
Eigen::MatrixXd periodMeans(const Eigen::MatrixXd& fine, int sub_steps, Eigen::Index columns);

/// Cubic Hermite (Catmull-Rom) value of a uniformly sampled signal
/// (joints x n, column m at m * step) at time x in [0, n * step]
/// (up to one step past the last sample, see the file header); outside
/// throws std::out_of_range.
void interpolateUniform(const Eigen::MatrixXd& samples, double step, double x, Eigen::Ref<Eigen::VectorXd> out);

}  // namespace undertow
