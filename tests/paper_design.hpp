// The design synthesized from configs/paper.json, computed once per test binary.
#pragma once

#include <gtest/gtest.h>

#include <string>

#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"

namespace boostdesign::testing {

inline const Design& paper_design() {
  static const Design d = [] {
    const DesignResult r = synthesize(load_config(std::string(BOOSTDESIGN_SOURCE_DIR) + "/configs/paper.json"));
    EXPECT_EQ(r.status, DesignStatus::Done) << r.message;
    return r.design;
  }();
  return d;
}

// The paper's config without measurement noise (simulation.noise.power = 0): its hysteresis is
// calibrated for the noise-free sampled loop, which the noise-free criteria then judge.
inline const Design& paper_design_noise_free() {
  static const Design d = [] {
    Config cfg = load_config(std::string(BOOSTDESIGN_SOURCE_DIR) + "/configs/paper.json");
    cfg.simulation.noise.power = 0.0;
    const DesignResult r = synthesize(cfg);
    EXPECT_EQ(r.status, DesignStatus::Done) << r.message;
    return r.design;
  }();
  return d;
}

// The paper's design with hysteresis.calibration = "formula": h from DESIGN.md §4 and no
// reference correction, the paper's own law. The simulator tests compare it with the formula's fs.
inline const Design& paper_design_formula() {
  static const Design d = [] {
    Config cfg = load_config(std::string(BOOSTDESIGN_SOURCE_DIR) + "/configs/paper.json");
    cfg.hysteresis.calibration = HysteresisCalibration::Formula;
    const DesignResult r = synthesize(cfg);
    EXPECT_EQ(r.status, DesignStatus::Done) << r.message;
    return r.design;
  }();
  return d;
}

}  // namespace boostdesign::testing
