// Li-ion battery for scenario S3 (DESIGN.md §7): the Tremblay–Dessaint model (modified
// Shepherd), "Experimental validation of a battery dynamic model for EV applications",
// World Electric Vehicle Journal 3, 2009. Parameters: docs/simulator.md.
// BatteryParams is declared in scenario.hpp, public because a Scenario holds it.
#pragma once

#include "boostdesign/scenario.hpp"

namespace boostdesign {

// Pack-level points from which Tremblay's extraction computes (E0, K, A, B): fully charged
// voltage, end of the exponential zone, end of the nominal zone, all at the nominal current.
struct BatteryDatasheet {
  double Q_Ah = 0;          // maximum capacity
  double V_full_V = 0;      // at it = 0
  double Q_exp_Ah = 0, V_exp_V = 0;  // end of the exponential zone
  double Q_nom_Ah = 0, V_nom_V = 0;  // end of the nominal zone
  double i_nom_A = 0;       // discharge current of these points
  double R_ohm = 0;
  double tau_s = 30;
};
// B = 3 / Q_exp; then E0, K, A solve the three point conditions exactly (a 3×3 linear system).
BatteryParams tremblay_parameters(const BatteryDatasheet& d);

// The 300 V, 50 Ah pack of the paper's S3: 81 NMC cells in series (documented representative
// cell points, docs/simulator.md).
BatteryDatasheet pack_300V_50Ah();

class Battery {
 public:
  Battery() = default;
  Battery(const BatteryParams& p, double soc0);
  // Terminal voltage for a current i (discharge positive) at the present state.
  double voltage(double i_A) const;
  // Current that holds the terminal voltage at v (constant-voltage charging).
  double current_for_voltage(double v_V) const;
  // Advances it and i* over dt with the current held (exact for the first-order filter).
  void advance(double i_A, double dt_s);
  double soc() const { return 1.0 - it_Ah_ / p_.Q_Ah; }
  double extracted_Ah() const { return it_Ah_; }
  double filtered_current_A() const { return i_star_; }
  const BatteryParams& params() const { return p_; }

 private:
  // V = E(it, i*) - R i.
  double internal_voltage() const;
  BatteryParams p_;
  double it_Ah_ = 0, i_star_ = 0;
};

}  // namespace boostdesign
