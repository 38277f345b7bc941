#include "undertow/math/ilc.hpp"

#include <algorithm>
#include <cmath>
#include <vector>
#include <sstream>
#include <stdexcept>

namespace undertow {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr int kEdgeFit = 8;  // samples of the line a segment end is reflected about
[[noreturn]] void invalid(const std::string& what) { throw std::invalid_argument(what); }

struct Biquad {  // y = b0 x + z1; z1 = b1 x - a1 y + z2; z2 = b2 x - a2 y  (a0 = 1)
  double b0, b1, b2, a1, a2;
};

Biquad butterworth(double period, double fc, int order) {
  const double w = std::tan(kPi * fc * period);  // prewarped analog cutoff (bilinear, T/2 folded in)
  if (order == 1) {
    const double n = 1.0 / (1.0 + w);
    return {w * n, w * n, 0.0, (w - 1.0) * n, 0.0};
  }
  const double s2 = std::sqrt(2.0), w2 = w * w;
  const double n = 1.0 / (1.0 + s2 * w + w2);
  return {w2 * n, 2.0 * w2 * n, w2 * n, 2.0 * (w2 - 1.0) * n, (1.0 - s2 * w + w2) * n};
}

void runFilter(const Biquad& f, std::vector<double>& x) {
  const double c = x.front();
  double z2 = (f.b2 - f.a2) * c;
  double z1 = (f.b1 - f.a1) * c + z2;
  for (double& v : x) {
    const double in = v;
    const double y = f.b0 * in + z1;
    z1 = f.b1 * in - f.a1 * y + z2;
    z2 = f.b2 * in - f.a2 * y;
    v = y;
  }
}

void checkFinite(const Eigen::MatrixXd& m, const char* name) {
  if (!m.allFinite()) invalid(std::string("ilcUpdate: ") + name + " contains non-finite values");
}

/// The filter with odd reflection about each end: about the end sample
/// itself (fit = 0), or about the least-squares line through the `fit`
/// samples at that end (a ramp still passes unchanged; the end sample is no
/// longer pinned to its raw value).
Eigen::MatrixXd lowPassReflected(const Eigen::MatrixXd& signal, double period, double cutoff_hz, int order, int fit) {
  if (!(std::isfinite(period) && period > 0.0)) invalid("zeroPhaseLowPass: period must be finite and > 0");
  if (order != 1 && order != 2) invalid("zeroPhaseLowPass: order must be 1 or 2, got " + std::to_string(order));
  if (!(cutoff_hz > 0.0 && cutoff_hz < 0.5 / period)) {
    std::ostringstream os;
    os << "zeroPhaseLowPass: cutoff " << cutoff_hz << " Hz must be in (0, Nyquist = " << 0.5 / period << " Hz)";
    invalid(os.str());
  }
  const int n = static_cast<int>(signal.cols());
  if (n < 2) return signal;
  const Biquad f = butterworth(period, cutoff_hz, order);
  const int pad = std::max(1, std::min(n - 1, static_cast<int>(std::ceil(3.0 / (cutoff_hz * period)))));
  Eigen::MatrixXd out(signal.rows(), n);
  std::vector<double> x(static_cast<std::size_t>(n + 2 * pad));
  const int w = std::min(fit, n);
  // the end values of the least-squares lines through the first / last w samples
  auto lineEnd = [&](int j, bool at_start) {
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (int i = 0; i < w; ++i) {
      const double xi = i, yi = at_start ? signal(j, i) : signal(j, n - 1 - i);
      sx += xi;
      sy += yi;
      sxx += xi * xi;
      sxy += xi * yi;
    }
    const double det = w * sxx - sx * sx;
    return det > 0.0 ? (sy * sxx - sx * sxy) / det : sy / w;
  };
  for (int j = 0; j < signal.rows(); ++j) {
    const double first = w >= 2 ? lineEnd(j, true) : signal(j, 0);
    const double last = w >= 2 ? lineEnd(j, false) : signal(j, n - 1);
    for (int i = 0; i < pad; ++i) {
      x[static_cast<std::size_t>(i)] = 2.0 * first - signal(j, pad - i);
      x[static_cast<std::size_t>(pad + n + i)] = 2.0 * last - signal(j, n - 2 - i);
    }
    for (int i = 0; i < n; ++i) x[static_cast<std::size_t>(pad + i)] = signal(j, i);
    runFilter(f, x);
    std::reverse(x.begin(), x.end());
    runFilter(f, x);
    std::reverse(x.begin(), x.end());
    for (int i = 0; i < n; ++i) out(j, i) = x[static_cast<std::size_t>(pad + i)];
  }
  return out;
}
}  // namespace

Eigen::MatrixXd zeroPhaseLowPass(const Eigen::MatrixXd& signal, double period, double cutoff_hz, int order) {
  return lowPassReflected(signal, period, cutoff_hz, order, 0);
}


