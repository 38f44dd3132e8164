// Hysteresis calibration for the controller as implemented (docs/calibration.md): at each node
// of the schedule grid, the h and the reference correction that make the loop's exact steady
// state switch at the target fs with mean vo = vo*.
#pragma once

#include <string>
#include <vector>

#include "boostdesign/design_types.hpp"
#include "boostdesign/model.hpp"
#include "sim_loop.hpp"

namespace boostdesign {

struct Design;

// x*(p) for the corrected reference v_r = vo* + vo_offset (DESIGN.md §2 in the controller's form):
// [v_r (v_r/Ro + p2) / p1, v_r].
Vector2 reference_equilibrium(const Circuit& c, const Vector2& p, double v_r);

// The loop as it will run: control period, comparator, noise, measurement chain (from the
// design's config).
struct LoopModel {
  double period_s = 0.0;          // control period T
  double Ts_s = 0.0;              // simulation step (noise is generated at this rate)
  int ctrl_every = 1;             // T / Ts
  bool continuous_comparator = false;
  bool noise = false;
  double noise_power = 0.0, noise_highpass_Hz = 0.0;
  bool noise_to_comparator = false;
  unsigned seed = 1;
  // The two-phase orbit of CCM with the state measured as it is: not with a diode (a third,
  // discontinuous phase), a dead time (body-diode phases) nor with ESR (the measured vo jumps at
  // every switching instant).
  bool two_phase_plant = true;
  // Config "measurement" (docs/plant.md "Measurement chain"), the simulator's chain on the step
  // grid: ADCs, sample instant, decision and comparator delays, per-channel noise scales.
  bool chain = false;
  MeasurementChain meas;
  SteadyStateMethod method() const {
    if (!continuous_comparator || noise || chain) return SteadyStateMethod::Simulation;
    return two_phase_plant ? SteadyStateMethod::PeriodicOrbit : SteadyStateMethod::ExactSimulation;
  }
  // Steps of Ts rather than whole control periods: noise is generated every Ts, a continuous
  // comparator is located inside them, a decision delay off the period grid lands inside a period.
  bool fine_steps() const {
    return noise || continuous_comparator || (chain && meas.delay_steps % ctrl_every != 0);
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
