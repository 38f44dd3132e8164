// Photovoltaic array for scenario S3 (DESIGN.md §7): the single-diode model of a datasheet
// module, modules in series and strings in parallel. Parameters and their source: docs/simulator.md.
#pragma once

#include <string>

namespace boostdesign {

// One module. Datasheet values at STC (1000 W/m², 25 °C cell temperature) and the
// single-diode parameters fitted to them by the cited source.
struct PvModuleParams {
  std::string name;
  // Datasheet, STC.
  double Isc_A = 0, Voc_V = 0, Imp_A = 0, Vmp_V = 0;
  int cells_series = 0;
  // Single-diode model I = Ipv - I0 (exp((V + I Rs) / (a Ns Vt)) - 1) - (V + I Rs) / Rp.
  double Ipv_A = 0;    // light-generated current at STC
  double I0_A = 0;     // diode saturation current
  double a = 0;        // diode ideality factor
  double Rs_ohm = 0;   // series resistance
  double Rp_ohm = 0;   // shunt resistance
  double T_K = 298.15; // cell temperature (held at STC)
};

// Kyocera KC200GT (datasheet at STC) with the single-diode fit of Villalva, Gazoli & Filho,
// "Comprehensive approach to modeling and simulation of photovoltaic arrays", IEEE Trans.
// Power Electronics 24(5), 2009, Table I/II.
PvModuleParams kyocera_kc200gt();

struct PvPoint {
  double v_V = 0, i_A = 0, p_W = 0;
};

// n_series modules per string, n_parallel strings; Ipv scales with irradiance G/1000 W/m².
class PvArray {
 public:
  PvArray() = default;
  PvArray(PvModuleParams module, int n_series, int n_parallel);

  // Array current at terminal voltage v and irradiance G (W/m²): the implicit single-diode
  // equation solved by Newton's method safeguarded by bisection on a bracket where the
  // residual changes sign (the residual is strictly decreasing in I, so the root is unique).
  double current(double v_V, double G_W_m2) const;
  // Same, starting Newton from a previous solution (array current) for speed.
  double current(double v_V, double G_W_m2, double i_guess_A) const;
  // dI/dV at (v, G) from the implicit function theorem (A/V, negative).
  double conductance(double v_V, double G_W_m2, double i_A) const;

  double open_circuit_voltage(double G_W_m2) const;   // I = 0
  double short_circuit_current(double G_W_m2) const;  // V = 0
  PvPoint max_power_point(double G_W_m2) const;       // golden-section search on V·I(V)

  const PvModuleParams& module() const { return module_; }
  int n_series() const { return ns_; }
  int n_parallel() const { return np_; }

 private:
  double module_current(double v_mod, double ipv, double i_guess, bool have_guess) const;
  PvModuleParams module_;
  int ns_ = 1, np_ = 1;
  double vta_ = 0;  // a Ns k T / q, V
};

}  // namespace boostdesign
