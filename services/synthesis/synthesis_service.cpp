// undertow_synthesis: learned patterns -> dynamics signature (published,
// transient local); synthesis requests -> torque pattern for any time scale.
//
//   in : ut/learned_pattern (latched, one per motion), ut/signature_request
//        (latched), ut/synthesis_request
//   out: ut/signature (latched), ut/torque_pattern
//
// Round 0: the signature is recovered (campaign::recoverCampaignSignature:
// math recoverSignature, docs/maths.md section 3, and the rest model of 5d
// when configured) once a pattern of every configured basic motion is present and
// all of them carry the same campaign_id; it is recomputed when a new
// complete set arrives.
// Refinement round k (a SignatureRequest): once every listed copy's pattern
// of that campaign is present, the request's previous signature is corrected
// by exactly those copies (campaign::refinedSignature, in the listed order
// with their factors) and published with the round and the request's
// lambda_min_samples (the planner's trust region); round 0 in a request is
// the basic motions' recovery again, for a restarted supervisor. A recovery
// that fails is published as a DynamicsSignature with `failure` set (the
// supervisor rolls the round back). Refined signatures are not persisted:
// the request and the patterns are latched, so a restarted service
// recomputes them.
//
// Durable state (campaign::CampaignJournal) in <root>/synthesis, root = env
// UNDERTOW_STATE_DIR (undertow_launch --state-dir) or synthesis_service.state_dir
// ("" = none, the default): the last published signature with its campaign
// record, written before it is published. A restarted service restores it
// (damaged files are logged with file and status and not loaded) and
// republishes it (latched) as soon as a learned pattern of that same campaign
// arrives (the patterns are latched too, so this happens right after
// discovery), without recomputing it; it never republishes a signature of a
// campaign nobody runs any more.
// Config: synthesis_service.{campaign_config, path_id, state_dir}; metrics:
// (service_metrics.hpp). Metrics: condition number of the last recovered
// signature; duration of each recovery and each synthesis answer.

#include <cmath>
#include <map>
#include <memory>

#include "undertow/config/environment.hpp"
#include "undertow/campaign/journal.hpp"
#include "undertow/campaign/refinement.hpp"
#include "undertow/persistence/state_dir.hpp"
#include "undertow/dds_runtime/campaign_conversions.hpp"
#include "undertow/dds_runtime/conversions.hpp"
#include "undertow/dds_runtime/heartbeat.hpp"
#include "undertow/dds_runtime/service.hpp"
#include "undertow/dds_runtime/topics.hpp"
#include "undertow/service_metrics/service_metrics.hpp"

namespace ud = undertow::dds;
namespace idl = undertow::idl;
using namespace std::chrono_literals;

