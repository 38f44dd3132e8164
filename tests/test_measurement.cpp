// The measurement and actuation chain (issue 10 §2, docs/plant.md "Measurement chain"): config
// rules, the ADC quantizers as the controller sees them, and the switching frequency under a
// decision delay against the first-order prediction.
//
// First-order prediction (DESIGN.md §4 picture): s rises at r1 in σ = 1 and falls at r0 in σ = 0,
// σ* = r0 / (r0 + r1) in steady state. A switch decided at a band edge takes effect τ_d later, so s
// overshoots by r1 τ_d above +h and by r0 τ_d below -h: each phase travels 2h + (r0 + r1) τ_d and
//   1/fs = (2h + (r0 + r1) τ_d) (1/r0 + 1/r1) = 1/fs0 + τ_d / (σ* (1 - σ*)),
// fs0 the frequency without the delay (measured here, so the formula's own error cancels).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "boostdesign/config.hpp"
#include "boostdesign/simulate.hpp"
#include "codegen/support.hpp"
#include "controller.hpp"
#include "sim_loop.hpp"

using namespace boostdesign;
using namespace boostdesign::testing;
using json = nlohmann::json;

namespace {

json paper_json() { return json::parse(slurp(source_path("configs/paper.json"))); }

// The paper's design with the formula's h (no calibration run: the prediction uses its picture),
// a 12-bit chain and the given sampled decision delay.
json paper_measured(double delay_s) {
  json j = paper_json();
  j["hysteresis"] = {{"calibration", "formula"}};
  j["measurement"] = {{"iL", {{"bits", 12}, {"full_scale", 128}}},
                      {"vo", {{"bits", 12}, {"full_scale", 512}}},
                      {"delay", delay_s}};
  return j;
}

// A constant operating point started at its equilibrium, estimator at the true p.
Scenario steady(const Circuit& c, double t_end_s) {
  Scenario sc;
  sc.name = "steady";
  sc.t_end_s = t_end_s;
  sc.vin.points = {{0.0, c.vin_V.nominal, false}};
  sc.iload.points = {{0.0, c.iload_A.nominal, false}};
  const Vector2 xs = equilibrium(c, Vector2(c.vin_V.nominal, c.iload_A.nominal));
  sc.has_initial_state = true;
  sc.iL0_A = xs(0);
  sc.vo0_V = xs(1);
  sc.has_estimator_guess = true;
  sc.p1_guess_V = c.vin_V.nominal;
  sc.p2_guess_A = c.iload_A.nominal;
  return sc;
}

// The reference controller, recording the measurements it is given.
class Recording {
 public:
  explicit Recording(const Design& d) : inner_(d, SwitchingController::configured_form(d)) {
    iL_.reserve(1 << 20);
    vo_.reserve(1 << 20);
  }
  void init(double vin0, double iload0) { inner_.init(vin0, iload0); }
  int step(double iL, double vo) {
    iL_.push_back(iL);
    vo_.push_back(vo);
    return inner_.step(iL, vo);
  }
  Vector2 estimate() const { return inner_.estimate(); }
  double surface() const { return inner_.surface(); }
  double width() const { return inner_.width(); }
  const std::vector<double>& iL() const { return iL_; }
  const std::vector<double>& vo() const { return vo_; }

