#include "undertow/persistence/records.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace undertow::persistence {
namespace {

constexpr std::uint32_t tag(const char (&s)[5]) {
  return static_cast<std::uint32_t>(static_cast<unsigned char>(s[0])) |
         static_cast<std::uint32_t>(static_cast<unsigned char>(s[1])) << 8 |
         static_cast<std::uint32_t>(static_cast<unsigned char>(s[2])) << 16 |
         static_cast<std::uint32_t>(static_cast<unsigned char>(s[3])) << 24;
}

constexpr std::uint32_t kTrialTag = tag("TRES");
constexpr std::uint32_t kPatternTag = tag("LPAT");
constexpr std::uint32_t kProgressTag = tag("LPRG");
constexpr std::uint32_t kSignatureTag = tag("DSIG");
constexpr std::uint32_t kCheckpointTag = tag("LCKP");
constexpr std::uint32_t kCampaignTag = tag("CREC");
constexpr std::uint32_t kRecordVersion = 1;

// Loaded numbers feed the learner and the arm: NaN/Inf in a record (a bug
// or a hand-edited file with a fixed-up digest) is refused, naming the field.
void requireFinite(const Eigen::MatrixXd& m, const char* record, const char* field, Eigen::Index cols = -1) {
  const Eigen::Index n = cols < 0 ? m.cols() : std::min(cols, m.cols());
  if (!m.leftCols(n).allFinite()) throw DecodeError(std::string("decode: ") + record + " " + field + " has a non-finite value");
}
void requireFinite(const std::vector<double>& v, const char* record, const char* field) {
  for (double x : v) {
    if (!std::isfinite(x)) throw DecodeError(std::string("decode: ") + record + " " + field + " has a non-finite value");
  }
}
void requirePeriod(double period, const char* record) {
  if (!(std::isfinite(period) && period > 0.0)) throw DecodeError(std::string("decode: ") + record + " period not finite and > 0");
}

void header(BinaryWriter& out, std::uint32_t record_tag) {
  out.u32(record_tag);
  out.u32(kRecordVersion);
}

void expectHeader(BinaryReader& in, std::uint32_t record_tag, const char* record) {
  const std::uint32_t t = in.u32("record tag");
  if (t != record_tag) {
    std::ostringstream os;
    os << "decode: not a " << record << " record (tag 0x" << std::hex << t << ", expected 0x" << record_tag << ")";
    throw DecodeError(os.str());
  }
  const std::uint32_t v = in.u32("record version");
  if (v != kRecordVersion) {
    std::ostringstream os;
    os << "decode: " << record << " record version " << v << ", this code reads " << kRecordVersion;
    throw DecodeError(os.str());
  }
}

// The grid of a sampled scale: its sample count from describe() and its
// domain end found where evaluation starts to throw (t <= end + 1e-9).
BaseGrid sampledGrid(const TimeScale& scale) {
  const std::string text = scale.describe();  // "sampled(N samples, dt=D)"
  const auto open = text.find('(');
  const auto dt_at = text.find("dt=");
  if (open == std::string::npos || dt_at == std::string::npos)
    throw std::logic_error("encodeTimeScale: cannot read the grid of " + text);
  const long samples = std::strtol(text.c_str() + open + 1, nullptr, 10);
  const double dt_printed = std::strtod(text.c_str() + dt_at + 3, nullptr);
  if (samples < 2 || !(dt_printed > 0.0)) throw std::logic_error("encodeTimeScale: cannot read the grid of " + text);
  auto valid = [&](double t) {
    try {
      (void)scale.lambda(t);
      return true;
    } catch (const std::out_of_range&) {
      return false;
    }
  };
  const double end_printed = dt_printed * static_cast<double>(samples - 1);
  double lo = end_printed * (1.0 - 1e-5);
  double hi = end_printed * (1.0 + 1e-5) + 1e-6;
  if (!valid(lo) || valid(hi)) throw std::logic_error("encodeTimeScale: cannot bracket the domain of " + text);
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (mid <= lo || mid >= hi) break;
    (valid(mid) ? lo : hi) = mid;
  }
  BaseGrid grid;
  grid.samples = static_cast<int>(samples);
  grid.dt = (lo - 1e-9) / static_cast<double>(samples - 1);
  return grid;
}

template <typename Decoder>
auto decodeFromStore(const StateStore& store, const std::string& key, Decoder decoder) {
  const Bytes payload = store.readOrThrow(key);
  try {
    return decoder(payload);
  } catch (const DecodeError& e) {
    throw DecodeError("state file " + store.pathOf(key) + ": " + e.what());
  }
}

}  // namespace

