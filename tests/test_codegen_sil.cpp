// Software in the loop (issue 4): the simulator's inner loop (sim_loop.hpp) runs the generated
// float C controller in place of the double-precision C++ one. The C controllers are the
// checked-in golden headers, compiled into this C++ translation unit, which also proves that
// the golden files build and run as shipped (their freshness is checked here and in
// test_codegen's golden test).
//
// Compared, same scenario, same noise sequence (the seed of the config):
//   cycle-averaged vo waveforms within 0.1 V RMS, switching counts within 1 %, p̂ within 0.1 %
// (p̂ relative to the parameter's scale: vin nominal, the iLoad range)
// on S2 with the paper design, on a corner of the paper's operating box, and on S2 with the
// polynomial-estimator design.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include <unsupported/Eigen/MatrixFunctions>

#include "boostdesign/simulate.hpp"
#include "codegen/golden/asbuilt_12to24_controller.h"
#include "codegen/golden/asbuilt_delay_controller.h"
#include "codegen/golden/deadtime_12to24_controller.h"
#include "codegen/golden/paper_adc12_controller.h"
#include "codegen/golden/asbuilt_light_12to24_controller.h"
#include "codegen/golden/paper_controller.h"
#include "codegen/golden/polynomial_controller.h"
#include "codegen/support.hpp"
#include "controller.hpp"
#include "sim_loop.hpp"
#include "tolerances.hpp"

using namespace boostdesign;
using namespace boostdesign::testing;

namespace {

static_assert(BD_REAL_IS_FLOAT == 1, "the SIL test runs the float build of the generated controller");

// The sim_loop controller contract around a generated C controller.
template <class State, void (*Init)(State*, BD_REAL, BD_REAL), int (*Step)(State*, BD_REAL, BD_REAL),
          void (*Estimate)(const State*, BD_REAL*, BD_REAL*)>
class GeneratedController {
 public:
  void init(double vin0_V, double iload0_A) { Init(&st_, static_cast<BD_REAL>(vin0_V), static_cast<BD_REAL>(iload0_A)); }
  int step(double iL_A, double vo_V) { return Step(&st_, static_cast<BD_REAL>(iL_A), static_cast<BD_REAL>(vo_V)); }
  Vector2 estimate() const {
    BD_REAL vin = 0, iload = 0;
    Estimate(&st_, &vin, &iload);
    return {static_cast<double>(vin), static_cast<double>(iload)};
  }
  // s = (v s) / v: the controller keeps the surface scaled by v = max(p̂1, floor) > 0.
  double surface() const { return static_cast<double>(st_.s_scaled) / static_cast<double>(st_.vin_used); }
  double width() const { return static_cast<double>(st_.h); }

