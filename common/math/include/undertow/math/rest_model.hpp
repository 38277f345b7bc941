#pragma once
// The signature next to the base motion's rest points (docs/maths.md, 5d).
//
// Where the base motion rests (q1' = 0: the ends of the path, the stops of a
// polyline) the minimum-time motion runs at a -> infinity (a quintic timing
// leaves rest with q1' ~ t^2, and the optimum with x = a^2 ~ c / t), so any
// absolute error of the learned f2, f3, f4 there is multiplied without bound,
// and the learned patterns are least reliable there (every trial's current
// has a kink where the arm leaves rest). Their structure there is known from
// the base path alone (note section 2: f2 = B q1', f4 = M q1' + M_A v1,
// f3 = M q1'' + terms of order |q1'|^2):
//
//     f2 = B0 q1',   f3 = M0 q1'',   f4 = M0 q1'        (next to the rest)
//
// with constant matrices B0, M0 (joints x joints: damping and inertia with
// added mass at the rest pose). withRestModel fits B0 and M0 per joint row
// by least squares on the learned f2, f3, f4 over a fit window next to each
// rest (where the basic motions measure them well), replaces f2, f3, f4 by
// the model between the rest and the window, and blends linearly from the
// model to the learned values across the window. Next to a rest q1' and q1''
// are nearly parallel, so only M0 along their direction is determined; the
// minimum-norm solution gives exactly that, which is all the model uses there.
// f1 (static: gravity, buoyancy, Coulomb friction) is kept.

#include <vector>

#include <Eigen/Core>

#include "undertow/math/cartesian_path.hpp"
#include "undertow/math/dynamics_signature.hpp"

namespace undertow {

/// Windows as fractions of the way from a rest to the middle between it and
/// the neighbouring rest (the other end of the path, or a stop): the paper's
/// path (T1 = 1.8 s, rests at both ends) has 0.9 s of base time on each side.
/// The side where the motion leaves a rest (departure: the start, after a
/// stop) and the side where it comes to rest (approach: the end, before a
/// stop) have windows of their own: the learned patterns are wrong over a
/// different reach there. Leaving rest, the Q filter rings after the
/// current's kink (+/-0.006 A in f3 at ~10 Hz on the paper arm, up to 20 % of
/// joint 2's f3 next to the start): a short window close to the rest, where
/// the constant-M0 structure holds best (0.15 / 0.15: 0.5 % off the plant's
/// f3 when fitted on the plant's own signature, 5 % at 0.28 / 0.28). Coming
/// to rest, the patterns of the time-scaled motions end at different base
/// times with their command delay and forward shift (f2, f3 up to 2 x the
/// plant's over the last ~0.35 s): a window beyond that reach.
struct RestModelSettings {
  double model_fraction = 0.28;  ///< departure: next to the rest, the model replaces f2..f4
  double fit_fraction = 0.28;    ///< departure: beyond it, the fit (and blend) window; sum <= 1
  double approach_model_fraction = 0.28;  ///< approach: as model_fraction
  double approach_fit_fraction = 0.28;    ///< approach: as fit_fraction
  /// Pivots of the fit's rank-revealing decomposition (design matrix rows
  /// q1', q1'') below this fraction of the largest are treated as zero: the
  /// minimum-norm solution then leaves M0 undetermined along directions the
  /// window hardly excites instead of fitting the learned values' errors
  /// there. 0 = Eigen's default (machine precision x size: no truncation).
  /// A trade (tests/math/rest_model_test.cpp): better when the learned f3, f4
  /// in the window are ~10 % off, worse when they are ~1 % off. On the paper
  /// arm the untruncated fit next to the end of the path gave 1.6-1.9 x the
  /// plant's f3 there, 0.01 gives 1.2-1.4 x (README, seeds 1-5). A value
  /// near the ratio of a direction's pivot makes the fit depend on the
  /// grid: 0.01 kept a direction on the 2.5 ms grid and dropped it on finer
  /// ones (T_opt 0.55 % apart); 0.003 keeps it on all (0.085 %).
  double rank_tolerance = 0.0;
  /// Leaving a rest (departure side only), f1 between the rest and the fit
  /// window takes its value at the window's edge (the first fitted sample)
  /// instead of the learned one. The basic motions (a <= 1) build the
  /// Coulomb friction up over the first samples, Fc tanh(a q1'/eps) with
  /// q1' ~ t^2, and the learned f1 carries that slow onset; the optimum
  /// leaves the rest at a -> infinity and meets the full friction almost at
  /// once (compact4, Fc 11 % of its yaw joint's limit: the plant's current
  /// 1.10 x the limit in the first 25 ms, 1.01 x with this). The static load's
  /// own change over the short departure window is neglected. Coming to
  /// rest the learned onset errs on the safe side (the friction brakes) and
  /// is kept. Config `friction_onset: immediate` (default `learned`).
  bool friction_onset_immediate = false;
};

/// Sample indices where the base motion rests: the first and last sample,
/// and interior samples where |q1'| has a local minimum below 1e-6 of its
/// largest value (a stop).
std::vector<int> restSamples(const JointPath& base);

/// The file header's signature. Throws std::invalid_argument if the base
/// path and the signature differ in grid or joints, or the windows are not
/// > 0 or do not fit the path, or rank_tolerance is not in [0, 1).
DynamicsSignature withRestModel(const DynamicsSignature& learned, const JointPath& base,
                                const RestModelSettings& settings);

}  // namespace undertow
