// The boost converter's instance of the polytopic LMI (DESIGN.md §3): vertices and scaling.
#pragma once

#include <vector>

#include "boostdesign/model.hpp"
#include "lmi.hpp"

namespace boostdesign {

// σ* ∈ {σ*min, σ*max} × Ro ∈ {Ro.min, Ro.max} (2 vertices when Ro is known, 4 when it is a
// range: A is affine in (σ, 1/Ro), Remark 2 of the paper) × the parasitic corners (one without
// ranges; 2^k for k parasitics given as ranges: A is affine in r_L, r_on, r_d and, at a given Ro,
// in 1/(Ro + r_C); docs/plant.md "Parasitics given as ranges").
std::vector<LmiVertex> lmi_vertices(const Circuit& c);

// Per-unit bases: V_base = vo*, Z_base = sqrt(L/C), I_base = V_base / Z_base,
// ω_base = 1/sqrt(L C). In these coordinates the averaged model's entries are O(1).
struct PerUnitBase {
  double V_base_V = 0.0;
  double I_base_A = 0.0;
  double omega_base_per_s = 0.0;
};
PerUnitBase per_unit_base(const Circuit& c);

// The LMI problem for a decay rate α, with vertex matrices A(μ) in physical units and
// the per-unit scaling filled in.
LmiProblem boost_lmi_problem(const Circuit& c, double alpha_per_s);

}  // namespace boostdesign
