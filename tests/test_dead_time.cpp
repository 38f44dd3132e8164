// The dead time of the synchronous rectifier (issue 10 §1, docs/plant.md §1–§2): after every change
// of σ both switches are off for t_dead and a body diode carries iL. Checked against independent
// computations: the body-diode modes written out by hand, the exact affine solution of each interval
// (Van Loan, not the simulator's series), the averaged model against open-loop PWM, and the closed
// loop of a dead-time design against its targets.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iostream>
#include <string>
#include <tuple>
#include <utility>

#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"
#include "boostdesign/scenario.hpp"
#include "boostdesign/simulate.hpp"
#include "sim_loop.hpp"

#include "paper_circuit.hpp"

namespace bd = boostdesign;

namespace {

using bd::testing::fixed;
using bd::testing::make_circuit;

struct NoController {};  // open loop: no comparator events

// 24 → 48 V, 100 µH, 1000 µF, 24 Ω, with every parasitic and a dead time.
bd::Circuit dead_time_circuit(double t_dead_s, double fs_Hz) {
  bd::Circuit c = make_circuit(100e-6, 1000e-6, fixed(24.0), fixed(24.0), fixed(0.5), 48.0);
  bd::Parasitics& q = c.parasitics;
  q.r_L_ohm = 0.1;
  q.r_C_ohm = 0.03;
  q.r_on_ohm = 0.02;
  q.v_f_V = 0.7;
  q.r_d_ohm = 0.05;
  q.t_dead_s = t_dead_s;
  q.t_dead_fs_Hz = fs_Hz;
  return c;
}

// x(t) of mode m from x0 with p held: the exact affine solution e^{At} x0 + ∫ e^{As} (G p + f) ds.
Eigen::Vector2d affine_solution(const bd::Circuit& c, int m, double Ro, const Eigen::Vector2d& x0,
                                const Eigen::Vector2d& p, double t) {
  const Eigen::Vector2d g = bd::mode_input_matrix(c, m, Ro) * p + bd::mode_offset(c, m);
  Eigen::MatrixXd Phi, Gam;
  bd::affine_exponential(bd::mode_matrix(c, m, Ro), Eigen::MatrixXd(g), t, Phi, Gam);
  return Phi * x0 + Gam.col(0);
}

// Steps of Ts from x0 right after σ changed to `sigma`, through the simulator's event location
// (the dead time is always out of line). Returns the state after `steps` steps, its mode and the
// dead time left.
Eigen::Vector2d simulate_after_switch(const bd::Circuit& c, int sigma, const Eigen::Vector2d& x0, double Ts,
                                      int steps, int& mode, double& dead_left) {
  const bd::ExactModes<2> modes = bd::converter_modes(c, Ts);
  const bd::PlantOutput po = bd::plant_output(c, c.Ro_ohm.nominal);
  const Eigen::Vector2d u(c.vin_V.nominal, c.iload_A.nominal);
  NoController none;
  bd::ExactModes<2>::Series series;
  mode = po.mode_at_switch(sigma, x0(0));
  dead_left = po.t_dead_s;
  Eigen::Vector2d x = x0;
  for (int k = 0; k < steps; ++k) {
    Eigen::Vector2d x_end = modes.step(mode, x, u);
    double on = 0.0;
    bool rose = false;
    if (dead_left > 0.0 || po.diode_event(x_end, mode, u) > 0.0)
      bd::locate_events(none, modes, po, false, x, u, 0.0, Ts, 16, sigma, mode, dead_left, x_end, on, rose, series);
    x = x_end;
  }
  return x;
}

double rel(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return (a - b).norm() / b.norm(); }

}  // namespace

