// The converter as built (issue 10 §1, docs/plant.md): parasitics, the diode rectifier and its
// discontinuous conduction, the lossy equilibrium and the converter's maximum gain, each checked
// against an independent closed form or a brute-force computation.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <string>

#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"
#include "boostdesign/scenario.hpp"
#include "boostdesign/simulate.hpp"
#include "hysteresis.hpp"
#include "sim_loop.hpp"

#include "paper_circuit.hpp"

namespace bd = boostdesign;

namespace {

using bd::testing::fixed;
using bd::testing::make_circuit;

// A lossless 24 → 48 V converter (100 µH, 1000 µF, 24 Ω), the base of the open-loop checks.
bd::Circuit open_loop_circuit() {
  return make_circuit(100e-6, 1000e-6, fixed(24.0), fixed(24.0), fixed(0.0), 48.0);
}

struct NoController {};  // open loop: no comparator events, only the diode's

// Open-loop PWM at duty D and period T from x0, exact plant with the diode's events and the dead
// time located;
// returns the mean of the measured vo and iL over the last `window` periods.
// D is realized on the step grid (1000 steps a period): duty is the realized one.
struct OpenLoopMeans {
  double vo = 0, iL = 0, iL_min = HUGE_VAL, duty = 0;
};
// From x0 (near the expected steady state: the lightly damped LC of a lossless converter rings
// for seconds from a power-up start).
OpenLoopMeans run_pwm(const bd::Circuit& c, double D, double T, int periods, int window, Eigen::Vector2d x0) {
  constexpr int kSteps = 1000;  // steps a period
  const double Ts = T / kSteps;
  const int on_steps = static_cast<int>(std::lround(D * kSteps));
  const bd::ExactModes<2> modes = bd::converter_modes(c, Ts);
  const bd::PlantOutput po = bd::plant_output(c, c.Ro_ohm.nominal);
  const Eigen::Vector2d u(c.vin_V.nominal, c.iload_A.nominal);
  Eigen::Vector2d x = x0;
  int sigma = 0, mode = po.diode && x(0) <= 0.0 ? bd::kModeDcm : bd::kModeOff;
  double dead_left = 0.0;
  NoController none;
  bd::ExactModes<2>::Series series;
  OpenLoopMeans m;
  m.duty = static_cast<double>(on_steps) / kSteps;
  long n = 0;
  for (int k = 0; k < periods * kSteps; ++k) {
    const int next = (k % kSteps) < on_steps ? 1 : 0;
    if (next != sigma) {
      sigma = next;
      mode = po.mode_at_switch(sigma, x(0));
      dead_left = po.t_dead_s;
    }
    if (k >= (periods - window) * kSteps) {
      m.vo += po.vo(x, mode, u);
      m.iL += x(0);
      m.iL_min = std::min(m.iL_min, x(0));
      ++n;
    }
    Eigen::Vector2d x_end = modes.step(mode, x, u);
    if (dead_left > 0.0 || (po.events && po.diode_event(x_end, mode, u) > 0.0)) {
      double on = 0;
      bool rose = false;
      bd::locate_events(none, modes, po, false, x, u, 0.0, Ts, 16, sigma, mode, dead_left, x_end, on, rose, series);
    }
    x = x_end;
  }
  m.vo /= static_cast<double>(n);
  m.iL /= static_cast<double>(n);
  return m;
}

}  // namespace

