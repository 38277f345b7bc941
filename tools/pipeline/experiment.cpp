#include "experiment.hpp"

#include <iomanip>
#include <optional>
#include <sstream>

#include "undertow/campaign/analytic_truth.hpp"
#include "undertow/campaign/in_process_executor.hpp"
#include "undertow/campaign/campaign.hpp"
#include "undertow/campaign/report.hpp"
#include "undertow/config/node.hpp"
#include "undertow/gateway/analytic_backend.hpp"
#include "undertow/gateway/mujoco_backend.hpp"
#include "undertow/plant/ground_truth.hpp"
#include "undertow/plant/tip_path_check.hpp"
#include "undertow/plant/underwater_arm_plant.hpp"

namespace undertow::tools {

void checkArmModels(const campaign::CampaignSettings& settings, gateway::HardwareBackend& backend,
                    const plant::UnderwaterArmPlant* truth_plant, std::ostream& out) {
  const JointPath base = campaign::makeBasePath(settings);
  const Eigen::MatrixXd points = campaign::basePathPoints(settings);
  const std::vector<Eigen::Matrix3d> orientations = campaign::basePathOrientations(settings);
  const auto say = [&](double position_m, double orientation_rad, const char* role) {
    std::ostringstream os;
    os << std::scientific << std::setprecision(1) << position_m << " m";
    if (orientation_rad >= 0.0) os << ", its orientation to " << orientation_rad << " rad";
    out << "  arm model (" << role << " plant): tip on the campaign path to " << os.str() << "\n";
  };
  if (const auto* mujoco = dynamic_cast<const gateway::MujocoBackend*>(&backend)) {
    for (const std::string& line : mujoco->plant().overrides()) out << "  plant YAML overrides the MJCF (trial): " << line << "\n";
  }
  // The backend's own check, as the gateway service runs it (a real arm: not checked).
  const gateway::ArmModelCheck trial = backend.checkArmModel(base.q, points, orientations, base.grid.dt);
  if (trial.position_m >= 0.0) say(trial.position_m, trial.orientation_rad, "trial");
  if (truth_plant != nullptr) {
    for (const std::string& line : truth_plant->overrides()) out << "  plant YAML overrides the MJCF (truth): " << line << "\n";
    const plant::TipPathCheck c = plant::checkTipFollowsPath(*truth_plant, base.q, points, orientations, base.grid.dt);
    say(c.max_deviation_m, c.orientation_checked ? c.max_orientation_deviation_rad : -1.0, "truth");
  }
}

int runExperiment(const ExperimentOptions& options, std::ostream& out) {
  const campaign::CampaignSettings settings = campaign::CampaignSettings::loadFile(options.campaign_config);
  if (settings.gateway_config.empty()) {
    throw config::ConfigError(options.campaign_config, "campaign.gateway_config",
                              "the gateway YAML to run trials in this process");
  }
  const config::Node gw = config::Node::loadFile(settings.gateway_config).child("gateway");
  std::string plant_yaml = options.truth_plant;
  if (plant_yaml.empty() && gw.has("mujoco")) {
    plant_yaml = gw.child("mujoco").resolvePath(gw.child("mujoco").get<std::string>("plant_config"));
  }
  std::optional<plant::UnderwaterArmPlant> truth_plant;
  if (!plant_yaml.empty()) truth_plant.emplace(plant::UnderwaterArmPlant::fromConfig(plant_yaml));

  auto executor = campaign::InProcessTrialExecutor::fromCampaign(settings);
  checkArmModels(settings, executor->backend(), truth_plant ? &*truth_plant : nullptr, out);
  out << "undertow experiment (in process): " << settings.motions.size() << " basic motions x "
      << settings.learning.iterations << " ILC trials on the " << executor->backend().kind() << " backend\n";
  out << std::fixed << std::setprecision(3);
  const campaign::ProgressFn progress = [&](const campaign::Progress& p) {
    if (options.quiet && p.stage == "learn" && p.iteration != settings.learning.iterations) return;
    if (options.quiet && p.stage == "refine" && p.iteration != settings.refinement.iterations) return;
    out << "  [" << p.stage << "] " << p.motion_id;
    if (p.stage == "learn" || p.stage == "refine") out << " iteration " << p.iteration << "  RMS " << p.rms_mm << " mm";
    if (p.stage == "execute") out << "  RMS " << p.rms_mm << " mm";
    if (!p.message.empty()) out << "  " << p.message;
    out << "\n" << std::flush;
  };
  campaign::TruthModel truth;
  if (truth_plant) {
    truth.signature = [&](const JointPath& base) {
      const auto [amplitude, smoothing] = plant::coulombCurrentTerm(*truth_plant);
      return campaign::TruthSignature{
          plant::groundTruthSignature(*truth_plant, base.grid, base.q, base.qd, base.qdd), {amplitude, smoothing}};
    };
    truth.current = [&](const MotionReference& ref) { return plant::groundTruthCurrent(*truth_plant, ref); };
  } else if (const auto* analytic = dynamic_cast<const gateway::AnalyticBackend*>(&executor->backend())) {
    truth = campaign::analyticTruthModel(analytic->options());
    out << "  truth: the analytic arm's own inverse dynamics\n";
  }
  const campaign::CampaignReport report = campaign::runCampaign(*executor, settings, progress, truth);
  campaign::printSummary(report, settings, out);
  campaign::ReportContext context;
  if (truth_plant) {
    context.model_file = truth_plant->parameters().mjcf_path;
    context.current_to_torque = truth_plant->currentToTorque();
  }
  campaign::writeReport(report, settings, context, options.out_dir);
  out << "  wrote " << options.out_dir << "/report.json and CSVs\n";
  return report.ok ? 0 : 1;
}

}  // namespace undertow::tools
