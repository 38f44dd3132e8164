// The exact engine's sampled controller (issue 12 §1, docs/simulator.md "Sampled controller"): one
// exact step a control period against the fixed-step engine at the same control period and
// Ts = period/10, /100 (the same samples to rounding, so the same decisions), with located extremes
// and exact integrals, noise taken at the samples from the fixed-step engine's sequence, and the
// refusals that remain.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"
#include "boostdesign/errors.hpp"
#include "boostdesign/scenario.hpp"
#include "boostdesign/simulate.hpp"
#include "io.hpp"

namespace bd = boostdesign;

namespace {

// A shipped config synthesized with firmware.f_ctrl = 50 fs and Ts = the control period.
bd::Design sampled_design(const std::string& file, const std::function<void(nlohmann::json&)>& edit = {}) {
  nlohmann::json j = nlohmann::json::parse(bd::read_file(std::string(BOOSTDESIGN_SOURCE_DIR) + "/configs/" + file));
  const double f_ctrl = 50.0 * bd::parse_config(j).controller.fs_Hz;
  j["firmware"] = {{"f_ctrl", f_ctrl}};
  j["simulation"]["Ts"] = 1.0 / f_ctrl;
  if (edit) edit(j);
  const bd::DesignResult r = bd::synthesize(bd::parse_config(j));
  EXPECT_EQ(r.status, bd::DesignStatus::Done) << r.message;
  EXPECT_TRUE(r.design.config.simulation.sampled_controller);
  return r.design;
}

// The same design simulated at Ts = period / ratio (the control period kept).
bd::Design at_ratio(bd::Design d, int ratio) {
  d.config.simulation.Ts_s = d.config.simulation.controller_period_s / ratio;
  return d;
}

bd::SimResult run(const bd::Design& d, const bd::Scenario& sc, bd::SimEngine engine, double t_end, bool noise = false) {
  bd::SimOptions o;
  o.engine = engine;
  o.noise = noise;
  o.t_end_s = t_end;
  return bd::simulate(d, sc, o);
}

double rel(double a, double b) { return std::fabs(a - b) / std::max(std::fabs(b), 1e-300); }

struct Agreement {
  long count = 0;       // worst |Δ switch count| over the segments
  double mean = 0.0;    // worst relative difference of the vo and iL means
  double fs = 0.0;      // worst relative difference of fs
};
Agreement compare(const bd::SimResult& exact, const bd::SimResult& ref, const std::string& what) {
  Agreement a;
  EXPECT_EQ(exact.status, bd::SimStatus::Completed) << what << ": " << exact.message;
  EXPECT_EQ(ref.status, bd::SimStatus::Completed) << what << ": " << ref.message;
  EXPECT_EQ(exact.segments.size(), ref.segments.size()) << what;
  for (size_t i = 0; i < std::min(exact.segments.size(), ref.segments.size()); ++i) {
    const bd::SegmentMetrics &e = exact.segments[i], &r = ref.segments[i];
    a.count = std::max(a.count, std::labs(e.switch_count - r.switch_count));
    a.mean = std::max({a.mean, rel(e.vo_mean, r.vo_mean), rel(e.iL_mean, r.iL_mean)});
    if (r.fs_avg > 0.0) a.fs = std::max(a.fs, rel(e.fs_avg, r.fs_avg));
    else EXPECT_EQ(e.fs_avg, 0.0) << what;
  }
  std::printf("[ measured ] %s: switch counts within %ld, means within %.2g, fs within %.2g\n", what.c_str(), a.count,
              a.mean, a.fs);
  return a;
}

const bd::Design& paper_sampled() {
  static const bd::Design d = sampled_design("paper.json");
  return d;
}

}  // namespace