// The body-diode modes against the circuit equations written out by hand (ρ = R/(R + r_C)):
//   rectifier's diode (iL > 0): L iL' = vin - (r_L + r_d + ρ r_C) iL - ρ vC + ρ r_C iLoad - v_f,
//                               C vC' = (R (iL - iLoad) - vC)/(R + r_C);
//   switch's diode (iL < 0):    L iL' = vin - (r_L + r_d) iL + v_f,  C vC' = -(vC + R iLoad)/(R + r_C);
// and the measured vo sees iD = iL through the rectifier's diode only.
TEST(DeadTime, BodyDiodeModesAreTheCircuitEquations) {
  const bd::Circuit c = dead_time_circuit(200e-9, 100e3);
  const double L = 100e-6, C = 1000e-6, R = 24.0, rL = 0.1, rC = 0.03, rd = 0.05, vf = 0.7;
  const double rho = R / (R + rC);
  bd::Matrix2 A_high, G_high, A_low, G_low;
  A_high << -(rL + rd + rho * rC) / L, -rho / L, rho / C, -1.0 / ((R + rC) * C);
  G_high << 1.0 / L, rho * rC / L, 0.0, -rho / C;
  A_low << -(rL + rd) / L, 0.0, 0.0, -1.0 / ((R + rC) * C);
  G_low << 1.0 / L, 0.0, 0.0, -rho / C;
  constexpr double kTol = 1e-15;
  EXPECT_LT((bd::mode_matrix(c, bd::kModeBodyHigh, R) - A_high).norm(), kTol * A_high.norm());
  EXPECT_LT((bd::mode_input_matrix(c, bd::kModeBodyHigh, R) - G_high).norm(), kTol * G_high.norm());
  EXPECT_LT((bd::mode_matrix(c, bd::kModeBodyLow, R) - A_low).norm(), kTol * A_low.norm());
  EXPECT_LT((bd::mode_input_matrix(c, bd::kModeBodyLow, R) - G_low).norm(), kTol * G_low.norm());
  EXPECT_NEAR(bd::mode_offset(c, bd::kModeBodyHigh)(0), -vf / L, kTol * vf / L);
  EXPECT_NEAR(bd::mode_offset(c, bd::kModeBodyLow)(0), vf / L, kTol * vf / L);
  const bd::PlantOutput po = bd::plant_output(c, R);
  const Eigen::Vector2d x(3.0, 47.0), u(24.0, 0.5);
  EXPECT_NEAR(po.vo(x, bd::kModeBodyHigh, u), rho * (47.0 + rC * (3.0 - 0.5)), 1e-13);
  EXPECT_NEAR(po.vo(x, bd::kModeBodyLow, u), rho * (47.0 - rC * 0.5), 1e-13);
  // Which diode conducts after a change of σ: the sign of iL, both blocking at 0.
  EXPECT_EQ(po.mode_at_switch(1, 3.0), bd::kModeBodyHigh);
  EXPECT_EQ(po.mode_at_switch(0, 3.0), bd::kModeBodyHigh);
  EXPECT_EQ(po.mode_at_switch(0, -1.0), bd::kModeBodyLow);
  EXPECT_EQ(po.mode_at_switch(1, 0.0), bd::kModeDcm);
  EXPECT_EQ(bd::converter_modes(c, 1e-7).count(), 5);
}

