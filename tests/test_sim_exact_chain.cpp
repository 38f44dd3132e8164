// The exact engine's sampled controller with the as-built measurement chain (ADCs, decision delay,
// per-channel noise densities) and with the multi-rate controller (firmware.slow_divider > 1),
// against the fixed-step engine at the same control period and Ts = period/10: both propagate the
// plant exactly, sample at the period start and draw the same noise sequence, so the controller
// sees the same codes and takes the same decisions (docs/simulator.md "Sampled controller").
// A sample inside the period and a delay of part of a period run on steps of part of the period;
// a chain with the continuous comparator is refused.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"
#include "boostdesign/scenario.hpp"
#include "boostdesign/simulate.hpp"
#include "io.hpp"

namespace bd = boostdesign;

namespace {

// The paper at firmware.f_ctrl = 50 fs with Ts = the control period / ratio, edited.
bd::Design paper_at_50fs(const std::function<void(nlohmann::json&)>& edit, int ratio = 1) {
  nlohmann::json j = nlohmann::json::parse(bd::read_file(std::string(BOOSTDESIGN_SOURCE_DIR) + "/configs/paper.json"));
  const double f_ctrl = 50.0 * bd::parse_config(j).controller.fs_Hz;
  j["firmware"] = {{"f_ctrl", f_ctrl}};
  j["simulation"]["Ts"] = 1.0 / f_ctrl / ratio;
  edit(j);
  const bd::DesignResult r = bd::synthesize(bd::parse_config(j));
  EXPECT_EQ(r.status, bd::DesignStatus::Done) << r.message;
  EXPECT_TRUE(r.design.config.simulation.sampled_controller);
  return r.design;
}

// 12-bit ADCs on both channels, the default delay (one control period).
void with_adcs(nlohmann::json& j) {
  j["measurement"] = {{"iL", {{"bits", 12}, {"full_scale", 120}}}, {"vo", {{"bits", 12}, {"full_scale", 500}}}};
}

bd::SimResult run(const bd::Design& d, bd::SimEngine engine, int ratio, double t_end, bool noise) {
  bd::Design at = d;
  at.config.simulation.Ts_s = d.config.simulation.controller_period_s / ratio;
  bd::SimOptions o;
  o.engine = engine;
  o.noise = noise;
  o.t_end_s = t_end;
  const bd::SimResult r = bd::simulate(at, bd::scenario_s2(d.config.circuit), o);
  EXPECT_EQ(r.status, bd::SimStatus::Completed) << r.message;
  EXPECT_EQ(r.engine, engine);
  return r;
}

double rel(double a, double b) { return std::fabs(a - b) / std::max(std::fabs(b), 1e-300); }

// Segment by segment: the switch counts equal, the means within mean_tol.
void expect_agree(const bd::SimResult& exact, const bd::SimResult& ref, double mean_tol, const std::string& what) {
  ASSERT_EQ(exact.segments.size(), ref.segments.size()) << what;
  double worst = 0.0;
  long count = 0;
  for (size_t i = 0; i < ref.segments.size(); ++i) {
    const bd::SegmentMetrics &e = exact.segments[i], &r = ref.segments[i];
    EXPECT_EQ(e.switch_count, r.switch_count) << what << ", segment " << i;
    count = std::max(count, std::labs(e.switch_count - r.switch_count));
    worst = std::max({worst, rel(e.vo_mean, r.vo_mean), rel(e.iL_mean, r.iL_mean)});
  }
  EXPECT_LE(worst, mean_tol) << what;
  std::printf("[ measured ] %s: %zu segments, switch counts within %ld, means within %.2g\n", what.c_str(),
              ref.segments.size(), count, worst);
}

std::string refusal(const bd::Design& d) {
  bd::SimOptions o;
  o.engine = bd::SimEngine::Exact;
  o.noise = false;
  o.t_end_s = 1e-3;
  try {
    bd::simulate(d, bd::scenario_s2(d.config.circuit), o);
  } catch (const bd::ConfigError& e) {
    EXPECT_EQ(e.path(), "simulation.engine") << e.what();
    return e.what();
  }
  ADD_FAILURE() << "not refused";
  return {};
}

}  // namespace

// S2's first 0.12 s (the nominal segment and the step to vin.min) through 12-bit ADCs with the
// decision applied one period after its sample. The fixed-step means are left Riemann sums of its
// steps, the exact engine's integrals: they differ by O(Ts) (the sampled tests: 2.2e-9 at /10).
TEST(SimExactChain, AdcsAndDelayAgreeWithFixedStep) {
  const bd::Design d = paper_at_50fs(with_adcs);
  const bd::SimResult e = run(d, bd::SimEngine::Exact, 1, 0.12, false);
  EXPECT_EQ(e.steps, std::lround(0.12 / d.config.simulation.controller_period_s));
  expect_agree(e, run(d, bd::SimEngine::FixedStep, 10, 0.12, false), 5e-9, "ADCs, delay one period");
}

