// The exact event-driven engine (simulation.engine = "exact"): method and limits in
// docs/simulator.md "Exact engine".
#pragma once

#include "boostdesign/simulate.hpp"
#include "sim_loop.hpp"

namespace boostdesign {

// Throws ConfigError (key simulation.engine) for a run the exact engine does not cover: S3, noise,
// a measurement chain, a sampled control rate, ramps in the profiles.
void check_exact_engine(const Design& design, const Scenario& scenario, const RunSetup& setup);

// The run of simulate() on the exact engine (the C++ reference controller, continuous comparator
// and continuous estimator).
SimResult simulate_exact(const Design& design, const Scenario& scenario, const SimOptions& options,
                         const SampleSink& sink);

}  // namespace boostdesign
