#include "undertow/config/environment.hpp"
#include "undertow/dds_runtime/campaign_conversions.hpp"

#include <cstdlib>

#include "undertow/dds_runtime/conversions.hpp"

namespace undertow::dds {

idl::LearnedPattern toIdl(const campaign::LearningOutcome& o, const campaign::BasicMotion& motion,
                          unsigned long motion_id, unsigned long long campaign_id, const BaseGrid& base) {
  Eigen::VectorXd lambda(base.samples), dlambda(base.samples);
  for (int k = 0; k < base.samples; ++k) {
    lambda[k] = motion.scale.lambda(base.time(k));
    dlambda[k] = motion.scale.dlambda(base.time(k));
  }
  idl::LearnedPattern p;
  p.motion_id(static_cast<uint32_t>(motion_id));
  p.motion_name(motion.id);
  p.campaign_id(campaign_id);
  p.time_scale(motion.scale.kind() == TimeScale::Kind::SquaredSpeed ? squaredSpeedTimeScale(motion.scale)
                                                                     : sampledTimeScale(base, lambda, dlambda));
  p.period_s(o.pattern.period);
  p.pattern_A(toIdl(o.pattern.u));
  p.learning_curve_rms_mm(o.rms_mm);
  p.trial_wall_s(o.trial_wall_s);
  p.clamped_feedforward_samples(static_cast<uint32_t>(std::max(o.clamped_feedforward_samples, 0)));
  p.failure(o.failure);
  p.iterations(static_cast<uint32_t>(std::max(o.trials, 0)));
  p.converged(o.converged);
  return p;
}

campaign::LearningOutcome toCore(const idl::LearnedPattern& p, const std::string& motion_name_fallback) {
  campaign::LearningOutcome o;
  o.motion_id = p.motion_name().empty() ? motion_name_fallback : p.motion_name();
  o.pattern = toCore(p);
  o.rms_mm = p.learning_curve_rms_mm();
  o.trial_wall_s = p.trial_wall_s();
  o.trials = static_cast<int>(p.iterations());
  o.clamped_feedforward_samples = static_cast<int>(p.clamped_feedforward_samples());
  o.converged = p.converged();
  o.failure = p.failure();
  return o;
}

campaign::CampaignSettings loadCampaignSettings(const config::Node& service_node) {
  std::string file = service_node.resolvePath(service_node.get<std::string>("campaign_config"));
  if (const char* env = undertow::config::envValue("UNDERTOW_CAMPAIGN_CONFIG"); env != nullptr && *env != '\0') file = env;
  return campaign::CampaignSettings::loadFile(file);
}

}  // namespace undertow::dds