 private:
  State st_{};
};

using PaperC = GeneratedController<bd_paper_state, bd_paper_init, bd_paper_step, bd_paper_estimate>;
using AsBuiltC = GeneratedController<bd_asbuilt_12to24_state, bd_asbuilt_12to24_init, bd_asbuilt_12to24_step,
                                     bd_asbuilt_12to24_estimate>;
using AsBuiltLightC = GeneratedController<bd_asbuilt_light_12to24_state, bd_asbuilt_light_12to24_init,
                                          bd_asbuilt_light_12to24_step, bd_asbuilt_light_12to24_estimate>;
using AsBuiltDelayC = GeneratedController<bd_asbuilt_delay_state, bd_asbuilt_delay_init, bd_asbuilt_delay_step,
                                          bd_asbuilt_delay_estimate>;
using DeadTimeC = GeneratedController<bd_deadtime_12to24_state, bd_deadtime_12to24_init, bd_deadtime_12to24_step,
                                      bd_deadtime_12to24_estimate>;
using PaperAdcC = GeneratedController<bd_paper_adc12_state, bd_paper_adc12_init, bd_paper_adc12_step,
                                      bd_paper_adc12_estimate>;
using PolynomialC =
    GeneratedController<bd_polynomial_state, bd_polynomial_init, bd_polynomial_step, bd_polynomial_estimate>;

struct Trace {
  std::vector<Sample> samples;
  std::vector<double> vo_cycle_mean;  // V, one value per target switching period
  SimResult result;
};

// Samples every kDecimation plant steps; vo is also kept as its mean over each window of one
// target switching period (kDecimation · kSamplesPerPeriod steps), which removes the switching
// ripple: the cycle-averaged waveform.
constexpr int kDecimation = 10;

template <class Controller>
Trace run(Controller& ctrl, const Design& d, const Scenario& sc) {
  Trace t;
  SimOptions opt;
  opt.decimation = kDecimation;
  const long per_period = std::lround(1.0 / (d.fs_target_Hz * d.config.simulation.Ts_s * kDecimation));
  double sum = 0;
  long count = 0;
  t.result = simulate_with(ctrl, d, sc, opt, [&](const Sample& s) {
    t.samples.push_back(s);
    sum += s.vo_V;
    if (++count == per_period) {
      t.vo_cycle_mean.push_back(sum / static_cast<double>(count));
      sum = 0;
      count = 0;
    }
  });
  return t;
}

struct Agreement {
  double vo_rms_V = 0;       // RMS of vo_C - vo_ref over the samples (ripple included)
  double vo_avg_rms_V = 0;   // RMS of the difference of the cycle-averaged vo
  double switch_rel = 0;     // |count_C - count_ref| / count_ref
  double p1_rel = 0;         // max |p̂1_C - p̂1_ref| / vin scale
  double p1_worst_t_s = 0;   // where
  double p2_rel = 0;         // max |p̂2_C - p̂2_ref| / iLoad scale
};

Agreement agreement(const Design& d, const Trace& c, const Trace& ref) {
  Agreement a;
  EXPECT_EQ(c.samples.size(), ref.samples.size());
  const size_t n = std::min(c.samples.size(), ref.samples.size());
  const Circuit& circ = d.config.circuit;
  const double p1_scale = circ.vin_V.nominal;
  const double p2_scale = std::max(1.0, circ.iload_A.max - circ.iload_A.min);
  double sum = 0;
  for (size_t i = 0; i < n; ++i) {
    EXPECT_EQ(c.samples[i].t_s, ref.samples[i].t_s);
    const double dv = c.samples[i].vo_V - ref.samples[i].vo_V;
    sum += dv * dv;
    const double p1_rel = std::fabs(c.samples[i].p1_hat_V - ref.samples[i].p1_hat_V) / p1_scale;
    if (p1_rel > a.p1_rel) a.p1_worst_t_s = c.samples[i].t_s;
    a.p1_rel = std::max(a.p1_rel, p1_rel);
    a.p2_rel = std::max(a.p2_rel, std::fabs(c.samples[i].p2_hat_A - ref.samples[i].p2_hat_A) / p2_scale);
  }
  a.vo_rms_V = n ? std::sqrt(sum / static_cast<double>(n)) : HUGE_VAL;
  EXPECT_EQ(c.vo_cycle_mean.size(), ref.vo_cycle_mean.size());
  const size_t m = std::min(c.vo_cycle_mean.size(), ref.vo_cycle_mean.size());
  double sum_avg = 0;
  for (size_t i = 0; i < m; ++i) {
    const double dv = c.vo_cycle_mean[i] - ref.vo_cycle_mean[i];
    sum_avg += dv * dv;
  }
  a.vo_avg_rms_V = m ? std::sqrt(sum_avg / static_cast<double>(m)) : HUGE_VAL;
  a.switch_rel = std::fabs(static_cast<double>(c.result.switch_count - ref.result.switch_count)) /
                 static_cast<double>(ref.result.switch_count);
  return a;
}

// vo_avg_bound_V: the cycle-averaged vo RMS difference allowed (0.1 V on the paper's 450 V);
// p2_bound_rel: the p̂2 difference allowed, relative to its scale.
void expect_agreement(const Design& d, const Trace& c, const Trace& ref, const std::string& what,
                      double vo_avg_bound_V = 0.1, double p2_bound_rel = tol::kSilParamRel,
                      double p1_bound_rel = tol::kSilParamRel) {
  ASSERT_EQ(ref.result.status, SimStatus::Completed) << what << ": " << ref.result.message;
  ASSERT_EQ(c.result.status, SimStatus::Completed) << what << ": " << c.result.message;
  const Agreement a = agreement(d, c, ref);
  std::printf("[ sil      ] %s: cycle-averaged vo RMS diff %.4g V, raw vo RMS diff %.4g V, switches C %ld ref %ld (rel %.3g), max p1 diff %.3g (t = %.6g s), p2 diff %.3g "
              "(relative to scale), %zu samples\n",
              what.c_str(), a.vo_avg_rms_V, a.vo_rms_V, c.result.switch_count, ref.result.switch_count, a.switch_rel, a.p1_rel,
              a.p1_worst_t_s, a.p2_rel, c.samples.size());
  // Cycle-averaged: the raw samples also compare the phase of the ~1 V switching ripple, which a
  // single float rounding at a threshold tie shifts by one sample for good (docs/firmware.md);
  // the raw figure is printed above for the record.
  EXPECT_LE(a.vo_avg_rms_V, vo_avg_bound_V) << what;
  EXPECT_LE(a.switch_rel, 0.01) << what;
  EXPECT_LE(a.p1_rel, p1_bound_rel) << what;
  EXPECT_LE(a.p2_rel, p2_bound_rel) << what;
  EXPECT_GT(ref.result.switch_count, 1000) << what;  // a switching run, not a stalled one
}

// The compiled-in golden headers are the current generator output for these designs.
void expect_golden_current(const Design& d) {
  EXPECT_EQ(params_header(d, Precision::Float), slurp(source_path("tests/codegen/golden/" + params_header_name(d))))
      << "regenerate the golden files (docs/firmware.md)";
  EXPECT_EQ(controller_header(d, Precision::Float),
            slurp(source_path("tests/codegen/golden/" + controller_header_name(d))))
      << "regenerate the golden files (docs/firmware.md)";
}

}  // namespace