// Per-channel noise densities: two deviates a step of Ts (iL, then vo); the exact engine takes the
// first step's pair of each period and skips the other steps' pairs, so both engines see the same
// noise at every sample. The ADC codes absorb the rounding of the state, so the decisions stay equal.
TEST(SimExactChain, NoiseDensitiesAreTheFixedStepSequence) {
  const bd::Design d = paper_at_50fs([](nlohmann::json& j) {
    with_adcs(j);
    j["measurement"]["noise_density_iL"] = 1e-5;  // σ 22 mA and 0.22 V over the 5 MHz bandwidth
    j["measurement"]["noise_density_vo"] = 1e-4;
    j["measurement"]["bandwidth"] = 5e6;
    j["simulation"]["noise"] = {{"power", 0}};
  });
  // Both at Ts = period/10: the noise sequence is the config's Ts's (ten pairs a period).
  const bd::SimResult e = run(d, bd::SimEngine::Exact, 10, 0.06, true);
  EXPECT_EQ(e.steps, std::lround(0.06 / d.config.simulation.controller_period_s));
  expect_agree(e, run(d, bd::SimEngine::FixedStep, 10, 0.06, true), 5e-9, "ADCs, noise densities");
  // The noise is really on: the same run without it switches differently.
  const bd::SimResult quiet = run(d, bd::SimEngine::Exact, 10, 0.06, false);
  EXPECT_NE(quiet.segments[0].switch_count, e.segments[0].switch_count);
}

// The multi-rate controller (fast comparator every sample, the estimator and h on blocks of 4
// samples) is the controller's own business: the sampled loop steps it as the fixed-step one does.
// Compared at Ts = the control period, where both take one exact step a period: the same decisions
// in every segment. (At Ts = period/2 the fixed-step engine's own runs part at 0.11 s: the
// multi-rate loop holds h over whole blocks and stays locked to the sample grid, so a sample that
// sits on the band edge within the rounding of the state decides differently, as the single-rate
// loop does at period/100, SimExactSampled.PaperAtPeriodOverHundred....)
TEST(SimExactChain, MultiRateControllerAgreesWithFixedStep) {
  const bd::Design d = paper_at_50fs([](nlohmann::json& j) { j["firmware"]["slow_divider"] = 4; });
  ASSERT_EQ(d.config.firmware.slow_divider, 4);
  const bd::SimResult e = run(d, bd::SimEngine::Exact, 1, 0.12, false);
  expect_agree(e, run(d, bd::SimEngine::FixedStep, 1, 0.12, false), 1e-7, "slow_divider 4, Ts = period");
}

// At Ts = period/10 the fixed-step engine samples 5 steps into the period at sample_phase 0.5, and
// applies a delay of 1.5 periods 15 steps after the sample. The exact engine then steps half
// periods (exact_sampled_stride: the largest part of the period holding both instants), each an
// exact map, and takes the same decisions.
TEST(SimExactChain, SampleInsideThePeriodAndFractionalDelayAgreeWithFixedStep) {
  const bd::Design adcs = paper_at_50fs(with_adcs);
  const double T = adcs.config.simulation.controller_period_s;
  bd::Design phase = adcs;
  phase.config.measurement.sample_phase = 0.5;
  const bd::SimResult e = run(phase, bd::SimEngine::Exact, 10, 0.06, false);
  EXPECT_EQ(e.steps, 2 * std::lround(0.06 / T));  // two exact steps a period
  expect_agree(e, run(phase, bd::SimEngine::FixedStep, 10, 0.06, false), 5e-9, "ADCs, sample_phase 0.5");

  bd::Design delay = adcs;
  delay.config.measurement.delay_s = 1.5 * T;
  const bd::SimResult ed = run(delay, bd::SimEngine::Exact, 10, 0.06, false);
  EXPECT_EQ(ed.steps, 2 * std::lround(0.06 / T));
  expect_agree(ed, run(delay, bd::SimEngine::FixedStep, 10, 0.06, false), 5e-9, "ADCs, delay 1.5 periods");
  // The instants matter: the half-period delay changes the run.
  EXPECT_NE(ed.segments[0].switch_count, run(adcs, bd::SimEngine::Exact, 10, 0.06, false).segments[0].switch_count);

  // A whole delay needs no step inside the period.
  bd::Design whole = adcs;
  whole.config.measurement.delay_s = 2.0 * T;
  EXPECT_EQ(run(whole, bd::SimEngine::Exact, 10, 0.06, false).steps, std::lround(0.06 / T));
}

// A chain with the continuous comparator stays refused: ADCs and delays belong to the sampled loop.
TEST(SimExactChain, ChainWithTheContinuousComparatorIsRefused) {
  const bd::Design adcs = paper_at_50fs(with_adcs);
  bd::Design continuous = adcs;
  continuous.config.simulation.sampled_controller = false;
  continuous.config.simulation.event_located = true;
  const std::string cont = refusal(continuous);
  EXPECT_NE(cont.find("a measurement section with the continuous comparator"), std::string::npos) << cont;
}