// One dead interval through the simulator against the exact affine solution of its modes: the dead
// time ending inside a step (t_dead = 205 ns, Ts = 1 µs) and spanning three steps (Ts = 100 ns), for
// each body diode, and iL reaching 0 inside the dead time (it stays 0 until the dead time ends).
TEST(DeadTime, DeadIntervalMatchesTheAffineSolutionOfItsModes) {
  const double t_dead = 205e-9, R = 24.0;
  const bd::Circuit c = dead_time_circuit(t_dead, 100e3);
  const Eigen::Vector2d p(24.0, 0.5);
  // The series solution is exact to rounding; the crossing of iL = 0 is located to 1e-10 of the step.
  constexpr double kExact = 1e-12, kCrossing = 1e-9;
  struct Case {
    const char* what;
    int sigma;
    double iL0;
    int dead_mode;
  };
  for (const Case& k : {Case{"rise edge, iL > 0: the rectifier's body diode", 1, 3.0, bd::kModeBodyHigh},
                        Case{"fall edge, iL > 0: the rectifier's body diode", 0, 3.0, bd::kModeBodyHigh},
                        Case{"fall edge, iL < 0: the switch's body diode", 0, -1.0, bd::kModeBodyLow},
                        Case{"rise edge, iL < 0: the switch's body diode", 1, -1.0, bd::kModeBodyLow}}) {
    const Eigen::Vector2d x0(k.iL0, 47.0);
    const Eigen::Vector2d xd = affine_solution(c, k.dead_mode, R, x0, p, t_dead);
    for (const auto& [Ts, steps] : {std::pair<double, int>{1e-6, 1}, std::pair<double, int>{100e-9, 3}}) {
      const Eigen::Vector2d expected = affine_solution(c, k.sigma, R, xd, p, steps * Ts - t_dead);
      int mode = -1;
      double dead_left = -1.0;
      const Eigen::Vector2d x = simulate_after_switch(c, k.sigma, x0, Ts, steps, mode, dead_left);
      std::cout << "[figure] dead interval, " << k.what << ", Ts " << Ts << " s: iL " << x(0) << " A (exact "
                << expected(0) << "), relative error " << rel(x, expected) << "\n";
      EXPECT_LT(rel(x, expected), kExact) << k.what << ", Ts " << Ts;
      EXPECT_EQ(mode, k.sigma) << k.what;  // the synchronous switch conducts after the dead time
      EXPECT_EQ(dead_left, 0.0) << k.what;
    }
  }
  // iL = 5 mA falls to 0 through the rectifier's body diode (L iL' ≈ 24 - 0.7 - 47 V: in ~21 ns), both
  // diodes block until t_dead (iL = 0, C discharges into the load), then σ = 1.
  for (const auto& [iL0, dead_mode, sigma] : {std::tuple<double, int, int>{5e-3, bd::kModeBodyHigh, 1},
                                             std::tuple<double, int, int>{-5e-3, bd::kModeBodyLow, 0}}) {
    const Eigen::Vector2d x0(iL0, 47.0);
    double lo = 0.0, hi = t_dead;  // the crossing on the exact solution, by bisection
    for (int it = 0; it < 200; ++it) {
      const double mid = 0.5 * (lo + hi);
      (affine_solution(c, dead_mode, R, x0, p, mid)(0) * iL0 > 0.0 ? lo : hi) = mid;
    }
    ASSERT_LT(hi, 0.5 * t_dead);
    Eigen::Vector2d xz = affine_solution(c, dead_mode, R, x0, p, hi);
    xz(0) = 0.0;
    const Eigen::Vector2d xb = affine_solution(c, bd::kModeDcm, R, xz, p, t_dead - hi);
    EXPECT_EQ(xb(0), 0.0);
    const Eigen::Vector2d expected = affine_solution(c, sigma, R, xb, p, 1e-6 - t_dead);
    int mode = -1;
    double dead_left = -1.0;
    const Eigen::Vector2d x = simulate_after_switch(c, sigma, x0, 1e-6, 1, mode, dead_left);
    std::cout << "[figure] dead interval, iL0 = " << iL0 << " A reaches 0 at " << hi << " s: relative error "
              << rel(x, expected) << "\n";
    EXPECT_LT(rel(x, expected), kCrossing);
    EXPECT_EQ(mode, sigma);
    // Stopped inside the dead time (two steps of 100 ns): both diodes block, iL is exactly 0.
    const Eigen::Vector2d x_mid = simulate_after_switch(c, sigma, x0, 100e-9, 2, mode, dead_left);
    EXPECT_EQ(mode, bd::kModeDcm);
    EXPECT_EQ(x_mid(0), 0.0);
    EXPECT_NEAR(dead_left, t_dead - 200e-9, 1e-20);
  }
}