TEST(CodegenSil, PaperS2FloatCAgreesWithDoubleReference) {
  const Design& d = design_from_config("paper.json");
  expect_golden_current(d);
  const Scenario sc = scenario_s2(d.config.circuit);
  SwitchingController ref_ctrl(d, SwitchingController::configured_form(d));
  PaperC c_ctrl;
  const Trace ref = run(ref_ctrl, d, sc);
  expect_agreement(d, run(c_ctrl, d, sc), ref, "paper S2");
  // Why the raw (ripple-included) comparison is not the criterion: the double reference itself,
  // started 1 µA away, does not stay in lock-step. The timing-error shaping (controller.hpp step
  // 6) carries each decision's sample error into the next band, as a ΣΔ modulator does, so one
  // decision flipped at a tie moves every later switch: measured raw vo RMS 0.49 V (the ripple
  // phase) and 0.080 V cycle-averaged, as for the C (0.079 V). The nudged reference must agree
  // with the reference as closely as the C must (the criteria above): the C's difference is the
  // loop's own sensitivity, not a defect of the C.
  Scenario nudged = sc;
  nudged.has_initial_state = true;
  nudged.iL0_A = 1e-6;
  nudged.vo0_V = sc.vin.points.front().value;  // the power-up state otherwise
  SwitchingController ref2(d, SwitchingController::configured_form(d));
  const Trace nudged_run = run(ref2, d, nudged);
  const Agreement base = agreement(d, nudged_run, ref);
  std::printf("[ sil      ] paper S2, double reference vs itself from iL0 = 1 uA: cycle-averaged vo RMS diff %.4g V, "
              "raw %.3g V, switches %ld / %ld\n",
              base.vo_avg_rms_V, base.vo_rms_V, nudged_run.result.switch_count, ref.result.switch_count);
  EXPECT_LE(base.vo_avg_rms_V, 0.1);
  EXPECT_LE(base.switch_rel, 1e-3);
}

