// The paper's Table I circuit (DESIGN.md §6), built directly so tests of the numerical modules
// do not depend on the config loader.
#pragma once

#include "boostdesign/model.hpp"

namespace boostdesign::testing {

inline Circuit paper_circuit() {
  Circuit c;
  c.L_H = 1e-3;
  c.C_F = 50e-6;
  c.Ro_ohm = {10.0, 10.0, 10.0};
  c.vin_V = {350.0, 300.0, 400.0};
  c.iload_A = {0.0, 0.0, 20.0};
  c.vo_ref_V = 450.0;
  return c;
}

}  // namespace boostdesign::testing