void encodeTimeScale(BinaryWriter& out, const TimeScale& scale) {
  switch (scale.kind()) {
    case TimeScale::Kind::Uniform:
      out.u32(0);
      out.doubles(scale.polynomialCoefficients());
      return;
    case TimeScale::Kind::Polynomial:
      out.u32(1);
      out.doubles(scale.polynomialCoefficients());
      return;
    case TimeScale::Kind::Sampled: {
      const BaseGrid grid = sampledGrid(scale);
      Eigen::VectorXd lambda(grid.samples), dlambda(grid.samples);
      for (int k = 0; k < grid.samples; ++k) {
        const double t = std::min(grid.time(k), grid.duration());
        lambda[k] = scale.lambda(t);
        dlambda[k] = scale.dlambda(t);
      }
      out.u32(2);
      out.f64(grid.dt);
      out.u32(static_cast<std::uint32_t>(grid.samples));
      out.vector(lambda);
      out.vector(dlambda);
      return;
    }
    case TimeScale::Kind::SquaredSpeed: {
      // Kind 3: x at the samples (x linear per interval, the records as they
      // always were); kind 4: the same followed by the bends per interval
      // (planner.bend_passes), so that a bent scale resumes as the same motion.
      const bool bent = scale.squaredSpeedBend().size() != 0;
      out.u32(bent ? 4 : 3);
      out.f64(scale.grid().dt);
      out.u32(static_cast<std::uint32_t>(scale.grid().samples));
      out.vector(scale.squaredSpeedSamples());
      if (bent) out.vector(scale.squaredSpeedBend());
      return;
    }
  }
  throw std::logic_error("encodeTimeScale: unknown kind");
}

TimeScale decodeTimeScale(BinaryReader& in) {
  const std::size_t start = in.offset();
  const std::uint32_t kind = in.u32("time scale kind");
  try {
    if (kind == 0) {
      const std::vector<double> c = in.doubles("uniform coefficients");
      if (c.size() != 2 || c[0] != 0.0) throw DecodeError("decode: uniform scale needs coefficients {0, k}");
      return TimeScale::uniform(c[1]);
    }
    if (kind == 1) return TimeScale::polynomial(in.doubles("polynomial coefficients"));
    if (kind == 2) {
      BaseGrid grid;
      grid.dt = in.f64("sampled dt");
      grid.samples = static_cast<int>(in.u32("sampled samples"));
      const Eigen::VectorXd lambda = in.vector("sampled lambda");
      const Eigen::VectorXd dlambda = in.vector("sampled dlambda");
      if (!(std::isfinite(grid.dt) && grid.dt > 0.0) || grid.samples < 2)
        throw DecodeError("decode: sampled scale with a bad grid");
      return TimeScale::fromLambdaSamples(grid, lambda, dlambda);
    }
    if (kind == 3 || kind == 4) {
      BaseGrid grid;
      grid.dt = in.f64("squared speed dt");
      grid.samples = static_cast<int>(in.u32("squared speed samples"));
      const Eigen::VectorXd x = in.vector("squared speed x");
      if (!(std::isfinite(grid.dt) && grid.dt > 0.0) || grid.samples < 2)
        throw DecodeError("decode: squared-speed scale with a bad grid");
      if (kind == 3) return TimeScale::fromSquaredSpeedSamples(grid, x);
      return TimeScale::fromSquaredSpeedSamples(grid, x, in.vector("squared speed bend"));
    }
  } catch (const std::invalid_argument& e) {
    std::ostringstream os;
    os << "decode: time scale at offset " << start << " is invalid: " << e.what();
    throw DecodeError(os.str());
  }
  std::ostringstream os;
  os << "decode: unknown time scale kind " << kind << " at offset " << start;
  throw DecodeError(os.str());
}

Bytes encodeTrialResult(const gateway::TrialResult& r) {
  BinaryWriter out;
  header(out, kTrialTag);
  out.u32(static_cast<std::uint32_t>(r.status));
  out.str(r.reason);
  out.f64(r.period_s);
  out.i32(r.samples_completed);
  out.matrix(r.q);
  out.matrix(r.qd);
  out.matrix(r.u);
  out.matrix(r.q_true);
  out.matrix(r.hold_q);
  out.matrix(r.hold_qd);
  out.matrix(r.hold_u);
  out.vectorInt(r.saturation_count);
  out.f64(r.rms_joint_error_rad);
  out.f64(r.max_abs_joint_error_rad);
  out.f64(r.max_period_jitter_s);
  out.f64(r.median_period_jitter_s);
  out.f64(r.p99_period_jitter_s);
  out.i32(r.overruns);
  out.f64(r.wall_time_s);
  return out.take();
}

