// Hysteresis calibration for the controller as implemented (docs/calibration.md): at each node
// of the schedule grid, the h and the reference correction that make the loop's exact steady
// state switch at the target fs with mean vo = vo*.
#pragma once

#include <string>
#include <vector>

#include "boostdesign/model.hpp"

namespace boostdesign {

struct Design;

// x*(p) for the corrected reference v_r = vo* + vo_offset (DESIGN.md §2 in the controller's form):
// [v_r (v_r/Ro + p2) / p1, v_r].
Vector2 reference_equilibrium(const Circuit& c, const Vector2& p, double v_r);

// The steady state of the closed loop at one operating point, for a given h and correction.
struct SteadyState {
  bool ok = false;            // a periodic switching steady state was found
  std::string why;            // when not ok
  double fs_Hz = 0.0;         // mean switching frequency
  double vo_mean_V = 0.0;     // time-averaged vo
  double iL_mean_A = 0.0;     // time-averaged iL
  double iL_ripple_pp_A = 0.0;  // max - min of iL over the steady state
  double vo_ripple_pp_V = 0.0;  // max - min of vo
};

// How the implementation's steady state is computed.
enum class SteadyStateMethod {
  PeriodicOrbit,  // continuous comparator, no noise: Newton on the exact closed-form orbit
  Simulation,     // sampled comparator and/or noise: a seeded exact simulation of the loop
};
const char* to_string(SteadyStateMethod m);

// The loop as it will run: control period, comparator, noise (from the design's config).
struct LoopModel {
  double period_s = 0.0;          // control period T
  double Ts_s = 0.0;              // simulation step (noise is generated at this rate)
  bool continuous_comparator = false;
  bool noise = false;
  double noise_power = 0.0, noise_highpass_Hz = 0.0;
  bool noise_to_comparator = false;
  unsigned seed = 1;
  SteadyStateMethod method() const {
    return continuous_comparator && !noise ? SteadyStateMethod::PeriodicOrbit : SteadyStateMethod::Simulation;
  }
};
LoopModel loop_model(const Design& design);

// Exact steady state of the loop at p with p̂ = p (the sampled estimator is unbiased, so this is
// where it settles), fixed h (1/s) and reference v_r = vo* + vo_offset (V).
SteadyState steady_state(const Design& design, const LoopModel& loop, const Vector2& p, double h,
                         double vo_offset_V);

struct CalibrationNode {
  double vin_V = 0.0, iload_A = 0.0;
  double h_formula = 0.0;       // DESIGN.md §4 (1/s)
  double h = 0.0;               // calibrated (1/s)
  double vo_offset_V = 0.0;     // reference correction v_r - vo* (V)
  SteadyState formula;          // the implementation with h_formula and no correction
  SteadyState calibrated;       // with h and the correction
  int evaluations = 0;          // steady-state computations spent on this node
};

enum class CalibrationStatus {
  Ok,           // every node reaches fs = target and mean vo = vo*
  Unreachable,  // some node cannot: `message` names it and the reason
};

struct CalibrationResult {
  CalibrationStatus status = CalibrationStatus::Ok;
  std::string message;
  SteadyStateMethod method = SteadyStateMethod::Simulation;
  std::vector<CalibrationNode> nodes;  // row-major over the schedule grid (vin, then iLoad)
  // Worst |fs/fs* - 1| and |vo/vo* - 1| over the nodes, with h_formula and after calibration.
  double worst_fs_dev_formula = 0.0, worst_fs_dev = 0.0;
  double worst_vo_dev_formula = 0.0, worst_vo_dev = 0.0;
  int evaluations = 0;
};

// Calibrates every node of design.schedule (whose h holds the formula widths). Deterministic.
CalibrationResult calibrate_hysteresis(const Design& design);

}  // namespace boostdesign
