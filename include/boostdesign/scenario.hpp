// Simulation scenarios (DESIGN.md §7): the paper's S1, S2, S3 and custom scenarios from
// the config's "scenarios" section (schema in docs/simulator.md).
#pragma once

#include <string>
#include <vector>

#include "boostdesign/config.hpp"

namespace boostdesign {

// A piecewise-constant / piecewise-linear profile. Each point gives the value reached at
// time t: with ramp = false the profile steps to it at t, with ramp = true it goes there
// linearly from the previous point. The first point is at t = 0; after the last the value
// is held.
struct ProfilePoint {
  double t_s = 0;
  double value = 0;
  bool ramp = false;
};
struct Profile {
  std::vector<ProfilePoint> points;
  double value(double t_s) const;  // right-continuous at steps
};

// Irradiance vs time, linear between points, held after the last (W/m²).
struct IrradianceProfile {
  std::vector<double> t_s, G_W_m2;
  double value(double t_s) const;
};

// CC-CV charging of the battery through an ideal downstream converter of efficiency η:
// the boost converter sees iLoad = P_bat / (η vo). Charging current (positive when charging):
// 0 until t_start, ramp at ramp_A_per_s up to i_cc, constant i_cc, and from t_cv on the
// terminal voltage is held at its value at t_cv (the current then follows the battery).
struct ChargingProfile {
  double t_start_s = 0.1;
  double ramp_A_per_s = 100.0;  // 0.1 A/ms
  double i_cc_A = 10.0;
  double t_cv_s = 0.3;
  double efficiency = 0.95;
};

// S3's plant parts, public because PvBatterySetup holds them: the PV array (the single-diode
// model; the KC200GT module in src/pv.hpp) and the battery's parameters (the Tremblay–Dessaint
// model; the battery itself and the 300 V pack in src/battery.hpp). Sources: docs/simulator.md.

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

// Discharge current positive (Tremblay's convention). it = extracted charge (Ah), i* =
// current through a first-order filter (A), Q = capacity (Ah):
//   discharge (i* ≥ 0): V = E0 - R i - K Q/(Q - it) (it + i*) + A exp(-B it)
//   charge    (i* < 0): V = E0 - R i - K Q/(Q - it) it - K Q/(it + 0.1 Q) i* + A exp(-B it)
struct BatteryParams {
  double E0_V = 0;      // constant voltage
  double R_ohm = 0;     // internal resistance
  double K = 0;         // polarisation constant, V/Ah (= polarisation resistance, Ω)
  double A_V = 0;       // exponential zone amplitude
  double B_per_Ah = 0;  // exponential zone time constant inverse
  double Q_Ah = 0;      // maximum capacity
  double tau_s = 0;     // response time of the current filter i*
};
struct PvBatterySetup {
  PvArray array;
  double vin0_V = 0;  // initial PV voltage (steady operating point at the initial irradiance)
  double Cin_F = 10e-6;
  IrradianceProfile irradiance;
  BatteryParams battery;
  double soc0 = 0.5;
  ChargingProfile charging;
};

struct Scenario {
  std::string name;
  double t_end_s = 0;
  bool estimator = true;          // false: the controller uses the nominal p (S1)
  Profile vin, iload;             // ignored by S3 (vin is a state, iLoad from the battery)
  std::vector<double> events_s;   // segment boundaries inside (0, t_end), ascending
  bool pv_battery = false;        // S3
  PvBatterySetup pv;
  // Initial plant state; default: simulation.initial_state of the config, or the power-up
  // state iL = 0, vo = vin(0) (S3: the steady operating point at the initial irradiance).
  bool has_initial_state = false;
  double iL0_A = 0, vo0_V = 0;
  // Estimator's initial guess p̂(0); default: the true p(0).
  bool has_estimator_guess = false;
  double p1_guess_V = 0, p2_guess_A = 0;
};

// Event times of a profile pair: every breakpoint inside (0, t_end), merged and sorted.
std::vector<double> profile_events(const Profile& vin, const Profile& iload, double t_end_s);

// S1/S2 step sequence of the paper expressed on the operating box: vin = nominal → min at
// 0.1 s → max at 0.2 s → nominal at 0.3 s; iLoad = min → max at 0.15 s → (min+max)/2 at
// 0.25 s → min at 0.3 s; 0.4 s. For the paper's circuit these are exactly 350/300/400/350 V
// and 0/20/10/0 A.
Scenario scenario_s1(const Circuit& c);
Scenario scenario_s2(const Circuit& c);
// S3: PV array of KC200GT modules sized for the circuit's vin range, Cin = 10 µF, the
// synthetic irradiance profile, the 300 V/50 Ah pack at 50 % SOC, the paper's CC-CV profile.
Scenario scenario_s3(const Circuit& c);
// S3 with a given irradiance profile (the PV array is sized from its minimum and maximum).
Scenario scenario_s3(const Circuit& c, const IrradianceProfile& irradiance);
// The synthetic irradiance profile of S3 (docs/simulator.md): clear-sky level with two
// cloud passages, time contracted so that the 0.4 s scenario spans them.
IrradianceProfile synthetic_irradiance();
// An irradiance profile from a CSV file of two columns, time (s) and irradiance (W/m²), one
// point a line; blank lines and lines starting with '#' are skipped, and the first other line
// may be a header: two names that each start with a letter ("t,G"). Any other line that is
// not two numbers is an error naming its line, so a malformed first data line is not skipped.
// Times are multiplied by time_scale (> 0; e.g. 1e-3 contracts 400 s of weather into 0.4 s).
// Rules: at least one point, times ≥ 0 and strictly increasing, 0 ≤ G ≤ 1500 W/m² (above the
// solar constant at ground level). Throws ConfigError("irradiance", "FILE line N: ...", rule).
IrradianceProfile load_irradiance_csv(const std::string& path, double time_scale = 1.0);

// A scenario with every time (events, breakpoints, horizon) multiplied by factor.
Scenario time_scaled(const Scenario& s, double factor);

// Custom scenarios of Config.extra["scenarios"] (NAME → {"t_end", "estimator", "vin", "iload"}).
// Throws ConfigError naming the JSON path ("scenarios.NAME.vin[2].t") on a bad entry.
std::vector<Scenario> custom_scenarios(const Config& cfg);
// "S1", "S2", "S3" and the custom names, in that order.
std::vector<std::string> scenario_names(const Config& cfg);
// By name; throws ConfigError("scenario", name, "unknown scenario ...") when there is none.
Scenario scenario_by_name(const Config& cfg, const std::string& name);

}  // namespace boostdesign
