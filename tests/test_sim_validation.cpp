// validate_design (validation.hpp): passes on the paper's design without noise, reports the
// effect of comparator noise on fs, fails a design whose h is wrong, and fails too short a run.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <string>
#include <vector>

#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"
#include "boostdesign/scenario.hpp"
#include "boostdesign/simulate.hpp"
#include "boostdesign/validation.hpp"
#include "hysteresis.hpp"
#include "io.hpp"
#include "sliding.hpp"

#include "paper_design.hpp"

namespace bd = boostdesign;

namespace {
const bd::Design& paper() { return bd::testing::paper_design(); }

// A shipped config synthesized with firmware.f_ctrl = 50 fs.
bd::DesignResult synthesize_at_fifty_fs(const std::string& file) {
  nlohmann::json j = nlohmann::json::parse(bd::read_file(std::string(BOOSTDESIGN_SOURCE_DIR) + "/configs/" + file));
  j["firmware"] = {{"f_ctrl", 50.0 * bd::parse_config(j).controller.fs_Hz}};
  return bd::synthesize(bd::parse_config(j));
}
}  // namespace

// The noise-free design (hysteresis calibrated for the noise-free sampled loop at 100 samples a
// period) meets the noise-free criteria everywhere: |vo - vo*| ≤ 0.05 % and fs within 2 %.
TEST(SimValidation, NoiseFreeDesignMeetsTheTightCriteria) {
  const bd::Design& d = bd::testing::paper_design_noise_free();
  const bd::ValidationResult v = bd::validate_design(d);
  std::cout << "[figure] validation (no noise): " << v.reason << ", " << v.steps << " steps, S2 scale "
            << v.s2_time_scale << ", corner runs " << v.corner_t_end_s << " s\n";
  EXPECT_FALSE(v.noisy);
  EXPECT_TRUE(v.pass) << v.reason;
  EXPECT_EQ(v.runs.size(), 5u);       // S2 + 4 corners
  EXPECT_EQ(v.checks.size(), 50u);    // (6 + 4 segments) × 5 checks
  // Horizons follow the sliding poles (slowest 2 % settling ≈ 4 ms): S2 at 0.25 × 0.4 s.
  EXPECT_LT(v.s2_time_scale, 0.5);
  double worst_vo = 0.0, worst_fs = 0.0;
  for (const bd::ValidationCheck& c : v.checks) {
    if (c.quantity == "vo_error") worst_vo = std::max(worst_vo, std::fabs(c.value) / d.config.circuit.vo_ref_V);
    if (c.quantity == "fs_error") worst_fs = std::max(worst_fs, std::fabs(c.value) / d.fs_target_Hz);
  }
  std::cout << "[figure] noise-free worst |vo/vo* - 1| " << 100 * worst_vo << " %, |fs/fs* - 1| " << 100 * worst_fs
            << " %\n";
  EXPECT_LE(worst_vo, bd::defaults::kValidationVoTolRel);
  EXPECT_LE(worst_fs, bd::defaults::kValidationFsTolRel);
  const nlohmann::json j = bd::validation_json(v);
  EXPECT_EQ(j.at("pass"), true);
  EXPECT_EQ(j.at("noise"), false);
  EXPECT_EQ(j.at("checks").size(), 50u);
  EXPECT_DOUBLE_EQ(j.at("criteria").at("fs_tol_rel").get<double>(), bd::defaults::kValidationFsTolRel);
}

