#include "undertow/math/rest_model.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/QR>

namespace undertow {

std::vector<int> restSamples(const JointPath& base) {
  const int N = base.grid.samples;
  std::vector<int> out{0};
  Eigen::VectorXd speed(N);
  for (int k = 0; k < N; ++k) speed(k) = base.qd.col(k).cwiseAbs().maxCoeff();
  const double tiny = 1e-6 * speed.maxCoeff();
  for (int k = 1; k + 1 < N; ++k) {
    if (speed(k) <= tiny && speed(k) <= speed(k - 1) && speed(k) < speed(k + 1)) out.push_back(k);
  }
  out.push_back(N - 1);
  return out;
}

DynamicsSignature withRestModel(const DynamicsSignature& learned, const JointPath& base,
                                const RestModelSettings& settings) {
  const int N = learned.grid.samples, n = learned.joints();
  if (base.grid.samples != N || base.joints() != n || std::abs(base.grid.dt - learned.grid.dt) > 1e-15) {
    throw std::invalid_argument("withRestModel: the base path and the signature differ in grid or joints");
  }
  if (!(settings.model_fraction > 0.0) || !(settings.fit_fraction > 0.0) ||
      !(settings.model_fraction + settings.fit_fraction <= 1.0) || !(settings.approach_model_fraction > 0.0) ||
      !(settings.approach_fit_fraction > 0.0) ||
      !(settings.approach_model_fraction + settings.approach_fit_fraction <= 1.0)) {
    throw std::invalid_argument("withRestModel: model and fit fractions must be > 0 with a sum <= 1");
  }
  if (!(settings.rank_tolerance >= 0.0 && settings.rank_tolerance < 1.0)) {
    throw std::invalid_argument("withRestModel: rank_tolerance must be in [0, 1)");
  }
  DynamicsSignature out = learned;
  const std::vector<int> rests = restSamples(base);
  for (std::size_t r = 0; r < rests.size(); ++r) {
    for (int side : {+1, -1}) {
      const int rest = rests[r];
      // the neighbouring rest bounds the reach of this one (half way)
      const int other = side > 0 ? (r + 1 < rests.size() ? rests[r + 1] : N - 1) : (r > 0 ? rests[r - 1] : 0);
      if ((side > 0 && rest == N - 1) || (side < 0 && rest == 0)) continue;
      const double reach = 0.5 * std::abs(other - rest);
      const bool approach = side < 0;
      const int n_model = static_cast<int>(
          std::lround((approach ? settings.approach_model_fraction : settings.model_fraction) * reach));
      const int n_fit =
          static_cast<int>(std::lround((approach ? settings.approach_fit_fraction : settings.fit_fraction) * reach));
      if (n_model < 1 || n_fit < 2 || n_model + n_fit + 1 > static_cast<int>(reach) + 1) {
        throw std::invalid_argument("withRestModel: the windows next to the rest at sample " + std::to_string(rest) +
                                    " are shorter than the grid step or longer than half the way to the next rest");
      }
      Eigen::MatrixXd A(2 * n_fit, n), A2(n_fit, n);
      for (int i = 0; i < n_fit; ++i) {
        const int k = rest + side * (n_model + 1 + i);
        A.row(2 * i) = base.qd.col(k).transpose();
        A.row(2 * i + 1) = base.qdd.col(k).transpose();
        A2.row(i) = base.qd.col(k).transpose();
      }
      Eigen::CompleteOrthogonalDecomposition<Eigen::MatrixXd> fit34, fit2;
      if (settings.rank_tolerance > 0.0) {
        fit34.setThreshold(settings.rank_tolerance);
        fit2.setThreshold(settings.rank_tolerance);
      }
      fit34.compute(A);
      fit2.compute(A2);
      for (int j = 0; j < n; ++j) {
        Eigen::VectorXd y(2 * n_fit), y2(n_fit);
        for (int i = 0; i < n_fit; ++i) {
          const int k = rest + side * (n_model + 1 + i);
          y(2 * i) = learned.f4(j, k);
          y(2 * i + 1) = learned.f3(j, k);
          y2(i) = learned.f2(j, k);
        }
        const Eigen::VectorXd m = fit34.solve(y), b = fit2.solve(y2);
        for (int i = 0; i <= n_model + n_fit; ++i) {
          const int k = rest + side * i;
          const double w = i <= n_model ? 1.0 : 1.0 - static_cast<double>(i - n_model) / (n_fit + 1);
          const double f4m = base.qd.col(k).dot(m), f3m = base.qdd.col(k).dot(m), f2m = base.qd.col(k).dot(b);
          out.f4(j, k) = w * f4m + (1.0 - w) * learned.f4(j, k);
          out.f3(j, k) = w * f3m + (1.0 - w) * learned.f3(j, k);
          out.f2(j, k) = w * f2m + (1.0 - w) * learned.f2(j, k);
          if (settings.friction_onset_immediate && !approach && i <= n_model) {
            out.f1(j, k) = learned.f1(j, rest + side * (n_model + 1));
          }
        }
      }
    }
  }
  return out;
}

}  // namespace undertow
