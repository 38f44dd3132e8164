// Simulator speed (issue 3): S2 at Ts = 50 ns over 0.4 s = 8 million steps, with and without
// measurement noise, fixed-step and event-located. Reported as plant steps per second.
#include <benchmark/benchmark.h>

#include <string>

#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"
#include "boostdesign/scenario.hpp"
#include "boostdesign/simulate.hpp"
#include "boostdesign/validation.hpp"

namespace bd = boostdesign;

namespace {

const bd::Design& paper() {
  static const bd::Design d =
      bd::synthesize(bd::load_config(std::string(BOOSTDESIGN_SOURCE_DIR) + "/configs/paper.json")).design;
  return d;
}

void BM_SimulateS2(benchmark::State& state) {
  const bool noise = state.range(0) != 0, event_located = state.range(1) != 0;
  const bd::Scenario s2 = bd::scenario_s2(paper().config.circuit);
  bd::SimOptions o;
  o.noise = noise;
  o.event_located = event_located;
  long steps = 0;
  for (auto _ : state) {
    const bd::SimResult r = bd::simulate(paper(), s2, o);
    benchmark::DoNotOptimize(r.switch_count);
    steps += r.steps;
  }
  state.counters["steps_per_s"] = benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
  state.SetLabel(std::string(noise ? "noise" : "no noise") + ", " + (event_located ? "event-located" : "fixed-step"));
}
BENCHMARK(BM_SimulateS2)
    ->ArgsProduct({{0, 1}, {0, 1}})
    ->ArgNames({"noise", "event"})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);

void BM_ValidateDesign(benchmark::State& state) {
  long steps = 0;
  for (auto _ : state) {
    const bd::ValidationResult v = bd::validate_design(paper());
    benchmark::DoNotOptimize(v.pass);
    steps += v.steps;
  }
  state.counters["steps_per_s"] = benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ValidateDesign)->Unit(benchmark::kMillisecond);

}  // namespace
