// Hysteresis calibration (docs/calibration.md): residuals at the nodes of the deterministic
// method, re-checked by an independent steady-state evaluation; the "formula" mode keeps the
// paper's law; the interpolation error between nodes on a grid 4× finer, stated.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <string>

#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"
#include "boostdesign/model.hpp"
#include "boostdesign/scenario.hpp"
#include "boostdesign/simulate.hpp"
#include "calibration.hpp"
#include "controller.hpp"
#include "hysteresis.hpp"
#include "sim_exact.hpp"

namespace bd = boostdesign;

namespace {

// The paper circuit with a continuous comparator and no noise: the periodic-orbit method.
const bd::Design& orbit_design() {
  static const bd::Design d = [] {
    bd::Config cfg = bd::load_config(std::string(BOOSTDESIGN_SOURCE_DIR) + "/configs/paper.json");
    cfg.simulation.event_located = true;
    cfg.simulation.noise.power = 0.0;
    const bd::DesignResult r = bd::synthesize(cfg);
    EXPECT_EQ(r.status, bd::DesignStatus::Done) << r.message;
    return r.design;
  }();
  return d;
}

}  // namespace

// Every node: fs and mean vo on target within 1e-6 relative, as the calibration reports them and
// as a fresh evaluation of the steady state at the stored (h, vo_offset) finds them.
TEST(Calibration, PeriodicOrbitResidualsAtTheNodesAreBelowOnePpm) {
  const bd::Design& d = orbit_design();
  const bd::CalibrationResult& c = d.calibration;
  ASSERT_EQ(c.status, bd::CalibrationStatus::Ok) << c.message;
  EXPECT_EQ(c.method, bd::SteadyStateMethod::PeriodicOrbit);
  ASSERT_EQ(c.nodes.size(), d.schedule.h.size());
  const bd::LoopModel L = bd::loop_model(d);
  double worst_fs = 0.0, worst_vo = 0.0;
  for (size_t k = 0; k < c.nodes.size(); ++k) {
    const bd::CalibrationNode& n = c.nodes[k];
    EXPECT_EQ(d.schedule.h[k], n.h);
    EXPECT_EQ(d.schedule.vo_offset[k], n.vo_offset_V);
    const bd::SteadyState s = bd::steady_state(d, L, bd::Vector2(n.vin_V, n.iload_A), n.h, n.vo_offset_V);
    ASSERT_TRUE(s.ok) << s.why;
    worst_fs = std::max(worst_fs, std::fabs(s.fs_Hz / d.fs_target_Hz - 1.0));
    worst_vo = std::max(worst_vo, std::fabs(s.vo_mean_V / d.config.circuit.vo_ref_V - 1.0));
    // The formula's h is a first-order statement: the orbit differs from it, but only slightly.
    EXPECT_NEAR(n.h / n.h_formula, 1.0, 0.01) << n.vin_V << " " << n.iload_A;
  }
  std::cout << "[figure] periodic-orbit calibration residuals: |fs/fs* - 1| " << worst_fs << ", |vo/vo* - 1| "
            << worst_vo << ", " << c.evaluations << " orbit solves\n";
  EXPECT_LE(worst_fs, 1e-6);
  EXPECT_LE(worst_vo, 1e-6);
}

// Between the nodes the tables are bilinear: on a grid 4× finer the steady state at the
// interpolated (h, vo_offset) misses the targets by the interpolation error, stated here.
TEST(Calibration, InterpolationErrorOnAFourTimesFinerGrid) {
  const bd::Design& d = orbit_design();
  const bd::LoopModel L = loop_model(d);
  const bd::Circuit& c = d.config.circuit;
  double worst_fs = 0.0, worst_vo = 0.0;
  const int nv = 4 * (static_cast<int>(d.schedule.vin_V.size()) - 1), ni = 4 * (static_cast<int>(d.schedule.iload_A.size()) - 1);
  for (int i = 0; i <= nv; ++i)
    for (int j = 0; j <= ni; ++j) {
      const double vin = c.vin_V.min + (c.vin_V.max - c.vin_V.min) * i / nv;
      const double il = c.iload_A.min + (c.iload_A.max - c.iload_A.min) * j / ni;
      const bd::SteadyState s =
          bd::steady_state(d, L, bd::Vector2(vin, il), d.schedule.lookup(vin, il), d.schedule.offset(vin, il));
      ASSERT_TRUE(s.ok) << s.why;
      worst_fs = std::max(worst_fs, std::fabs(s.fs_Hz / d.fs_target_Hz - 1.0));
      worst_vo = std::max(worst_vo, std::fabs(s.vo_mean_V / c.vo_ref_V - 1.0));
    }
  std::cout << "[figure] interpolation error on the 4x finer grid: |fs/fs* - 1| " << worst_fs << ", |vo/vo* - 1| "
            << worst_vo << "\n";
  EXPECT_LE(worst_fs, 0.005);  // well inside the noise-free criterion of 2 %
  EXPECT_LE(worst_vo, 5e-5);   // a tenth of the noise-free criterion of 0.05 %
}

