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

}  // namespace boostdesign::testing
