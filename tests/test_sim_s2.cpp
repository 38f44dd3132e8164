// Scenario S2 on the paper's design (DESIGN.md §6–§7): event-located and fixed-step runs,
// switching frequency against the formula, settling against the sliding pole, and S1.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"
#include "boostdesign/scenario.hpp"
#include "boostdesign/simulate.hpp"
#include "hysteresis.hpp"
#include "sliding.hpp"

#include "paper_design.hpp"

namespace bd = boostdesign;

namespace {

const bd::Design& paper() { return bd::testing::paper_design_formula(); }

// S2 without measurement noise: the switching-frequency formula of DESIGN.md §4 is a noise-free
// statement (noise at the comparator switches early and raises fs; see the validation test).
const bd::SimResult& s2_run(bool event_located) {
  static bd::SimResult runs[2];
  static bool done[2] = {false, false};
  if (!done[event_located]) {
    bd::SimOptions o;
    o.noise = false;
    o.event_located = event_located;
    runs[event_located] = bd::simulate(paper(), bd::scenario_s2(paper().config.circuit), o);
    done[event_located] = true;
  }
  return runs[event_located];
}

double fs_formula(const bd::Design& d, const bd::SegmentMetrics& s) {
  const bd::Vector2 p(s.vin_mean, s.iload_mean);
  return bd::switching_frequency(d.config.circuit, d.P, p, d.schedule.lookup(p(0), p(1)));
}

}  // namespace

TEST(SimS2, EventLocatedTracksVoStarWithFsOnTheFormula) {
  const bd::Design& d = paper();
  const bd::SimResult& r = s2_run(true);
  ASSERT_EQ(r.status, bd::SimStatus::Completed) << r.message;
  ASSERT_EQ(r.segments.size(), 6u);
  const double vo_ref = d.config.circuit.vo_ref_V;
  for (const bd::SegmentMetrics& s : r.segments) {
    const double fs = fs_formula(d, s);
    std::cout << "[figure] S2 event-located [" << s.t_start << ", " << s.t_end << "): vo error "
              << 100 * s.vo_error / vo_ref << " %, fs " << s.fs_avg << " Hz (formula " << fs << ", "
              << 100 * (s.fs_avg / fs - 1) << " %), ripple " << s.vo_ripple_pp << " V, p̂ errors "
              << s.p1_hat_error << " V, " << s.p2_hat_error << " A\n";
    ASSERT_TRUE(s.settled) << s.t_start;
    EXPECT_LE(std::fabs(s.vo_error), 5e-4 * vo_ref) << "steady-state error ≤ 0.05 % at " << s.t_start;
    EXPECT_NEAR(s.fs_avg, fs, 0.02 * fs) << "fs within 2 % of the formula at " << s.t_start;
    // p̂ → p after every step. Noise-free, the zero-order hold of x over 50 ns biases p̂ by
    // G⁻¹ (Ts/2) Σσ dσ Aσ bσ ≈ (-5 mV, +2 mA) at the nominal point (docs/simulator.md);
    // measured ≤ 11 mV and 2.5 mA: bound 1e-4 and 2.5e-4 of the ranges' largest magnitudes.
    EXPECT_LE(std::fabs(s.p1_hat_error), 1e-4 * d.config.circuit.vin_V.max) << s.t_start;
    EXPECT_LE(std::fabs(s.p2_hat_error), 2.5e-4 * d.config.circuit.iload_A.max) << s.t_start;
  }
}