// The as-built converter (docs/plant.md): ESR, DCR, on-resistance and a diode rectifier. The C
// runs the measurement map (vC behind the measured vo, the estimator's z, p̂2 shifted back by
// v_f/Ro) and the lossy x*(p̂) as the C++ reference does; the same relative bound as the paper's
// (0.1 V of 450 V).
namespace {

// The loop's own sensitivity, as for the paper: the cycle-averaged vo RMS difference of the double
// reference started iL0 away from ref's run (1 µA; with an ADC, enough to change the first code),
// bounded by 4× the paper's relative 0.1 V.
double reference_spread_V(const Design& d, const Scenario& sc, const Trace& ref, const std::string& what,
                          double iL0_A = 1e-6) {
  Scenario nudged = sc;
  nudged.has_initial_state = true;
  nudged.iL0_A = iL0_A;
  nudged.vo0_V = sc.vin.points.front().value;
  SwitchingController ref2(d, SwitchingController::configured_form(d));
  const Agreement base = agreement(d, run(ref2, d, nudged), ref);
  std::printf("[ sil      ] %s, double reference vs itself from iL0 = %.3g A: cycle-averaged vo RMS diff %.4g V\n",
              what.c_str(), iL0_A, base.vo_avg_rms_V);
  EXPECT_LE(base.vo_avg_rms_V, 0.1 * d.config.circuit.vo_ref_V / 450.0 * 4.0) << what;
  return base.vo_avg_rms_V;
}

}  // namespace

TEST(CodegenSil, AsBuiltS2FloatCAgreesWithDoubleReference) {
  const Design& d = design_from_config("asbuilt_12to24.json");
  expect_golden_current(d);
  const Scenario sc = scenario_s2(d.config.circuit);
  SwitchingController ref_ctrl(d, SwitchingController::configured_form(d));
  AsBuiltC c_ctrl;
  const Trace ref = run(ref_ctrl, d, sc);
  // The C within the paper's relative bound or twice the reference's own spread, whichever is larger.
  const double spread = reference_spread_V(d, sc, ref, "as-built S2");
  expect_agreement(d, run(c_ctrl, d, sc), ref, "as-built S2", std::max(0.1 * 24.0 / 450.0, 2.0 * spread));
}

// The diode converter at light load (configs/asbuilt_light_12to24.json, Ro = 100 Ω): discontinuous
// conduction at small iLoad, where the C's estimator takes the DCM update at the periods the
// reference does (the same rule on the same samples, docs/plant.md §3). S2 runs from the DCM
// corner (iLoad = 0) through CCM and back.
TEST(CodegenSil, AsBuiltLightLoadInDcmFloatCAgreesWithDoubleReference) {
  const Design& d = design_from_config("asbuilt_light_12to24.json");
  expect_golden_current(d);
  ASSERT_TRUE(d.realization.sampled.dcm);
  const Scenario sc = scenario_s2(d.config.circuit);
  SwitchingController ref_ctrl(d, SwitchingController::configured_form(d));
  AsBuiltLightC c_ctrl;
  const Trace ref = run(ref_ctrl, d, sc);
  Scenario nudged = sc;
  nudged.has_initial_state = true;
  nudged.iL0_A = 1e-6;
  nudged.vo0_V = sc.vin.points.front().value;
  SwitchingController ref2(d, SwitchingController::configured_form(d));
  const Agreement base = agreement(d, run(ref2, d, nudged), ref);
  std::printf("[ sil      ] light-load S2, double reference vs itself from iL0 = 1 uA: cycle-averaged vo RMS diff %.4g V, "
              "max p1 diff %.3g (t = %.6g s)\n",
              base.vo_avg_rms_V, base.p1_rel, base.p1_worst_t_s);
  EXPECT_LE(base.vo_avg_rms_V, 0.1 * 24.0 / 450.0 * 4.0);
  // In DCM p1 is unobservable for most of each cycle, so p̂1 wanders with the noise the trajectory
  // meets: the reference's own spread (1.1 % of vin) bounds the C's p̂ too.
  EXPECT_LE(base.p1_rel, 0.03);
  expect_agreement(d, run(c_ctrl, d, sc), ref, "light-load S2 (DCM)", std::max(0.1 * 24.0 / 450.0, 2.0 * base.vo_avg_rms_V),
                   tol::kSilParamRel, std::max(tol::kSilParamRel, 2.0 * base.p1_rel));
}

