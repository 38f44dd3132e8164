// The exact event-driven engine (simulation.engine = "exact"): method and limits in
// docs/simulator.md "Exact engine".
#pragma once

#include "boostdesign/simulate.hpp"
#include "sim_loop.hpp"

namespace boostdesign {

// Throws ConfigError (key simulation.engine) for a run the exact engine does not cover: S3, noise
// or a measurement chain or the multi-rate split with the continuous comparator, ramps in the
// profiles, and with a sampled controller a scenario change off the simulation.Ts grid.
void check_exact_engine(const Design& design, const Scenario& scenario, const SimOptions& options);

// The exact sampled loop's step in steps of simulation.Ts (docs/simulator.md "Sampled controller"):
// the control period's, or the largest divisor of it that holds the chain's sample and decision
// instants and the scenario's changes inside the horizon (on the Ts grid: check_exact_engine).
int exact_sampled_stride(const Design& design, const Scenario& scenario, const SimOptions& options);

// Whether the exact engine runs this scenario with these options (check_exact_engine would not
// throw): validation takes it for its noise-free runs of a continuous-comparator design.
bool exact_engine_covers(const Design& design, const Scenario& scenario, const SimOptions& options);

// The run of simulate() on the exact engine (the C++ reference controller, continuous comparator
// and continuous estimator).
SimResult simulate_exact(const Design& design, const Scenario& scenario, const SimOptions& options,
                         const SampleSink& sink);

// Where a steady-state run stopped, to start the next one there (the calibration's warm start).
struct SteadyWarmStart {
  bool valid = false;
  Vector2 x = Vector2::Zero();
  int sigma = 1;
  int mode = kModeOn;        // the plant's (docs/plant.md)
  double dead_left_s = 0.0;  // a dead time running on at the stop
};

// A steady-state run's length, in target periods.
struct SteadyBudget {
  double settle_periods = 0;  // before the window
  double window_periods = 0;  // measured
};

// The calibration's steady state of the continuous loop on this engine (docs/calibration.md
// "Exact simulation"): the plant at circuit.Ro.nominal and p, ctrl (form None, continuous
// comparator) with p̂ = p known, fixed h (1/s) and reference correction vo_offset (V); no noise, no
// measurement chain. Settles for budget.settle_periods, then measures over whole cycles between
// the first and the last 0→1 switch of the window: fs, exact integrals of iL and vo, located
// extremes. Starts from `start` (its valid flag is not read) and leaves the stop in it.
SteadyState exact_steady_state(const Design& design, SwitchingController& ctrl, const Vector2& p, double h,
                               double vo_offset_V, const SteadyBudget& budget, SteadyWarmStart& start);

}  // namespace boostdesign