// The paper's fixed 50 ns step: a sampled comparator overshoots ±h by up to one step, so fs
// falls below the formula and the realised duty is quantised (DESIGN.md §6).
TEST(SimS2, FixedStepErrorsAndTheirDifferenceFromEventLocation) {
  const bd::Design& d = paper();
  const bd::SimResult& fixed = s2_run(false);
  const bd::SimResult& exact = s2_run(true);
  ASSERT_EQ(fixed.status, bd::SimStatus::Completed) << fixed.message;
  const double vo_ref = d.config.circuit.vo_ref_V;
  double worst_fs_gap = 0.0, worst_err = 0.0;
  for (size_t i = 0; i < fixed.segments.size(); ++i) {
    const bd::SegmentMetrics& f = fixed.segments[i];
    const bd::SegmentMetrics& e = exact.segments[i];
    const double fs = fs_formula(d, f);
    const double gap = f.fs_avg / fs - 1.0;
    std::cout << "[figure] S2 fixed-step [" << f.t_start << ", " << f.t_end << "): vo error "
              << 100 * f.vo_error / vo_ref << " % (event-located " << 100 * e.vo_error / vo_ref << " %), fs "
              << 100 * gap << " % from the formula (event-located " << 100 * (e.fs_avg / fs - 1) << " %), ripple "
              << f.vo_ripple_pp << " V vs " << e.vo_ripple_pp << " V\n";
    EXPECT_LE(std::fabs(f.vo_error), 5e-3 * vo_ref) << "≤ 0.5 % at " << f.t_start;
    // Measured: fs 1.9 %–7.2 % below the formula (7.2 % at vin = vin.max, where the short on-time
    // of ~11 steps makes the overshoot count most); event-located stays within 0.1 %.
    EXPECT_LT(gap, 0.0) << "a sampled comparator can only switch late";
    EXPECT_GT(gap, -0.08) << f.t_start;
    // Late switching widens the band: the ripple grows by the same few percent.
    EXPECT_GE(f.vo_ripple_pp, e.vo_ripple_pp * 0.99) << f.t_start;
    EXPECT_LE(f.vo_ripple_pp, e.vo_ripple_pp * 1.15) << f.t_start;
    worst_fs_gap = std::min(worst_fs_gap, gap);
    worst_err = std::max(worst_err, std::fabs(f.vo_error) / vo_ref);
  }
  std::cout << "[figure] fixed-step worst fs gap " << 100 * worst_fs_gap << " %, worst vo error " << 100 * worst_err << " %\n";
  EXPECT_LT(worst_fs_gap, -0.01);  // the difference is real: at least 1 % somewhere
}

// After each step the 2 % settling time is that of the sliding pole at the new operating point,
// 4/|pole| (DESIGN.md §4b): measured ratios 0.99–1.12 (the reaching phase adds a little).
// The fixed-step fs shortfall is the step's quantization of the switching instants: at the
// worst point of the box (vin = 400 V, duty 0.11, on-time ≈ 11 steps of 50 ns) halving Ts roughly
// halves it. A comparator sampled every Ts detects each crossing on average Ts/2 late, which
// lengthens the period by about (Ts/2)(2 + r + 1/r), r the ratio of the two ramp rates of s
// (≈ (1-D)/D = 8 here): 5 % at 50 ns, and the measured 7.15 % includes the locking of the short
// on-time to the step grid. Measured: -7.15 % at 50 ns, -3.25 % at 25 ns.
TEST(SimS2, FixedStepFsShortfallShrinksWithTheStep) {
  auto gap_at = [](double Ts) {
    bd::Design d = paper();
    d.config.simulation.Ts_s = Ts;
    d.config.simulation.controller_period_s = Ts;
    bd::Scenario sc;
    sc.name = "vin_max";
    sc.t_end_s = 0.02;
    sc.vin.points = {{0.0, 400.0, false}};
    sc.iload.points = {{0.0, 10.0, false}};
    sc.has_initial_state = true;  // start on x*(p) so that 20 ms is steady state
    sc.iL0_A = bd::equilibrium(d.config.circuit, bd::Vector2(400.0, 10.0))(0);
    sc.vo0_V = d.config.circuit.vo_ref_V;
    bd::SimOptions o;
    o.noise = false;
    o.event_located = false;
    const bd::SimResult r = bd::simulate(d, sc, o);
    EXPECT_EQ(r.status, bd::SimStatus::Completed) << r.message;
    EXPECT_EQ(r.segments.size(), 1u);
    return r.segments.at(0).fs_avg / fs_formula(d, r.segments.at(0)) - 1.0;
  };
  const double g50 = gap_at(50e-9), g25 = gap_at(25e-9);
  std::cout << "[figure] fixed-step fs gap at vin = 400 V, 10 A: " << 100 * g50 << " % at 50 ns, " << 100 * g25
            << " % at 25 ns\n";
  EXPECT_LT(g50, -0.04);
  EXPECT_GT(g50, -0.08);
  EXPECT_LT(g25, 0.0);
  EXPECT_GT(g25, 0.6 * g50);  // shrinks at least in proportion to Ts, with a margin
}