// The dead time (docs/plant.md): 50 ns with 0.7 V body diodes. The C applies the estimator's
// dead-time map and the dead time's terms of the lossy x*(p̂) as the C++ reference does; the same
// vo bound as the as-built converter's. The map adds δ iL of the sample to p̂2 (docs/plant.md §3), so
// p̂2 carries δ times the iL ripple, and a switching phase that float rounding shifts by a sample
// samples it elsewhere: p̂2 may differ by up to 2 δ ΔiL (ΔiL the ripple at the nominal point).
TEST(CodegenSil, DeadTimeS2FloatCAgreesWithDoubleReference) {
  const Design& d = design_from_config("deadtime_12to24.json");
  expect_golden_current(d);
  const Scenario sc = scenario_s2(d.config.circuit);
  SwitchingController ref_ctrl(d, SwitchingController::configured_form(d));
  DeadTimeC c_ctrl;
  const Trace ref = run(ref_ctrl, d, sc);
  Scenario nudged = sc;
  nudged.has_initial_state = true;
  nudged.iL0_A = 1e-6;
  nudged.vo0_V = sc.vin.points.front().value;
  SwitchingController ref2(d, SwitchingController::configured_form(d));
  const Agreement base = agreement(d, run(ref2, d, nudged), ref);
  std::printf("[ sil      ] dead-time S2, double reference vs itself from iL0 = 1 uA: cycle-averaged vo RMS diff %.4g V\n",
              base.vo_avg_rms_V);
  EXPECT_LE(base.vo_avg_rms_V, 0.1 * 24.0 / 450.0 * 4.0);
  const Circuit& c = d.config.circuit;
  const double ripple_A = c.vin_V.nominal * d.duty.sigma_star_nominal / (d.fs_target_Hz * c.L_H);
  const double delta = c.parasitics.t_dead_s * d.fs_target_Hz;
  const double p2_scale = std::max(1.0, c.iload_A.max - c.iload_A.min);
  expect_agreement(d, run(c_ctrl, d, sc), ref, "dead-time S2", std::max(0.1 * 24.0 / 450.0, 2.0 * base.vo_avg_rms_V),
                   std::max(tol::kSilParamRel, 2.0 * delta * ripple_A / p2_scale));
}