// Open-loop PWM with a dead time against the averaged model of docs/plant.md §2: per period "on" for
// (D - δ) T, the synchronous rectifier for (1 - D - δ) T and the rectifier's body diode for 2δT,
// δ = t_dead/T. 100 kHz, t_dead = 205 ns (δ = 0.0205, off the step grid), every parasitic.
TEST(DeadTime, OpenLoopPwmMatchesTheAveragedModel) {
  const double T = 10e-6, t_dead = 205e-9, R = 24.0;
  const bd::Circuit c = dead_time_circuit(t_dead, 1.0 / T);
  const Eigen::Vector2d p(24.0, 0.5);
  constexpr int kSteps = 1000;  // steps a period
  const double Ts = T / kSteps;
  // The duty the averaged model gives for vo* = 48 V, realized on the grid.
  const double sigma_star = bd::sigma_star(c, p, R);
  ASSERT_TRUE(std::isfinite(sigma_star));
  const int on_steps = static_cast<int>(std::lround(sigma_star * kSteps));
  const double D = static_cast<double>(on_steps) / kSteps, delta = t_dead / T;
  // The averaged model's equilibrium at the realized duty D, from the mode matrices directly.
  bd::Matrix2 A = bd::Matrix2::Zero();
  Eigen::Vector2d b = Eigen::Vector2d::Zero();
  const double w[3] = {1.0 - D - delta, D - delta, 2.0 * delta};
  const int m[3] = {bd::kModeOff, bd::kModeOn, bd::kModeBodyHigh};
  for (int i = 0; i < 3; ++i) {
    A += w[i] * bd::mode_matrix(c, m[i], R);
    b += w[i] * (bd::mode_input_matrix(c, m[i], R) * p + bd::mode_offset(c, m[i]));
  }
  const Eigen::Vector2d xa = -A.partialPivLu().solve(b);
  // The library's σ* and x* solve the same averaged model (at vo* rather than at D's vo).
  const Eigen::Vector2d xs = bd::equilibrium(c, p, R);
  EXPECT_LT(bd::equilibrium_residual(c, p, xs, R).norm(), 1e-9 * xs.norm());
  EXPECT_NEAR(xs(1), 48.0, 1e-12 * 48.0);

  const bd::ExactModes<2> modes = bd::converter_modes(c, Ts);
  const bd::PlantOutput po = bd::plant_output(c, R);
  NoController none;
  bd::ExactModes<2>::Series series;
  Eigen::Vector2d x = xa;
  int sigma = 0, mode = bd::kModeOff;
  double dead_left = 0.0, vo_sum = 0.0, iL_sum = 0.0, iL_min = HUGE_VAL;
  long n = 0;
  const int periods = 6000, window = 200;  // 60 ms: 40 time constants of the LC's decay
  for (long k = 0; k < static_cast<long>(periods) * kSteps; ++k) {
    const int next = (k % kSteps) < on_steps ? 1 : 0;
    if (next != sigma) {
      sigma = next;
      mode = po.mode_at_switch(sigma, x(0));
      dead_left = po.t_dead_s;
    }
    if (k >= static_cast<long>(periods - window) * kSteps) {
      vo_sum += po.vo(x, mode, p);
      iL_sum += x(0);
      iL_min = std::min(iL_min, x(0));
      ++n;
    }
    Eigen::Vector2d x_end = modes.step(mode, x, p);
    if (dead_left > 0.0 || po.diode_event(x_end, mode, p) > 0.0) {
      double on = 0.0;
      bool rose = false;
      bd::locate_events(none, modes, po, false, x, p, 0.0, Ts, 16, sigma, mode, dead_left, x_end, on, rose, series);
    }
    x = x_end;
  }
  const double vo = vo_sum / static_cast<double>(n), iL = iL_sum / static_cast<double>(n);
  // Without the dead time's terms (the lossy model at the same D) the prediction is far off.
  bd::Circuit no_dead = c;
  no_dead.parasitics.t_dead_s = 0.0;
  const bd::Matrix2 A0 = bd::averaged_matrix(no_dead, D, R);
  const bd::Matrix2 G0 = D * bd::mode_input_matrix(no_dead, 1, R) + (1 - D) * bd::mode_input_matrix(no_dead, 0, R);
  const Eigen::Vector2d x0 = -A0.partialPivLu().solve(G0 * p);
  std::cout << "[figure] open-loop PWM with dead time (D " << D << ", delta " << delta << "): mean vo " << vo
            << " V, averaged model " << xa(1) << " V (" << (vo / xa(1) - 1.0) * 100 << " %), without the dead time "
            << x0(1) << " V; mean iL " << iL << " A (model " << xa(0) << " A), iL min " << iL_min << " A\n";
  ASSERT_GT(iL_min, 0.0);  // iL > 0 at both edges: the case the averaged model covers
  // The averaged model neglects the ripple's second-order effect (iL ripple ±25 % here): 0.06 %.
  EXPECT_NEAR(vo, xa(1), 6e-4 * xa(1));
  EXPECT_NEAR(iL, xa(0), 6e-4 * xa(0));
  EXPECT_GT(std::fabs(x0(1) - vo), 20.0 * 6e-4 * xa(1));  // the dead time's effect is 20× the tolerance
}

