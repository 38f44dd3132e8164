// Hysteresis calibration of the paper's 9 × 5 grid (issue 9: state the cost; target < 50 ms for
// the deterministic part), for each way the loop can be implemented:
//   PeriodicOrbit    continuous comparator, no noise (Newton on the closed-form orbit)
//   SampledNoiseFree sampled comparator at 100 fs with its threshold dither (seeded simulation)
//   SampledNoisy     the paper's default: sampled, with its measurement noise
//   SampledNoisyAdc12  the same through tests/codegen/configs/paper_adc12.json's chain (12-bit
//                      ADCs, one-period decision delay: docs/plant.md "Measurement chain")
//   ExactAsbuilt     configs/asbuilt_12to24.json (diode, ESR), continuous comparator, no noise:
//                    the exact event-driven engine (docs/calibration.md "Exact simulation")
// Run: boostdesign_bench --benchmark_filter=Calibration
#include <benchmark/benchmark.h>

#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"
#include "calibration.hpp"
#include "realization.hpp"

namespace {

using namespace boostdesign;

// The paper design with the formula's h (the calibration's input), for one implementation.
Design formula_design(bool event_located, double noise_power, const char* config = BOOSTDESIGN_SOURCE_DIR "/configs/paper.json") {
  Config cfg = load_config(config);
  cfg.simulation.event_located = event_located;
  cfg.simulation.noise.power = noise_power;
  cfg.hysteresis.calibration = HysteresisCalibration::Formula;
  Design d = synthesize(cfg).design;
  d.config.hysteresis.calibration = HysteresisCalibration::Implementation;  // dither, as calibrated
  d.realization = realize_controller(d, d.config.simulation.controller_period_s, false);
  return d;
}

void run(benchmark::State& state, const Design& d) {
  int evaluations = 0;
  for (auto _ : state) {
    const CalibrationResult r = calibrate_hysteresis(d);
    evaluations = r.evaluations;
    benchmark::DoNotOptimize(r);
  }
  state.counters["evaluations"] = evaluations;
}

void BM_CalibrationPeriodicOrbit(benchmark::State& state) { run(state, formula_design(true, 0.0)); }
BENCHMARK(BM_CalibrationPeriodicOrbit)->Unit(benchmark::kMillisecond);

void BM_CalibrationSampledNoiseFree(benchmark::State& state) { run(state, formula_design(false, 0.0)); }
BENCHMARK(BM_CalibrationSampledNoiseFree)->Unit(benchmark::kMillisecond);

void BM_CalibrationSampledNoisy(benchmark::State& state) { run(state, formula_design(false, 1e-10)); }
BENCHMARK(BM_CalibrationSampledNoisy)->Unit(benchmark::kMillisecond);

void BM_CalibrationSampledNoisyAdc12(benchmark::State& state) {
  run(state, formula_design(false, 1e-10, BOOSTDESIGN_SOURCE_DIR "/tests/codegen/configs/paper_adc12.json"));
}
BENCHMARK(BM_CalibrationSampledNoisyAdc12)->Unit(benchmark::kMillisecond);

void BM_CalibrationExactAsbuilt(benchmark::State& state) {
  run(state, formula_design(true, 0.0, BOOSTDESIGN_SOURCE_DIR "/configs/asbuilt_12to24.json"));
}
BENCHMARK(BM_CalibrationExactAsbuilt)->Unit(benchmark::kMillisecond);

}  // namespace
