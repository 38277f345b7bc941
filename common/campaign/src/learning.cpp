#include "undertow/campaign/learning.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include "undertow/persistence/digest.hpp"

namespace undertow::campaign {

void hashArm(persistence::Fnv1a64& h, const kinematics::Arm& arm) {
  if (const auto& g = arm.closedForm()) {  // the paper arm: the digest it always had
    h.vector(g->base).f64(g->l1).f64(g->l2).f64(g->l3);
    return;
  }
  const kinematics::SerialChain& c = arm.chain();
  h.str(c.name()).i64(c.joints()).matrix(c.base().matrix()).matrix(c.tip().matrix());
  for (const kinematics::RevoluteJoint& j : c.jointList()) {
    h.matrix(j.placement.matrix()).vector(j.axis).f64(j.lower).f64(j.upper);
  }
  h.vector(arm.qStart());
}

std::string motionIdProblem(const std::string& id) {
  const char* expected = "1..64 characters of [A-Za-z0-9_-], not of the refinement copies' form q<round>_<index>";
  if (id.empty() || id.size() > 64) return expected;
  for (char c : id) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
    if (!ok) return expected;
  }
  const std::size_t underscore = id.find('_');
  auto digits = [](const std::string& t) { return !t.empty() && t.find_first_not_of("0123456789") == std::string::npos; };
  if (id[0] == 'q' && underscore != std::string::npos && digits(id.substr(1, underscore - 1)) &&
      digits(id.substr(underscore + 1))) {
    return expected;
  }
  return {};
}

std::vector<BasicMotion> paperBasicMotions() {
  return {{"r1", TimeScale::uniform(1.0)},
          {"r2", TimeScale::uniform(3.0)},
          {"r3", TimeScale::uniform(1.5)},
          {"r4", TimeScale::polynomial({0.0, 1.0, 0.2})}};
}

gateway::TrialRequest makeTrialRequest(const MotionReference& reference, const Eigen::MatrixXd& u_ff,
                                       const TrialSettings& trial) {
  if (u_ff.size() != 0 && (u_ff.rows() != reference.q.rows() || u_ff.cols() != reference.q.cols())) {
    throw std::invalid_argument("feedforward is " + std::to_string(u_ff.rows()) + "x" + std::to_string(u_ff.cols()) +
                                ", the reference " + std::to_string(reference.q.rows()) + "x" +
                                std::to_string(reference.q.cols()));
  }
  gateway::TrialRequest r = gateway::makeTrialRequest(
      trial, reference.q, reference.qd,
      u_ff.size() ? u_ff : Eigen::MatrixXd::Zero(reference.q.rows(), reference.q.cols()).eval());
  r.period_s = reference.period;
  return r;
}

