// Hysteresis calibration for the controller as implemented (docs/calibration.md): at each node
// of the schedule grid, the h and the reference correction that make the loop's exact steady
// state switch at the target fs with mean vo = vo*.
#pragma once

#include <string>
#include <vector>

#include "boostdesign/design_types.hpp"
#include "boostdesign/model.hpp"

namespace boostdesign {

struct Design;

// x*(p) for the corrected reference v_r = vo* + vo_offset (DESIGN.md §2 in the controller's form):
// [v_r (v_r/Ro + p2) / p1, v_r].
Vector2 reference_equilibrium(const Circuit& c, const Vector2& p, double v_r);

// The loop as it will run: control period, comparator, noise (from the design's config).
struct LoopModel {
  double period_s = 0.0;          // control period T
  double Ts_s = 0.0;              // simulation step (noise is generated at this rate)
  bool continuous_comparator = false;
  bool noise = false;
  double noise_power = 0.0, noise_highpass_Hz = 0.0;
  bool noise_to_comparator = false;
  unsigned seed = 1;
  // The two-phase orbit of CCM with the state measured as it is: not with a diode (a third,
  // discontinuous phase), a dead time (body-diode phases) nor with ESR (the measured vo jumps at
  // every switching instant).
  bool two_phase_plant = true;
  SteadyStateMethod method() const {
    return continuous_comparator && !noise && two_phase_plant ? SteadyStateMethod::PeriodicOrbit
                                                               : SteadyStateMethod::Simulation;
  }
};
LoopModel loop_model(const Design& design);

// Exact steady state of the loop at p with p̂ = p (the sampled estimator is unbiased, so this is
// where it settles), fixed h (1/s) and reference v_r = vo* + vo_offset (V).
SteadyState steady_state(const Design& design, const LoopModel& loop, const Vector2& p, double h,
                         double vo_offset_V);

// Calibrates every node of design.schedule (whose h holds the formula widths). Deterministic.
CalibrationResult calibrate_hysteresis(const Design& design);

}  // namespace boostdesign