// Every parasitic 0: the matrices, the equilibrium and σ* are today's bit for bit, and a config
// that spells the zeros out simulates exactly like one without circuit.parasitics.
TEST(PlantParasitics, ZeroParasiticsReproduceTheIdealModel) {
  const bd::Circuit c = bd::testing::paper_circuit();
  bd::Matrix2 A0, A1, G, D;
  A0 << 0.0, -1.0 / c.L_H, 1.0 / c.C_F, -1.0 / (10.0 * c.C_F);
  A1 << 0.0, 0.0, 0.0, -1.0 / (10.0 * c.C_F);
  G << 1.0 / c.L_H, 0.0, 0.0, -1.0 / c.C_F;
  D << 0.0, 1.0 / c.L_H, -1.0 / c.C_F, 0.0;
  EXPECT_EQ(bd::mode_matrix(c, 0, 10.0), A0);
  EXPECT_EQ(bd::mode_matrix(c, 1, 10.0), A1);
  EXPECT_EQ(bd::input_matrix(c), G);
  EXPECT_EQ(bd::mode_input_matrix(c, 0, 10.0), G);
  EXPECT_EQ(bd::switch_difference(c), D);
  const bd::Vector2 p(320.0, 5.0);
  EXPECT_EQ(bd::sigma_star(c, p, 10.0), 1.0 - 320.0 / 450.0);
  EXPECT_EQ(bd::mode_offset(c, 0), bd::Vector2::Zero());

  const std::string path = std::string(BOOSTDESIGN_SOURCE_DIR) + "/configs/lv_12to24.json";
  nlohmann::json j = nlohmann::json::parse(std::ifstream(path));
  const bd::Config plain = bd::parse_config(j);
  j["circuit"]["parasitics"] = {{"r_L", 0}, {"r_C", 0}, {"r_on", 0}, {"rectifier", "synchronous"},
                                {"v_f", 0}, {"r_d", 0}, {"t_dead", 0}};
  const bd::Config zeros = bd::parse_config(j);
  EXPECT_EQ(bd::resolved_config(plain).dump(), bd::resolved_config(zeros).dump());
  const bd::DesignResult a = bd::synthesize(plain), b = bd::synthesize(zeros);
  ASSERT_EQ(a.status, bd::DesignStatus::Done);
  ASSERT_EQ(b.status, bd::DesignStatus::Done);
  bd::SimOptions o;
  o.t_end_s = 0.02;
  o.noise = false;
  const bd::SimResult ra = bd::simulate(a.design, bd::scenario_s1(a.design.config.circuit), o);
  const bd::SimResult rb = bd::simulate(b.design, bd::scenario_s1(b.design.config.circuit), o);
  EXPECT_EQ(bd::metrics_json(ra).dump(), bd::metrics_json(rb).dump());
  // A parasitic of 1e-12 of the load takes the lossy formulas' path: the design moves by no more
  // than that (the closed loop's switching phase is not continuous in its parameters, its design is).
  j["circuit"]["parasitics"] = {{"r_L", 5.76e-12}};
  const bd::DesignResult t = bd::synthesize(bd::parse_config(j));
  ASSERT_EQ(t.status, bd::DesignStatus::Done);
  EXPECT_LT((t.design.P - a.design.P).norm(), 1e-9 * a.design.P.norm());
  EXPECT_LT((t.design.x_star - a.design.x_star).norm(), 1e-9 * a.design.x_star.norm());
  EXPECT_NEAR(t.design.duty.sigma_star_max, a.design.duty.sigma_star_max, 1e-11);
  // The formula's h (DESIGN.md §4) on each circuit with its own P, over the box (the calibrated h
  // comes from a sampled simulation whose staircase in h is not continuous).
  for (double vin : {10.0, 12.0, 14.0})
    for (double il : {0.0, 2.0}) {
      const bd::Vector2 q(vin, il);
      const double ha = bd::hysteresis_width(a.design.config.circuit, a.design.P, q, 100e3);
      const double ht = bd::hysteresis_width(t.design.config.circuit, t.design.P, q, 100e3);
      EXPECT_NEAR(ht, ha, 1e-9 * ha) << vin << " V " << il << " A";
    }
}

