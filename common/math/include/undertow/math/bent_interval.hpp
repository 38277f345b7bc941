#pragma once
// The exact duration of a bent interval of the squared speed ratio x = 1/lambda^2
// (the planner's Plan::bend, TimeScale::fromSquaredSpeedSamples with bends).
//
// On an interval of base time dt, with tau = (t - t_k)/dt in [0, 1],
//
//     x(tau) = (1 - tau) x0 + tau x1 + b tau (1 - tau),      x0, x1 >= 0, x > 0 inside,
//
// the motion's time over it is dt times
//
//     integral_0^1 dtau / sqrt(x(tau)) = (2 / S) (1 + bentShareFactor(b / S^2)),   S = sqrt(x0) + sqrt(x1),
//
// exactly (docs/maths.md, "The duration of a bent interval"): the substitution
// u = sqrt of the straight part turns every term of the expansion in b into
// (-b / S^2)^k / (2k + 1), so
//
//     bentShareFactor(z) = atan(sqrt z) / sqrt z - 1           (z > 0)
//                        = atanh(sqrt -z) / sqrt -z - 1        (-1 < z < 0)
//                        = sum_{k >= 1} (-z)^k / (2k + 1).
//
// b = 0 gives the straight interval's 2 / S. The same holds on a part [0, sigma]
// of the interval with x1 -> x(sigma) and b -> b sigma^2 (the part is again a
// bent interval), which TimeScale uses within an interval.
// z = -1 only where x touches 0 inside (x0 = x1, b = -S^2): +inf; below -1 x is
// negative somewhere: NaN.
#include <cmath>

namespace undertow {

/// atan(sqrt z)/sqrt z - 1 (header comment): the series to z^12 for |z| <=
/// 1/16 (remainder below 1e-17; the planner's bends, |b| <= x/4, keep z
/// there), the closed form beyond.
inline double bentShareFactor(double z) {
  if (std::abs(z) <= 0.0625) {
    double p = 1.0 / 25.0;
    p = -1.0 / 23.0 + z * p;
    p = 1.0 / 21.0 + z * p;
    p = -1.0 / 19.0 + z * p;
    p = 1.0 / 17.0 + z * p;
    p = -1.0 / 15.0 + z * p;
    p = 1.0 / 13.0 + z * p;
    p = -1.0 / 11.0 + z * p;
    p = 1.0 / 9.0 + z * p;
    p = -1.0 / 7.0 + z * p;
    p = 1.0 / 5.0 + z * p;
    p = -1.0 / 3.0 + z * p;
    return z * p;
  }
  if (z > 0.0) {
    const double r = std::sqrt(z);
    return std::atan(r) / r - 1.0;
  }
  const double r = std::sqrt(-z);
  return std::atanh(r) / r - 1.0;
}

}  // namespace undertow
