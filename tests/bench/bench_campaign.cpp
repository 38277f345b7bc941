// Learning and the whole in-process campaign on the MuJoCo gateway core, fast
// clock mode, noise model on (config/campaign/paper.yaml).
//   bench_campaign --benchmark_filter=Learn   15 ILC trials of motion r1 (1.8 s each)
//   bench_campaign --benchmark_filter=Whole   4 x 15 trials + signature + plan + 2 executions
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <string>
#include <utility>

#include "undertow/campaign/in_process_executor.hpp"
#include "undertow/campaign/campaign.hpp"

namespace {

using namespace undertow;

std::string configPath() {
  const char* d = std::getenv("UNDERTOW_SOURCE_DIR");
  return std::string(d ? d : UNDERTOW_SOURCE_DIR_DEFAULT) + "/config/campaign/paper.yaml";
}

void BM_LearnMotion1_15Iterations(benchmark::State& state) {
  const campaign::CampaignSettings s = campaign::CampaignSettings::loadFile(configPath());
  auto executor = campaign::InProcessTrialExecutor::fromCampaign(s);
  const JointPath base = campaign::makeBasePath(s);
  const kinematics::Arm& arm = s.arm;
  double rms = 0;
  for (auto _ : state) {
    const campaign::LearningOutcome o =
        campaign::learnBasicMotion(*executor, base, arm, s.motions.at(0), s.trial, s.learning);
    if (o.rms_mm.empty()) {
      state.SkipWithError(o.failure.c_str());
      return;
    }
    rms = o.rms_mm.back();
    benchmark::DoNotOptimize(std::as_const(rms));  // non-const ref garbles doubles (GB 1.7.1, GCC)
  }
  state.counters["final_rms_mm"] = rms;
  state.counters["simulated_s"] = s.learning.iterations * (base.grid.duration() + 2 * s.learning.dwell_s);
}
BENCHMARK(BM_LearnMotion1_15Iterations)->Unit(benchmark::kMillisecond)->Iterations(3);

void BM_WholeCampaignInProcess(benchmark::State& state) {
  const campaign::CampaignSettings s = campaign::CampaignSettings::loadFile(configPath());
  auto executor = campaign::InProcessTrialExecutor::fromCampaign(s);
  double t_opt = 0;
  for (auto _ : state) {
    const campaign::CampaignReport r = campaign::runCampaign(*executor, s);
    if (!r.ok) {
      state.SkipWithError(r.failure.c_str());
      return;
    }
    t_opt = r.plan.duration_s;
    benchmark::DoNotOptimize(std::as_const(t_opt));
  }
  state.counters["T_opt_s"] = t_opt;
}
BENCHMARK(BM_WholeCampaignInProcess)->Unit(benchmark::kMillisecond)->Iterations(3);

}  // namespace
