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

TEST(SimValidation, PaperDesignPassesEveryCheckWithoutNoise) {
  bd::ValidationOptions o;
  o.noise = false;
  const bd::ValidationResult v = bd::validate_design(paper(), o);
  std::cout << "[figure] validation (no noise): " << v.reason << ", " << v.steps << " steps, S2 scale "
            << v.s2_time_scale << ", corner runs " << v.corner_t_end_s << " s\n";
  EXPECT_TRUE(v.pass) << v.reason;
  EXPECT_EQ(v.runs.size(), 5u);       // S2 + 4 corners
  EXPECT_EQ(v.checks.size(), 50u);    // (6 + 4 segments) × 5 checks
  // Horizons follow the sliding poles (slowest 2 % settling ≈ 4 ms): S2 at 0.25 × 0.4 s.
  EXPECT_LT(v.s2_time_scale, 0.5);
  const nlohmann::json j = bd::validation_json(v);
  EXPECT_EQ(j.at("pass"), true);
  EXPECT_EQ(j.at("checks").size(), 50u);
  EXPECT_DOUBLE_EQ(j.at("criteria").at("fs_tol_rel").get<double>(), paper().config.validation.fs_tol_rel);
}

// With the config's measurement noise (DESIGN.md §6, seen by controller and estimator), vo and p̂
// stay within tolerance everywhere; noise at the comparator makes it switch early, so fs rises
// above the formula, most at vin = vin.max (measured ≈ +12 % to +21 % there).
TEST(SimValidation, WithNoiseVoAndEstimatesPassAndFsRisesAtHighVin) {
  bd::ValidationOptions noisy_fs;
  noisy_fs.fs_without_noise = false;
  const bd::ValidationResult v = bd::validate_design(paper(), noisy_fs);
  double worst_fs = 0.0;
  for (const bd::ValidationCheck& c : v.checks) {
    if (c.quantity == "fs_error") {
      worst_fs = std::max(worst_fs, c.value / paper().fs_target_Hz);
      EXPECT_GT(c.value, -0.05 * paper().fs_target_Hz) << c.run << " " << c.segment;
    } else {
      EXPECT_TRUE(c.pass) << c.run << " " << c.segment << " " << c.quantity << " = " << c.value;
    }
  }
  std::cout << "[figure] validation with noise: " << v.reason << "; worst fs excess " << 100 * worst_fs << " %\n";
  EXPECT_GT(worst_fs, 0.0);
  EXPECT_EQ(v.pass, worst_fs <= paper().config.validation.fs_tol_rel);
}

// With fs judged on noise-free twins, the paper's design passes with the config's noise.
TEST(SimValidation, FsWithoutNoiseOptionJudgesFsOnNoiseFreeRuns) {
  bd::ValidationOptions o;
  o.fs_without_noise = true;
  const bd::ValidationResult v = bd::validate_design(paper(), o);
  std::cout << "[figure] validation with noise, fs noise-free: " << v.reason << ", " << v.steps << " steps\n";
  EXPECT_TRUE(v.pass) << v.reason;
  EXPECT_EQ(v.checks.size(), 50u);
}

// Halving h doubles fs (eq. switchingFrequency): every fs check must fail, and the reason says so.
TEST(SimValidation, DesignWithWrongHysteresisFailsOnFs) {
  bd::Design d = paper();
  d.config.simulation.event_located = true;  // fixed steps would add their own fs deficit
  d.h_nominal *= 0.5;
  for (double& h : d.schedule.h) h *= 0.5;
  bd::ValidationOptions o;
  o.noise = false;
  const bd::ValidationResult v = bd::validate_design(d, o);
  EXPECT_FALSE(v.pass);
  EXPECT_NE(v.reason.find("fs_error"), std::string::npos) << v.reason;
  for (const bd::ValidationCheck& c : v.checks)
    if (c.quantity == "fs_error") {
      EXPECT_NEAR(c.value / d.fs_target_Hz, 1.0, 0.1) << c.run;
    }
}

TEST(SimValidation, TooShortAHorizonFailsAsNotSettled) {
  bd::ValidationOptions o;
  o.noise = false;
  o.time_scale = 0.05;
  const bd::ValidationResult v = bd::validate_design(paper(), o);
  EXPECT_FALSE(v.pass);
  EXPECT_NE(v.reason.find("settled"), std::string::npos) << v.reason;
}

// Every design config shipped in configs/ passes the validation that `synth` runs by default
// (with the config's noise, fs judged on the noise-free twins), so the examples are designs a
// user can start from.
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
