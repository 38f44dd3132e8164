// ngspice netlist of the closed loop at one operating point (issue 10 §5, docs/spice.md): the
// power stage with its parasitics and rectifier as real device models, the switching law s(x)
// with its hysteresis band as behavioural sources and a hysteretic switch (DESIGN.md §4), a
// .tran that locates the switching instants, and measurements a test can parse. The estimator
// is left out: p is known, as in the controller at p̂ = p.
#pragma once

#include <optional>
#include <string>

#include "boostdesign/design.hpp"
#include "boostdesign/model.hpp"

namespace boostdesign {

struct SpiceExportOptions {
  std::optional<double> vin_V;    // operating point p1, V (default circuit.vin.nominal)
  std::optional<double> iload_A;  // p2, A (default circuit.iload.nominal)
  double plant_Ro_ohm = 0.0;      // > 0: the plant's load resistance (x* keeps Ro nominal), Ω
  bool start_at_equilibrium = false;  // initial state x*(p) instead of power-up (iL = 0, vo = vin)
  double t_end_s = 0.0;           // > 0: horizon, s (default: start-up + window, docs/spice.md)
  double window_s = 0.0;          // > 0: steady-state window at the end of the run, s
};

// What the netlist holds, for the caller (and its test) to compare with.
struct SpiceExport {
  std::string netlist;  // <name>.cir
  std::string readme;   // README.md of the output folder
  double vin_V = 0.0, iload_A = 0.0, Ro_plant_ohm = 0.0;
  double h = 0.0;            // hysteresis half-width h(p), in the units of s(x) (the schedule's)
  double vo_offset_V = 0.0;  // calibrated reference correction at p, V
  Vector2 x_star;            // x*(p) with v_r = vo* + vo_offset, as the controller computes it
  double t_end_s = 0.0, t_window_start_s = 0.0, max_step_s = 0.0;
  double r_on_used_ohm = 0.0;  // switch on-resistance in the netlist (a tiny one when r_on = 0)
};

// File names (in the output folder) of the netlist and of what ngspice writes when run there.
std::string spice_netlist_name(const Design& design);   // "<name>.cir"
std::string spice_results_name(const Design& design);   // "<name>_results.txt" (the measurements)
std::string spice_waveform_name(const Design& design);  // "<name>_waveform.txt" (wrdata)

// Throws ConfigError("--vin" / "--iload", value, rule) for an operating point outside the design
// box, and ConfigError naming plant_Ro, t_end or window for those options out of range.
SpiceExport export_spice(const Design& design, const SpiceExportOptions& options = {});

}  // namespace boostdesign