// With t_dead = 0 the body diode's v_f and r_d of a synchronous rectifier play no part: a config that
// gives them simulates exactly like one without them (sampled and event-located), the plant keeps
// its two modes.
TEST(DeadTime, ZeroDeadTimeLeavesTheSynchronousConverterBitIdentical) {
  const std::string path = std::string(BOOSTDESIGN_SOURCE_DIR) + "/configs/lv_12to24.json";
  nlohmann::json j = nlohmann::json::parse(std::ifstream(path));
  j["circuit"]["parasitics"] = {{"r_L", "50 mΩ"}, {"r_on", "20 mΩ"}};
  const bd::DesignResult a = bd::synthesize(bd::parse_config(j));
  j["circuit"]["parasitics"] = {{"r_L", "50 mΩ"}, {"r_on", "20 mΩ"}, {"t_dead", 0}, {"v_f", "0.7 V"}, {"r_d", "20 mΩ"}};
  const bd::DesignResult b = bd::synthesize(bd::parse_config(j));
  ASSERT_EQ(a.status, bd::DesignStatus::Done) << a.message;
  ASSERT_EQ(b.status, bd::DesignStatus::Done) << b.message;
  EXPECT_EQ(bd::converter_modes(b.design.config.circuit, 1e-7).count(), 2);
  EXPECT_EQ(a.design.P, b.design.P);
  for (const bool event_located : {false, true}) {
    bd::SimOptions o;
    o.t_end_s = 0.01;
    o.event_located = event_located;
    const bd::SimResult ra = bd::simulate(a.design, bd::scenario_s2(a.design.config.circuit), o);
    const bd::SimResult rb = bd::simulate(b.design, bd::scenario_s2(b.design.config.circuit), o);
    EXPECT_EQ(bd::metrics_json(ra).dump(), bd::metrics_json(rb).dump()) << "event-located " << event_located;
  }
}

namespace {

// configs/deadtime_12to24.json designed for the sampled or the continuous comparator.
bd::Design dead_time_design(bool event_located) {
  nlohmann::json j =
      nlohmann::json::parse(std::ifstream(std::string(BOOSTDESIGN_SOURCE_DIR) + "/configs/deadtime_12to24.json"));
  j["simulation"]["event_located"] = event_located;
  const bd::DesignResult r = bd::synthesize(bd::parse_config(j));
  EXPECT_EQ(r.status, bd::DesignStatus::Done) << r.message;
  return r.design;
}

// A constant operating point for 60 ms (12 sliding time constants), with the design's noise (the
// calibration's condition). Without the estimator the controller holds the nominal p.
bd::SegmentMetrics run_constant(const bd::Design& d, double vin, double iload, bool estimator) {
  bd::Scenario sc;
  sc.name = "constant";
  sc.t_end_s = 0.06;
  sc.vin.points = {{0.0, vin, false}};
  sc.iload.points = {{0.0, iload, false}};
  sc.estimator = estimator;
  const bd::SimResult res = bd::simulate(d, sc, bd::SimOptions{});
  EXPECT_EQ(res.status, bd::SimStatus::Completed) << res.message;
  return res.segments.back();
}

}  // namespace