gateway::TrialResult decodeTrialResult(const Bytes& payload) {
  BinaryReader in(payload);
  expectHeader(in, kTrialTag, "trial result");
  gateway::TrialResult r;
  const std::uint32_t status = in.u32("status");
  if (status > static_cast<std::uint32_t>(gateway::TrialStatus::Failed)) {
    std::ostringstream os;
    os << "decode: trial result status " << status << " unknown";
    throw DecodeError(os.str());
  }
  r.status = static_cast<gateway::TrialStatus>(status);
  r.reason = in.str("reason");
  r.period_s = in.f64("period_s");
  r.samples_completed = in.i32("samples_completed");
  r.q = in.matrix("q");
  r.qd = in.matrix("qd");
  r.u = in.matrix("u");
  r.q_true = in.matrix("q_true");
  r.hold_q = in.matrix("hold_q");
  r.hold_qd = in.matrix("hold_qd");
  r.hold_u = in.matrix("hold_u");
  r.saturation_count = in.vectorInt("saturation_count");
  r.rms_joint_error_rad = in.f64("rms_joint_error_rad");
  r.max_abs_joint_error_rad = in.f64("max_abs_joint_error_rad");
  r.max_period_jitter_s = in.f64("max_period_jitter_s");
  r.median_period_jitter_s = in.f64("median_period_jitter_s");
  r.p99_period_jitter_s = in.f64("p99_period_jitter_s");
  r.overruns = in.i32("overruns");
  r.wall_time_s = in.f64("wall_time_s");
  in.expectEnd("trial result");
  if (r.q.rows() != r.qd.rows() || r.q.cols() != r.qd.cols() || r.q.rows() != r.u.rows() ||
      r.q.cols() != r.u.cols())
    throw DecodeError("decode: trial result q, qd, u differ in size");
  if (r.samples_completed < 0 || r.samples_completed > r.q.cols())
    throw DecodeError("decode: trial result samples_completed outside [0, samples]");
  for (const auto& [m, field] : {std::pair{&r.q, "q"}, std::pair{&r.qd, "qd"}, std::pair{&r.u, "u"}}) {
    requireFinite(*m, "trial result", field, r.samples_completed);  // columns after an abort are NaN by design
  }
  return r;
}

Bytes encodeLearnedPattern(const LearnedPattern& p) {
  BinaryWriter out;
  header(out, kPatternTag);
  encodeTimeScale(out, p.scale);
  out.f64(p.period);
  out.matrix(p.u);
  return out.take();
}

LearnedPattern decodeLearnedPattern(const Bytes& payload) {
  BinaryReader in(payload);
  expectHeader(in, kPatternTag, "learned pattern");
  LearnedPattern p;
  p.scale = decodeTimeScale(in);
  p.period = in.f64("period");
  p.u = in.matrix("u");
  in.expectEnd("learned pattern");
  requirePeriod(p.period, "learned pattern");
  requireFinite(p.u, "learned pattern", "u");
  return p;
}

Bytes encodeLearningProgress(const LearningProgress& p) {
  if (p.motion_id.empty()) throw std::invalid_argument("encodeLearningProgress: empty motion_id");
  if (p.iteration < 0 || p.learning_curve.size() != static_cast<std::size_t>(p.iteration)) {
    std::ostringstream os;
    os << "encodeLearningProgress(" << p.motion_id << "): learning curve has " << p.learning_curve.size()
       << " entries for iteration " << p.iteration;
    throw std::invalid_argument(os.str());
  }
  BinaryWriter out;
  header(out, kProgressTag);
  out.str(p.motion_id);
  out.i32(p.iteration);
  out.doubles(p.learning_curve);
  out.f64(p.period_s);
  out.matrix(p.feedforward);
  return out.take();
}

LearningProgress decodeLearningProgress(const Bytes& payload) {
  BinaryReader in(payload);
  expectHeader(in, kProgressTag, "learning progress");
  LearningProgress p;
  p.motion_id = in.str("motion_id");
  p.iteration = in.i32("iteration");
  p.learning_curve = in.doubles("learning_curve");
  p.period_s = in.f64("period_s");
  p.feedforward = in.matrix("feedforward");
  in.expectEnd("learning progress");
  if (p.motion_id.empty() || p.iteration < 0 || p.learning_curve.size() != static_cast<std::size_t>(p.iteration))
    throw DecodeError("decode: learning progress inconsistent (motion id / iteration / curve length)");
  requirePeriod(p.period_s, "learning progress");
  requireFinite(p.learning_curve, "learning progress", "learning_curve");
  requireFinite(p.feedforward, "learning progress", "feedforward");
  return p;
}