TEST(SimS2, SettlingTimeFollowsTheSlidingPole) {
  const bd::Design& d = paper();
  const bd::SimResult& r = s2_run(true);
  for (size_t i = 1; i < r.segments.size(); ++i) {
    const bd::SegmentMetrics& s = r.segments[i];
    const double pole = bd::sliding_pole(d.config.circuit, d.P, bd::Vector2(s.vin_mean, s.iload_mean));
    const double ratio = s.settling_time / bd::settling_time_2pct(pole);
    std::cout << "[figure] settling at (" << s.vin_mean << " V, " << s.iload_mean << " A): " << s.settling_time
              << " s, 4/|pole| = " << bd::settling_time_2pct(pole) << " s, ratio " << ratio << "\n";
    EXPECT_GT(ratio, 0.8) << s.t_start;
    EXPECT_LT(ratio, 1.3) << s.t_start;
  }
}

// S1 (no estimator, x* fixed at the nominal p): offset after the vin step, switching stops and
// vo falls to vin where the fixed x* is unreachable, 450 V recovered at 0.3 s (DESIGN.md §7).
TEST(SimS1, OffsetsAndRecoveryAsThePaperDescribes) {
  const bd::Design& d = paper();
  bd::SimOptions o;
  o.event_located = true;
  o.t_end_s = 0.4;
  const bd::SimResult r = bd::simulate(d, bd::scenario_s1(d.config.circuit), o);
  ASSERT_EQ(r.status, bd::SimStatus::Completed) << r.message;
  ASSERT_EQ(r.segments.size(), 6u);
  const double vo_ref = d.config.circuit.vo_ref_V;
  for (const bd::SegmentMetrics& s : r.segments)
    std::cout << "[figure] S1 [" << s.t_start << ", " << s.t_end << "): vo " << s.vo_mean << " V, fs " << s.fs_avg
              << " Hz\n";
  EXPECT_LE(std::fabs(r.segments[0].vo_error), 5e-3 * vo_ref);          // nominal: on target
  EXPECT_GT(std::fabs(r.segments[1].vo_error), 0.05 * vo_ref);          // vin 300 V: offset (measured 366 V)
  EXPECT_GT(r.segments[1].fs_avg, 0.1 * paper().fs_target_Hz);          // ... still switching
  // Unreachable x*: switching stops and vo falls to vin. Where the mode-0 rest point lies inside
  // the band (|s| < h), the start-up/stall rule drops the band after 10 periods without a switch
  // and fires a pulse when s < 0, so a few pulses remain there (measured ≤ 12.4 kHz, vo 0.44 V above
  // vin, at 400 V, 10 A).
  for (int i : {2, 3, 4}) {
    EXPECT_NEAR(r.segments[i].vo_mean, r.segments[i].vin_mean, 2e-3 * vo_ref) << i;
    EXPECT_LT(r.segments[i].fs_avg, 0.1 * paper().fs_target_Hz) << i;
  }
  EXPECT_LE(std::fabs(r.segments[5].vo_error), 5e-3 * vo_ref);          // nominal again at 0.3 s
}