// The closed loop of a dead-time design (configs/deadtime_12to24.json: t_dead = 50 ns, v_f = 0.7 V,
// δ = 0.005 at 100 kHz) holds its calibrated targets fs and vo*, for the sampled and for the
// continuous comparator (each calibrated for its own): with p known at the nominal point (the
// calibration's condition) to validation's noise-free tolerances, and with the estimator at three
// points of the box to its noisy ones. The estimator's dead-time map (docs/plant.md §3) removes the
// first-order bias p̂1 - p1 = -δ (vo + 2 v_f + 2 (r_d - r_on) iL), p̂2 - p2 = -δ iL (measured
// without the map: -0.127 V and -0.081 A at 10 V, 2 A): p̂1 to below 5 % of it (measured ≤ 2 %), p̂2
// to below 15 % (measured 8–10 %: the rise edge feeds the capacitor the valley current, δ ΔiL/2 =
// 3.4 mA below the mean the map uses at 12 V).
TEST(DeadTime, ClosedLoopHoldsTheCalibratedTargets) {
  const double delta = 50e-9 * 100e3, vf = 0.7, rd = 0.02, ron = 0.02;
  for (const bool event_located : {false, true}) {
    const bd::Design d = dead_time_design(event_located);
    const bd::ValidationSettings& vs = d.config.validation;
    const char* comparator = event_located ? "event-located" : "sampled";
    const bd::SegmentMetrics known = run_constant(d, 12.0, 0.0, false);
    std::cout << "[figure] dead time 50 ns, " << comparator << ", p known (12 V, 0 A): fs " << known.fs_avg
              << " Hz, vo error " << known.vo_error << " V\n";
    EXPECT_NEAR(known.fs_avg, d.fs_target_Hz, vs.fs_tol_rel * d.fs_target_Hz) << comparator;
    EXPECT_LT(std::fabs(known.vo_error), vs.vo_tol_rel * 24.0) << comparator;
    for (const auto& [vin, iload] : {std::pair<double, double>{12.0, 0.0}, {10.0, 2.0}, {14.0, 1.0}}) {
      const bd::SegmentMetrics m = run_constant(d, vin, iload, true);
      const double p1_bias = -delta * (m.vo_mean + 2.0 * vf + 2.0 * (rd - ron) * m.iL_mean);
      const double p2_bias = -delta * m.iL_mean;
      std::cout << "[figure] dead time 50 ns, " << comparator << ", estimator (" << vin << " V, " << iload
                << " A): fs " << m.fs_avg << " Hz, vo error " << m.vo_error << " V, p1_hat error " << m.p1_hat_error
                << " V (first-order bias removed " << p1_bias << "), p2_hat error " << m.p2_hat_error << " A ("
                << p2_bias << ")\n";
      const std::string at = std::string(comparator) + " at " + std::to_string(vin) + " V, " + std::to_string(iload) + " A";
      EXPECT_NEAR(m.fs_avg, d.fs_target_Hz, vs.fs_tol_rel * d.fs_target_Hz) << at;
      EXPECT_LT(std::fabs(m.vo_error), vs.vo_tol_noisy_rel * 24.0) << at;
      EXPECT_LT(std::fabs(m.p1_hat_error), 0.05 * std::fabs(p1_bias)) << at;
      EXPECT_LT(std::fabs(m.p2_hat_error), 0.15 * std::fabs(p2_bias)) << at;
    }
  }
}