Eigen::MatrixXd ilcUpdate(const Eigen::MatrixXd& u, const Eigen::MatrixXd& e, const Eigen::MatrixXd& de,
                          double period, const IlcGains& gains) {
  const Eigen::Index n = u.rows(), M = u.cols();
  auto sizeError = [&](const char* name, const Eigen::MatrixXd& m) {
    std::ostringstream os;
    os << "ilcUpdate: " << name << " is " << m.rows() << " x " << m.cols() << ", u is " << n << " x " << M;
    invalid(os.str());
  };
  if (e.rows() != n || e.cols() != M) sizeError("e", e);
  if (de.rows() != n || de.cols() != M) sizeError("de", de);
  if (gains.phi.size() != n || gains.gamma.size() != n) {
    std::ostringstream os;
    os << "ilcUpdate: gains phi (" << gains.phi.size() << ") and gamma (" << gains.gamma.size()
       << ") need one entry per joint (" << n << ")";
    invalid(os.str());
  }
  if (!gains.phi.allFinite() || !gains.gamma.allFinite()) invalid("ilcUpdate: gains contain non-finite values");
  if (gains.shift < 0) invalid("ilcUpdate: shift must be >= 0 samples, got " + std::to_string(gains.shift));
  if (!(std::isfinite(period) && period > 0.0)) invalid("ilcUpdate: period must be finite and > 0");
  if (!(gains.q_cutoff_hz >= 0.0) || !std::isfinite(gains.q_cutoff_hz)) {
    invalid("ilcUpdate: q_cutoff_hz must be >= 0 (0 = no Q filter)");
  }
  checkFinite(u, "u");
  checkFinite(e, "e");
  checkFinite(de, "de");
  Eigen::MatrixXd v(n, M);
  for (Eigen::Index m = 0; m < M; ++m) {
    const Eigen::Index src = std::min<Eigen::Index>(M - 1, m + gains.shift);
    v.col(m) = u.col(m) + gains.phi.cwiseProduct(e.col(src)) + gains.gamma.cwiseProduct(de.col(src));
  }
  if (gains.q_cutoff_hz <= 0.0) return v;
  if (gains.q_segments.empty()) return zeroPhaseLowPass(v, period, gains.q_cutoff_hz, gains.q_order);
  Eigen::MatrixXd out(n, M);
  Eigen::Index begin = 0;
  for (std::size_t i = 0; i <= gains.q_segments.size(); ++i) {
    const Eigen::Index end = i < gains.q_segments.size() ? gains.q_segments[i] : M;
    if (end <= begin || end > M) invalid("ilcUpdate: q_segments must increase strictly inside (0, samples)");
    out.middleCols(begin, end - begin) =
        lowPassReflected(v.middleCols(begin, end - begin), period, gains.q_cutoff_hz, gains.q_order, kEdgeFit);
    begin = end;
  }
  return out;
}

namespace {

template <typename Tip>
double rmsErrorMm(const Tip& tip, const Eigen::MatrixXd& q_ref, const Eigen::MatrixXd& q, double period) {
  if (!(std::isfinite(period) && period > 0.0)) invalid("endEffectorRmsErrorMm: period must be finite and > 0");
  const Eigen::Index M = q.cols();
  double integral = 0.0;
  for (Eigen::Index m = 0; m < M; ++m) {
    const double e2 = (tip(q_ref.col(m)) - tip(q.col(m))).squaredNorm();
    integral += (m == 0 || m == M - 1) ? 0.5 * e2 : e2;
  }
  const double T = static_cast<double>(M - 1) * period;
  return 1000.0 * std::sqrt(integral * period / T);
}

void checkSizes(const Eigen::MatrixXd& q_ref, const Eigen::MatrixXd& q, Eigen::Index rows, const char* expected) {
  if ((rows > 0 && q_ref.rows() != rows) || q.rows() != q_ref.rows() || q_ref.cols() != q.cols() || q.cols() < 2) {
    std::ostringstream os;
    os << "endEffectorRmsErrorMm: q_ref (" << q_ref.rows() << " x " << q_ref.cols() << ") and q (" << q.rows()
       << " x " << q.cols() << ") must both be " << expected << " x M with M >= 2";
    invalid(os.str());
  }
}

}  // namespace

double endEffectorRmsErrorMm(const YawPitchPitchArm& arm, const Eigen::MatrixXd& q_ref, const Eigen::MatrixXd& q,
                             double period) {
  checkSizes(q_ref, q, 3, "3");
  return rmsErrorMm([&arm](const auto& qk) { return arm.forward(qk); }, q_ref, q, period);
}

double endEffectorRmsErrorMm(const TipPositionFn& tip, const Eigen::MatrixXd& q_ref, const Eigen::MatrixXd& q,
                             double period) {
  checkSizes(q_ref, q, 0, "n");
  return rmsErrorMm([&tip](const auto& qk) { return tip(qk); }, q_ref, q, period);
}

}  // namespace undertow