// The paper at f_ctrl = 10 MHz, S2's first 0.12 s (the nominal segment and the step to vin.min),
// noise-free, against fixed-step at Ts = period/10 and period/20. Both engines propagate the plant
// exactly, so the controller sees the same samples to rounding and takes the same decisions: the
// switch counts and fs agree. The fixed-step means are left Riemann sums of the steps; the exact
// engine integrates. Measured: counts and fs equal, means within 2.2e-9 (/10) and 1.1e-9 (/20):
// the difference shrinks as Ts.
TEST(SimExactSampled, PaperS2AgreesWithFixedStepAtTheSameControlPeriod) {
  const bd::Design& d = paper_sampled();
  const bd::Scenario sc = bd::scenario_s2(d.config.circuit);
  const double t_end = 0.12;
  const bd::SimResult e = run(d, sc, bd::SimEngine::Exact, t_end);
  EXPECT_EQ(e.engine, bd::SimEngine::Exact);
  EXPECT_EQ(e.steps, std::lround(t_end / d.config.simulation.controller_period_s));  // one step a sample
  double previous_mean = HUGE_VAL;
  for (int ratio : {10, 20}) {
    const bd::SimResult r = run(at_ratio(d, ratio), sc, bd::SimEngine::FixedStep, t_end);
    EXPECT_EQ(r.engine, bd::SimEngine::FixedStep);
    const Agreement a = compare(e, r, "paper S2, Ts = period/" + std::to_string(ratio));
    EXPECT_LE(a.count, 1);
    EXPECT_LE(a.fs, 1e-4);  // one event in the window
    EXPECT_LE(a.mean, 5e-8 / ratio);
    EXPECT_LT(a.mean, previous_mean);
    previous_mean = a.mean;
    // Extremes located inside the steps: never inside the sampled ones, and the sampled ones
    // approach them (the ripple within 2 %/ratio).
    for (size_t i = 0; i < r.segments.size() && i < e.segments.size(); ++i) {
      const bd::SegmentMetrics &se = e.segments[i], &sr = r.segments[i];
      EXPECT_GE(se.vo_peak, sr.vo_peak - 1e-9 * sr.vo_peak);
      EXPECT_LE(se.vo_min, sr.vo_min + 1e-9 * sr.vo_min);
      EXPECT_GE(se.iL_peak, sr.iL_peak - 1e-9 * sr.iL_peak);
      EXPECT_GE(se.vo_ripple_pp, sr.vo_ripple_pp * (1.0 - 1e-9));
      EXPECT_LE(se.vo_ripple_pp, sr.vo_ripple_pp * (1.0 + 0.2 / ratio));
    }
  }
}

// At Ts = period/100 the fixed-step state at the samples differs from the exact one by rounding
// (measured 5.9e-9 in |Δvo| + |ΔiL|, 1.3e-11 of the state), but a sampled hysteresis loop locked to
// the sample grid repeats its samples every cycle, and one that lands within that of the band
// edge flips a decision (measured: at 15.4 ms of S2): from there the runs part and agree
// statistically. Checked: the samples agree to 1e-10 of the state up to the first differing σ,
// and over 0.12 s the counts within 0.2 %, fs within 0.5 %, the means within 2e-5 (measured: 5 of
// 7860 events, 1.3e-3, 4.1e-6).
TEST(SimExactSampled, PaperAtPeriodOverHundredAgreesToRoundingThenStatistically) {
  const bd::Design& d = paper_sampled();
  const bd::Design fine = at_ratio(d, 100);
  const bd::Scenario sc = bd::scenario_s2(d.config.circuit);
  std::vector<bd::Sample> exact, fixed;
  bd::SimOptions o;
  o.noise = false;
  o.t_end_s = 0.12;
  o.decimation = 100;  // one row a control period in both
  o.engine = bd::SimEngine::Exact;
  const bd::SimResult e = bd::simulate(fine, sc, o, [&](const bd::Sample& s) { exact.push_back(s); });
  o.engine = bd::SimEngine::FixedStep;
  const bd::SimResult r = bd::simulate(fine, sc, o, [&](const bd::Sample& s) { fixed.push_back(s); });
  ASSERT_EQ(exact.size(), fixed.size());
  double worst = 0.0;
  size_t k = 0;
  for (; k < exact.size() && exact[k].sigma == fixed[k].sigma; ++k) {
    ASSERT_NEAR(exact[k].t_s, fixed[k].t_s, 1e-12 * fixed[k].t_s);  // k·period and (100 k)·Ts
    worst = std::max(worst, (std::fabs(exact[k].vo_V - fixed[k].vo_V) + std::fabs(exact[k].iL_A - fixed[k].iL_A)) /
                                (std::fabs(exact[k].vo_V) + std::fabs(exact[k].iL_A)));
  }
  std::printf("[ measured ] first differing decision at t = %.6g s, samples within %.2g of the state before it\n",
              k < exact.size() ? exact[k].t_s : o.t_end_s, worst);
  EXPECT_LE(worst, 1e-10);
  EXPECT_GT(k, 1000u);  // the first microseconds at least
  const Agreement a = compare(e, r, "paper S2, Ts = period/100");
  for (size_t i = 0; i < r.segments.size(); ++i)
    EXPECT_LE(std::labs(e.segments[i].switch_count - r.segments[i].switch_count),
              2 + r.segments[i].switch_count / 500);
  EXPECT_LE(a.fs, 0.005);
  EXPECT_LE(a.mean, 2e-5);
}

