#include "undertow/gateway/trial.hpp"

#include <cmath>
#include <sstream>

namespace undertow::gateway {

const char* toString(SaturationPolicy policy) { return policy == SaturationPolicy::Clamp ? "clamp" : "abort"; }

const char* toString(TrialStatus status) {
  switch (status) {
    case TrialStatus::Completed: return "completed";
    case TrialStatus::Aborted: return "aborted";
    case TrialStatus::Rejected: return "rejected";
    case TrialStatus::Failed: return "failed";
  }
  return "?";
}

const char* toString(OperatorHold hold) {
  switch (hold) {
    case OperatorHold::None: return "none";
    case OperatorHold::Stop: return "stop";
    case OperatorHold::Estop: return "estop";
  }
  return "?";
}

const char* toString(ClaimRefusal refusal) {
  switch (refusal) {
    case ClaimRefusal::None: return "none";
    case ClaimRefusal::OtherCampaign: return "other_campaign";
    case ClaimRefusal::NoCampaign: return "no_campaign";
  }
  return "?";
}

namespace {

std::string dims(const Eigen::MatrixXd& m) {
  return std::to_string(m.rows()) + " x " + std::to_string(m.cols());
}

// First non-finite entry of a matrix as "field(joint j, sample k)", or "".
std::string firstNonFinite(const Eigen::MatrixXd& m, const char* field) {
  for (Eigen::Index k = 0; k < m.cols(); ++k) {
    for (Eigen::Index j = 0; j < m.rows(); ++j) {
      if (!std::isfinite(m(j, k))) {
        std::ostringstream s;
        s << field << " has a non-finite value (" << m(j, k) << ") at joint " << j << ", sample " << k;
        return s.str();
      }
    }
  }
  return {};
}

std::string firstNonFinite(const Eigen::VectorXd& v, const char* field) {
  for (Eigen::Index j = 0; j < v.size(); ++j) {
    if (!std::isfinite(v[j])) {
      std::ostringstream s;
      s << field << " has a non-finite value (" << v[j] << ") at joint " << j;
      return s.str();
    }
  }
  return {};
}

}  // namespace

std::string validateTrialRequest(const TrialRequest& r, int joints) {
  if (!std::isfinite(r.period_s) || r.period_s <= 0.0) {
    return "period_s must be a positive finite number of seconds, got " + std::to_string(r.period_s);
  }
  if (r.q_ref.rows() != joints) {
    return "q_ref has " + std::to_string(r.q_ref.rows()) + " rows, the arm has " + std::to_string(joints) + " joints";
  }
  if (r.q_ref.cols() < 2) return "q_ref needs at least 2 samples, has " + std::to_string(r.q_ref.cols());
  if (r.qd_ref.rows() != r.q_ref.rows() || r.qd_ref.cols() != r.q_ref.cols()) {
    return "qd_ref is " + dims(r.qd_ref) + ", q_ref is " + dims(r.q_ref);
  }
  if (r.u_ff.rows() != r.q_ref.rows() || r.u_ff.cols() != r.q_ref.cols()) {
    return "u_ff is " + dims(r.u_ff) + ", q_ref is " + dims(r.q_ref);
  }
  const std::pair<const Eigen::VectorXd*, const char*> vectors[] = {
      {&r.kp, "kp"}, {&r.kd, "kd"}, {&r.u_min, "u_min"}, {&r.u_max, "u_max"},
      {&r.q_min, "q_min"}, {&r.q_max, "q_max"}, {&r.qd_max, "qd_max"}};
  for (const auto& [v, name] : vectors) {
    if (v->size() != joints) {
      return std::string(name) + " has " + std::to_string(v->size()) + " entries, the arm has " +
             std::to_string(joints) + " joints";
    }
    if (auto why = firstNonFinite(*v, name); !why.empty()) return why;
  }
  for (const auto& [m, name] : {std::pair<const Eigen::MatrixXd*, const char*>{&r.q_ref, "q_ref"},
                                {&r.qd_ref, "qd_ref"}, {&r.u_ff, "u_ff"}}) {
    if (auto why = firstNonFinite(*m, name); !why.empty()) return why;
  }
  for (int j = 0; j < joints; ++j) {
    const std::string at = " at joint " + std::to_string(j);
    if (r.kp[j] < 0.0) return "kp must be >= 0" + at;
    if (r.kd[j] < 0.0) return "kd must be >= 0" + at;
    if (!(r.u_min[j] < r.u_max[j])) return "u_min must be < u_max" + at;
    if (!(r.q_min[j] < r.q_max[j])) return "q_min must be < q_max" + at;
    if (!(r.qd_max[j] > 0.0)) return "qd_max must be > 0" + at;
  }
  for (Eigen::Index k = 0; k < r.q_ref.cols(); ++k) {
    for (int j = 0; j < joints; ++j) {
      if (r.u_ff(j, k) < r.u_min[j] || r.u_ff(j, k) > r.u_max[j]) {
        std::ostringstream s;
        s << "u_ff = " << r.u_ff(j, k) << " A at joint " << j << ", sample " << k << " is outside the current limits ["
          << r.u_min[j] << ", " << r.u_max[j] << "] A";
        return s.str();
      }
      if (r.q_ref(j, k) < r.q_min[j] || r.q_ref(j, k) > r.q_max[j]) {
        std::ostringstream s;
        s << "q_ref = " << r.q_ref(j, k) << " rad at joint " << j << ", sample " << k << " is outside the joint limits ["
          << r.q_min[j] << ", " << r.q_max[j] << "] rad";
        return s.str();
      }
      if (std::abs(r.qd_ref(j, k)) > r.qd_max[j]) {
        std::ostringstream s;
        s << "|qd_ref| = " << std::abs(r.qd_ref(j, k)) << " rad/s at joint " << j << ", sample " << k
          << " exceeds qd_max = " << r.qd_max[j] << " rad/s";
        return s.str();
      }
    }
  }
  return {};
}

}  // namespace undertow::gateway

namespace undertow::gateway {
namespace {
class Fnv1a {
 public:
  void bytes(const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) {
      h_ ^= p[i];
      h_ *= 0x100000001b3ULL;
    }
  }
  template <typename M>
  void matrix(const M& m) {
    const std::int64_t dims[2] = {static_cast<std::int64_t>(m.rows()), static_cast<std::int64_t>(m.cols())};
    bytes(dims, sizeof dims);
    if (m.size() > 0) bytes(m.data(), sizeof(double) * static_cast<std::size_t>(m.size()));
  }
  std::uint64_t value() const { return h_; }

 private:
  std::uint64_t h_ = 0xcbf29ce484222325ULL;
};
}  // namespace

std::uint64_t trialContentKey(const TrialRequest& r) {
  Fnv1a h;
  h.bytes(&r.period_s, sizeof r.period_s);
  h.matrix(r.q_ref);
  h.matrix(r.qd_ref);
  h.matrix(r.u_ff);
  h.matrix(r.kp);
  h.matrix(r.kd);
  h.matrix(r.u_min);
  h.matrix(r.u_max);
  h.matrix(r.q_min);
  h.matrix(r.q_max);
  h.matrix(r.qd_max);
  const int policy = r.policy == SaturationPolicy::Abort ? 1 : 0;
  h.bytes(&policy, sizeof policy);
  return h.value();
}

}  // namespace undertow::gateway
