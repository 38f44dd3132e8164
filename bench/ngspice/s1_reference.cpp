// The reference run of bench/ngspice_vs_exact.sh: scenario S1 of a config's design, noise-free,
// event-located, at a simulation step Ts much shorter than the config's. The design (P, the h
// schedule, the reference correction) is synthesized from the config as it stands, and only then
// is the step shortened: a config with a shorter simulation.Ts would calibrate h anew (the
// calibration's noise and sub-steps depend on Ts), and the reference would be another loop.
//
// Usage: boostdesign_s1_reference CONFIG.json OUT_METRICS.json [Ts_s (default 5e-9)]
#include <cmath>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <iostream>
#include <string>

#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"
#include "boostdesign/scenario.hpp"
#include "boostdesign/simulate.hpp"

namespace bd = boostdesign;

int main(int argc, char** argv) {
  if (argc < 3 || argc > 4) {
    std::cerr << "usage: " << argv[0] << " CONFIG.json OUT_METRICS.json [Ts_s (default 5e-9)]\n";
    return 2;
  }
  try {
    const double Ts_s = argc == 4 ? std::stod(argv[3]) : 5e-9;
    bd::DesignResult dr = bd::synthesize(bd::load_config(argv[1]));
    if (dr.status != bd::DesignStatus::Done) {
      std::cerr << "design failed: " << dr.message << "\n";
      return 3;
    }
    bd::Design& d = dr.design;
    // The controller keeps its period (a whole multiple of the new step is checked by simulate).
    d.config.simulation.Ts_s = Ts_s;
    bd::SimOptions o;
    o.noise = false;
    o.engine = bd::SimEngine::EventLocated;
    const bd::SimResult r = bd::simulate(d, bd::scenario_s1(d.config.circuit), o);
    nlohmann::json j = bd::metrics_json(r);
    j["Ts"] = Ts_s;
    j["controller_period"] = d.config.simulation.controller_period_s;
    std::ofstream(argv[2]) << j.dump(2) << "\n";
    return r.status == bd::SimStatus::Completed ? 0 : 1;
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
}
