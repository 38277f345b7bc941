#pragma once
// A smoother learned f4 (docs/maths.md, 5g).
//
// f4 is the inertia term of the signature: f4 = M(q) q1' along the base path
// (with the added mass in M), a smooth function of the base time s between
// two rests of the base motion. Only the basic motions whose speed changes
// (lambda' != 0: the polynomial time scales) carry it, with small lambda'
// (0.2-0.4 per second in config/campaign/*.yaml), so the recovery divides
// their residual pattern errors by lambda': the learned f4 oscillates about
// the plant's by +/-5-10 % at the ILC closed loop's frequencies (~8 Hz of
// base time on the paper arm's polyline). The optimum multiplies f4 by its
// path acceleration a^3 lambda', largest at its switches.
//
// smoothInertiaTerm replaces f4 at every sample by the value at that sample
// of the least-squares cubic in s through the learned f4 over a window of
// +/- half_width_s centred on it (a Savitzky-Golay filter). The window never
// reaches across a rest (restSamples, rest_model.hpp): closer to one than
// half_width_s it shrinks to the distance to the rest, so it stays centred
// (a one-sided cubic's end value is noisier than the samples it smooths)
// and the smoothing fades out towards the rest, where f4 -> 0 and the rest
// model takes over; samples within two steps of a rest are kept. A cubic
// follows M(q) q1' to O(h^4 f4'''') and passes every cubic in s unchanged;
// oscillations with a period shorter than the window average out. f1, f2, f3 are kept (f3 = M q1'' + the quadratic
// terms has structure on a shorter scale: smoothing it too was worse,
// README). Runs before the rest model, so that model's fit sees the
// smoothed f4 too.

#include "undertow/math/cartesian_path.hpp"
#include "undertow/math/dynamics_signature.hpp"

namespace undertow {

/// The file header's smoothing of learned.f4. Throws std::invalid_argument
/// if the base path and the signature differ in grid or joints, or
/// half_width_s is not finite or shorter than three grid steps.
DynamicsSignature smoothInertiaTerm(const DynamicsSignature& learned, const JointPath& base, double half_width_s);

}  // namespace undertow