// DCR only (ideal switch and rectifier): vo/vin = 1/(1-D) · 1/(1 + r_L/(R(1-D)²)), the classic
// lossy boost ratio, for σ* and for the equilibrium; and open-loop PWM of the exact plant averages
// to it within the ripple's second-order effect.
TEST(PlantParasitics, LossyCcmEquilibriumMatchesTheClassicRatio) {
  bd::Circuit c = open_loop_circuit();
  c.parasitics.r_L_ohm = 0.3;
  const double R = 24.0, vin = 24.0, rL = 0.3;
  const bd::Vector2 p(vin, 0.0);
  const double D = bd::sigma_star(c, p, R);
  ASSERT_TRUE(std::isfinite(D));
  const double ratio = 1.0 / (1.0 - D) / (1.0 + rL / (R * (1.0 - D) * (1.0 - D)));
  EXPECT_NEAR(ratio * vin, 48.0, 1e-12 * 48.0);
  const bd::Vector2 xs = bd::equilibrium(c, p, R);
  EXPECT_NEAR(xs(1), 48.0, 1e-12 * 48.0);
  EXPECT_NEAR(xs(0), 48.0 / R / (1.0 - D), 1e-12 * xs(0));
  EXPECT_LT(bd::equilibrium_residual(c, p, xs, R).norm(), 1e-9);
  // Lossless at the same duty gives more: the loss is real.
  EXPECT_GT(D, 0.5);

  // Open loop at D (as realized on the step grid), 20 kHz: 60 ms (90 time constants of the LC
  // decay), mean over the last 100 periods, against the classic ratio at that duty.
  const OpenLoopMeans m = run_pwm(c, D, 50e-6, 1200, 100, xs);
  const double Dr = m.duty;
  const double vo_classic = vin / (1.0 - Dr) / (1.0 + rL / (R * (1.0 - Dr) * (1.0 - Dr)));
  std::cout << "open-loop CCM: mean vo " << m.vo << " V, classic ratio " << vo_classic << " V\n";
  EXPECT_NEAR(m.vo, vo_classic, 1e-3 * vo_classic);
}

// A diode at light load: discontinuous conduction, with the averaged DCM ratio
// M = (1 + √(1 + 4D²/K))/2, K = 2L/(R T) (ideal diode, no losses).
TEST(PlantParasitics, OpenLoopDcmMatchesTheAveragedConversionRatio) {
  bd::Circuit c = open_loop_circuit();
  c.Ro_ohm = fixed(100.0);
  c.parasitics.rectifier = bd::Rectifier::Diode;
  const double L = c.L_H, R = 100.0, T = 50e-6, D = 0.25;
  const double K = 2.0 * L / (R * T);
  ASSERT_LT(K, D * (1 - D) * (1 - D));  // in DCM: K < D(1-D)²
  const double M = 0.5 * (1.0 + std::sqrt(1.0 + 4.0 * D * D / K));
  const OpenLoopMeans m = run_pwm(c, D, T, 4000, 100, Eigen::Vector2d(0.0, M * 24.0));
  std::cout << "open-loop DCM: mean vo " << m.vo << " V, averaged-model " << M * 24.0 << " V\n";
  EXPECT_EQ(m.iL_min, 0.0);  // clamped at 0, never below
  // The averaged DCM model neglects the output ripple's effect on the inductor's fall time:
  // vo ripple here is ~0.2 % of vo, the ratio agrees to about that.
  EXPECT_NEAR(m.vo, M * 24.0, 3e-3 * M * 24.0);
  // The synchronous rectifier at the same duty stays in CCM at 1/(1-D) (iL goes negative).
  bd::Circuit s = open_loop_circuit();
  s.Ro_ohm = fixed(100.0);
  const OpenLoopMeans ms = run_pwm(s, D, T, 4000, 100, Eigen::Vector2d(32.0 / 100.0 / (1 - D), 32.0));
  EXPECT_LT(ms.iL_min, 0.0);
  EXPECT_NEAR(ms.vo, 24.0 / (1.0 - D), 3e-3 * 32.0);
}