Bytes encodeDynamicsSignature(const DynamicsSignature& s) {
  const Eigen::MatrixXd* fs[] = {&s.f1, &s.f2, &s.f3, &s.f4};
  for (const auto* f : fs) {
    if (f->rows() != s.f1.rows() || f->cols() != s.grid.samples) {
      std::ostringstream os;
      os << "encodeDynamicsSignature: f1..f4 must all be joints x " << s.grid.samples << " (got " << f->rows()
         << " x " << f->cols() << ")";
      throw std::invalid_argument(os.str());
    }
  }
  BinaryWriter out;
  header(out, kSignatureTag);
  out.f64(s.grid.dt);
  out.i32(s.grid.samples);
  out.matrix(s.f1);
  out.matrix(s.f2);
  out.matrix(s.f3);
  out.matrix(s.f4);
  out.f64(s.condition_number);
  return out.take();
}

DynamicsSignature decodeDynamicsSignature(const Bytes& payload) {
  BinaryReader in(payload);
  expectHeader(in, kSignatureTag, "dynamics signature");
  DynamicsSignature s;
  s.grid.dt = in.f64("grid.dt");
  s.grid.samples = in.i32("grid.samples");
  s.f1 = in.matrix("f1");
  s.f2 = in.matrix("f2");
  s.f3 = in.matrix("f3");
  s.f4 = in.matrix("f4");
  s.condition_number = in.f64("condition_number");
  in.expectEnd("dynamics signature");
  const Eigen::MatrixXd* fs[] = {&s.f1, &s.f2, &s.f3, &s.f4};
  for (const auto* f : fs)
    if (f->rows() != s.f1.rows() || f->cols() != s.grid.samples)
      throw DecodeError("decode: dynamics signature f1..f4 are not all joints x grid.samples");
  requirePeriod(s.grid.dt, "dynamics signature");
  requireFinite(s.f1, "dynamics signature", "f1");
  requireFinite(s.f2, "dynamics signature", "f2");
  requireFinite(s.f3, "dynamics signature", "f3");
  requireFinite(s.f4, "dynamics signature", "f4");
  return s;
}

Bytes encodeLearnerCheckpoint(const LearnerCheckpoint& c) {
  if (c.motion_id.empty()) throw std::invalid_argument("encodeLearnerCheckpoint: empty motion_id");
  if (c.rms_mm.size() != c.trial_wall_s.size() || c.trials < static_cast<int>(c.rms_mm.size()) ||
      c.clamped_feedforward_samples < 0 || c.pattern_terms < 0 || c.retries < 0) {
    std::ostringstream os;
    os << "encodeLearnerCheckpoint(" << c.motion_id << "): inconsistent (" << c.rms_mm.size() << " rms, "
       << c.trial_wall_s.size() << " wall times, " << c.trials << " trials, terms " << c.pattern_terms
       << ", retries " << c.retries << ")";
    throw std::invalid_argument(os.str());
  }
  BinaryWriter out;
  header(out, kCheckpointTag);
  out.str(c.motion_id);
  out.u64(c.fingerprint);
  out.matrix(c.u_ff);
  encodeTimeScale(out, c.pattern.scale);
  out.f64(c.pattern.period);
  out.matrix(c.pattern.u);
  out.doubles(c.rms_mm);
  out.doubles(c.trial_wall_s);
  out.i32(c.trials);
  out.i32(c.clamped_feedforward_samples);
  out.u32(c.converged ? 1u : 0u);
  out.str(c.failure);
  out.matrix(c.pattern_sum);
  out.i32(c.pattern_terms);
  out.i32(c.retries);
  return out.take();
}

