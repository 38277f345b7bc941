// undertow_pipeline: the method in one process (no DDS).
//   undertow_pipeline analytic                       core maths on the analytic arm
//   undertow_pipeline experiment --config FILE [--out DIR] [--quiet] [--truth-plant FILE]
//   undertow_pipeline check-arm --config FILE [--plant FILE] [--target-peak-A A]   (check_arm.hpp)
#include <cstring>
#include <exception>
#include <iostream>
#include <string>

#include "analytic_demo.hpp"
#include "check_arm.hpp"
#include "experiment.hpp"

namespace {

void usage(std::ostream& out) {
  out << "usage: undertow_pipeline analytic\n"
         "       undertow_pipeline experiment --config config/campaign/paper.yaml [--out out] [--quiet]\n"
         "                  [--truth-plant config/arm/paper_arm.yaml]   (model-based T*, comparison only)\n"
         "       undertow_pipeline check-arm --config config/campaign/paper.yaml [--plant FILE] [--target-peak-A 0.7]\n";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h")) {
    usage(argc < 2 ? std::cerr : std::cout);
    return argc < 2 ? 2 : 0;
  }
  const std::string mode = argv[1];
  try {
    if (mode == "analytic") return undertow::tools::runAnalyticDemo({}, std::cout);
    if (mode == "check-arm") {
      undertow::tools::CheckArmOptions o;
      for (int i = 2; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--config" && i + 1 < argc) {
          o.campaign_config = argv[++i];
        } else if (a == "--plant" && i + 1 < argc) {
          o.plant_config = argv[++i];
        } else if (a == "--target-peak-A" && i + 1 < argc) {
          o.target_peak_A = std::stod(argv[++i]);
        } else {
          std::cerr << "undertow_pipeline: unknown argument '" << a << "'\n";
          usage(std::cerr);
          return 2;
        }
      }
      if (o.campaign_config.empty() || !(o.target_peak_A > 0.0)) {
        std::cerr << "undertow_pipeline: check-arm needs --config FILE (and --target-peak-A > 0)\n";
        return 2;
      }
      return undertow::tools::runCheckArm(o, std::cout);
    }
    if (mode == "experiment") {
      undertow::tools::ExperimentOptions o;
      for (int i = 2; i < argc; ++i) {
        const std::string a = argv[i];
        if (a == "--config" && i + 1 < argc) {
          o.campaign_config = argv[++i];
        } else if (a == "--out" && i + 1 < argc) {
          o.out_dir = argv[++i];
        } else if (a == "--truth-plant" && i + 1 < argc) {
          o.truth_plant = argv[++i];
        } else if (a == "--quiet") {
          o.quiet = true;
        } else {
          std::cerr << "undertow_pipeline: unknown argument '" << a << "'\n";
          usage(std::cerr);
          return 2;
        }
      }
      if (o.campaign_config.empty()) {
        std::cerr << "undertow_pipeline: experiment needs --config FILE\n";
        return 2;
      }
      return undertow::tools::runExperiment(o, std::cout);
    }
  } catch (const std::exception& e) {
    std::cerr << "undertow_pipeline: error: " << e.what() << "\n";
    return 2;
  }
  std::cerr << "undertow_pipeline: unknown mode '" << mode << "'\n";
  usage(std::cerr);
  return 2;
}