// With the paper's measurement noise (DESIGN.md §6, seen by controller and estimator) the design,
// calibrated for that noise, holds fs within 5 % of 200 kHz in every segment, judged on the noisy
// runs themselves (with the formula's h the noise raised fs by up to +21 % at vin = 400 V).
TEST(SimValidation, PaperWithItsNoiseHoldsFsWithinFivePercent) {
  const bd::ValidationResult v = bd::validate_design(paper());
  EXPECT_TRUE(v.noisy);
  double worst_fs = 0.0, worst_vo = 0.0;
  for (const bd::ValidationCheck& c : v.checks) {
    EXPECT_TRUE(c.pass) << c.run << " " << c.segment << " " << c.quantity << " = " << c.value;
    if (c.quantity == "fs_error") worst_fs = std::max(worst_fs, std::fabs(c.value) / paper().fs_target_Hz);
    if (c.quantity == "vo_error") worst_vo = std::max(worst_vo, std::fabs(c.value) / paper().config.circuit.vo_ref_V);
  }
  std::cout << "[figure] validation with noise: " << v.reason << "; worst |fs/fs* - 1| " << 100 * worst_fs
            << " %, |vo/vo* - 1| " << 100 * worst_vo << " %\n";
  EXPECT_LE(worst_fs, 0.05);
  EXPECT_TRUE(v.pass) << v.reason;
  EXPECT_EQ(bd::validation_json(v).at("criteria").at("fs_tol_rel").get<double>(), bd::defaults::kValidationFsTolRelNoisy);
}

// Halving h roughly doubles fs (eq. switchingFrequency): every fs check must fail, and the reason
// says so. The controller reads the realization's tables, so that is where h is halved.
TEST(SimValidation, DesignWithWrongHysteresisFailsOnFs) {
  bd::Design d = bd::testing::paper_design_noise_free();
  d.realization.h_nominal *= 0.5;
  for (double& h : d.realization.schedule.h) h *= 0.5;
  const bd::ValidationResult v = bd::validate_design(d);
  EXPECT_FALSE(v.pass);
  EXPECT_NE(v.reason.find("fs_error"), std::string::npos) << v.reason;
  for (const bd::ValidationCheck& c : v.checks)
    if (c.quantity == "fs_error") {
      EXPECT_NEAR(c.value / d.fs_target_Hz, 1.0, 0.2) << c.run;
    }
}

TEST(SimValidation, TooShortAHorizonFailsAsNotSettled) {
  bd::ValidationOptions o;
  o.noise = false;
  o.time_scale = 0.05;
  const bd::ValidationResult v = bd::validate_design(bd::testing::paper_design_noise_free(), o);
  EXPECT_FALSE(v.pass);
  long unsettled = 0;
  for (const bd::ValidationCheck& c : v.checks) unsettled += c.quantity == "settled" && !c.pass;
  EXPECT_GT(unsettled, 0) << v.reason;
}

// Every design config shipped in configs/ passes the validation that `synth` runs by default
// (with the config's noise, judged by the noisy criteria), so the examples are designs a user
// can start from.
class ShippedConfigValidation : public ::testing::TestWithParam<const char*> {};

TEST_P(ShippedConfigValidation, PassesTheDefaultValidation) {
  const bd::Config cfg = bd::load_config(std::string(BOOSTDESIGN_SOURCE_DIR) + "/configs/" + GetParam());
  const bd::DesignResult r = bd::synthesize(cfg);
  ASSERT_EQ(r.status, bd::DesignStatus::Done) << r.message;
  const bd::ValidationResult v = bd::validate_design(r.design);
  // An Ro range adds the 4 corners at Ro.min and at Ro.max (8 runs × 5 checks); parasitic ranges add
  // them on the least and the most lossy plant (8 runs × 7 checks with both ratings).
  const bool ro_range = cfg.circuit.Ro_ohm.min < cfg.circuit.Ro_ohm.max;
  const bool parasitic_ranges = bd::parasitics_spread(cfg.circuit);
  EXPECT_EQ(v.checks.size(), ro_range ? 90u : parasitic_ranges ? 126u : cfg.circuit.ratings.iL_max_A > 0.0 ? 70u : 50u);
  if (parasitic_ranges) {
    size_t low = 0, high = 0;
    for (const bd::ValidationRunSummary& run : v.runs) {
      low += run.name.find(" parasitics (min) r_L=0.04 \u03a9 r_C=0.01 \u03a9") != std::string::npos;
      high += run.name.find(" parasitics (max) r_L=0.06 \u03a9 r_C=0.03 \u03a9") != std::string::npos;
    }
    EXPECT_EQ(low, 4u);
    EXPECT_EQ(high, 4u);
  }
  for (const bd::ValidationCheck& c : v.checks)
    EXPECT_TRUE(c.pass) << GetParam() << ": " << c.run << " segment " << c.segment << " " << c.quantity << " = "
                        << c.value;
  EXPECT_TRUE(v.pass) << GetParam() << ": " << v.reason;
}
INSTANTIATE_TEST_SUITE_P(Configs, ShippedConfigValidation,
                         ::testing::Values("paper.json", "lv_12to24.json", "ev_400to800.json", "ro_range.json",
                                           "polynomial.json", "usb_3v3to5.json", "auto_12to24.json",
                                           "telecom_24to48.json", "led_5to12.json", "ev_500to800.json",
                                           "asbuilt_12to24.json", "asbuilt_light_12to24.json",
                                           "asbuilt_range_12to24.json", "deadtime_12to24.json", "paper_exact.json"));

