#include "undertow/campaign/journal.hpp"

#include <cmath>
#include <stdexcept>

#include "undertow/persistence/digest.hpp"

namespace undertow::campaign {
namespace {

namespace up = persistence;
const char* const kCampaignKey = "campaign";
const char* const kSignatureKey = "signature";

std::string motionKey(const std::string& motion_id, const char* what) { return "motion-" + motion_id + "-" + what; }

}  // namespace

std::uint64_t campaignFingerprint(const CampaignSettings& s) {
  up::Fnv1a64 h;
  if (const auto& g = s.arm.closedForm()) {  // the paper arm: the fingerprint it always had
    h.f64(g->l1).f64(g->l2).f64(g->l3).vector(g->base).u64(g->elbow_up ? 1 : 0);
  } else {
    hashArm(h, s.arm);
  }
  const JointPath base = makeBasePath(s);
  h.f64(base.grid.dt).i64(base.grid.samples).matrix(base.q).matrix(base.qd).matrix(base.qdd);
  h.u64(s.motions.size());
  for (const auto& m : s.motions) {
    h.str(m.id).str(m.scale.describe()).i64(static_cast<int>(m.scale.kind()));
    if (m.scale.kind() == TimeScale::Kind::Uniform || m.scale.kind() == TimeScale::Kind::Polynomial)
      for (double c : m.scale.polynomialCoefficients()) h.f64(c);
  }
  const TrialSettings& t = s.trial;
  h.f64(t.period_s).vector(t.kp).vector(t.kd).vector(t.u_min).vector(t.u_max).vector(t.q_min).vector(t.q_max);
  h.vector(t.qd_max).u64(static_cast<std::uint64_t>(t.policy));
  const LearningSettings& l = s.learning;
  h.i64(l.iterations).f64(l.tolerance_mm).i64(l.max_retries).f64(l.dwell_s).i64(l.average_last);
  h.vector(l.gains.phi).vector(l.gains.gamma).i64(l.gains.shift).f64(l.gains.q_cutoff_hz).i64(l.gains.q_order);
  if (l.q_segments_at_rest) h.str("q_segments_at_rest");  // absent: digests as before
  const PlannerLimits& p = s.planner_limits;
  h.vector(p.u_min).vector(p.u_max).f64(p.lambda_min).f64(p.lambda_max);
  h.u64(p.joint_velocity_max ? 1 : 0);
  if (p.joint_velocity_max) h.vector(*p.joint_velocity_max);
  if (p.u_min_path.size() > 0) h.matrix(p.u_min_path);
  if (p.u_max_path.size() > 0) h.matrix(p.u_max_path);
  h.str(s.solver).f64(s.max_condition);
  if (s.planner_options.subdivision > 1) h.str("subdivision").i64(s.planner_options.subdivision);  // absent: as before
  if (s.planner_options.bend_passes > 0) h.str("bend_passes").i64(s.planner_options.bend_passes);  // absent: as before
  if (s.joint_viscous) h.str("joint_viscous");  // absent: as before
  if (s.feedforward_delay_s > 0.0) h.str("feedforward_delay").f64(s.feedforward_delay_s);  // absent: as before
  if (s.f4_smoothing_s > 0.0) h.str("f4_smoothing").f64(s.f4_smoothing_s);  // absent: as before
  if (!std::isinf(s.planner_options.current_rate_max)) h.str("current_rate_max").f64(s.planner_options.current_rate_max);
  if (s.rest_model) h.str("rest_model").f64(s.rest_model->model_fraction).f64(s.rest_model->fit_fraction);
  if (s.rest_model && s.rest_model->friction_onset_immediate) h.str("friction_onset_immediate");
  if (s.rest_model && s.rest_model->rank_tolerance > 0.0) h.str("rank_tolerance").f64(s.rest_model->rank_tolerance);
  if (s.rest_model && (s.rest_model->approach_model_fraction != s.rest_model->model_fraction ||
                       s.rest_model->approach_fit_fraction != s.rest_model->fit_fraction)) {
    h.str("approach").f64(s.rest_model->approach_model_fraction).f64(s.rest_model->approach_fit_fraction);
  }
  const RefinementSettings& r = s.refinement;
  if (r.correction == RefinementSettings::Correction::Static) {  // absent: as before
    h.str("refinement_static").f64(r.edge_start_s).f64(r.edge_end_s).i64(r.switch_guard_periods).f64(r.switch_jump_A);
  }
  if (r.q_filter_correction_only) h.str("refinement_q_filter_correction");  // absent: as before
  return h.value();
}

std::uint64_t patternDigest(const LearnedPattern& pattern) { return up::digest(pattern.u); }

CampaignJournal::CampaignJournal(const std::string& directory, DamageFn on_damage)
    : store_(directory), on_damage_(std::move(on_damage)) {
  removed_temp_ = store_.removeLeftoverTempFiles();
  damaged_ = store_.verifyAll();
  for (const auto& d : damaged_) reportDamage(d.key, d.status, d.message);
}

void CampaignJournal::reportDamage(const std::string& key, up::ReadStatus status, const std::string& message) const {
  if (on_damage_) on_damage_(key, status, message);
}

std::optional<up::CampaignRecord> CampaignJournal::campaign(std::uint64_t fingerprint, std::string* why) const {
  const up::ReadResult r = store_.read(kCampaignKey);
  if (r.status == up::ReadStatus::Missing) {
    if (why) *why = "no campaign record in " + store_.directory();
    return std::nullopt;
  }
  if (!r.ok()) {
    if (why) *why = r.message;
    return std::nullopt;
  }
  up::CampaignRecord record;
  try {
    record = up::decodeCampaignRecord(r.payload);
  } catch (const up::DecodeError& e) {
    if (why) *why = "state file " + store_.pathOf(kCampaignKey) + ": " + e.what();
    return std::nullopt;
  }
  if (record.fingerprint != fingerprint) {
    if (why) *why = "state file " + store_.pathOf(kCampaignKey) + " is of another campaign configuration (fingerprint " +
                    up::hex64(record.fingerprint) + ", this configuration " + up::hex64(fingerprint) + ")";
    return std::nullopt;
  }
  return record;
}

void CampaignJournal::clear() {
  for (const auto& key : store_.list()) store_.remove(key);
}

void CampaignJournal::begin(const up::CampaignRecord& record) {
  clear();
  up::save(store_, kCampaignKey, record);
}

void CampaignJournal::update(const up::CampaignRecord& record) { up::save(store_, kCampaignKey, record); }

void CampaignJournal::saveLearner(const MotionLearner& learner) const {
  if (learner.done()) up::save(store_, motionKey(learner.motion().id, "pattern"), learner.outcome().pattern);
  up::save(store_, motionKey(learner.motion().id, "checkpoint"), learner.checkpoint());
}

CampaignJournal::Restore CampaignJournal::restoreLearner(MotionLearner& learner, std::string* message) const {
  const std::string key = motionKey(learner.motion().id, "checkpoint");
  const up::ReadResult r = store_.read(key);
  if (r.status == up::ReadStatus::Missing) return Restore::Missing;
  std::string why;
  up::ReadStatus status = r.status;
  if (r.ok()) {
    try {
      learner.restore(up::decodeLearnerCheckpoint(r.payload));
      return Restore::Restored;
    } catch (const std::exception& e) {  // DecodeError or MotionLearner::restore's refusal
      why = "state file " + store_.pathOf(key) + ": " + e.what();
      status = up::ReadStatus::Ok;
    }
  } else {
    why = r.message;
  }
  reportDamage(key, status, why);
  store_.remove(key);
  if (message) *message = why;
  return Restore::Damaged;
}

std::string CampaignJournal::learningTrialPrefix(const std::string& motion_id) { return motionKey(motion_id, "trial"); }

void CampaignJournal::saveSignature(const DynamicsSignature& signature) const {
  up::save(store_, kSignatureKey, signature);
}

std::optional<DynamicsSignature> CampaignJournal::loadSignature() const {
  const up::ReadResult r = store_.read(kSignatureKey);
  if (r.status == up::ReadStatus::Missing) return std::nullopt;
  if (!r.ok()) {
    reportDamage(kSignatureKey, r.status, r.message);
    return std::nullopt;
  }
  try {
    return up::decodeDynamicsSignature(r.payload);
  } catch (const up::DecodeError& e) {
    reportDamage(kSignatureKey, up::ReadStatus::Ok, "state file " + store_.pathOf(kSignatureKey) + ": " + e.what());
    return std::nullopt;
  }
}

JournalingExecutor::JournalingExecutor(TrialExecutor& inner, const up::StateStore* store, std::string prefix,
                                       CampaignJournal::DamageFn on_damage)
    : inner_(inner), store_(store), prefix_(std::move(prefix)), on_damage_(std::move(on_damage)) {}

gateway::TrialResult JournalingExecutor::execute(const gateway::TrialRequest& request) {
  last_replayed_ = false;
  if (store_ == nullptr) return inner_.execute(request);
  const std::string key = prefix_ + "-" + up::hex64(up::digest(request));
  const up::ReadResult r = store_->read(key);
  if (r.ok()) {
    try {
      gateway::TrialResult result = up::decodeTrialResult(r.payload);
      if (result.status == gateway::TrialStatus::Completed && result.q.cols() == request.q_ref.cols() &&
          result.q.rows() == request.q_ref.rows()) {
        last_replayed_ = true;
        ++replayed_;
        return result;
      }
      if (on_damage_) on_damage_(key, up::ReadStatus::Ok, "state file " + store_->pathOf(key) + ": does not fit its request");
    } catch (const up::DecodeError& e) {
      if (on_damage_) on_damage_(key, up::ReadStatus::Ok, "state file " + store_->pathOf(key) + ": " + e.what());
    }
  } else if (r.status != up::ReadStatus::Missing && on_damage_) {
    on_damage_(key, r.status, r.message);
  }
  gateway::TrialResult result = inner_.execute(request);
  if (result.status == gateway::TrialStatus::Completed) up::save(*store_, key, result);
  return result;
}

}  // namespace undertow::campaign