// "formula" keeps DESIGN.md §4: h at the nodes is the formula's, no correction, no dither.
TEST(Calibration, FormulaModeKeepsThePapersLaw) {
  bd::Config cfg = bd::load_config(std::string(BOOSTDESIGN_SOURCE_DIR) + "/configs/paper.json");
  cfg.hysteresis.calibration = bd::HysteresisCalibration::Formula;
  const bd::DesignResult r = bd::synthesize(cfg);
  ASSERT_EQ(r.status, bd::DesignStatus::Done) << r.message;
  const bd::Design& d = r.design;
  EXPECT_TRUE(d.calibration.nodes.empty());
  EXPECT_EQ(d.realization.dither_rel, 0.0);
  for (size_t k = 0; k < d.schedule.h.size(); ++k) {
    EXPECT_EQ(d.schedule.h[k], d.schedule_formula.h[k]);
    EXPECT_EQ(d.schedule.vo_offset[k], 0.0);
  }
  EXPECT_NEAR(d.h_nominal, 7.0149, 1e-4);  // the paper design's h at 350 V, 0 A (README)
}

namespace {

// A shipped config with the continuous comparator (engine "exact"), no noise, simulated at its
// default step Ts divided by ts_divisor (the control period with it): the exact-simulation method
// when the plant has a diode, ESR or a dead time.
bd::Design exact_design(const std::string& name, double ts_divisor = 1.0) {
  bd::Config cfg = bd::load_config(std::string(BOOSTDESIGN_SOURCE_DIR) + "/configs/" + name);
  cfg.simulation.engine = bd::SimEngine::Exact;
  cfg.simulation.event_located = true;
  cfg.simulation.noise.power = 0.0;
  cfg.simulation.Ts_s /= ts_divisor;
  cfg.simulation.controller_period_s /= ts_divisor;
  const bd::DesignResult r = bd::synthesize(cfg);
  EXPECT_EQ(r.status, bd::DesignStatus::Done) << r.message;
  return r.design;
}

const bd::Design& asbuilt_exact() {
  static const bd::Design d = exact_design("asbuilt_12to24.json");
  return d;
}

double rel_dev(double a, double b) { return std::fabs(a / b - 1.0); }
// A grid coordinate at a box value (the grid's arithmetic may round the last digit).
bool at(double grid_value, double box_value) { return std::fabs(grid_value - box_value) <= 1e-9 * std::fabs(box_value) + 1e-12; }

}  // namespace

// The continuous loop has one steady state: with a diode rectifier and ESR (asbuilt_12to24) and
// with a dead time (deadtime_12to24) the calibration on the exact engine finds the same h and
// correction at the default step and at a quarter of it (the step simulation moved h by up to 1e-4
// at a node between 100 ns and 25 ns, 8e-4 on asbuilt_light). Every node equal to 1e-9 relative
// (measured: identical).
TEST(Calibration, ExactSimulationIsIndependentOfTheStep) {
  for (const std::string name : {"asbuilt_12to24.json", "deadtime_12to24.json"}) {
    const bd::Design coarse = name == "asbuilt_12to24.json" ? asbuilt_exact() : exact_design(name);
    const bd::Design fine = exact_design(name, 4.0);
    ASSERT_LT(fine.config.simulation.Ts_s, 0.3 * coarse.config.simulation.Ts_s);
    const bd::CalibrationResult &a = coarse.calibration, &b = fine.calibration;
    ASSERT_EQ(a.status, bd::CalibrationStatus::Ok) << name << ": " << a.message;
    ASSERT_EQ(b.status, bd::CalibrationStatus::Ok) << name << ": " << b.message;
    EXPECT_EQ(a.method, bd::SteadyStateMethod::ExactSimulation) << name;
    ASSERT_EQ(a.nodes.size(), b.nodes.size()) << name;
    double worst_h = 0.0, worst_offset = 0.0;
    for (size_t k = 0; k < a.nodes.size(); ++k) {
      worst_h = std::max(worst_h, rel_dev(b.nodes[k].h, a.nodes[k].h));
      worst_offset = std::max(worst_offset, std::fabs(b.nodes[k].vo_offset_V - a.nodes[k].vo_offset_V) /
                                                coarse.config.circuit.vo_ref_V);
    }
    std::cout << "[figure] " << name << " exact-simulation calibration at Ts " << coarse.config.simulation.Ts_s
              << " s vs " << fine.config.simulation.Ts_s << " s: h within " << worst_h << " relative, correction within "
              << worst_offset << " of vo*; " << a.evaluations << " evaluations, worst |fs/fs* - 1| " << a.worst_fs_dev
              << ", |vo/vo* - 1| " << a.worst_vo_dev << "\n";
    EXPECT_LE(worst_h, 1e-9) << name;
    EXPECT_LE(worst_offset, 1e-9) << name;
  }
}

