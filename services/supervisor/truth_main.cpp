// undertow_supervisor_truth --plant PLANT_YAML --dir SCRATCH: the model-based
// truth of a campaign report, run by the supervisor as a separate process
// (campaign/model_truth.hpp), the only topside program that links MuJoCo.
// Reads record "base" (and "references", if present) from SCRATCH, writes
// record "truth" (and "currents"). Exit 0 on success,
// 1 with a message on stderr otherwise, 2 for a bad command line.
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>
#include <tuple>
#include <vector>

#include "undertow/campaign/model_truth.hpp"
#include "undertow/plant/ground_truth.hpp"
#include "undertow/plant/underwater_arm_plant.hpp"

int main(int argc, char** argv) {
  std::string plant_yaml, dir;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (std::strcmp(argv[i], "--plant") == 0) plant_yaml = argv[i + 1];
    else if (std::strcmp(argv[i], "--dir") == 0) dir = argv[i + 1];
  }
  if (plant_yaml.empty() || dir.empty() || argc != 5) {
    std::fprintf(stderr, "usage: %s --plant PLANT_YAML --dir SCRATCH\n", argv[0]);
    return 2;
  }
  try {
    namespace uc = undertow::campaign;
    const undertow::persistence::StateStore store(dir);
    const undertow::JointPath base = uc::decodeBasePath(store.readOrThrow("base"));
    const auto plant = undertow::plant::UnderwaterArmPlant::fromConfig(plant_yaml);
    uc::ModelTruth truth;
    truth.signature = undertow::plant::groundTruthSignature(plant, base.grid, base.q, base.qd, base.qdd);
    truth.model_file = plant.parameters().mjcf_path;
    truth.current_to_torque = plant.currentToTorque();
    std::tie(truth.coulomb.amplitude_A, truth.coulomb.smoothing_rad_s) = undertow::plant::coulombCurrentTerm(plant);
    store.write("truth", uc::encodeModelTruth(truth));
    if (store.read("references").status != undertow::persistence::ReadStatus::Missing) {
      std::vector<Eigen::MatrixXd> currents;
      for (const undertow::MotionReference& ref : uc::decodeReferences(store.readOrThrow("references"))) {
        currents.push_back(undertow::plant::groundTruthCurrent(plant, ref));
      }
      store.write("currents", uc::encodeCurrents(currents));
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "undertow_supervisor_truth: %s\n", e.what());
    return 1;
  }
  return 0;
}