MotionLearner::MotionLearner(const JointPath& base, const kinematics::Arm& arm, BasicMotion motion,
                             TrialSettings trial, LearningSettings learning, const Eigen::MatrixXd& initial_feedforward,
                             const Eigen::MatrixXd& initial_rest_feedforward)
    : arm_(arm), motion_(std::move(motion)), learning_(std::move(learning)) {
  if (learning_.iterations < 1) throw std::invalid_argument("learning.iterations must be >= 1");
  if (!(learning_.dwell_s >= 0.0)) throw std::invalid_argument("learning.dwell_s must be >= 0");
  reference_ = referenceInMotionTime(base, motion_.scale, trial.period_s);
  dwell_ = static_cast<int>(std::lround(learning_.dwell_s / trial.period_s));
  const int n = static_cast<int>(reference_.q.rows());
  const int m = reference_.samples();
  trial_reference_.period = reference_.period;
  for (Eigen::MatrixXd* mat : {&trial_reference_.q, &trial_reference_.qd, &trial_reference_.qdd}) {
    mat->setZero(n, m + 2 * dwell_);
  }
  trial_reference_.q.leftCols(dwell_) = reference_.q.col(0).replicate(1, dwell_);
  trial_reference_.q.middleCols(dwell_, m) = reference_.q;
  trial_reference_.q.rightCols(dwell_) = reference_.q.col(m - 1).replicate(1, dwell_);
  trial_reference_.qd.middleCols(dwell_, m) = reference_.qd;
  trial_reference_.qdd.middleCols(dwell_, m) = reference_.qdd;
  Eigen::MatrixXd u0;
  if (initial_rest_feedforward.size() != 0 && initial_feedforward.size() == 0) {
    throw std::invalid_argument("MotionLearner(" + motion_.id + "): initial rest feedforward without u_0");
  }
  if (initial_feedforward.size() != 0) {
    if (initial_feedforward.rows() != n || initial_feedforward.cols() != m || !initial_feedforward.allFinite()) {
      throw std::invalid_argument("MotionLearner(" + motion_.id + "): initial feedforward must be finite and " +
                                  std::to_string(n) + "x" + std::to_string(m));
    }
    Eigen::MatrixXd rest(n, 2);
    rest << initial_feedforward.col(0), initial_feedforward.col(m - 1);
    if (initial_rest_feedforward.size() != 0) {
      if (initial_rest_feedforward.rows() != n || initial_rest_feedforward.cols() != 2 ||
          !initial_rest_feedforward.allFinite()) {
        throw std::invalid_argument("MotionLearner(" + motion_.id + "): initial rest feedforward must be finite and " +
                                    std::to_string(n) + "x2");
      }
      rest = initial_rest_feedforward;
    }
    u0.resize(n, m + 2 * dwell_);
    u0.leftCols(dwell_) = rest.col(0).replicate(1, dwell_);
    u0.middleCols(dwell_, m) = initial_feedforward;
    u0.rightCols(dwell_) = rest.col(1).replicate(1, dwell_);
  }
  if (learning_.q_segments_at_rest && dwell_ > 0) learning_.gains.q_segments = {dwell_, dwell_ + m};
  request_ = makeTrialRequest(trial_reference_, u0, trial);
  if (learning_.q_filter_correction_only) u0_ = u0;
  outcome_.motion_id = motion_.id;
  outcome_.pattern.scale = motion_.scale;
  outcome_.pattern.period = trial.period_s;
  outcome_.pattern.u = request_.u_ff.middleCols(dwell_, m);

  persistence::Fnv1a64 h;
  h.str(motion_.id).u64(persistence::digest(request_));
  h.i64(learning_.iterations).f64(learning_.tolerance_mm).i64(learning_.max_retries).f64(learning_.dwell_s);
  h.i64(learning_.average_last).vector(learning_.gains.phi).vector(learning_.gains.gamma);
  h.i64(learning_.gains.shift).f64(learning_.gains.q_cutoff_hz).i64(learning_.gains.q_order);
  if (learning_.q_segments_at_rest) h.str("q_segments_at_rest");  // absent: fingerprints as before
  if (u0_.size() != 0) h.str("q_filter_correction_only");
  hashArm(h, arm_);
  fingerprint_ = h.value();
}

persistence::LearnerCheckpoint MotionLearner::checkpoint() const {
  persistence::LearnerCheckpoint c;
  c.motion_id = motion_.id;
  c.fingerprint = fingerprint_;
  c.u_ff = request_.u_ff;
  c.pattern = outcome_.pattern;
  c.rms_mm = outcome_.rms_mm;
  c.trial_wall_s = outcome_.trial_wall_s;
  c.trials = outcome_.trials;
  c.clamped_feedforward_samples = outcome_.clamped_feedforward_samples;
  c.converged = outcome_.converged;
  c.failure = outcome_.failure;
  c.pattern_sum = pattern_sum_;
  c.pattern_terms = pattern_terms_;
  c.retries = retries_;
  return c;
}

void MotionLearner::restore(const persistence::LearnerCheckpoint& c) {
  const auto refuse = [&](const std::string& what) {
    throw std::invalid_argument("MotionLearner(" + motion_.id + ")::restore: " + what);
  };
  if (c.motion_id != motion_.id) refuse("checkpoint is of motion '" + c.motion_id + "'");
  if (c.fingerprint != fingerprint_) refuse("checkpoint was taken with another configuration (fingerprint differs)");
  if (c.u_ff.rows() != request_.u_ff.rows() || c.u_ff.cols() != request_.u_ff.cols())
    refuse("u_ff is " + std::to_string(c.u_ff.rows()) + "x" + std::to_string(c.u_ff.cols()) + ", expected " +
           std::to_string(request_.u_ff.rows()) + "x" + std::to_string(request_.u_ff.cols()));
  if (c.pattern.u.rows() != outcome_.pattern.u.rows() || c.pattern.u.cols() != outcome_.pattern.u.cols())
    refuse("pattern size differs");
  if (c.pattern_terms > 0 && (c.pattern_sum.rows() != c.pattern.u.rows() || c.pattern_sum.cols() != c.pattern.u.cols()))
    refuse("pattern_sum size differs");
  if (c.rms_mm.size() != c.trial_wall_s.size() || c.rms_mm.size() > static_cast<std::size_t>(learning_.iterations) ||
      c.trials < static_cast<int>(c.rms_mm.size()) || c.retries < 0 || c.retries > learning_.max_retries + 1 ||
      c.pattern_terms < 0)
    refuse("counts inconsistent with the learning settings");
  request_.u_ff = c.u_ff;
  outcome_.pattern = c.pattern;
  outcome_.rms_mm = c.rms_mm;
  outcome_.trial_wall_s = c.trial_wall_s;
  outcome_.trials = c.trials;
  outcome_.clamped_feedforward_samples = c.clamped_feedforward_samples;
  outcome_.converged = c.converged;
  outcome_.failure = c.failure;
  pattern_sum_ = c.pattern_sum;
  pattern_terms_ = c.pattern_terms;
  retries_ = c.retries;
}

