// Simulator speed (issue 3): S2 at Ts = 50 ns over 0.4 s = 8 million steps, with and without
// measurement noise, fixed-step and event-located. Reported as plant steps per second.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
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

// Event-located switching does not quantize the switching instants to the step, so it keeps its
// accuracy at a step 10× longer than the paper's: S2 noise-free at Ts = controller period = 0.5 µs
// (800 000 steps). Reports the worst fs deviation from the target over the segments next to the speed.
void BM_SimulateS2EventLocatedCoarse(benchmark::State& state) {
  static const bd::Design d = [] {
    bd::Config cfg = bd::load_config(std::string(BOOSTDESIGN_SOURCE_DIR) + "/configs/paper.json");
    cfg.simulation.Ts_s = 5e-7;
    cfg.simulation.controller_period_s = 5e-7;
    return bd::synthesize(cfg).design;
  }();
  const bd::Scenario s2 = bd::scenario_s2(d.config.circuit);
  bd::SimOptions o;
  o.noise = false;
  o.event_located = true;
  long steps = 0;
  double fs_err = 0.0;
  for (auto _ : state) {
    const bd::SimResult r = bd::simulate(d, s2, o);
    benchmark::DoNotOptimize(r.switch_count);
    steps += r.steps;
    for (const bd::SegmentMetrics& m : r.segments)
      if (m.fs_avg > 0) fs_err = std::max(fs_err, std::fabs(m.fs_avg / d.fs_target_Hz - 1.0));
  }
  state.counters["steps_per_s"] = benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
  state.counters["fs_err_pct"] = 100.0 * fs_err;
  state.SetLabel("no noise, event-located, Ts = 0.5 us");
}
BENCHMARK(BM_SimulateS2EventLocatedCoarse)->Unit(benchmark::kMillisecond)->MinTime(2.0);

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

namespace {

// The exact engine (issue 12): S1 and S2 of the paper's design calibrated for the continuous
// comparator without noise (the loop the engine runs), 0.4 s each. Reports the pieces (intervals
// between events) per second and the switch events per second of wall time.
const bd::Design& paper_exact(int fs_factor) {
  static const bd::Design d1 = bd::synthesize(bd::load_config(std::string(BOOSTDESIGN_SOURCE_DIR) + "/configs/paper_exact.json")).design;
  static const bd::Design d4 = [] {  // the same circuit switching 4 times faster
    bd::Config cfg = bd::load_config(std::string(BOOSTDESIGN_SOURCE_DIR) + "/configs/paper_exact.json");
    cfg.controller.fs_Hz *= 4.0;
    cfg.simulation.Ts_s /= 4.0;
    cfg.simulation.controller_period_s /= 4.0;
    return bd::synthesize(cfg).design;
  }();
  return fs_factor == 4 ? d4 : d1;
}

// Args: {scenario 1/2, horizon factor, fs factor}. The horizon ×10 holds the last segment 10×
// longer; fs ×4 is the same circuit designed for 800 kHz (4× the switching events).
void BM_SimulateExact(benchmark::State& state) {
  const bd::Design& d = paper_exact(static_cast<int>(state.range(2)));
  const bd::Circuit& c = d.config.circuit;
  const bool s2 = state.range(0) == 2;
  bd::Scenario sc = s2 ? bd::scenario_s2(c) : bd::scenario_s1(c);
  sc.t_end_s *= static_cast<double>(state.range(1));
  long pieces = 0, switches = 0;
  for (auto _ : state) {
    const bd::SimResult r = bd::simulate(d, sc);
    benchmark::DoNotOptimize(r.switch_count);
    pieces += r.steps;
    switches += r.switch_count;
  }
  state.counters["pieces_per_s"] = benchmark::Counter(static_cast<double>(pieces), benchmark::Counter::kIsRate);
  state.counters["switches_per_s"] = benchmark::Counter(static_cast<double>(switches), benchmark::Counter::kIsRate);
  state.counters["switches"] = static_cast<double>(switches) / static_cast<double>(state.iterations());
  state.SetLabel(std::string(s2 ? "S2" : "S1") + ", horizon x" + std::to_string(state.range(1)) + ", fs x" +
                 std::to_string(state.range(2)));
}
BENCHMARK(BM_SimulateExact)
    ->Args({1, 1, 1})
    ->Args({2, 1, 1})
    ->Args({1, 10, 1})
    ->Args({2, 10, 1})
    ->Args({1, 1, 4})
    ->Args({2, 1, 4})
    ->ArgNames({"S", "horizon", "fs"})
    ->Unit(benchmark::kMillisecond);

}  // namespace

namespace {

// The exact engine's sampled controller (docs/simulator.md "Sampled controller"): the paper at
// firmware.f_ctrl = 10 MHz (50 fs), S2 over 0.4 s, against the fixed-step engine at the same
// control period and Ts = period/ratio. Reports the control periods per second of wall time (both
// engines run 4 M of them) and the switch events, so the two runs can be compared side by side.
const bd::Design& paper_sampled() {
  static const bd::Design d = [] {
    bd::Config cfg = bd::load_config(std::string(BOOSTDESIGN_SOURCE_DIR) + "/configs/paper.json");
    cfg.simulation.controller_period_s = 1e-7;
    cfg.simulation.Ts_s = 1e-7;
    cfg.simulation.sampled_controller = true;
    return bd::synthesize(cfg).design;
  }();
  return d;
}

// Args: {Ts ratio (period / Ts), exact 0/1, noise 0/1}.
void BM_SimulateSampledS2(benchmark::State& state) {
  bd::Design d = paper_sampled();
  const int ratio = static_cast<int>(state.range(0));
  const bool exact = state.range(1) != 0, noise = state.range(2) != 0;
  d.config.simulation.Ts_s = d.config.simulation.controller_period_s / ratio;
  const bd::Scenario s2 = bd::scenario_s2(d.config.circuit);
  bd::SimOptions o;
  o.noise = noise;
  o.engine = exact ? bd::SimEngine::Exact : bd::SimEngine::FixedStep;
  long switches = 0;
  for (auto _ : state) {
    const bd::SimResult r = bd::simulate(d, s2, o);
    benchmark::DoNotOptimize(r.switch_count);
    switches += r.switch_count;
  }
  const double periods = s2.t_end_s / d.config.simulation.controller_period_s * static_cast<double>(state.iterations());
  state.counters["periods_per_s"] = benchmark::Counter(periods, benchmark::Counter::kIsRate);
  state.counters["switches"] = static_cast<double>(switches) / static_cast<double>(state.iterations());
  state.SetLabel(std::string(exact ? "exact" : "fixed-step") + ", Ts = period/" + std::to_string(ratio) +
                 (noise ? ", noise" : ", no noise"));
}
BENCHMARK(BM_SimulateSampledS2)
    ->ArgsProduct({{2, 10}, {0, 1}, {0, 1}})
    ->ArgNames({"ratio", "exact", "noise"})
    ->Unit(benchmark::kMillisecond);

}  // namespace