// Start-up (issue 9): every shipped design starts switching from the power-up state (iL = 0,
// vo = vin) at every corner of its box, noise-free, and reaches vo* within the noise-free
// criterion; designs whose mode-0 rest point lies inside the band at some node (reported as
// rest_points_in_band) rely on the start-up/stall rule for it.
class ShippedConfigStartUp : public ::testing::TestWithParam<const char*> {};

TEST_P(ShippedConfigStartUp, StartsSwitchingFromPowerUpAtEveryCorner) {
  bd::Config cfg = bd::load_config(std::string(BOOSTDESIGN_SOURCE_DIR) + "/configs/" + GetParam());
  const bd::DesignResult r = bd::synthesize(cfg);
  ASSERT_EQ(r.status, bd::DesignStatus::Done) << r.message;
  const bd::Design& d = r.design;
  const bd::Circuit& c = d.config.circuit;
  const double settle = std::max(4.0 / 150.0, 12.0 / std::fabs(d.sliding.front().pole_per_s));
  for (const bd::Vector2& p : bd::report_points(c)) {
    bd::Scenario sc;
    sc.name = "power_up";
    sc.t_end_s = settle;
    sc.estimator = true;
    sc.vin.points = {{0.0, p(0), false}};
    sc.iload.points = {{0.0, p(1), false}};
    sc.has_estimator_guess = true;  // the estimator starts at the nominal p, the plant at rest
    sc.p1_guess_V = c.vin_V.nominal;
    sc.p2_guess_A = c.iload_A.nominal;
    bd::SimOptions o;
    o.noise = false;
    const bd::SimResult s = bd::simulate(d, sc, o);
    ASSERT_EQ(s.status, bd::SimStatus::Completed) << GetParam() << ": " << s.message;
    ASSERT_EQ(s.segments.size(), 1u);
    EXPECT_GT(s.switch_count, 100) << GetParam() << " at " << p.transpose();
    // Reached vo* (0.5 %; the steady-state precision is the validation's to judge).
    EXPECT_LE(std::fabs(s.segments[0].vo_error), 5e-3 * c.vo_ref_V)
        << GetParam() << " at " << p.transpose() << ": vo " << s.segments[0].vo_mean;
  }
  std::cout << "[figure] " << GetParam() << ": " << d.rest_points_in_band.size()
            << " schedule nodes with the mode-0 rest point inside the band\n";
}
INSTANTIATE_TEST_SUITE_P(Configs, ShippedConfigStartUp,
                         ::testing::Values("paper.json", "lv_12to24.json", "ev_400to800.json", "ro_range.json",
                                           "polynomial.json", "usb_3v3to5.json", "auto_12to24.json",
                                           "telecom_24to48.json", "led_5to12.json", "ev_500to800.json",
                                           "asbuilt_light_12to24.json", "paper_exact.json"));

