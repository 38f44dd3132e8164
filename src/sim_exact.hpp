// The exact event-driven engine (simulation.engine = "exact"): method and limits in
// docs/simulator.md "Exact engine".
#pragma once

#include "boostdesign/simulate.hpp"
#include "sim_loop.hpp"

namespace boostdesign {

// Throws ConfigError (key simulation.engine) for a run the exact engine does not cover: S3, noise,
// a measurement chain, a sampled control rate, the multi-rate split, ramps in the profiles.
void check_exact_engine(const Design& design, const Scenario& scenario, const SimOptions& options);

// Whether the exact engine runs this scenario with these options (check_exact_engine would not
// throw): validation takes it for its noise-free runs of a continuous-comparator design.
bool exact_engine_covers(const Design& design, const Scenario& scenario, const SimOptions& options);

// The run of simulate() on the exact engine (the C++ reference controller, continuous comparator
// and continuous estimator).
SimResult simulate_exact(const Design& design, const Scenario& scenario, const SimOptions& options,
                         const SampleSink& sink);

}  // namespace boostdesign
