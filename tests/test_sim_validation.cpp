// validate_design (validation.hpp): passes on the paper's design without noise, reports the
// effect of comparator noise on fs, fails a design whose h is wrong, and fails too short a run.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <string>

#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"
#include "boostdesign/hysteresis.hpp"
#include "boostdesign/validation.hpp"

#include "paper_design.hpp"

namespace bd = boostdesign;

namespace {
const bd::Design& paper() { return bd::testing::paper_design(); }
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
  EXPECT_NE(v.reason.find("settled"), std::string::npos) << v.reason;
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
  EXPECT_TRUE(v.pass) << GetParam() << ": " << v.reason;
  EXPECT_EQ(v.checks.size(), 50u);
}
INSTANTIATE_TEST_SUITE_P(Configs, ShippedConfigValidation,
                         ::testing::Values("paper.json", "lv_12to24.json", "ev_400to800.json", "ro_range.json",
                                           "polynomial.json"));
