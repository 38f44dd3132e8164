// Simulation scenarios (DESIGN.md §7): the paper's S1, S2, S3 and custom scenarios from
// the config's "scenarios" section (schema in docs/simulator.md).
#pragma once

#include <string>
#include <vector>

#include "boostdesign/config.hpp"
#include "battery.hpp"
#include "pv.hpp"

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