 private:
  SwitchingController inner_;
  std::vector<double> iL_, vo_;
};

double steady_fs(const Design& d, const Scenario& sc, bool event_located) {
  SimOptions opt;
  opt.noise = false;
  opt.event_located = event_located;
  opt.steady_fraction = 0.6;
  const SimResult r = simulate(d, sc, opt);
  EXPECT_EQ(r.status, SimStatus::Completed) << r.message;
  return r.segments.empty() ? 0.0 : r.segments.back().fs_avg;
}

std::string config_error(const json& j) {
  try {
    parse_config(j);
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(accepted)";
}

}  // namespace

TEST(Measurement, AbsentSectionResolvesAsBefore) {
  const Config c = parse_config(paper_json());
  EXPECT_FALSE(c.measurement.given);
  EXPECT_FALSE(resolved_config(c).contains("measurement"));
  const RunSetup st = make_run_setup(design_from_config("paper.json"), steady(c.circuit, 1e-4), SimOptions{});
  EXPECT_FALSE(st.loop.meas.iL.on);
  EXPECT_FALSE(st.loop.meas.vo.on);
  EXPECT_EQ(st.loop.meas.delay_steps, 0);
  EXPECT_EQ(st.loop.meas.sample_offset, 0);
  EXPECT_FALSE(st.loop.meas.noise_per_channel);
}

TEST(Measurement, DefaultsAndRoundTrip) {
  json j = paper_json();
  j["measurement"] = {{"iL", {{"bits", 12}, {"full_scale", "128 A"}}}};
  const Config c = parse_config(j);
  ASSERT_TRUE(c.measurement.given);
  EXPECT_EQ(c.measurement.iL.bits, 12);
  EXPECT_EQ(c.measurement.vo.bits, 0);  // not given: an ideal vo channel
  EXPECT_EQ(c.measurement.sample_phase, 0.0);
  EXPECT_DOUBLE_EQ(c.measurement.delay_s, c.simulation.controller_period_s);  // one control period
  const json r = resolved_config(c);
  const Config back = parse_config(r);
  EXPECT_EQ(resolved_config(back).dump(), r.dump());
  // Density noise replaces the paper's power, and the pair resolves and reads back.
  j["measurement"]["noise_density_iL"] = 1e-4;
  j["measurement"]["noise_density_vo"] = 2e-4;
  j["measurement"]["bandwidth"] = "5 MHz";
  const Config dn = parse_config(j);
  EXPECT_EQ(dn.simulation.noise.power, 0.0);
  EXPECT_EQ(resolved_config(parse_config(resolved_config(dn))).dump(), resolved_config(dn).dump());
  // σ per sample = density · sqrt(bandwidth), unit deviates without the high-pass.
  Design d = design_from_config("paper.json");
  d.config = dn;
  const RunSetup st = make_run_setup(d, steady(dn.circuit, 1e-4), SimOptions{});
  EXPECT_TRUE(st.noise_on);
  EXPECT_TRUE(st.loop.meas.noise_per_channel);
  EXPECT_DOUBLE_EQ(st.loop.meas.noise_iL, 1e-4 * std::sqrt(5e6));
  EXPECT_DOUBLE_EQ(st.loop.meas.noise_vo, 2e-4 * std::sqrt(5e6));
  EXPECT_DOUBLE_EQ(st.noise_power, st.loop.Ts_s);
  EXPECT_EQ(st.noise_highpass_Hz, 0.0);
}

TEST(Measurement, EveryRuleNamesKeyValueAndRule) {
  auto with = [](const json& m) {
    json j = paper_json();
    j["measurement"] = m;
    return config_error(j);
  };
  const json adc_ok = {{"bits", 12}, {"full_scale", 128}};
  EXPECT_EQ(with({{"iL", {{"bits", 3}, {"full_scale", 128}}}}), "measurement.iL.bits = 3: must be from 4 to 24");
  EXPECT_EQ(with({{"vo", {{"bits", 25}, {"full_scale", 512}}}}), "measurement.vo.bits = 25: must be from 4 to 24");
  EXPECT_EQ(with({{"iL", {{"bits", 12.5}, {"full_scale", 128}}}}),
            "measurement.iL.bits = 12.5: must be an integer (no fractional part)");
  // The paper's largest iL* is at vin = 300 V, iLoad = 20 A: 450 (45 + 20) / 300 = 97.5 A.
  EXPECT_EQ(with({{"iL", {{"bits", 12}, {"full_scale", 100}}}}),
            "measurement.iL.full_scale = 100 A: must be \u2265 102.375 A: the largest steady-state iL* over the box "
            "(vin, iload, Ro corners) = 97.5 A plus 5 % headroom (docs/plant.md \"Measurement chain\")");
  EXPECT_EQ(with({{"vo", {{"bits", 12}, {"full_scale", 450}}}}),
            "measurement.vo.full_scale = 450 V: must be \u2265 472.5 V: circuit.vo_ref = 450 V plus 5 % headroom "
            "(docs/plant.md \"Measurement chain\")");
  EXPECT_EQ(with({{"iL", {{"bits", 12}}}}), "measurement.iL.full_scale: required field is missing (a number in A)");
  EXPECT_EQ(with({{"iL", adc_ok}, {"delay", -1e-7}}), "measurement.delay = -1e-07 s: must be \u2265 0");
  EXPECT_EQ(with({{"comparator_delay", -1e-9}}), "measurement.comparator_delay = -1e-09 s: must be \u2265 0");
  EXPECT_EQ(with({{"delay", 1e-6}}), "measurement.delay = 1e-06 s: must be \u2264 8 control periods = 4e-07 s");
  EXPECT_EQ(with({{"sample_phase", 1}}), "measurement.sample_phase = 1: must be \u2265 0 and < 1");
  EXPECT_EQ(with({{"sample_phase", -0.1}}), "measurement.sample_phase = -0.1: must be \u2265 0 and < 1");
  EXPECT_EQ(with({{"noise_density_iL", 1e-4}}),
            "measurement.bandwidth: required field is missing (a number in Hz)");
  EXPECT_EQ(with({{"adc", 1}}).rfind("measurement.adc = 1: unknown key; allowed here: iL, vo, sample_phase", 0), 0u)
      << with({{"adc", 1}});
  json both = paper_json();
  both["simulation"] = {{"noise", {{"power", 1e-10}}}};
  both["measurement"] = {{"noise_density_vo", 1e-4}, {"bandwidth", 1e6}};
  EXPECT_EQ(config_error(both),
            "simulation.noise.power = 1e-10: measurement.noise_density_iL / noise_density_vo also give the measurement "
            "noise: use one of the two forms (set simulation.noise.power = 0 or drop the densities)");
}

// The controller's inputs are whole ADC codes: iL on [-128, 128) A, vo on [0, 512) V, 12 bits.
TEST(Measurement, ControllerSeesWholeAdcCodes) {
  Design d = design_from_json(paper_measured(0.0).dump());
  const Scenario sc = steady(d.config.circuit, 1e-3);
  Recording rec(d);
  SimOptions opt;  // noise on: the codes must hold for noisy samples too
  const SimResult r = simulate_with(rec, d, sc, opt, nullptr);
  ASSERT_EQ(r.status, SimStatus::Completed) << r.message;
  const double lsb_iL = 256.0 / 4096.0, lsb_vo = 512.0 / 4096.0;
  ASSERT_GT(rec.iL().size(), 10000u);
  double worst_iL = 0, worst_vo = 0;
  std::vector<double> codes_iL;
  for (size_t i = 0; i < rec.iL().size(); ++i) {
    const double ci = rec.iL()[i] / lsb_iL, cv = rec.vo()[i] / lsb_vo;
    worst_iL = std::max(worst_iL, std::fabs(ci - std::round(ci)));
    worst_vo = std::max(worst_vo, std::fabs(cv - std::round(cv)));
    EXPECT_GE(ci, -2048.0);
    EXPECT_LE(ci, 2047.0);
    EXPECT_GE(cv, 0.0);
    EXPECT_LE(cv, 4095.0);
    if (i < 2000) codes_iL.push_back(std::round(ci));
  }
  std::sort(codes_iL.begin(), codes_iL.end());
  const long distinct = std::unique(codes_iL.begin(), codes_iL.end()) - codes_iL.begin();
  std::printf("[ adc      ] %zu samples: max distance from a code iL %.3g LSB, vo %.3g LSB; %ld distinct iL codes "
              "in the first 2000\n",
              rec.iL().size(), worst_iL, worst_vo, distinct);
  EXPECT_EQ(worst_iL, 0.0);  // LSBs are powers of two here: the codes are exact in double
  EXPECT_EQ(worst_vo, 0.0);
  EXPECT_GE(distinct, 5);  // the 0.4 A ripple spans ~6 codes: a live ADC, not a clamped one
}

// Event-located switching with a comparator/driver delay of 130 ns (2.6 steps: the sub-step part
// is located, not rounded) and 250 ns: the measured fs against the first-order prediction.
TEST(Measurement, ComparatorDelayShiftsFsAsPredicted) {
  Design d = design_from_json(paper_measured(0.0).dump());
  d.config.measurement.iL = {};
  d.config.measurement.vo = {};
  const Circuit& c = d.config.circuit;
  const Scenario sc = steady(c, 10e-3);
  const double sig = sigma_star(c, Vector2(c.vin_V.nominal, c.iload_A.nominal), c.Ro_ohm.nominal);
  const double fs0 = steady_fs(d, sc, true);
  for (double td : {130e-9, 250e-9}) {
    d.config.measurement.comparator_delay_s = td;
    const double fs = steady_fs(d, sc, true);
    const double predicted = 1.0 / (1.0 / fs0 + td / (sig * (1.0 - sig)));
    std::printf("[ delay    ] event-located, comparator delay %.3g s: fs0 %.6g Hz, fs %.6g Hz, predicted %.6g Hz "
                "(error %.3g %%)\n",
                td, fs0, fs, predicted, 100.0 * (fs / predicted - 1.0));
    EXPECT_NEAR(fs / predicted, 1.0, 0.02) << td;
    EXPECT_LT(fs, 0.95 * fs0);  // the shift itself is well above the tolerance
  }
}

// The sampled loop with decision delays of 2 and 4 control periods (Tc = Ts = 50 ns): fs0 with
// the chain at zero delay.
TEST(Measurement, SampledDecisionDelayShiftsFsAsPredicted) {
  Design d = design_from_json(paper_measured(0.0).dump());
  const Circuit& c = d.config.circuit;
  const Scenario sc = steady(c, 10e-3);
  const double sig = sigma_star(c, Vector2(c.vin_V.nominal, c.iload_A.nominal), c.Ro_ohm.nominal);
  const double fs0 = steady_fs(d, sc, false);
  const double Tc = d.config.simulation.controller_period_s;
  for (int periods : {2, 4}) {
    d.config.measurement.delay_s = periods * Tc;
    const double fs = steady_fs(d, sc, false);
    const double td = periods * Tc;
    const double predicted = 1.0 / (1.0 / fs0 + td / (sig * (1.0 - sig)));
    std::printf("[ delay    ] sampled, decision delay %d periods (%.3g s): fs0 %.6g Hz, fs %.6g Hz, predicted %.6g Hz "
                "(error %.3g %%)\n",
                periods, td, fs0, fs, predicted, 100.0 * (fs / predicted - 1.0));
    EXPECT_NEAR(fs / predicted, 1.0, 0.02) << periods;
  }
}

namespace {

// A constant operating point p started at its equilibrium, the estimator's guess at p̂0.
Scenario steady_at(const Circuit& c, const Vector2& p, const Vector2& p_hat0, double t_end_s) {
  Scenario sc = steady(c, t_end_s);
  sc.vin.points = {{0.0, p(0), false}};
  sc.iload.points = {{0.0, p(1), false}};
  const Vector2 xs = equilibrium(c, p);
  sc.iL0_A = xs(0);
  sc.vo0_V = xs(1);
  sc.p1_guess_V = p_hat0(0);
  sc.p2_guess_A = p_hat0(1);
  return sc;
}

SegmentMetrics steady_metrics(const SimResult& r) {
  EXPECT_EQ(r.status, SimStatus::Completed) << r.message;
  return r.segments.empty() ? SegmentMetrics{} : r.segments.back();
}

}  // namespace

// The calibration runs its loop through the chain (docs/calibration.md §2). Two designs, each
// measured by the simulator at the corners and the centre of the box, started at the equilibrium
// with p̂ = p, the controller sampled as calibrated:
//  - paper_adc12 as shipped (12-bit ADCs, the default one-period delay, the paper's noise; noisy
//    runs): fs within 2 % of the target, mean vo within 0.1 % (validation's noisy vo tolerance);
//  - the paper with a two-period delay only, noise-free: fs within 1 %, mean vo within 0.05 %.
// Without the chain in the calibration a delay τ_d alone moves fs by about −τ_d fs / (σ*(1 − σ*)):
// −5.6 % at 400 V (σ* = 1/9) for one period, −11 % for two, which either bound catches.
TEST(Measurement, CalibrationRunsThroughTheChain) {
  struct Case {
    json config;
    bool noise;
    double fs_tol, vo_tol;
  };
  json delayed = paper_json();
  delayed["name"] = "paper_delay2";
  delayed["simulation"] = {{"noise", {{"power", 0.0}}}};
  delayed["measurement"] = {{"delay", 2 * 50e-9}};
  const Case cases[] = {{json::parse(slurp(source_path("tests/codegen/configs/paper_adc12.json"))), true, 0.02, 1e-3},
                        {delayed, false, 0.01, 5e-4}};
  for (const Case& k : cases) {
    const Design& d = design_from_json(k.config.dump());
    ASSERT_EQ(d.calibration.status, CalibrationStatus::Ok) << d.calibration.message;
    EXPECT_EQ(d.calibration.method, SteadyStateMethod::Simulation);
    const Circuit& c = d.config.circuit;
    SimOptions opt;
    opt.noise = k.noise;
    opt.event_located = false;
    opt.steady_fraction = 0.6;
    double worst_fs = 0.0, worst_vo = 0.0;
    for (const Vector2& p : {Vector2(300, 0), Vector2(400, 0), Vector2(300, 20), Vector2(400, 20), Vector2(350, 10)}) {
      const SegmentMetrics m = steady_metrics(simulate(d, steady_at(c, p, p, 10e-3), opt));
      const double fs_dev = m.fs_avg / d.fs_target_Hz - 1.0, vo_dev = m.vo_mean / c.vo_ref_V - 1.0;
      std::printf("[ cal-chain] %s, vin %g V, iload %g A: fs %.6g Hz (%+.3g %%), mean vo %.6g V (%+.3g %%)\n",
                  d.config.name.c_str(), p(0), p(1), m.fs_avg, 100.0 * fs_dev, m.vo_mean, 100.0 * vo_dev);
      EXPECT_NEAR(fs_dev, 0.0, k.fs_tol) << d.config.name << " " << p.transpose();
      EXPECT_NEAR(vo_dev, 0.0, k.vo_tol) << d.config.name << " " << p.transpose();
      worst_fs = std::max(worst_fs, std::fabs(fs_dev));
      worst_vo = std::max(worst_vo, std::fabs(vo_dev));
    }
    std::printf("[ cal-chain] %s: worst |fs/fs* - 1| %.3g %%, worst |vo/vo* - 1| %.3g %%\n", d.config.name.c_str(),
                100.0 * worst_fs, 100.0 * worst_vo);
  }
}

// ESR with a decision delay (docs/plant.md "Measurement chain"): the controller reconstructs vC
// and the estimator's z from the σ the plant holds at the sample, the command decided one period
// before the latest. asbuilt_12to24 (ESR 20 mΩ, diode) with a one-period delay, no ADC, no noise,
// the estimator started 1 V and 0.5 A off: p̂ settles to p within 1e-6 relative and mean vo is
// within validation's noise-free tolerance. The same plant and chain with a controller that takes
// its latest decision for the plant's σ (the logic before the delay was tracked: its design copy
// has delay 0) leaves p̂2 biased by more than 5 mA and mean vo outside that tolerance.
TEST(Measurement, EsrReconstructionUsesTheDelayedSigma) {
  json j = json::parse(slurp(source_path("configs/asbuilt_12to24.json")));
  j["measurement"] = json::object();  // the default delay: one control period
  const Design& d = design_from_json(j.dump());
  ASSERT_EQ(decision_delay_periods(d.config), 1);
  ASSERT_GT(d.config.circuit.parasitics.r_C_ohm, 0.0);
  Design undelayed = d;  // the controller built from it assumes σ reaches the plant at once
  undelayed.config.measurement.delay_s = 0.0;
  ASSERT_EQ(decision_delay_periods(undelayed.config), 0);
  const Circuit& c = d.config.circuit;
  const Vector2 p(c.vin_V.nominal, c.iload_A.nominal);
  const Scenario sc = steady_at(c, p, p + Vector2(-1.0, 0.5), 20e-3);
  SimOptions opt;
  opt.noise = false;
  opt.event_located = false;
  opt.steady_fraction = 0.5;
  auto run = [&](const Design& controller_design) {
    SwitchingController ctrl(controller_design, SwitchingController::configured_form(controller_design));
    return steady_metrics(simulate_with(ctrl, d, sc, opt, nullptr));
  };
  const SegmentMetrics tracked = run(d), latest = run(undelayed);
  std::printf("[ esr-delay] applied sigma: p1_hat - vin %.3g V, p2_hat - iload %.3g A, vo - vo* %.3g V, fs %.6g Hz\n",
              tracked.p1_hat_error, tracked.p2_hat_error, tracked.vo_error, tracked.fs_avg);
  std::printf("[ esr-delay] latest decision: p1_hat - vin %.3g V, p2_hat - iload %.3g A, vo - vo* %.3g V, fs %.6g Hz\n",
              latest.p1_hat_error, latest.p2_hat_error, latest.vo_error, latest.fs_avg);
  EXPECT_LE(std::fabs(tracked.p1_hat_error), 1e-6 * p(0));
  EXPECT_LE(std::fabs(tracked.p2_hat_error), 1e-6 * p(0) / c.Ro_ohm.nominal);
  EXPECT_GT(std::fabs(latest.p2_hat_error), 5e-3);  // A: 2.5 × 10⁻³ of the iLoad range of 2 A
  // Validation's noise-free vo tolerance (0.05 %): met with the applied σ, missed with the latest.
  EXPECT_LE(std::fabs(tracked.vo_error), defaults::kValidationVoTolRel * c.vo_ref_V);
  EXPECT_GT(std::fabs(latest.vo_error), defaults::kValidationVoTolRel * c.vo_ref_V);
}
