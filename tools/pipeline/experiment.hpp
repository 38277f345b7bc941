#pragma once
// `undertow_pipeline experiment`: the paper's experiment in one process on the
// gateway core (docs/maths.md section 3): learn the basic motions by ILC on the
// configured backend, recover the signature, plan, execute FF+FB and FB-only,
// compare with the model-based truth, print the table and write out/.

#include <ostream>
#include <string>

namespace undertow::campaign {
struct CampaignSettings;
}
namespace undertow::gateway {
class HardwareBackend;
}
namespace undertow::plant {
class UnderwaterArmPlant;
}

namespace undertow::tools {

struct ExperimentOptions {
  std::string campaign_config;  ///< config/campaign/*.yaml
  std::string out_dir = "out";  ///< report.json, *.csv
  bool quiet = false;           ///< no per-iteration progress lines
  /// Plant YAML for the model-based truth T* (comparison only). Empty: the
  /// gateway config's `mujoco.plant_config` if it has one, else no truth.
  std::string truth_plant;
};

/// Before the first trial: logs each plant YAML override of an MJCF value and
/// checks that the trial backend (HardwareBackend::checkArmModel, as the
/// gateway service does: MuJoCo and the analytic arm; a real arm is not
/// checked) and the truth plant put the tip on the campaign path, and on a
/// pose path give it the path's orientation (plant/tip_path_check.hpp);
/// throws their "arm model mismatch" error otherwise.
void checkArmModels(const campaign::CampaignSettings& settings, gateway::HardwareBackend& backend,
                    const plant::UnderwaterArmPlant* truth_plant, std::ostream& out);

int runExperiment(const ExperimentOptions& options, std::ostream& out);

}  // namespace undertow::tools
