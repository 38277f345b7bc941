#include "undertow/math/signature.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <Eigen/Dense>

#include "undertow/math/resampling.hpp"

namespace undertow {

namespace {
[[noreturn]] void invalid(const std::string& what) { throw std::invalid_argument(what); }

double conditionFromSingularValues(const Eigen::Vector4d& sv) {
  const double mx = sv.maxCoeff(), mn = sv.minCoeff();
  if (!(mn > 0.0)) return std::numeric_limits<double>::infinity();
  return mx / mn;
}

// Singular values of a P x 4 design by one-sided (Hestenes) Jacobi, warm
// started from the previous sample's right singular vectors V (the design
// varies smoothly along the grid, so usually one sweep confirms convergence).
// Converges to full accuracy whatever V is; V is updated in place.
Eigen::Vector4d singularValuesWarm(const Eigen::Matrix4d& A, Eigen::Matrix4d& V) {
  Eigen::Matrix4d B;
  B.noalias() = A * V;
  Eigen::Vector4d norm2 = B.colwise().squaredNorm().transpose();
  for (int sweep = 0; sweep < 60; ++sweep) {
    bool rotated = false;
    for (int i = 0; i < 3; ++i) {
      for (int j = i + 1; j < 4; ++j) {
        const double alpha = norm2[i], beta = norm2[j], gamma = B.col(i).dot(B.col(j));
        if (!(gamma * gamma > 1e-18 * alpha * beta) || gamma == 0.0) continue;  // columns orthogonal to 1e-9
        rotated = true;
        const double zeta = (beta - alpha) / (2.0 * gamma);
        const double t = (zeta >= 0.0 ? 1.0 : -1.0) / (std::abs(zeta) + std::sqrt(1.0 + zeta * zeta));
        const double c = 1.0 / std::sqrt(1.0 + t * t), s = c * t;
        for (int r = 0; r < 4; ++r) {
          const double bi = B(r, i), bj = B(r, j);
          B(r, i) = c * bi - s * bj;
          B(r, j) = s * bi + c * bj;
          const double vi = V(r, i), vj = V(r, j);
          V(r, i) = c * vi - s * vj;
          V(r, j) = s * vi + c * vj;
        }
        norm2[i] = alpha - t * gamma;  // exact update of the rotated column norms
        norm2[j] = beta + t * gamma;
      }
    }
    if (!rotated) break;
  }
  Eigen::Vector4d sv;
  for (int i = 0; i < 4; ++i) sv[i] = B.col(i).norm();
  return sv;
}
}  // namespace

DynamicsSignature recoverSignatureOnBaseGrid(const std::vector<TimeScale>& scales,
                                             const std::vector<Eigen::MatrixXd>& ys, const BaseGrid& grid,
                                             double max_condition) {
  const int P = static_cast<int>(scales.size());
  if (P < 4) invalid("recoverSignature: needs at least 4 patterns (one per unknown f1..f4), got " + std::to_string(P));
  if (static_cast<int>(ys.size()) != P) invalid("recoverSignature: number of patterns differs from number of scales");
  if (grid.samples < 2 || !(grid.dt > 0.0)) invalid("recoverSignature: base grid needs samples >= 2 and dt > 0");
  if (!(max_condition > 1.0)) invalid("recoverSignature: max_condition must be > 1");
  const int n = static_cast<int>(ys[0].rows());
  if (n < 1) invalid("recoverSignature: pattern 0 has no joints");
  for (int i = 0; i < P; ++i) {
    if (ys[static_cast<std::size_t>(i)].rows() != n) {
      std::ostringstream os;
      os << "recoverSignature: pattern " << i << " has " << ys[static_cast<std::size_t>(i)].rows()
         << " joints, pattern 0 has " << n;
      invalid(os.str());
    }
    if (ys[static_cast<std::size_t>(i)].cols() != grid.samples) {
      std::ostringstream os;
      os << "recoverSignature: pattern " << i << " has " << ys[static_cast<std::size_t>(i)].cols()
         << " base samples, grid has " << grid.samples;
      invalid(os.str());
    }
    if (!ys[static_cast<std::size_t>(i)].allFinite()) {
      invalid("recoverSignature: pattern " + std::to_string(i) + " contains non-finite values");
    }
    scales[static_cast<std::size_t>(i)].validateOn(grid.duration());
  }
  DynamicsSignature sig;
  sig.grid = grid;
  sig.f1.resize(n, grid.samples);
  sig.f2.resize(n, grid.samples);
  sig.f3.resize(n, grid.samples);
  sig.f4.resize(n, grid.samples);
  double worst = 1.0;
  Eigen::MatrixXd A(P, 4), Y(P, n);
  Eigen::Matrix4d A4, V = Eigen::Matrix4d::Identity();
  Eigen::Matrix<double, 4, Eigen::Dynamic> X(4, n);
  for (int k = 0; k < grid.samples; ++k) {
    const double t = grid.time(k);
    for (int i = 0; i < P; ++i) {
      const auto& sc = scales[static_cast<std::size_t>(i)];
      const double a = 1.0 / sc.lambda(t), b = sc.dlambda(t);
      A(i, 0) = 1.0;
      A(i, 1) = a;
      A(i, 2) = a * a;
      A(i, 3) = -a * a * a * b;
      Y.row(i) = ys[static_cast<std::size_t>(i)].col(k).transpose();
    }
    double cond;
    if (P == 4) {
      A4 = A;
      cond = conditionFromSingularValues(singularValuesWarm(A4, V));
      if (cond <= max_condition) {
        const Eigen::PartialPivLU<Eigen::Matrix4d> lu(A4);
        for (int j = 0; j < n; ++j) X.col(j) = lu.solve(Eigen::Vector4d(Y.col(j)));
      }
    } else {
      // cond(A) = cond(R) for A = QR
      const Eigen::HouseholderQR<Eigen::MatrixXd> qr(A);
      A4 = qr.matrixQR().topRows<4>().triangularView<Eigen::Upper>();
      cond = conditionFromSingularValues(singularValuesWarm(A4, V));
      if (cond <= max_condition) X = qr.solve(Y);
    }
    if (!(cond <= max_condition)) {
      std::ostringstream os;
      os << "recoverSignature: design is singular or poorly conditioned at base time t = " << t
         << " s (sample " << k << "): condition number " << cond << " > " << max_condition
         << " (two equal uniform scales, or no scale with lambda' != 0?)";
      invalid(os.str());
    }
    worst = std::max(worst, cond);
    sig.f1.col(k) = X.row(0).transpose();
    sig.f2.col(k) = X.row(1).transpose();
    sig.f3.col(k) = X.row(2).transpose();
    sig.f4.col(k) = X.row(3).transpose();
  }
  sig.condition_number = worst;
  return sig;
}

namespace {
void resampleAll(const std::vector<LearnedPattern>& patterns, const BaseGrid& grid, std::vector<TimeScale>& scales,
                 std::vector<Eigen::MatrixXd>& ys) {
  if (patterns.size() < 4) {
    invalid("recoverSignature: needs at least 4 patterns (one per unknown f1..f4), got " +
            std::to_string(patterns.size()));
  }
  for (std::size_t i = 0; i < patterns.size(); ++i) {
    const auto& p = patterns[i];
    if (p.u.rows() != patterns[0].u.rows()) {
      std::ostringstream os;
      os << "recoverSignature: pattern " << i << " has " << p.u.rows() << " joints, pattern 0 has "
         << patterns[0].u.rows();
      invalid(os.str());
    }
    try {
      ys.push_back(resampleToBaseGrid(p.u, p.period, p.scale, grid));
    } catch (const std::exception& e) {
      invalid("recoverSignature: pattern " + std::to_string(i) + ": " + e.what());
    }
    scales.push_back(p.scale);
  }
}
}  // namespace

DynamicsSignature recoverSignature(const std::vector<LearnedPattern>& patterns, const BaseGrid& grid,
                                   double max_condition) {
  std::vector<TimeScale> scales;
  std::vector<Eigen::MatrixXd> ys;
  resampleAll(patterns, grid, scales, ys);
  return recoverSignatureOnBaseGrid(scales, ys, grid, max_condition);
}

DynamicsSignature recoverSignatureJointViscous(const std::vector<LearnedPattern>& patterns, const JointPath& base,
                                               double max_condition) {
  const BaseGrid& grid = base.grid;
  std::vector<TimeScale> scales;
  std::vector<Eigen::MatrixXd> ys;
  resampleAll(patterns, grid, scales, ys);
  // the unconstrained solve validates the patterns and the design's condition
  DynamicsSignature sig = recoverSignatureOnBaseGrid(scales, ys, grid, max_condition);
  const int n = sig.joints(), P = static_cast<int>(scales.size());
  if (base.joints() != n || base.qd.cols() != grid.samples) {
    invalid("recoverSignatureJointViscous: base path has " + std::to_string(base.joints()) + " joints and " +
            std::to_string(base.qd.cols()) + " samples, the patterns " + std::to_string(n) + " and " +
            std::to_string(grid.samples));
  }
  Eigen::MatrixXd C(P, 3), Y(P, n);
  Eigen::VectorXd w(P);
  auto design = [&](int k) {
    const double t = grid.time(k);
    for (int i = 0; i < P; ++i) {
      const auto& sc = scales[static_cast<std::size_t>(i)];
      const double a = 1.0 / sc.lambda(t), b = sc.dlambda(t);
      C(i, 0) = 1.0;
      C(i, 1) = a * a;
      C(i, 2) = -a * a * a * b;
      w[i] = a;
      Y.row(i) = ys[static_cast<std::size_t>(i)].col(k).transpose();
    }
  };
  // per sample: the fit of f1, f3, f4 is linear, so with f2 = B q1' fixed it
  // is C+ y - f2 C+ w; one QR per sample serves both B and the final fit
  std::vector<Eigen::MatrixXd> fit_y(static_cast<std::size_t>(grid.samples));
  std::vector<Eigen::Vector3d> fit_w(static_cast<std::size_t>(grid.samples));
  Eigen::VectorXd num = Eigen::VectorXd::Zero(n), den = Eigen::VectorXd::Zero(n);
  for (int k = 0; k < grid.samples; ++k) {
    design(k);
    const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(C);
    const auto ks = static_cast<std::size_t>(k);
    fit_w[ks] = qr.solve(w);
    fit_y[ks] = qr.solve(Y);
    const Eigen::VectorXd pw = w - C * fit_w[ks];
    const Eigen::MatrixXd py = Y - C * fit_y[ks];
    for (int j = 0; j < n; ++j) {
      const double v = base.qd(j, k);
      num[j] += v * py.col(j).dot(pw);
      den[j] += v * v * pw.squaredNorm();
    }
  }
  Eigen::VectorXd B(n);
  for (int j = 0; j < n; ++j) B[j] = den[j] > 0.0 ? std::max(0.0, num[j] / den[j]) : 0.0;
  for (int k = 0; k < grid.samples; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    for (int j = 0; j < n; ++j) {
      const double f2 = B[j] * base.qd(j, k);
      const Eigen::Vector3d x = fit_y[ks].col(j) - f2 * fit_w[ks];
      sig.f1(j, k) = x[0];
      sig.f2(j, k) = f2;
      sig.f3(j, k) = x[1];
      sig.f4(j, k) = x[2];
    }
  }
  return sig;
}

LearnedPattern delayedPattern(const LearnedPattern& pattern, double delay_s) {
  if (!(delay_s >= 0.0) || !std::isfinite(delay_s) || !(pattern.period > 0.0) || pattern.u.cols() < 2) {
    std::ostringstream os;
    os << "delayedPattern: delay " << delay_s << " s on a pattern of period " << pattern.period << " s and "
       << pattern.u.cols() << " samples: need a finite delay >= 0, a period > 0 and >= 2 samples";
    invalid(os.str());
  }
  if (delay_s == 0.0) return pattern;
  LearnedPattern out = pattern;
  const Eigen::Index M = pattern.u.cols();
  const double shift = delay_s / pattern.period;
  for (Eigen::Index m = 0; m < M; ++m) {
    const double x = std::clamp(static_cast<double>(m) - shift, 0.0, static_cast<double>(M - 1));
    const Eigen::Index k = std::min<Eigen::Index>(static_cast<Eigen::Index>(x), M - 2);
    const double w = x - static_cast<double>(k);
    out.u.col(m) = (1.0 - w) * pattern.u.col(k) + w * pattern.u.col(k + 1);
  }
  return out;
}

Eigen::MatrixXd synthesizeOnBaseGrid(const DynamicsSignature& sig, const Eigen::VectorXd& lambda,
                                     const Eigen::VectorXd& dlambda) {
  const int N = sig.grid.samples;
  if (sig.f1.cols() != N || sig.f2.cols() != N || sig.f3.cols() != N || sig.f4.cols() != N ||
      sig.f2.rows() != sig.f1.rows() || sig.f3.rows() != sig.f1.rows() || sig.f4.rows() != sig.f1.rows()) {
    invalid("synthesizeOnBaseGrid: signature f1..f4 must all be joints x grid.samples");
  }
  if (lambda.size() != N || dlambda.size() != N) {
    std::ostringstream os;
    os << "synthesizeOnBaseGrid: lambda has " << lambda.size() << " and dlambda " << dlambda.size()
       << " samples, grid has " << N;
    invalid(os.str());
  }
  Eigen::MatrixXd u(sig.f1.rows(), N);
  for (int k = 0; k < N; ++k) {
    const double l = lambda[k], dl = dlambda[k];
    if (!(l > 0.0) || !std::isfinite(l) || !std::isfinite(dl)) {
      std::ostringstream os;
      os << "synthesizeOnBaseGrid: lambda = " << l << ", lambda' = " << dl << " at t = " << sig.grid.time(k)
         << " s (sample " << k << "): need finite lambda > 0";
      invalid(os.str());
    }
    const double a = 1.0 / l;
    u.col(k) = sig.f1.col(k) + a * sig.f2.col(k) + (a * a) * sig.f3.col(k) - (dl * a * a * a) * sig.f4.col(k);
  }
  return u;
}

Eigen::MatrixXd synthesize(const DynamicsSignature& sig, const TimeScale& scale, double period) {
  const BaseGrid& g = sig.grid;
  scale.validateOn(g.duration());
  Eigen::VectorXd lambda(g.samples), dlambda(g.samples);
  for (int k = 0; k < g.samples; ++k) {
    lambda[k] = scale.lambda(g.time(k));
    dlambda[k] = scale.dlambda(g.time(k));
  }
  return resampleToMotionTime(synthesizeOnBaseGrid(sig, lambda, dlambda), scale, g, period);
}

}  // namespace undertow