// The calibrated design run by the simulator's exact engine, noise-free, started at the
// equilibrium with p̂ = p at two nodes (nominal and the corner vin min, iLoad max): fs on target
// within the calibration's acceptance (10 × its tolerance, 1e-5) plus the window's count
// resolution (one switch event in 2 fs T_window), mean vo within 1e-6. A fresh cold-start
// evaluation at the stored (h, correction) finds the same within the acceptance.
TEST(Calibration, ExactSimulationCalibratedLoopRunsAtTheTarget) {
  const bd::Design& d = asbuilt_exact();
  const bd::Circuit& c = d.config.circuit;
  ASSERT_EQ(d.calibration.status, bd::CalibrationStatus::Ok) << d.calibration.message;
  const bd::LoopModel L = bd::loop_model(d);
  for (const bd::CalibrationNode& n : d.calibration.nodes) {
    const bool nominal = at(n.vin_V, c.vin_V.nominal) && at(n.iload_A, c.iload_A.nominal);
    const bool corner = at(n.vin_V, c.vin_V.min) && at(n.iload_A, c.iload_A.max);
    if (!nominal && !corner) continue;
    const bd::Vector2 p(n.vin_V, n.iload_A);
    const bd::SteadyState again = bd::steady_state(d, L, p, n.h, n.vo_offset_V);
    ASSERT_TRUE(again.ok) << again.why;
    EXPECT_LE(rel_dev(again.fs_Hz, d.fs_target_Hz), 1e-5) << n.vin_V << " V, " << n.iload_A << " A";
    EXPECT_LE(rel_dev(again.vo_mean_V, c.vo_ref_V), 1e-6) << n.vin_V << " V, " << n.iload_A << " A";

    bd::Scenario sc;
    sc.name = "steady";
    sc.t_end_s = 0.5;
    sc.vin.points = {{0.0, p(0), false}};
    sc.iload.points = {{0.0, p(1), false}};
    const bd::Vector2 xs = bd::equilibrium(c, p);
    sc.has_initial_state = true;
    sc.iL0_A = xs(0);
    sc.vo0_V = xs(1);
    sc.has_estimator_guess = true;
    sc.p1_guess_V = p(0);
    sc.p2_guess_A = p(1);
    bd::SimOptions o;
    o.engine = bd::SimEngine::Exact;
    o.noise = false;
    o.steady_fraction = 0.6;
    const bd::SimResult r = bd::simulate(d, sc, o);
    ASSERT_EQ(r.status, bd::SimStatus::Completed) << r.message;
    ASSERT_EQ(r.engine, bd::SimEngine::Exact);
    const bd::SegmentMetrics& m = r.segments.back();
    const double window = m.t_end - m.t_window_start;
    const double fs_tol = 1e-5 + 1.0 / (2.0 * d.fs_target_Hz * window);
    std::cout << "[figure] asbuilt_12to24 calibrated on the exact engine at " << n.vin_V << " V, " << n.iload_A
              << " A: simulated |fs/fs* - 1| " << rel_dev(m.fs_avg, d.fs_target_Hz) << " (bound " << fs_tol
              << "), |vo/vo* - 1| " << rel_dev(m.vo_mean, c.vo_ref_V) << "; cold re-evaluation "
              << rel_dev(again.fs_Hz, d.fs_target_Hz) << ", " << rel_dev(again.vo_mean_V, c.vo_ref_V) << "\n";
    EXPECT_LE(rel_dev(m.fs_avg, d.fs_target_Hz), fs_tol) << n.vin_V << " V, " << n.iload_A << " A";
    EXPECT_LE(rel_dev(m.vo_mean, c.vo_ref_V), 1e-6) << n.vin_V << " V, " << n.iload_A << " A";
  }
}