// Discontinuous conduction with a diode rectifier: asbuilt_light_12to24 at f_ctrl = 5 MHz without
// ESR, S2's first 0.05 s at iLoad = 0 (the diode blocks every cycle: events located inside the
// control periods, the integrals taken piece by piece), against fixed-step at Ts = period/10.
// Measured: counts equal, means within 1.7e-6.
TEST(SimExactSampled, DiodeDiscontinuousConductionAgreesWithFixedStep) {
  const bd::Design d =
      sampled_design("asbuilt_light_12to24.json", [](nlohmann::json& j) { j["circuit"]["parasitics"]["r_C"] = 0.0; });
  const bd::Scenario sc = bd::scenario_s2(d.config.circuit);
  const bd::SimResult e = run(d, sc, bd::SimEngine::Exact, 0.05);
  const bd::SimResult r = run(at_ratio(d, 10), sc, bd::SimEngine::FixedStep, 0.05);
  ASSERT_FALSE(e.segments.empty());
  EXPECT_GT(e.segments.front().iL_peak, 2.0 * e.segments.front().iL_mean);  // the plant is in DCM
  const Agreement a = compare(e, r, "asbuilt_light DCM, Ts = period/10");
  EXPECT_LE(a.count, 1);
  EXPECT_LE(a.fs, 1e-4);
  EXPECT_LE(a.mean, 1e-5);
}

// With the paper's noise the exact engine draws the fixed-step engine's sequence at the config's Ts
// (σ² = power / Ts a sample, the same high-pass) and takes it at the samples, so the two see the
// same noise: the same bytes twice, and fs and the means close to fixed-step at that Ts (a decision
// flipped by rounding near the band edge lets the runs part; tolerances stated loose: fs within
// 1 %, means within 1e-4). Measured: counts equal, means 3e-6.
TEST(SimExactSampled, NoiseIsTakenAtTheSamples) {
  const bd::Design d = at_ratio(paper_sampled(), 10);  // noise at Ts = 10 ns
  ASSERT_GT(d.config.simulation.noise.power, 0.0);
  const bd::Scenario sc = bd::scenario_s2(d.config.circuit);
  bd::SimOptions o;
  o.engine = bd::SimEngine::Exact;
  o.t_end_s = 0.12;
  std::ostringstream a, b;
  const bd::SimResult ra = bd::simulate_to_csv(d, sc, a, o);
  const bd::SimResult rb = bd::simulate_to_csv(d, sc, b, o);
  EXPECT_EQ(a.str(), b.str());
  EXPECT_EQ(bd::metrics_json(ra).dump(), bd::metrics_json(rb).dump());
  const bd::SimResult r = run(d, sc, bd::SimEngine::FixedStep, 0.12, true);
  const Agreement g = compare(ra, r, "paper S2 with noise, Ts = period/10");
  EXPECT_LE(g.fs, 0.01);
  EXPECT_LE(g.mean, 1e-4);
  // The noise matters: the noise-free run switches differently.
  const bd::SimResult quiet = run(d, sc, bd::SimEngine::Exact, 0.12);
  EXPECT_GT(rel(ra.segments.front().fs_avg, quiet.segments.front().fs_avg), 0.01);
  // Another seed, other bytes.
  o.seed = 12345;
  std::ostringstream c;
  (void)bd::simulate_to_csv(d, sc, c, o);
  EXPECT_NE(a.str(), c.str());
}

