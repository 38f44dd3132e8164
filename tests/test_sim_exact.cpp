// The exact event-driven engine (issue 12, docs/simulator.md "Exact engine"): against the
// event-located engine at a short step (the accuracy criterion on S1 and S2), against the
// calibration's independent periodic-orbit solution, on every plant mode (diode DCM, dead time,
// ESR), and its refusals.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <sstream>
#include <string>

#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"
#include "boostdesign/errors.hpp"
#include "boostdesign/scenario.hpp"
#include "boostdesign/simulate.hpp"
#include "calibration.hpp"
#include "exact_agreement.hpp"

namespace bd = boostdesign;
using bd::testing::at_step;
using bd::testing::continuous_design;
using bd::testing::expect_agreement;
using bd::testing::rel;
using bd::testing::run_on;

namespace {

const bd::Design& paper_continuous() {
  static const bd::Design d = continuous_design("paper.json");
  return d;
}

}  // namespace

// The criterion: S1 and S2 of the paper without noise against the event-located engine at
// Ts = 5 ns (80 M steps each): switch counts within ±2, segment means of vo and iL within 1e-6, fs
// within 1e-5. Measured: counts within 1; means within 1.5e-8 (S2) and 7.2e-7 (S1, whose fourth
// segment runs with the wrong p known and the stall rule timing each phase); fs within 1e-11.
TEST(SimExact, PaperS1AndS2AgreeWithEventLocatedAtFiveNanoseconds) {
  const bd::Design& d = paper_continuous();
  const bd::Design ref = at_step(d, 5e-9);
  for (const bd::Scenario& sc : {bd::scenario_s1(d.config.circuit), bd::scenario_s2(d.config.circuit)}) {
    const bd::SimResult e = run_on(d, sc, bd::SimEngine::Exact);
    const bd::SimResult r = run_on(ref, sc, bd::SimEngine::EventLocated);
    EXPECT_EQ(e.engine, bd::SimEngine::Exact);
    EXPECT_EQ(r.engine, bd::SimEngine::EventLocated);
    expect_agreement(e, r, 2, 1e-6, 1e-5, sc.name);
    // The exact engine has no time grid: its pieces are the events, the scenario's instants and
    // the ends of long phases (the series' reach, the stall rule).
    EXPECT_LE(e.steps, e.switch_count * 1.02 + 200) << sc.name;
  }
}

// An independent exact solution: the calibration's periodic orbit (Newton on the closed-form flows
// between the band edges) at the nominal point with the controller's own h and correction. The
// engine's S1 first segment (p known, 0.1 s) must reach it: fs within one switch event of the
// window count, vo and iL means within 1e-8 relative.
TEST(SimExact, PaperSteadyStateIsThePeriodicOrbit) {
  const bd::Design& d = paper_continuous();
  const bd::Circuit& c = d.config.circuit;
  const bd::Vector2 p = bd::nominal_parameters(c);
  const bd::LoopModel L = bd::loop_model(d);
  ASSERT_EQ(L.method(), bd::SteadyStateMethod::PeriodicOrbit);
  const double h = d.schedule.lookup(p(0), p(1)), offset = d.schedule.offset(p(0), p(1));
  const bd::SteadyState orbit = bd::steady_state(d, L, p, h, offset);
  ASSERT_TRUE(orbit.ok) << orbit.why;
  const bd::SimResult e = run_on(d, bd::scenario_s1(c), bd::SimEngine::Exact, 0.1);
  ASSERT_EQ(e.status, bd::SimStatus::Completed) << e.message;
  const bd::SegmentMetrics& s = e.segments.front();
  const double window = s.t_end - s.t_window_start;
  EXPECT_NEAR(s.fs_avg, orbit.fs_Hz, 1.01 / (2.0 * window));
  EXPECT_LE(rel(s.vo_mean, orbit.vo_mean_V), 1e-8) << s.vo_mean << " vs " << orbit.vo_mean_V;
  EXPECT_LE(rel(s.iL_mean, orbit.iL_mean_A), 1e-8) << s.iL_mean << " vs " << orbit.iL_mean_A;
  // The ripple extremes are located, not sampled: the orbit's own (64 points a phase) is ≤ it.
  EXPECT_GE(s.vo_ripple_pp, orbit.vo_ripple_pp_V * (1.0 - 1e-9));
  EXPECT_LE(s.vo_ripple_pp, orbit.vo_ripple_pp_V * (1.0 + 1e-3));
}

// Every plant mode against the event-located engine at Ts ≈ 10 ns on the same design, S1's first
// 0.05 s from power-up (p known: the plant and the comparator alone): the diode in discontinuous
// conduction (the light-load design at iLoad = 0, without ESR), the dead time's body-diode modes,
// and ESR (the measured vo jumps by ρ r_C iL at every switch; the reference's step-start sums see
// each jump up to a step late, a bias of at most ρ r_C iL Ts fs = 2e-6 of vo* that averages out
// over many cycles only while the switching instants drift across the grid: the calibrated loop
// switches at exactly 100 kHz, 1000 steps of 10 ns, so the reference steps by 9.7 ns, off the
// period's grid). Measured: switch counts equal, means within 2e-7 (DCM), 9e-9 (dead time),
// 1.4e-8 (ESR; 1.8e-6 with the reference at 10 ns).
TEST(SimExact, PlantModesAgreeWithEventLocated) {
  struct Case {
    const char* config;
    bool drop_esr;
  };
  for (const Case& k : {Case{"asbuilt_light_12to24.json", true}, Case{"deadtime_12to24.json", false},
                        Case{"asbuilt_12to24.json", false}}) {
    const bd::Design d = continuous_design(k.config, [&](bd::Config& cfg) {
      if (k.drop_esr) cfg.circuit.parasitics.r_C_ohm = 0.0;
      cfg.circuit.iload_A.nominal = cfg.circuit.iload_A.min;  // S1's first segment at the known p
    });
    const bd::Design ref = at_step(d, 9.7e-9);
    const bd::Scenario sc = bd::scenario_s1(d.config.circuit);
    const bd::SimResult e = run_on(d, sc, bd::SimEngine::Exact, 0.05);
    const bd::SimResult r = run_on(ref, sc, bd::SimEngine::EventLocated, 0.05);
    expect_agreement(e, r, 2, 1e-6, 1e-5, k.config);
  }
}

