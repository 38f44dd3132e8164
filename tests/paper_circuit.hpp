// The paper's Table I circuit (DESIGN.md §6), built directly so tests of the numerical modules
// do not depend on the config loader.
#pragma once

#include "boostdesign/model.hpp"

namespace boostdesign::testing {

// A circuit from its parts (SI units; ranges {nominal, min, max}).
inline Circuit make_circuit(double L_H, double C_F, Range Ro_ohm, Range vin_V, Range iload_A, double vo_ref_V) {
  Circuit c;
  c.L_H = L_H;
  c.C_F = C_F;
  c.Ro_ohm = Ro_ohm;
  c.vin_V = vin_V;
  c.iload_A = iload_A;
  c.vo_ref_V = vo_ref_V;
  return c;
}

// A range that is one value.
inline Range fixed(double v) { return {v, v, v}; }

inline Circuit paper_circuit() {
  return make_circuit(1e-3, 50e-6, fixed(10.0), {350.0, 300.0, 400.0}, {0.0, 0.0, 20.0}, 450.0);
}

}  // namespace boostdesign::testing