// ESR: at a switching instant the measured vo jumps by r_C ΔiC, ΔiC = ΔiD - Δvo/R.
TEST(PlantParasitics, EsrStepAtASwitchingInstantIsRcTimesTheCapacitorCurrentStep) {
  bd::Circuit c = open_loop_circuit();
  c.parasitics.r_C_ohm = 0.05;
  const double R = 24.0, rC = 0.05;
  const bd::PlantOutput po = bd::plant_output(c, R);
  const Eigen::Vector2d u(24.0, 0.5);
  const Eigen::Vector2d x(6.0, 47.0);  // iL, vC
  const double vo_off = po.vo(x, bd::kModeOff, u), vo_on = po.vo(x, bd::kModeOn, u);
  // The capacitor current from its own definition in each mode: iC = iD - vo/R - iLoad.
  const double iC_off = x(0) - vo_off / R - u(1), iC_on = 0.0 - vo_on / R - u(1);
  EXPECT_NEAR(vo_off - vo_on, rC * (iC_off - iC_on), 1e-12 * 48.0);
  EXPECT_NEAR(vo_off, x(1) + rC * iC_off, 1e-12 * 48.0);
  EXPECT_GT(vo_off - vo_on, 0.9 * rC * x(0));  // a visible step: about r_C iL = 0.3 V
  // The measured output's mean equals vC's over a steady cycle (∮ iC = 0): open loop at D.
  const double D = bd::sigma_star(c, bd::Vector2(24.0, 0.0), R);
  const OpenLoopMeans m = run_pwm(c, D, 50e-6, 4000, 100, Eigen::Vector2d(48.0 / R / (1 - D), 48.0));
  // Against the averaged model's equilibrium at the realized duty (ESR lowers the gain a little:
  // ρ r_C Io in the inductor's loop, docs/plant.md §2).
  const double d = m.duty;
  const bd::Matrix2 G = d * bd::mode_input_matrix(c, 1, R) + (1 - d) * bd::mode_input_matrix(c, 0, R);
  const bd::Vector2 xa = -bd::averaged_matrix(c, d, R).partialPivLu().solve(G * bd::Vector2(24.0, 0.0));
  std::cout << "open-loop ESR: mean vo " << m.vo << " V, averaged model " << xa(1) << " V\n";
  EXPECT_NEAR(m.vo, xa(1), 1e-3 * 48.0);
}

// The lossy boost has a maximum gain: max_output_voltage against a brute-force scan of the
// averaged model's vo over the duty, and σ* is NaN beyond it.
TEST(PlantParasitics, MaximumGainAgreesWithABruteForceScanOfTheAveragedModel) {
  bd::Circuit c = open_loop_circuit();
  c.parasitics.r_L_ohm = 0.5;
  c.parasitics.r_on_ohm = 0.05;
  c.parasitics.rectifier = bd::Rectifier::Diode;
  c.parasitics.v_f_V = 0.7;
  c.parasitics.r_d_ohm = 0.02;
  const double R = 24.0;
  const bd::Vector2 p(24.0, 0.5);
  double best = 0;
  for (int i = 1; i < 200000; ++i) {
    const double d = i / 200000.0;
    // x = -A(d)^-1 (Ḡ p + (1-d) f): the averaged model's equilibrium at duty d.
    const bd::Matrix2 A = bd::averaged_matrix(c, d, R);
    const bd::Matrix2 G = d * bd::mode_input_matrix(c, 1, R) + (1 - d) * bd::mode_input_matrix(c, 0, R);
    const bd::Vector2 x = -A.partialPivLu().solve(G * p + (1 - d) * bd::mode_offset(c, 0));
    best = std::max(best, x(1));
  }
  const double vmax = bd::max_output_voltage(c, p, R);
  std::cout << "maximum gain: vo_max " << vmax << " V (scan " << best << " V)\n";
  EXPECT_NEAR(vmax, best, 1e-6 * best);
  c.vo_ref_V = 0.99 * vmax;
  EXPECT_TRUE(std::isfinite(bd::sigma_star(c, p, R)));
  c.vo_ref_V = 1.01 * vmax;
  EXPECT_TRUE(std::isnan(bd::sigma_star(c, p, R)));
}