// CSV rows at the sample instants: every round(decimation · Ts / period) control periods.
TEST(SimExactSampled, CsvRowsAtTheSampleInstants) {
  const bd::Design d = at_ratio(paper_sampled(), 10);
  const bd::Scenario sc = bd::scenario_s2(d.config.circuit);
  bd::SimOptions o;
  o.engine = bd::SimEngine::Exact;
  o.noise = false;
  o.t_end_s = 0.01;
  o.decimation = 250;  // 2.5 µs at Ts = 10 ns: 25 control periods
  std::ostringstream csv;
  (void)bd::simulate_to_csv(d, sc, csv, o);
  std::istringstream in(csv.str());
  std::string line;
  std::getline(in, line);  // header
  long rows = 0;
  double t_last = -1.0;
  while (std::getline(in, line)) {
    const double t = std::stod(line.substr(0, line.find(',')));
    EXPECT_NEAR(t, rows * 2.5e-6, 1e-15);
    t_last = t;
    ++rows;
  }
  EXPECT_EQ(rows, 4000);  // 0.01 s / 2.5 µs
  EXPECT_NEAR(t_last, 0.01 - 2.5e-6, 1e-15);
}

// What the sampled exact engine still does not run is refused before the first step, naming
// simulation.engine: S3, a ramp, a scenario change off the simulation.Ts grid; and the continuous
// controller with noise (no samples to take it at). (The measurement chain and the multi-rate
// split run: tests/test_sim_exact_chain.cpp.)
TEST(SimExactSampled, RefusesWhatItDoesNotRun) {
  const bd::Design& d = paper_sampled();
  auto refused = [&](const bd::Design& dd, const bd::Scenario& sc, bool noise, const std::string& needle) {
    bd::SimOptions o;
    o.engine = bd::SimEngine::Exact;
    o.noise = noise;
    try {
      (void)bd::simulate(dd, sc, o);
      ADD_FAILURE() << "not refused: " << needle;
    } catch (const bd::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("simulation.engine"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  const bd::Scenario s2 = bd::scenario_s2(d.config.circuit);
  refused(d, bd::scenario_s3(d.config.circuit), false, "S3");
  bd::Scenario ramp = s2;
  ramp.vin.points.push_back({0.35, 320.0, true});
  refused(d, ramp, false, "ramp");
  bd::Scenario off_grid = s2;
  off_grid.iload.points.push_back({0.35 + 0.3 * d.config.simulation.controller_period_s, 1.0, false});
  off_grid.events_s.push_back(off_grid.iload.points.back().t_s);
  refused(d, off_grid, false, "simulation.Ts grid");
  bd::Design continuous = d;
  continuous.config.simulation.sampled_controller = false;
  refused(continuous, s2, true, "noise");
}

// A load step half a control period after a period start, on the Ts grid at Ts = period/10: the
// exact engine steps half periods (exact_sampled_stride) and applies it where the fixed-step
// engine does. Measured: counts and fs equal, means within 2e-9.
TEST(SimExactSampled, ChangeInsideAPeriodAgreesWithFixedStep) {
  const bd::Design d = at_ratio(paper_sampled(), 10);
  const double T = d.config.simulation.controller_period_s;
  bd::Scenario sc = bd::scenario_s2(d.config.circuit);
  const double t_step = 0.02 + 0.5 * T;
  sc.vin.points = {{0.0, 350.0, false}};
  sc.iload.points = {{0.0, 0.0, false}, {t_step, 5.0, false}};
  // No segment boundary at the step: the steady window (the last 20 % of 0.04 s) starts on the
  // period grid, where both engines' steps put it.
  sc.events_s.clear();
  const bd::SimResult e = run(d, sc, bd::SimEngine::Exact, 0.04);
  EXPECT_EQ(e.steps, 2 * std::lround(0.04 / T));
  const Agreement a = compare(e, run(d, sc, bd::SimEngine::FixedStep, 0.04), "load step at half a period");
  EXPECT_EQ(a.count, 0);
  EXPECT_LE(a.mean, 5e-9);
  EXPECT_EQ(a.fs, 0.0);
  ASSERT_EQ(e.segments.size(), 1u);
  EXPECT_NEAR(e.segments[0].iload_mean, 5.0, 1e-12);
  // The step's instant matters: half a period later it runs differently.
  bd::Scenario later = sc;
  later.iload.points.back().t_s = t_step + 0.5 * T;
  EXPECT_NE(run(d, later, bd::SimEngine::Exact, 0.04).segments[0].vo_mean, e.segments[0].vo_mean);
}