// Any other estimator runs on the engine's dynamic-size path (the constant model's 6 states have a
// fixed-size one): the first-order polynomial exo-model, 4 exo-states and 2 filter states, 8
// states with the plant, on S2 against event-located at Ts = 10 ns. Measured: counts within 1,
// means within 1e-7; the continuous estimator settles on p to 1e-11 where the sampled one keeps
// its zero-order-hold bias (a few µV at 10 ns).
TEST(SimExact, PolynomialEstimatorRunsOnTheDynamicPath) {
  const bd::Design d = continuous_design("polynomial.json");
  ASSERT_EQ(d.config.estimator.model, bd::ExoModelKind::Polynomial);
  const bd::Scenario sc = bd::scenario_s2(d.config.circuit);
  const bd::SimResult e = run_on(d, sc, bd::SimEngine::Exact);
  const bd::SimResult r = run_on(at_step(d, 1e-8), sc, bd::SimEngine::EventLocated);
  expect_agreement(e, r, 2, 1e-6, 1e-5, "polynomial S2");
  for (const bd::SegmentMetrics& s : e.segments) {
    EXPECT_LE(std::fabs(s.p1_hat_error), 1e-9);
    EXPECT_LE(std::fabs(s.p2_hat_error), 1e-9);
  }
}

// The continuous estimator in discontinuous conduction (the light-load design at iLoad = 0, S2's
// first segment): with F_dcm, B_dcm while the diode blocks it settles on p itself (the sampled
// estimator keeps a bias of a few mV there, docs/plant.md §3).
TEST(SimExact, ContinuousEstimatorIsUnbiasedInDiscontinuousConduction) {
  const bd::Design d = continuous_design("asbuilt_light_12to24.json");
  const bd::SimResult e = run_on(d, bd::scenario_s2(d.config.circuit), bd::SimEngine::Exact, 0.1);
  ASSERT_EQ(e.status, bd::SimStatus::Completed) << e.message;
  const bd::SegmentMetrics& s = e.segments.front();
  EXPECT_GT(s.iL_peak, 2.0 * s.iL_mean);  // the plant is in DCM
  EXPECT_LE(std::fabs(s.p1_hat_error), 1e-9);
  EXPECT_LE(std::fabs(s.p2_hat_error), 1e-9);
}

// What the exact engine does not run is refused before the first step, naming simulation.engine
// and the reason: noise, S3 (ramps run: tests/test_sim_exact_ramp.cpp; a sampled control rate
// runs: tests/test_sim_exact_sampled.cpp).
TEST(SimExact, RefusesWhatItDoesNotRun) {
  const bd::Design& d = paper_continuous();
  auto refused = [&](const bd::Design& dd, const bd::Scenario& sc, bd::SimOptions o, const std::string& needle) {
    o.engine = bd::SimEngine::Exact;
    try {
      (void)bd::simulate(dd, sc, o);
      ADD_FAILURE() << "not refused: " << needle;
    } catch (const bd::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("simulation.engine"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  bd::SimOptions noisy;
  bd::Design with_noise = d;
  with_noise.config.simulation.noise.power = 1e-6;
  refused(with_noise, bd::scenario_s2(d.config.circuit), noisy, "noise");
  bd::SimOptions quiet;
  quiet.noise = false;
  refused(d, bd::scenario_s3(d.config.circuit), quiet, "S3");
}

// Same input, same bytes: two runs write identical CSV and metrics.
TEST(SimExact, Deterministic) {
  const bd::Design& d = paper_continuous();
  bd::SimOptions o;
  o.engine = bd::SimEngine::Exact;
  o.noise = false;
  o.t_end_s = 0.02;
  std::ostringstream a, b;
  const bd::SimResult ra = bd::simulate_to_csv(d, bd::scenario_s2(d.config.circuit), a, o);
  const bd::SimResult rb = bd::simulate_to_csv(d, bd::scenario_s2(d.config.circuit), b, o);
  EXPECT_EQ(a.str(), b.str());
  EXPECT_EQ(bd::metrics_json(ra).dump(), bd::metrics_json(rb).dump());
  // The CSV has the step engines' rows (every decimation·Ts), the state evaluated inside pieces.
  const std::string csv = a.str();
  const long rows = static_cast<long>(std::count(csv.begin(), csv.end(), '\n')) - 1;
  const long dec = bd::effective_decimation(d, bd::scenario_s2(d.config.circuit), o);
  EXPECT_EQ(rows, (std::lround(0.02 / d.config.simulation.Ts_s) + dec - 1) / dec);
}
