#pragma once
// PD-type (Arimoto) iterative learning control law, as pure functions on
// trajectories (joints x samples, column m at s = m * period of the motion's
// own time). No plant inside: the caller runs the trial and measures e, de.
//
//     v(m)       = u_k(m) + Phi e_k(m + shift) + Gamma de_k(m + shift)
//     u_{k+1}    = Q[v]                       (Q optional, zero phase)
//
// e = q_ref - q [rad], de = dq_ref/ds - dq/ds [rad/s] (the caller's
// measurement or derivative; the law does not differentiate), Phi [u/rad],
// Gamma [u s/rad] per joint. `shift` >= 0 samples is a forward time shift
// (learn from the error `shift` samples later, to compensate plant delay /
// relative degree); indices past the end use the last error sample.
// Q is a zero-phase low-pass: a Butterworth filter of order 1 or 2 (bilinear
// transform with frequency prewarping, cutoff q_cutoff_hz [Hz] at sample rate
// 1/period) run forward then backward (so the overall magnitude is |H|^2,
// -6 dB at the cutoff, and the phase is exactly zero). Edge handling: odd
// reflection of the signal about each end (length min(n - 1, 3 / (fc period))
// samples) and the filter state initialised to steady state on the first
// padded value, so constants and ramps pass unchanged.

#include <functional>
#include <vector>

#include <Eigen/Core>

#include "undertow/math/arm_kinematics.hpp"

namespace undertow {

struct IlcGains {
  Eigen::VectorXd phi;    ///< P gain per joint [u/rad]
  Eigen::VectorXd gamma;  ///< D gain per joint [u s/rad]
  int shift = 0;          ///< forward time shift [samples], >= 0
  double q_cutoff_hz = 0.0;  ///< Q-filter cutoff [Hz]; 0 = no Q filter
  int q_order = 2;        ///< Butterworth order of the Q filter: 1 or 2
  /// Optional sample indices 0 < b_1 < ... < M where the Q filter is cut:
  /// each segment [b_i, b_{i+1}) is filtered on its own, reflected at both of
  /// its ends about the least-squares line through its 8 end samples (ramps
  /// pass unchanged, the end sample is not pinned to its raw value). A trial's rest boundaries
  /// (dwell -> motion -> dwell) are kinks of the current (it leaves the
  /// static current with a finite slope, the faster the motion the steeper);
  /// filtered across, the kink is smeared over ~1/q_cutoff_hz and the learned
  /// pattern is biased there. Empty: one segment (the classic law).
  std::vector<int> q_segments;
};

/// u_{k+1} from u_k, e_k, de_k (all joints x samples) per the file header.
/// Throws std::invalid_argument naming the argument for size mismatch, gains
/// of the wrong length, non-finite values, shift < 0, period <= 0, bad
/// cutoff (must be < Nyquist 0.5/period) or order.
Eigen::MatrixXd ilcUpdate(const Eigen::MatrixXd& u, const Eigen::MatrixXd& e, const Eigen::MatrixXd& de,
                          double period, const IlcGains& gains);

/// The zero-phase Butterworth filter alone (each row filtered), see the file
/// header. Signals of fewer than 2 samples are returned unchanged.
Eigen::MatrixXd zeroPhaseLowPass(const Eigen::MatrixXd& signal, double period, double cutoff_hz, int order);

/// The paper's (18): sqrt( (1/T) integral_0^T e(s)^2 ds ) in mm, with
/// e = |p(q_ref) - p(q)| the end-effector position error [m] from forward
/// kinematics; trapezoidal rule over T = (M - 1) * period.
/// q_ref, q: 3 x M with M >= 2.
double endEffectorRmsErrorMm(const YawPitchPitchArm& arm, const Eigen::MatrixXd& q_ref, const Eigen::MatrixXd& q,
                             double period);
/// The same for any arm: `tip` maps a joint vector (q_ref.rows() entries) to
/// the tip position [m]; q_ref, q: n x M with M >= 2.
using TipPositionFn = std::function<Eigen::Vector3d(const Eigen::VectorXd& q)>;
double endEffectorRmsErrorMm(const TipPositionFn& tip, const Eigen::MatrixXd& q_ref, const Eigen::MatrixXd& q,
                             double period);

}  // namespace undertow