// Two independent methods on a two-phase plant (the paper, continuous, noise-free): the exact
// engine's steady state against the periodic orbit at the corners and the centre of the box, with
// the calibrated h and correction. Settled for 20000 periods (the budget's cap) from x*: fs and the
// means of iL and vo within 1e-9 relative, the ripples within 0.1 % (the orbit samples 64 points a
// phase, the engine locates the extremes). Through steady_state, whose cold start settles for 3
// sliding time constants only (the exact engine forced by taking the plant for one the orbit does
// not cover): within what that settling leaves, fs 5e-6 and the means 1e-6.
TEST(Calibration, ExactSimulationMatchesThePeriodicOrbit) {
  const bd::Design& d = orbit_design();
  const bd::LoopModel orbit = bd::loop_model(d);
  ASSERT_EQ(orbit.method(), bd::SteadyStateMethod::PeriodicOrbit);
  bd::LoopModel exact = orbit;
  exact.two_phase_plant = false;
  ASSERT_EQ(exact.method(), bd::SteadyStateMethod::ExactSimulation);
  const bd::Circuit& c = d.config.circuit;
  bd::SwitchingController ctrl(d, bd::EstimatorForm::None);
  ctrl.use_continuous_comparator();
  double worst_fs = 0.0, worst_mean = 0.0, worst_ripple = 0.0, worst_cold_fs = 0.0, worst_cold_mean = 0.0;
  int checked = 0;
  for (const bd::CalibrationNode& n : d.calibration.nodes) {
    const bool edge_v = at(n.vin_V, c.vin_V.min) || at(n.vin_V, c.vin_V.max);
    const bool edge_i = at(n.iload_A, c.iload_A.min) || at(n.iload_A, c.iload_A.max);
    const bool centre = at(n.vin_V, c.vin_V.nominal) && at(n.iload_A, 0.5 * (c.iload_A.min + c.iload_A.max));
    if (!(edge_v && edge_i) && !centre) continue;
    ++checked;
    const bd::Vector2 p(n.vin_V, n.iload_A);
    SCOPED_TRACE(std::to_string(n.vin_V) + " V, " + std::to_string(n.iload_A) + " A");
    const bd::SteadyState o = bd::steady_state(d, orbit, p, n.h, n.vo_offset_V);
    ASSERT_TRUE(o.ok) << o.why;
    bd::SteadyWarmStart start;
    start.x = bd::reference_equilibrium(c, p, c.vo_ref_V + n.vo_offset_V);
    bd::SteadyBudget long_run;
    long_run.settle_periods = 20000.0;
    long_run.window_periods = 300.0;
    const bd::SteadyState e = bd::exact_steady_state(d, ctrl, p, n.h, n.vo_offset_V, long_run, start);
    ASSERT_TRUE(e.ok) << e.why;
    worst_fs = std::max(worst_fs, rel_dev(e.fs_Hz, o.fs_Hz));
    worst_mean = std::max({worst_mean, rel_dev(e.vo_mean_V, o.vo_mean_V), rel_dev(e.iL_mean_A, o.iL_mean_A)});
    worst_ripple = std::max({worst_ripple, rel_dev(e.vo_ripple_pp_V, o.vo_ripple_pp_V),
                             rel_dev(e.iL_ripple_pp_A, o.iL_ripple_pp_A)});
    EXPECT_LE(rel_dev(e.fs_Hz, o.fs_Hz), 1e-9) << e.fs_Hz << " vs " << o.fs_Hz;
    EXPECT_LE(rel_dev(e.vo_mean_V, o.vo_mean_V), 1e-9) << e.vo_mean_V << " vs " << o.vo_mean_V;
    EXPECT_LE(rel_dev(e.iL_mean_A, o.iL_mean_A), 1e-9) << e.iL_mean_A << " vs " << o.iL_mean_A;
    EXPECT_GE(e.vo_ripple_pp_V, o.vo_ripple_pp_V * (1.0 - 1e-9));
    EXPECT_LE(rel_dev(e.vo_ripple_pp_V, o.vo_ripple_pp_V), 1e-3);
    EXPECT_GE(e.iL_ripple_pp_A, o.iL_ripple_pp_A * (1.0 - 1e-9));
    EXPECT_LE(rel_dev(e.iL_ripple_pp_A, o.iL_ripple_pp_A), 1e-3);

    const bd::SteadyState cold = bd::steady_state(d, exact, p, n.h, n.vo_offset_V);
    ASSERT_TRUE(cold.ok) << cold.why;
    worst_cold_fs = std::max(worst_cold_fs, rel_dev(cold.fs_Hz, o.fs_Hz));
    worst_cold_mean = std::max({worst_cold_mean, rel_dev(cold.vo_mean_V, o.vo_mean_V), rel_dev(cold.iL_mean_A, o.iL_mean_A)});
    EXPECT_LE(rel_dev(cold.fs_Hz, o.fs_Hz), 5e-6);
    EXPECT_LE(rel_dev(cold.vo_mean_V, o.vo_mean_V), 1e-6);
    EXPECT_LE(rel_dev(cold.iL_mean_A, o.iL_mean_A), 1e-6);
  }
  EXPECT_EQ(checked, 5);
  std::cout << "[figure] exact engine vs periodic orbit (paper, " << checked << " nodes), 20000 periods settled: fs within "
            << worst_fs << ", means within " << worst_mean << ", ripples within " << worst_ripple
            << "; the calibration's cold budget: fs within " << worst_cold_fs << ", means within " << worst_cold_mean
            << "\n";
}
