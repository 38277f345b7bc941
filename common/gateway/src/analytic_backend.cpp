#include "undertow/gateway/analytic_backend.hpp"

#include <cmath>
#include <memory>
#include <sstream>
#include <stdexcept>

#include <Eigen/Cholesky>

#include "undertow/config/node.hpp"

namespace undertow::gateway {

AnalyticBackendOptions AnalyticBackendOptions::fromConfig(const config::Node& n) {
  n.rejectUnknownKeys({"current_to_torque_Nm_per_A", "coulomb_smoothing_rad_s", "substeps"});
  AnalyticBackendOptions o;
  if (n.has("current_to_torque_Nm_per_A")) {
    const std::vector<double> k = n.getVector("current_to_torque_Nm_per_A", 3);
    for (int j = 0; j < 3; ++j) {
      if (!(k[static_cast<std::size_t>(j)] > 0.0) || !std::isfinite(k[static_cast<std::size_t>(j)])) {
        n.fail("current_to_torque_Nm_per_A", "three torque constants > 0 [N m/A]");
      }
      o.current_to_torque[j] = k[static_cast<std::size_t>(j)];
    }
  }
  if (n.has("coulomb_smoothing_rad_s")) o.coulomb_smoothing_rad_s = n.getPositive("coulomb_smoothing_rad_s");
  o.substeps = n.get<int>("substeps", o.substeps);
  if (o.substeps < 1 || o.substeps > 100) n.fail("substeps", "an integer in 1 .. 100");
  return o;
}

namespace {

Eigen::Vector3d coulombFriction(const AnalyticBackendOptions& o, const Eigen::Vector3d& qd) {
  Eigen::Vector3d f;
  for (int j = 0; j < 3; ++j) f[j] = o.arm.coulomb[j] * std::tanh(qd[j] / o.coulomb_smoothing_rad_s);
  return f;
}

Eigen::Vector3d jointFriction(const AnalyticBackendOptions& o, const Eigen::Vector3d& qd) {
  return o.arm.viscous.cwiseProduct(qd) + coulombFriction(o, qd);
}

}  // namespace

Eigen::MatrixXd analyticArmCurrent(const AnalyticBackendOptions& options, const Eigen::MatrixXd& q,
                                   const Eigen::MatrixXd& qd, const Eigen::MatrixXd& qdd) {
  if (q.rows() != 3 || qd.rows() != 3 || qdd.rows() != 3 || qd.cols() != q.cols() || qdd.cols() != q.cols()) {
    throw std::invalid_argument("analyticArmCurrent: q, qd, qdd must be 3 x samples each");
  }
  const ReferenceArmDynamics model(options.arm);
  Eigen::MatrixXd u(3, q.cols());
  for (Eigen::Index k = 0; k < q.cols(); ++k) {
    const Eigen::Vector3d qk = q.col(k), vk = qd.col(k), ak = qdd.col(k);
    const Eigen::Vector3d tau = model.bodyForces(qk, vk, ak) + model.staticLoad(qk) + jointFriction(options, vk);
    u.col(k) = tau.cwiseQuotient(options.current_to_torque);
  }
  return u;
}

DynamicsSignature analyticArmSignature(const AnalyticBackendOptions& options, const JointPath& base) {
  if (base.joints() != 3) throw std::invalid_argument("analyticArmSignature: the base path must have 3 joints");
  const ReferenceArmDynamics model(options.arm);
  DynamicsSignature s;
  s.grid = base.grid;
  for (Eigen::MatrixXd* f : {&s.f1, &s.f2, &s.f3, &s.f4}) f->resize(3, base.grid.samples);
  for (int k = 0; k < base.grid.samples; ++k) {
    const Eigen::Vector3d q = base.q.col(k), v = base.qd.col(k), a = base.qdd.col(k);
    s.f1.col(k) = (model.staticLoad(q) + coulombFriction(options, v)).cwiseQuotient(options.current_to_torque);
    s.f2.col(k) = options.arm.viscous.cwiseProduct(v).cwiseQuotient(options.current_to_torque);
    s.f3.col(k) = model.bodyForces(q, v, a).cwiseQuotient(options.current_to_torque);
    s.f4.col(k) = (model.massMatrix(q) * v).cwiseQuotient(options.current_to_torque);
  }
  return s;
}

AnalyticBackend::AnalyticBackend() = default;

bool AnalyticBackend::configure(const AnalyticBackendOptions& options) {
  // Through the base-class lifecycle, with the options handed to onConfigure().
  direct_options_ = std::make_unique<AnalyticBackendOptions>(options);
  const bool ok = HardwareBackend::configure(config::Node::loadString("{}", "<AnalyticBackendOptions>"));
  direct_options_.reset();
  return ok;
}

void AnalyticBackend::onConfigure(const config::Node& node) {
  options_ = direct_options_ ? *direct_options_ : AnalyticBackendOptions::fromConfig(node);
  model_ = ReferenceArmDynamics(options_.arm);
  state_.setZero();
  period_s_ = 0.0;
}

ArmModelCheck AnalyticBackend::checkArmModel(const Eigen::MatrixXd& q, const Eigen::MatrixXd& p,
                                             const std::vector<Eigen::Matrix3d>& orientations, double dt) const {
  if (q.rows() != 3 || p.rows() != 3 || q.cols() != p.cols()) {
    throw std::invalid_argument("analytic: checkArmModel needs 3 x samples of q and p");
  }
  if (!orientations.empty()) {
    throw std::invalid_argument("analytic: the reference arm's tip has no orientation (a position path only)");
  }
  double worst = 0.0;
  Eigen::Index at = 0;
  for (Eigen::Index k = 0; k < q.cols(); ++k) {
    const double d = (model_.arm().forward(q.col(k)) - p.col(k)).norm();
    if (d > worst) {
      worst = d;
      at = k;
    }
  }
  if (worst > 1e-6) {
    std::ostringstream os;
    os << "arm model mismatch: the analytic reference arm's tip is " << worst << " m off the campaign path at sample "
       << at << " (t = " << static_cast<double>(at) * dt << " s; its geometry is Table I's, base at "
       << model_.arm().geometry().base.transpose() << " m)";
    throw std::runtime_error(os.str());
  }
  return {worst, -1.0};
}

void AnalyticBackend::onStartTrial(const Eigen::VectorXd& q_start, double period_s) {
  if (q_start.size() != 3 || !q_start.allFinite()) throw std::invalid_argument("analytic: q_start must be 3 finite angles");
  if (!(period_s > 0.0) || !std::isfinite(period_s)) throw std::invalid_argument("analytic: period must be > 0");
  state_.head<3>() = q_start;
  state_.tail<3>().setZero();
  period_s_ = period_s;
  time_s_ = 0.0;
}

Eigen::Matrix<double, 6, 1> AnalyticBackend::derivative(const Eigen::Matrix<double, 6, 1>& x,
                                                        const Eigen::Vector3d& tau) const {
  const Eigen::Vector3d q = x.head<3>(), qd = x.tail<3>();
  const Eigen::Vector3d bias =
      model_.bodyForces(q, qd, Eigen::Vector3d::Zero()) + model_.staticLoad(q) + jointFriction(options_, qd);
  Eigen::Matrix<double, 6, 1> dx;
  dx.head<3>() = qd;
  dx.tail<3>() = model_.massMatrix(q).ldlt().solve(tau - bias);
  return dx;
}

bool AnalyticBackend::onRead(JointMeasurement& out) {
  if (out.q.size() != 3 || out.qd.size() != 3 || out.q_true.size() != 3 || out.qd_true.size() != 3) {
    setError("analytic: read(): measurement not sized (call JointMeasurement::resize(joints()) first)");
    return false;
  }
  if (period_s_ == 0.0) {
    setError("analytic: read() before startTrial()");
    return false;
  }
  out.q = state_.head<3>();
  out.qd = state_.tail<3>();
  out.time_s = time_s_;
  out.has_truth = true;
  out.q_true = out.q;
  out.qd_true = out.qd;
  return true;
}

bool AnalyticBackend::onWrite(const Eigen::VectorXd& current_A) {
  if (current_A.size() != 3 || !current_A.allFinite()) {
    setError("analytic: write(): the current must be 3 finite values");
    return false;
  }
  if (period_s_ == 0.0) {
    setError("analytic: write() before startTrial()");
    return false;
  }
  const Eigen::Vector3d tau = current_A.cwiseProduct(options_.current_to_torque);
  const double h = period_s_ / options_.substeps;
  for (int s = 0; s < options_.substeps; ++s) {
    const Eigen::Matrix<double, 6, 1> k1 = derivative(state_, tau);
    const Eigen::Matrix<double, 6, 1> k2 = derivative(state_ + 0.5 * h * k1, tau);
    const Eigen::Matrix<double, 6, 1> k3 = derivative(state_ + 0.5 * h * k2, tau);
    const Eigen::Matrix<double, 6, 1> k4 = derivative(state_ + h * k3, tau);
    state_ += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  time_s_ += period_s_;
  if (!state_.allFinite()) {
    setError("analytic: the state became non-finite");
    return false;
  }
  return true;
}

void registerAnalyticBackend() {
  registerBackendFactory("analytic", [] { return std::unique_ptr<HardwareBackend>(std::make_unique<AnalyticBackend>()); });
}

}  // namespace undertow::gateway
