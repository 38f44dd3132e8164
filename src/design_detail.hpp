// Internals of the design step that the realization and the tests share: the equilibrium in
// the controller's division-free form and the start-up check.
#pragma once

#include <vector>

#include "boostdesign/design.hpp"
#include "boostdesign/model.hpp"

namespace boostdesign {

// x*(p) in the form firmware evaluates without division by a variable other than p1:
//   iL* = (c0 + c1 p2) / p1,  vo* = vo_ref   (DESIGN.md §2 expanded).
struct EquilibriumCoefficients {
  double c0 = 0.0;  // vo*^2 / Ro, W
  double c1 = 0.0;  // vo*, V
  // p1 is clamped below at this floor, V: keeps x*(p̂) finite while p̂1 converges (the C++ and
  // the generated C controllers both use it).
  double p1_floor_V = 0.0;
};
EquilibriumCoefficients equilibrium_coefficients(const Circuit& c);

// Mode-0 rest points inside the hysteresis band at the schedule nodes (Design::rest_points_in_band).
std::vector<Design::RestPoint> rest_points_in_band(const Design& d);

}  // namespace boostdesign
