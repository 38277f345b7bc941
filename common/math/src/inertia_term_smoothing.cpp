#include "undertow/math/inertia_term_smoothing.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/QR>

#include "undertow/math/rest_model.hpp"

namespace undertow {

DynamicsSignature smoothInertiaTerm(const DynamicsSignature& learned, const JointPath& base, double half_width_s) {
  const int N = learned.grid.samples;
  if (base.grid.samples != N || base.joints() != learned.joints() || std::abs(base.grid.dt - learned.grid.dt) > 1e-15) {
    throw std::invalid_argument("smoothInertiaTerm: the base path and the signature differ in grid or joints");
  }
  if (!std::isfinite(half_width_s) || !(half_width_s >= 3.0 * learned.grid.dt)) {
    throw std::invalid_argument("smoothInertiaTerm: half_width_s must be at least three grid steps (" +
                                std::to_string(3.0 * learned.grid.dt) + " s), got " + std::to_string(half_width_s));
  }
  constexpr int kDegree = 3;
  const int h = static_cast<int>(std::lround(half_width_s / learned.grid.dt));
  const std::vector<int> rests = restSamples(base);
  DynamicsSignature out = learned;
  for (std::size_t r = 0; r + 1 < rests.size(); ++r) {
    const int first = rests[r], last = rests[r + 1];
    for (int k = first; k <= last; ++k) {
      const int half = std::min({h, k - first, last - k});
      if (half < 2) continue;  // a cubic through <= 3 samples: kept as learned
      const int lo = k - half, m = 2 * half + 1;
      Eigen::MatrixXd A(m, kDegree + 1);
      for (int i = 0; i < m; ++i) {
        const double x = static_cast<double>(i - half) / half;
        double power = 1.0;
        for (int d = 0; d <= kDegree; ++d, power *= x) A(i, d) = power;
      }
      const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> fit(A);
      for (Eigen::Index j = 0; j < out.f4.rows(); ++j) {
        out.f4(j, k) = fit.solve(learned.f4.row(j).segment(lo, m).transpose())(0);
      }
    }
  }
  return out;
}

}  // namespace undertow