// Timing-error shaping of the sampled comparator (controller.hpp step 6): at 50 samples a period
// each decision is up to a sample late, and without shaping those errors random-walk through the
// sliding dynamics: a ±0.17 % wander of the 10-period averages of vo on usb_3v3to5 (std 2.5 mV,
// measured). With it, the std of those averages in steady state is 0.14 mV (2.8e-5 vo*), so
// the bound of 1e-4 vo* leaves 3.5× and fails without the shaping by 5×.
TEST(SimValidation, SampledComparatorWanderIsShapedAway) {
  const bd::DesignResult r = synthesize_at_fifty_fs("usb_3v3to5.json");
  ASSERT_EQ(r.status, bd::DesignStatus::Done) << r.message;
  const bd::Design& d = r.design;
  const double fs = d.fs_target_Hz;
  ASSERT_GT(d.realization.dither_rel, 0.0);  // the sampled comparator, shaped
  const bd::Circuit& c = d.config.circuit;
  const double settle = 12.0 / std::fabs(d.sliding.front().pole_per_s), window = 0.02;
  bd::Scenario sc;
  sc.name = "steady";
  sc.t_end_s = settle + window;
  sc.estimator = true;
  sc.vin.points = {{0.0, c.vin_V.nominal, false}};
  sc.iload.points = {{0.0, c.iload_A.nominal, false}};
  bd::SimOptions o;
  o.noise = false;
  o.decimation = 1;
  const double block = 10.0 / fs;
  std::vector<double> sums, counts;
  const bd::SimResult s = bd::simulate(d, sc, o, [&](const bd::Sample& x) {
    if (x.t_s < settle) return;
    const size_t b = static_cast<size_t>((x.t_s - settle) / block);
    if (b >= sums.size()) {
      sums.resize(b + 1, 0.0);
      counts.resize(b + 1, 0.0);
    }
    sums[b] += x.vo_V;
    counts[b] += 1.0;
  });
  ASSERT_EQ(s.status, bd::SimStatus::Completed) << s.message;
  ASSERT_GE(sums.size(), 900u);
  sums.pop_back();  // the last block may be partial
  double mean = 0.0;
  for (size_t b = 0; b < sums.size(); ++b) mean += sums[b] / counts[b];
  mean /= static_cast<double>(sums.size());
  double var = 0.0;
  for (size_t b = 0; b < sums.size(); ++b) var += std::pow(sums[b] / counts[b] - mean, 2);
  const double std_V = std::sqrt(var / static_cast<double>(sums.size() - 1));
  std::cout << "[figure] usb_3v3to5 at 50 fs: std of 10-period vo averages " << std_V * 1e3 << " mV ("
            << std_V / c.vo_ref_V << " vo*), mean error " << (mean / c.vo_ref_V - 1.0) * 100 << " %\n";
  EXPECT_LE(std_V, 1e-4 * c.vo_ref_V);
  EXPECT_LE(std::fabs(mean / c.vo_ref_V - 1.0), 5e-4);
}

// The converter examples of issue 9 also pass the default validation with the controller at a
// firmware rate of 50 fs (the estimator, comparator and calibration at that rate).
class ConverterAtFirmwareRate : public ::testing::TestWithParam<const char*> {};

TEST_P(ConverterAtFirmwareRate, PassesTheDefaultValidationAtFiftyTimesFs) {
  const bd::DesignResult r = synthesize_at_fifty_fs(GetParam());
  ASSERT_EQ(r.status, bd::DesignStatus::Done) << r.message;
  const double fs = r.design.fs_target_Hz;
  EXPECT_NEAR(r.design.realization.period_s, 1.0 / (50.0 * fs), 1e-18);
  const bd::ValidationResult v = bd::validate_design(r.design);
  EXPECT_NEAR(v.control_period_s, 1.0 / (50.0 * fs), 1e-18);
  EXPECT_TRUE(v.pass) << GetParam() << ": " << v.reason;
}
INSTANTIATE_TEST_SUITE_P(Converters, ConverterAtFirmwareRate,
                         ::testing::Values("usb_3v3to5.json", "auto_12to24.json", "telecom_24to48.json", "led_5to12.json",
                                           "ev_500to800.json"));