LearnerCheckpoint decodeLearnerCheckpoint(const Bytes& payload) {
  BinaryReader in(payload);
  expectHeader(in, kCheckpointTag, "learner checkpoint");
  LearnerCheckpoint c;
  c.motion_id = in.str("motion_id");
  c.fingerprint = in.u64("fingerprint");
  c.u_ff = in.matrix("u_ff");
  c.pattern.scale = decodeTimeScale(in);
  c.pattern.period = in.f64("pattern.period");
  c.pattern.u = in.matrix("pattern.u");
  c.rms_mm = in.doubles("rms_mm");
  c.trial_wall_s = in.doubles("trial_wall_s");
  c.trials = in.i32("trials");
  c.clamped_feedforward_samples = in.i32("clamped_feedforward_samples");
  const std::uint32_t converged = in.u32("converged");
  c.failure = in.str("failure");
  c.pattern_sum = in.matrix("pattern_sum");
  c.pattern_terms = in.i32("pattern_terms");
  c.retries = in.i32("retries");
  in.expectEnd("learner checkpoint");
  if (converged > 1) throw DecodeError("decode: learner checkpoint 'converged' is neither 0 nor 1");
  c.converged = converged == 1;
  if (c.motion_id.empty() || c.rms_mm.size() != c.trial_wall_s.size() ||
      c.trials < static_cast<int>(c.rms_mm.size()) || c.clamped_feedforward_samples < 0 || c.pattern_terms < 0 ||
      c.retries < 0)
    throw DecodeError("decode: learner checkpoint inconsistent (motion id / curve sizes / counts)");
  if (c.pattern_terms > 0 && (c.pattern_sum.rows() != c.pattern.u.rows() || c.pattern_sum.cols() != c.pattern.u.cols()))
    throw DecodeError("decode: learner checkpoint pattern_sum and pattern.u differ in size");
  if (c.u_ff.rows() != c.pattern.u.rows() || c.u_ff.cols() < c.pattern.u.cols())
    throw DecodeError("decode: learner checkpoint u_ff smaller than its pattern");
  requireFinite(c.u_ff, "learner checkpoint", "u_ff");
  requireFinite(c.pattern.u, "learner checkpoint", "pattern.u");
  requireFinite(c.pattern_sum, "learner checkpoint", "pattern_sum");
  return c;
}

Bytes encodeCampaignRecord(const CampaignRecord& r) {
  if (r.campaign_id == 0) throw std::invalid_argument("encodeCampaignRecord: campaign_id 0");
  BinaryWriter out;
  header(out, kCampaignTag);
  out.u64(r.campaign_id);
  out.u64(r.fingerprint);
  out.u64(static_cast<std::uint64_t>(r.start_unix_ns));
  out.str(r.stage);
  return out.take();
}

CampaignRecord decodeCampaignRecord(const Bytes& payload) {
  BinaryReader in(payload);
  expectHeader(in, kCampaignTag, "campaign record");
  CampaignRecord r;
  r.campaign_id = in.u64("campaign_id");
  r.fingerprint = in.u64("fingerprint");
  r.start_unix_ns = static_cast<std::int64_t>(in.u64("start_unix_ns"));
  r.stage = in.str("stage");
  in.expectEnd("campaign record");
  if (r.campaign_id == 0) throw DecodeError("decode: campaign record with campaign_id 0");
  return r;
}

void save(const StateStore& store, const std::string& key, const gateway::TrialResult& result) {
  store.write(key, encodeTrialResult(result));
}
void save(const StateStore& store, const std::string& key, const LearnedPattern& pattern) {
  store.write(key, encodeLearnedPattern(pattern));
}
void save(const StateStore& store, const std::string& key, const LearningProgress& progress) {
  store.write(key, encodeLearningProgress(progress));
}
void save(const StateStore& store, const std::string& key, const DynamicsSignature& signature) {
  store.write(key, encodeDynamicsSignature(signature));
}
void save(const StateStore& store, const std::string& key, const LearnerCheckpoint& checkpoint) {
  store.write(key, encodeLearnerCheckpoint(checkpoint));
}
void save(const StateStore& store, const std::string& key, const CampaignRecord& record) {
  store.write(key, encodeCampaignRecord(record));
}

gateway::TrialResult loadTrialResult(const StateStore& store, const std::string& key) {
  return decodeFromStore(store, key, decodeTrialResult);
}
LearnedPattern loadLearnedPattern(const StateStore& store, const std::string& key) {
  return decodeFromStore(store, key, decodeLearnedPattern);
}
LearningProgress loadLearningProgress(const StateStore& store, const std::string& key) {
  return decodeFromStore(store, key, decodeLearningProgress);
}
DynamicsSignature loadDynamicsSignature(const StateStore& store, const std::string& key) {
  return decodeFromStore(store, key, decodeDynamicsSignature);
}
LearnerCheckpoint loadLearnerCheckpoint(const StateStore& store, const std::string& key) {
  return decodeFromStore(store, key, decodeLearnerCheckpoint);
}
CampaignRecord loadCampaignRecord(const StateStore& store, const std::string& key) {
  return decodeFromStore(store, key, decodeCampaignRecord);
}

}  // namespace undertow::persistence