bool MotionLearner::done() const {
  if (!outcome_.failure.empty()) return true;
  if (iteration() >= learning_.iterations) return true;
  return learning_.tolerance_mm > 0.0 && !outcome_.rms_mm.empty() && outcome_.rms_mm.back() < learning_.tolerance_mm;
}

bool MotionLearner::absorb(const gateway::TrialResult& result) {
  ++outcome_.trials;
  if (result.status != gateway::TrialStatus::Completed) {
    if (++retries_ > learning_.max_retries) {
      outcome_.failure = "motion " + motion_.id + " trial " + std::to_string(iteration() + 1) + " " +
                         gateway::toString(result.status) + ": " + result.reason;
    }
    return false;
  }
  retries_ = 0;
  outcome_.trial_wall_s.push_back(result.wall_time_s);
  outcome_.last_trial_saturation_samples = result.saturation_count.size() ? result.saturation_count.sum() : 0;
  const int m = reference_.samples();
  outcome_.rms_mm.push_back(
      kinematics::endEffectorRmsErrorMm(arm_, reference_.q, result.q.middleCols(dwell_, m), reference_.period));

  const Eigen::MatrixXd e = trial_reference_.q - result.q;
  const Eigen::MatrixXd de = trial_reference_.qd - result.qd;
  Eigen::MatrixXd next = ilcUpdate(u0_.size() ? (request_.u_ff - u0_).eval() : request_.u_ff, e, de, reference_.period,
                                   learning_.gains);
  if (u0_.size() != 0) next += u0_;
  for (Eigen::Index j = 0; j < next.rows(); ++j) {
    for (Eigen::Index k = 0; k < next.cols(); ++k) {
      double& v = next(j, k);
      if (v > request_.u_max(j)) {
        v = request_.u_max(j);
        ++outcome_.clamped_feedforward_samples;
      } else if (v < request_.u_min(j)) {
        v = request_.u_min(j);
        ++outcome_.clamped_feedforward_samples;
      }
    }
  }
  request_.u_ff = next;
  const int first_averaged = learning_.iterations - std::max(1, learning_.average_last) + 1;
  if (iteration() >= first_averaged) {
    if (pattern_terms_ == 0) pattern_sum_.setZero(next.rows(), m);
    pattern_sum_ += request_.u_ff.middleCols(dwell_, m);
    ++pattern_terms_;
    outcome_.pattern.u = pattern_sum_ / pattern_terms_;
  } else {
    outcome_.pattern.u = request_.u_ff.middleCols(dwell_, m);
  }
  outcome_.converged = learning_.tolerance_mm > 0.0 ? outcome_.rms_mm.back() < learning_.tolerance_mm
                                                    : iteration() >= learning_.iterations;
  return true;
}

LearningOutcome learnBasicMotion(TrialExecutor& executor, const JointPath& base, const kinematics::Arm& arm,
                                 const BasicMotion& motion, const TrialSettings& trial,
                                 const LearningSettings& learning, const ProgressFn& progress) {
  MotionLearner learner(base, arm, motion, trial, learning);
  while (!learner.done()) {
    const gateway::TrialResult result = executor.execute(learner.nextRequest());
    const bool ok = learner.absorb(result);
    if (progress) {
      Progress p;
      p.stage = "learn";
      p.motion_id = motion.id;
      p.iteration = learner.iteration();
      p.rms_mm = ok ? learner.outcome().rms_mm.back() : 0.0;
      p.message = ok ? "" : std::string(gateway::toString(result.status)) + ": " + result.reason;
      progress(p);
    }
  }
  return learner.outcome();
}

}  // namespace undertow::campaign