// The estimator on the as-built plant (ESR, DCR, on-resistance, diode in CCM): in the coordinates
// z = (vo + v_f)/ρ - r_C iD, p̃2 = iLoad - v_f/Ro the plant is x' = A_σ x + G p̃ exactly, so p̂
// converges to p to rounding (docs/plant.md §3); and the lossy x*(p̂) holds vo* in closed loop.
TEST(PlantParasitics, EstimatorIsExactOnTheAsBuiltPlant) {
  const bd::Config cfg = bd::load_config(std::string(BOOSTDESIGN_SOURCE_DIR) + "/configs/asbuilt_12to24.json");
  const bd::DesignResult r = bd::synthesize(cfg);
  ASSERT_EQ(r.status, bd::DesignStatus::Done) << r.message;
  bd::Scenario sc;
  sc.name = "constant";
  sc.t_end_s = 0.06;
  sc.vin.points = {{0.0, 11.0, false}};
  sc.iload.points = {{0.0, 1.5, false}};
  bd::SimOptions o;
  o.noise = false;
  const bd::SimResult res = bd::simulate(r.design, sc, o);
  ASSERT_EQ(res.status, bd::SimStatus::Completed) << res.message;
  const bd::SegmentMetrics& m = res.segments.back();
  std::cout << "as-built: p1_hat_error " << m.p1_hat_error << " V, p2_hat_error " << m.p2_hat_error
            << " A, vo_error " << m.vo_error << " V, fs " << m.fs_avg << " Hz\n";
  EXPECT_LT(std::fabs(m.p1_hat_error), 1e-9 * 11.0);
  EXPECT_LT(std::fabs(m.p2_hat_error), 1e-9 * 2.0);
  EXPECT_LT(std::fabs(m.vo_error), cfg.validation.vo_tol_rel * 24.0);
  EXPECT_NEAR(m.fs_avg, 100e3, cfg.validation.fs_tol_rel * 100e3);
}

// The estimator in discontinuous conduction (docs/plant.md §3 "Estimator in DCM"): the as-built
// converter at Ro = 100 Ω, 11 V, 0.05 A conducts discontinuously (iL_peak > 2 iL_mean: a
// triangle that stays above 0 has iL_peak < 2 iL_mean). Its iL row says nothing on vin while
// iL = 0, and read as "off" it would make p̂1 = vo; the DCM update keeps p̂ on p. Noise-free, the
// only approximation is the blend of the one period a cycle that passes from "off" into DCM
// (its share predicted on the off-mode ramp).
TEST(PlantParasitics, EstimatorFollowsTheParametersInDiscontinuousConduction) {
  bd::Config cfg = bd::load_config(std::string(BOOSTDESIGN_SOURCE_DIR) + "/configs/asbuilt_12to24.json");
  cfg.circuit.Ro_ohm = fixed(100.0);
  cfg.hysteresis.calibration = bd::HysteresisCalibration::Formula;  // the estimator is the subject
  const bd::DesignResult r = bd::synthesize(cfg);
  ASSERT_EQ(r.status, bd::DesignStatus::Done) << r.message;
  ASSERT_TRUE(r.design.realization.sampled.dcm);
  bd::Scenario sc;
  sc.name = "constant";
  sc.t_end_s = 0.06;
  sc.vin.points = {{0.0, 11.0, false}};
  sc.iload.points = {{0.0, 0.05, false}};
  bd::SimOptions o;
  o.noise = false;
  const bd::SimResult res = bd::simulate(r.design, sc, o);
  ASSERT_EQ(res.status, bd::SimStatus::Completed) << res.message;
  const bd::SegmentMetrics& m = res.segments.back();
  std::cout << "DCM: p1_hat_error " << m.p1_hat_error << " V, p2_hat_error " << m.p2_hat_error << " A, iL_mean "
            << m.iL_mean << " A, iL_peak " << m.iL_peak << " A, fs " << m.fs_avg << " Hz, vo_error " << m.vo_error
            << " V\n";
  EXPECT_GT(m.iL_peak, 2.0 * m.iL_mean);  // discontinuous
  EXPECT_LT(std::fabs(m.p1_hat_error), 1e-3 * 11.0);
  EXPECT_LT(std::fabs(m.p2_hat_error), 1e-3 * 2.0);
}