// The measurement chain (issue 10 §2): the paper's design with 12-bit ADCs and the default
// one-period delay (tests/codegen/configs/paper_adc12.json). The loop drives the generated C and
// the reference with the timing the header's banner states: iL and vo sampled at the period
// start, quantized to whole codes, sigma applied one control period (here one step) later.
TEST(CodegenSil, PaperWithAdcsAndOnePeriodDelay) {
  const Design& d = design_from_json(slurp(source_path("tests/codegen/configs/paper_adc12.json")));
  expect_golden_current(d);
  const Scenario sc = scenario_s2(d.config.circuit);
  const RunSetup st = make_run_setup(d, sc, SimOptions{});
  ASSERT_TRUE(st.loop.meas.iL.on && st.loop.meas.vo.on);
  EXPECT_EQ(st.loop.meas.iL.lsb, 256.0 / 4096.0);
  EXPECT_EQ(st.loop.meas.vo.lsb, 512.0 / 4096.0);
  EXPECT_EQ(st.loop.meas.sample_offset, 0);
  EXPECT_EQ(st.loop.meas.delay_steps, st.loop.ctrl_every);  // one control period
  EXPECT_NE(controller_header(d, Precision::Float).find("drives the switch\n * 5e-08 s (1 T) after the sample"),
            std::string::npos);
  SwitchingController ref_ctrl(d, SwitchingController::configured_form(d));
  PaperAdcC c_ctrl;
  const Trace ref = run(ref_ctrl, d, sc);
  expect_agreement(d, run(c_ctrl, d, sc), ref, "paper S2, 12-bit ADCs, one-period delay");
}

// ESR with a decision delay (tests/codegen/configs/asbuilt_delay.json: asbuilt_12to24 with 12-bit
// ADCs and a two-period delay): the generated C reconstructs vC and z from the σ the switch holds
// at the sample (st->applied, decided two samples before the latest), as the reference does. Had
// the C used its latest decision there, the two would part by the ESR step r_C iL for two samples
// at every switch.
TEST(CodegenSil, AsBuiltWithTwoPeriodDelay) {
  const Design& d = design_from_json(slurp(source_path("tests/codegen/configs/asbuilt_delay.json")));
  expect_golden_current(d);
  ASSERT_EQ(decision_delay_periods(d.config), 2);
  const Scenario sc = scenario_s2(d.config.circuit);
  const RunSetup st = make_run_setup(d, sc, SimOptions{});
  EXPECT_EQ(st.loop.meas.delay_steps, 2 * st.loop.ctrl_every);
  const std::string header = controller_header(d, Precision::Float);
  EXPECT_NE(header.find("st->applied = (int)((st->decisions >> 2) & 1U);"), std::string::npos);
  EXPECT_NE(header.find("((st->applied == 0) ? iL_meas"), std::string::npos);
  SwitchingController ref_ctrl(d, SwitchingController::configured_form(d));
  AsBuiltDelayC c_ctrl;
  const Trace ref = run(ref_ctrl, d, sc);
  const std::string what = "as-built S2, 12-bit ADCs, two-period delay";
  const double spread = reference_spread_V(d, sc, ref, what, 0.64 * st.loop.meas.iL.lsb);
  expect_agreement(d, run(c_ctrl, d, sc), ref, what, std::max(0.1 * 24.0 / 450.0, 2.0 * spread));
  for (const SegmentMetrics& m : ref.result.segments) {
    EXPECT_NEAR(m.p1_hat_error, 0.0, 0.02 * m.vin_mean) << m.t_start;
    EXPECT_NEAR(m.vo_error, 0.0, 1e-3 * d.config.circuit.vo_ref_V) << m.t_start;
  }
}

TEST(CodegenSil, PaperCornerOfTheOperatingBox) {
  const Design& d = design_from_config("paper.json");
  const Circuit& c = d.config.circuit;
  // vin = vin.max, iLoad = iLoad.max from power-up, estimator started at the nominal p.
  Scenario sc;
  sc.name = "corner";
  sc.t_end_s = 0.1;
  sc.vin.points = {{0.0, c.vin_V.max, false}};
  sc.iload.points = {{0.0, c.iload_A.max, false}};
  sc.has_estimator_guess = true;
  sc.p1_guess_V = c.vin_V.nominal;
  sc.p2_guess_A = c.iload_A.nominal;
  SwitchingController ref_ctrl(d, SwitchingController::configured_form(d));
  PaperC c_ctrl;
  expect_agreement(d, run(c_ctrl, d, sc), run(ref_ctrl, d, sc), "paper corner (400 V, 20 A)");
}