namespace {

int serve(ud::ServiceContext& ctx) {
  const undertow::config::Node svc = ctx.config.child("synthesis_service");
  svc.rejectUnknownKeys({"campaign_config", "path_id", "state_dir"});
  const auto settings = ud::loadCampaignSettings(svc);
  const std::string state_dir = undertow::persistence::serviceStateDirectory(
      svc.get<std::string>("state_dir", ""), undertow::config::envValue("UNDERTOW_STATE_DIR"), ctx.info.name);
  const std::uint64_t fingerprint = undertow::campaign::campaignFingerprint(settings);
  std::unique_ptr<undertow::campaign::CampaignJournal> journal;
  if (!state_dir.empty()) {
    journal = std::make_unique<undertow::campaign::CampaignJournal>(
        state_dir, [&ctx](const std::string& key, undertow::persistence::ReadStatus status, const std::string& message) {
          ctx.log.error("damaged state file not loaded",
                        {{"key", key}, {"status", undertow::persistence::toString(status)}, {"error", message}});
        });
    ctx.log.info("state directory", {{"dir", state_dir}, {"temp_files_removed", journal->removedTempFiles()},
                                     {"damaged_files", journal->damagedAtStartup().size()}});
  }
  const std::string path_id = svc.get<std::string>("path_id", "path");
  const undertow::JointPath base = undertow::campaign::makeBasePath(settings);

  ctx.arm = settings.arm_name;  // samples of other arms are not seen (runtime.hpp)
  ud::Runtime rt(ctx.runtimeOptions());
  undertow::service_metrics::ServiceMetrics metrics(ctx, rt);
  const auto m_condition = metrics.registry().gauge(undertow::metrics::catalog::synthesisConditionNumber());
  const auto m_duration = metrics.registry().histogram(undertow::metrics::catalog::synthesisDuration());
  auto& patterns = rt.makeReader<idl::LearnedPattern>(ud::topics::kLearnedPattern, ud::topics::kProfileLatched,
                                                      [](const idl::LearnedPattern& p) { return ud::check(p); });
  auto& requests = rt.makeReader<idl::SynthesisRequest>(ud::topics::kSynthesisRequest, ud::topics::kProfileTrial,
                                                        [](const idl::SynthesisRequest& r) { return ud::check(r); });
  auto& signature_requests = rt.makeReader<idl::SignatureRequest>(
      ud::topics::kSignatureRequest, ud::topics::kProfileLatched, [](const idl::SignatureRequest& r) { return ud::check(r); });
  signature_requests.onRejected([&ctx](const std::string& why) {
    ctx.log.warn("sample rejected", {{"topic", ud::topics::kSignatureRequest}, {"reason", why}});
  });
  auto& signature_out = rt.makeWriter<idl::DynamicsSignature>(ud::topics::kSignature, ud::topics::kProfileLatched);
  auto& answers = rt.makeWriter<idl::TorquePattern>(ud::topics::kTorquePattern, ud::topics::kProfileTrial);
  patterns.onRejected([&ctx](const std::string& why) {
    ctx.log.warn("sample rejected", {{"topic", ud::topics::kLearnedPattern}, {"reason", why}});
  });
  requests.onRejected([&ctx](const std::string& why) {
    ctx.log.warn("sample rejected", {{"topic", ud::topics::kSynthesisRequest}, {"reason", why}});
  });
  ud::HeartbeatPublisher heartbeat(rt, ctx.info.name, std::chrono::milliseconds(ctx.dds.heartbeat_period_ms));
  heartbeat.setState(idl::HEALTH_OK, idl::ACTIVITY_WAITING, "waiting for patterns");

  std::map<std::string, idl::LearnedPattern> latest;  // by motion id
  std::optional<undertow::DynamicsSignature> signature;
  unsigned long long published_for = 0;
  // A restored signature waits for evidence that its campaign still runs.
  std::optional<undertow::DynamicsSignature> restored;
  unsigned long long restored_for = 0;
  if (journal) {
    std::string why;
    if (auto record = journal->campaign(fingerprint, &why)) {
      if ((restored = journal->loadSignature())) {
        restored_for = record->campaign_id;
        ctx.log.info("signature restored", {{"campaign", restored_for}, {"dir", state_dir}});
      }
    } else if (journal->store().read("campaign").status != undertow::persistence::ReadStatus::Missing) {
      ctx.log.error("signature state not resumed", {{"reason", why}});
    }
  }
  std::optional<idl::SignatureRequest> wanted;  // a request waiting for its patterns
  // Serves `wanted` once all its patterns are here; false while some are missing.
  auto serveRequest = [&]() {
    std::vector<undertow::LearnedPattern> core;
    for (const std::string& id : wanted->motion_ids()) {
      const auto found = latest.find(id);
      if (found == latest.end() || found->second.campaign_id() != wanted->campaign_id()) return false;
      core.push_back(ud::toCore(found->second));
    }
    idl::DynamicsSignature out;
    const auto t0 = std::chrono::steady_clock::now();
    try {
      undertow::DynamicsSignature s =
          wanted->round() == 0
              ? undertow::campaign::recoverCampaignSignature(core, base, settings)
              : undertow::campaign::refinedSignature(ud::toCore(wanted->previous()), core, wanted->slowdowns(),
                                                       settings.refinement);
      m_duration.observe(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      if (std::isfinite(s.condition_number)) m_condition.set(s.condition_number);
      out = ud::toIdl(s, path_id);
      out.lambda_min_samples(wanted->lambda_min_samples());
      signature = std::move(s);
    } catch (const std::exception& e) {
      out.path_id(path_id);
      out.failure(e.what());
    }
    out.campaign_id(wanted->campaign_id());
    out.round(wanted->round());
    std::string why;
    if (!signature_out.write(out, &why)) ctx.log.error("cannot publish signature", {{"error", why}});
    ctx.log.info("signature published", {{"campaign", wanted->campaign_id()}, {"round", wanted->round()},
                                         {"patterns", core.size()}, {"condition_number", out.condition_number()},
                                         {"failure", out.failure()}});
    heartbeat.setState(idl::HEALTH_OK, idl::ACTIVITY_WAITING, "signature published");
    return true;
  };
  while (!ctx.shutdown.requested()) {
    bool changed = false;
    while (auto p = patterns.take(0ms)) {
      ctx.log.info("pattern received", {{"motion", p->motion_id()}, {"campaign", p->campaign_id()},
                                        {"samples", p->pattern_A().cols()}});
      if (restored && p->campaign_id() == restored_for && published_for != restored_for) {
        idl::DynamicsSignature out = ud::toIdl(*restored, path_id);
        out.campaign_id(restored_for);
        std::string why;
        if (signature_out.write(out, &why)) {
          const double condition = restored->condition_number;
          signature = std::move(restored);
          published_for = restored_for;
          if (std::isfinite(condition)) m_condition.set(condition);
          heartbeat.setState(idl::HEALTH_OK, idl::ACTIVITY_WAITING, "signature published");
          ctx.log.info("signature republished", {{"campaign", restored_for}, {"condition_number", condition}});
        } else {
          ctx.log.error("cannot republish signature", {{"error", why}});
        }
        restored.reset();
      }
      const std::string id = p->motion_id();
      latest[id] = std::move(*p);
      changed = true;
    }
    // Round 0: a pattern of every basic motion of the campaign file, in its order.
    std::vector<const idl::LearnedPattern*> basics;
    for (const auto& motion : settings.motions) {
      const auto it = latest.find(motion.id);
      if (it != latest.end()) basics.push_back(&it->second);
    }
    if (changed && basics.size() == settings.motions.size()) {
      const unsigned long long campaign = basics.front()->campaign_id();
      bool same = true;
      for (const idl::LearnedPattern* b : basics) same = same && b->campaign_id() == campaign && b->failure().empty();
      if (same && campaign != published_for) {
        try {
          std::vector<undertow::LearnedPattern> core;
          for (const idl::LearnedPattern* b : basics) core.push_back(ud::toCore(*b));
          const auto t0 = std::chrono::steady_clock::now();
          signature = undertow::campaign::recoverCampaignSignature(core, base, settings);
          const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
          m_duration.observe(ms * 1e-3);
          if (std::isfinite(signature->condition_number)) m_condition.set(signature->condition_number);
          idl::DynamicsSignature out = ud::toIdl(*signature, path_id);
          out.campaign_id(campaign);
          if (journal) {  // durable before anyone can have seen it
            undertow::persistence::CampaignRecord record;
            record.campaign_id = campaign;
            record.fingerprint = fingerprint;
            record.start_unix_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                                       std::chrono::system_clock::now().time_since_epoch()).count();
            record.stage = "signature";
            journal->begin(record);
            journal->saveSignature(*signature);
          }
          signature_out.write(out);
          published_for = campaign;
          heartbeat.setState(idl::HEALTH_OK, idl::ACTIVITY_WAITING, "signature published");
          ctx.log.info("signature published", {{"campaign", campaign}, {"condition_number", signature->condition_number},
                                               {"synthesis_ms", ms}});
        } catch (const std::exception& e) {
          heartbeat.setState(idl::HEALTH_DEGRADED, idl::ACTIVITY_WAITING, std::string("signature: ") + e.what(),
                             idl::SERVICE_ERROR_SIGNATURE);
          ctx.log.error("signature recovery failed", {{"campaign", campaign}, {"error", e.what()}});
          published_for = campaign;
        }
      }
    }
    while (auto r = signature_requests.take(0ms)) {
      ctx.log.info("signature request", {{"campaign", r->campaign_id()}, {"round", r->round()},
                                         {"patterns", r->motion_ids().size()}});
      wanted = std::move(*r);
      changed = true;
    }
    if (wanted && changed && serveRequest()) wanted.reset();
    if (auto r = requests.take(20ms)) {
      idl::TorquePattern answer;
      answer.request_id(r->request_id());
      answer.period_s(r->period_s());
      const auto t0 = std::chrono::steady_clock::now();
      try {
        if (!signature) throw std::runtime_error("no signature yet");
        const undertow::TimeScale scale = ud::toCore(r->time_scale(), "SynthesisRequest.time_scale");
        answer.u_A(ud::toIdl(undertow::synthesize(*signature, scale, r->period_s())));
        answer.duration_s(scale.motionDuration(signature->grid.duration()));
        answer.ok(true);
      } catch (const std::exception& e) {
        answer.ok(false);
        answer.reason(e.what());
      }
      m_duration.observe(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
      bool unmatched = false;
      std::string why;
      const bool sent = answers.writeAnswer(answer, ud::topics::kAnswerMatchWait, &unmatched, &why);
      if (unmatched) {
        ctx.log.warn("synthesis answer published with no reader matched",
                     {{"request", r->request_id()}, {"waited_ms", static_cast<int>(ud::topics::kAnswerMatchWait.count())}});
      }
      if (!sent) ctx.log.error("cannot publish synthesis answer", {{"request", r->request_id()}, {"error", why}});
      ctx.log.info("synthesis answered", {{"request", r->request_id()}, {"ok", answer.ok()}, {"reason", answer.reason()}});
    }
  }
  heartbeat.stop();
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  return ud::runService(argc, argv, {"synthesis", "Recovers the dynamics signature from learned patterns; synthesises patterns."},
                        serve);
}
