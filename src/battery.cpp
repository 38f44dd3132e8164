#include "battery.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <stdexcept>

namespace boostdesign {

BatteryParams tremblay_parameters(const BatteryDatasheet& d) {
  if (!(d.Q_Ah > 0 && d.Q_exp_Ah > 0 && d.Q_exp_Ah < d.Q_nom_Ah && d.Q_nom_Ah < d.Q_Ah))
    throw std::invalid_argument("tremblay_parameters: needs 0 < Q_exp < Q_nom < Q");
  BatteryParams p;
  p.Q_Ah = d.Q_Ah;
  p.R_ohm = d.R_ohm;
  p.tau_s = d.tau_s;
  p.B_per_Ah = 3.0 / d.Q_exp_Ah;  // the exponential term has decayed by e^-3 at the end of its zone
  // Discharge at i = i* = i_nom: V(it) + R i = E0 - K Q/(Q - it) (it + i) + A exp(-B it),
  // imposed at it = 0, Q_exp, Q_nom: linear in (E0, K, A).
  const double i = d.i_nom_A, Q = d.Q_Ah;
  Eigen::Matrix3d M;
  Eigen::Vector3d rhs;
  const double its[3] = {0.0, d.Q_exp_Ah, d.Q_nom_Ah};
  const double vs[3] = {d.V_full_V, d.V_exp_V, d.V_nom_V};
  for (int r = 0; r < 3; ++r) {
    M(r, 0) = 1.0;
    M(r, 1) = -Q / (Q - its[r]) * (its[r] + i);
    M(r, 2) = std::exp(-p.B_per_Ah * its[r]);
    rhs(r) = vs[r] + d.R_ohm * i;
  }
  const Eigen::Vector3d x = M.fullPivLu().solve(rhs);
  p.E0_V = x(0);
  p.K = x(1);
  p.A_V = x(2);
  return p;
}

BatteryDatasheet pack_300V_50Ah() {
  // 81 cells in series (81 × 3.7 V = 299.7 V nominal). Per cell: 4.2 V fully charged, 4.0 V at
  // the end of the exponential zone (5 % of capacity), 3.7 V at the end of the nominal zone
  // (90 %), at 0.2 C (10 A); 1 mΩ per 50 Ah cell; 30 s response time. See docs/simulator.md.
  constexpr double kCells = 81;
  BatteryDatasheet d;
  d.Q_Ah = 50.0;
  d.V_full_V = 4.2 * kCells;
  d.Q_exp_Ah = 0.05 * d.Q_Ah;
  d.V_exp_V = 4.0 * kCells;
  d.Q_nom_Ah = 0.90 * d.Q_Ah;
  d.V_nom_V = 3.7 * kCells;
  d.i_nom_A = 10.0;
  d.R_ohm = 1e-3 * kCells;
  d.tau_s = 30.0;
  return d;
}

Battery::Battery(const BatteryParams& p, double soc0) : p_(p), it_Ah_((1.0 - soc0) * p.Q_Ah) {
  if (!(soc0 > 0.0 && soc0 <= 1.0)) throw std::invalid_argument("Battery: soc0 must be in (0, 1]");
}

double Battery::internal_voltage() const {
  const double Q = p_.Q_Ah, it = it_Ah_, is = i_star_;
  const double common = p_.E0_V - p_.K * Q / (Q - it) * it + p_.A_V * std::exp(-p_.B_per_Ah * it);
  if (is >= 0.0) return common - p_.K * Q / (Q - it) * is;  // discharge
  return common - p_.K * Q / (it + 0.1 * Q) * is;           // charge
}

double Battery::voltage(double i_A) const { return internal_voltage() - p_.R_ohm * i_A; }

double Battery::current_for_voltage(double v_V) const { return (internal_voltage() - v_V) / p_.R_ohm; }

void Battery::advance(double i_A, double dt_s) {
  it_Ah_ += i_A * dt_s / 3600.0;
  // i*' = (i - i*)/τ with i held: exact.
  i_star_ = i_A + (i_star_ - i_A) * std::exp(-dt_s / p_.tau_s);
}

}  // namespace boostdesign