TEST(CodegenSil, PolynomialEstimatorS2) {
  const Design& d = design_from_config("polynomial.json");
  expect_golden_current(d);
  const Scenario sc = scenario_s2(d.config.circuit);
  SwitchingController ref_ctrl(d, SwitchingController::configured_form(d));
  PolynomialC c_ctrl;
  expect_agreement(d, run(c_ctrl, d, sc), run(ref_ctrl, d, sc), "polynomial S2");
}

// SIL on a plant written here, independent of the project's simulator (issue 9): the exact flow of
// each mode over one control period from Eigen's matrix exponential of [[A_σ, G p], [0, 0]] T,
// the controller sampled at its own f_ctrl, σ held over the period. The generated float C and
// the double C++ controller each close their own loop from the same start; noise-free, p at the
// nominal point held for 40 ms (8000 switching periods). Compared over the last half: switch
// counts within 0.1 %, mean vo within 0.05 % of each other and of vo*.
namespace {

template <class Controller>
std::pair<long, double> closed_loop_on_own_plant(Controller& ctrl, const Design& d, double t_end_s) {
  const Circuit& c = d.config.circuit;
  const double T = 1.0 / d.config.firmware.f_ctrl_Hz;
  const Eigen::Vector2d p(c.vin_V.nominal, c.iload_A.nominal);
  Eigen::Matrix3d M[2];
  for (int s = 0; s < 2; ++s) {
    const double off = s ? 0.0 : 1.0;  // DESIGN.md §1 written out
    M[s] << 0.0, -off / c.L_H, p(0) / c.L_H,
        off / c.C_F, -1.0 / (c.Ro_ohm.nominal * c.C_F), -p(1) / c.C_F,
        0.0, 0.0, 0.0;
    M[s] = (M[s] * T).exp().eval();
  }
  Eigen::Vector3d z(c.vo_ref_V * (c.vo_ref_V / c.Ro_ohm.nominal + p(1)) / p(0), c.vo_ref_V, 1.0);
  ctrl.init(p(0), p(1));
  const long n = std::lround(t_end_s / T), half = n / 2;
  long switches = 0;
  int sigma = 0;
  double vo_sum = 0.0;
  for (long k = 0; k < n; ++k) {
    const int next = ctrl.step(z(0), z(1));
    if (k >= half) {
      switches += next != sigma;
      vo_sum += z(1);
    }
    sigma = next;
    z = M[sigma] * z;
  }
  return {switches, vo_sum / static_cast<double>(n - half)};
}

}  // namespace

TEST(CodegenSil, FloatCOnAnIndependentExactPlantAtItsOwnRate) {
  const Design& d = design_from_config("paper.json");
  PaperC c_ctrl;
  SwitchingController ref_ctrl(d, SwitchingController::configured_form(d));
  const auto [c_switches, c_vo] = closed_loop_on_own_plant(c_ctrl, d, 0.04);
  const auto [r_switches, r_vo] = closed_loop_on_own_plant(ref_ctrl, d, 0.04);
  const double vo_ref = d.config.circuit.vo_ref_V;
  std::printf("[ sil      ] own plant at f_ctrl = %.6g Hz: switches C %ld ref %ld, mean vo C %.6f ref %.6f V\n",
              d.config.firmware.f_ctrl_Hz, c_switches, r_switches, c_vo, r_vo);
  EXPECT_GT(r_switches, 1000);
  EXPECT_LE(std::fabs(static_cast<double>(c_switches - r_switches)), 1e-3 * static_cast<double>(r_switches));
  EXPECT_LE(std::fabs(c_vo - r_vo), 5e-4 * vo_ref);
  EXPECT_LE(std::fabs(c_vo - vo_ref), 5e-4 * vo_ref);
  EXPECT_LE(std::fabs(r_vo - vo_ref), 5e-4 * vo_ref);
}
