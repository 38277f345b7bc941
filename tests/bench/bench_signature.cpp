// Signature recovery + synthesis for the paper's grid (N = 720 intervals,
// 721 samples, 3 joints, 4 basic motions). Target: <= 1 ms for recovery +
// synthesis (docs/maths.md sections 3 and 4).
#include <benchmark/benchmark.h>

#include "undertow/math/cartesian_path.hpp"
#include "undertow/math/reference_arm_dynamics.hpp"
#include "undertow/math/resampling.hpp"
#include "undertow/math/signature.hpp"

namespace {

using namespace undertow;

struct Fixture {
  JointPath base = sampleJointPath(PaperPath(), YawPitchPitchArm(), paperGrid());
  ReferenceArmDynamics model;
  std::vector<TimeScale> scales{TimeScale::uniform(1.0), TimeScale::uniform(3.0), TimeScale::uniform(1.5),
                                TimeScale::polynomial({0.0, 1.0, 0.2})};
  std::vector<Eigen::MatrixXd> ys;
  std::vector<LearnedPattern> patterns;
  TimeScale r0 = TimeScale::polynomial({0.0, 0.8, -0.1, 0.05});
  Eigen::VectorXd lambda, dlambda;
  double period = 0.001;

  Fixture() {
    const DynamicsSignature sig = signatureFromModel(model, base);
    for (const auto& s : scales) {
      Eigen::VectorXd l(base.grid.samples), dl(base.grid.samples);
      for (int k = 0; k < base.grid.samples; ++k) {
        l[k] = s.lambda(base.grid.time(k));
        dl[k] = s.dlambda(base.grid.time(k));
      }
      ys.push_back(synthesizeOnBaseGrid(sig, l, dl));
      patterns.push_back({s, period, resampleToMotionTime(ys.back(), s, base.grid, period)});
    }
    lambda.resize(base.grid.samples);
    dlambda.resize(base.grid.samples);
    for (int k = 0; k < base.grid.samples; ++k) {
      lambda[k] = r0.lambda(base.grid.time(k));
      dlambda[k] = r0.dlambda(base.grid.time(k));
    }
  }
};

const Fixture& fixture() {
  static const Fixture f;
  return f;
}

// Core: 4 patterns already on the base grid -> f1..f4 -> u0 on the base grid.
void BM_RecoverAndSynthesizeOnBaseGrid(benchmark::State& state) {
  const Fixture& f = fixture();
  for (auto _ : state) {
    const DynamicsSignature sig = recoverSignatureOnBaseGrid(f.scales, f.ys, f.base.grid);
    Eigen::MatrixXd u = synthesizeOnBaseGrid(sig, f.lambda, f.dlambda);
    benchmark::DoNotOptimize(u.data());
  }
}
BENCHMARK(BM_RecoverAndSynthesizeOnBaseGrid)->Unit(benchmark::kMicrosecond);

// Full chain: 4 patterns in motion time at 1 kHz (5.4 + 2.7 + 1.8 + 2.45 s)
// -> resample -> recover -> synthesise for r0 -> resample to 1 kHz motion time.
void BM_RecoverAndSynthesizeInMotionTime(benchmark::State& state) {
  const Fixture& f = fixture();
  for (auto _ : state) {
    const DynamicsSignature sig = recoverSignature(f.patterns, f.base.grid);
    Eigen::MatrixXd u = synthesize(sig, f.r0, f.period);
    benchmark::DoNotOptimize(u.data());
  }
}
BENCHMARK(BM_RecoverAndSynthesizeInMotionTime)->Unit(benchmark::kMicrosecond);

void BM_SynthesizeOnBaseGrid(benchmark::State& state) {
  const Fixture& f = fixture();
  const DynamicsSignature sig = recoverSignatureOnBaseGrid(f.scales, f.ys, f.base.grid);
  for (auto _ : state) {
    Eigen::MatrixXd u = synthesizeOnBaseGrid(sig, f.lambda, f.dlambda);
    benchmark::DoNotOptimize(u.data());
  }
}
BENCHMARK(BM_SynthesizeOnBaseGrid)->Unit(benchmark::kMicrosecond);

}  // namespace
