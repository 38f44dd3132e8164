// The exact engine against the event-located engine at a short step (issue 12's accuracy
// criterion): the designs, the reference runs and the per-segment comparison that
// tests/test_sim_exact.cpp and tests/test_sim_exact_ramp.cpp share.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <string>

#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"
#include "boostdesign/scenario.hpp"
#include "boostdesign/simulate.hpp"

namespace boostdesign::testing {

inline std::string config_path(const std::string& name) {
  return std::string(BOOSTDESIGN_SOURCE_DIR) + "/configs/" + name;
}

// A config's design for the continuous comparator without noise: the loop the exact engine runs.
inline Design continuous_design(const std::string& name, const std::function<void(Config&)>& edit = {}) {
  Config cfg = load_config(config_path(name));
  cfg.simulation.event_located = true;
  cfg.simulation.engine = SimEngine::EventLocated;
  cfg.simulation.noise.power = 0.0;
  if (edit) edit(cfg);
  const DesignResult r = synthesize(cfg);
  EXPECT_EQ(r.status, DesignStatus::Done) << r.message;
  return r.design;
}

// The same design simulated at another step (and control period) Ts: the reference runs.
inline Design at_step(Design d, double Ts_s) {
  d.config.simulation.Ts_s = Ts_s;
  d.config.simulation.controller_period_s = Ts_s;
  return d;
}

// A noise-free run on an engine, over the scenario's horizon or t_end (s).
inline SimResult run_on(const Design& d, const Scenario& sc, SimEngine engine, double t_end = 0.0) {
  SimOptions o;
  o.engine = engine;
  o.noise = false;
  o.t_end_s = t_end;
  return simulate(d, sc, o);
}

inline double rel(double a, double b) { return std::fabs(a - b) / std::max(std::fabs(b), 1e-300); }

// Per segment: switch count within ±count_tol, vo and iL means within mean_tol relative, fs within
// fs_tol relative (equal when both are 0: a stalled segment). Prints the worst of each.
inline void expect_agreement(const SimResult& exact, const SimResult& ref, long count_tol, double mean_tol,
                             double fs_tol, const std::string& what) {
  ASSERT_EQ(exact.status, SimStatus::Completed) << what << ": " << exact.message;
  ASSERT_EQ(ref.status, SimStatus::Completed) << what << ": " << ref.message;
  ASSERT_EQ(exact.segments.size(), ref.segments.size()) << what;
  long worst_count = 0;
  double worst_mean = 0.0, worst_fs = 0.0;
  for (size_t i = 0; i < ref.segments.size(); ++i) {
    const SegmentMetrics &e = exact.segments[i], &r = ref.segments[i];
    worst_count = std::max(worst_count, std::labs(e.switch_count - r.switch_count));
    worst_mean = std::max({worst_mean, rel(e.vo_mean, r.vo_mean), rel(e.iL_mean, r.iL_mean)});
    if (r.fs_avg > 0.0) worst_fs = std::max(worst_fs, rel(e.fs_avg, r.fs_avg));
  }
  std::printf("[ measured ] %s: switch counts within %ld, means within %.2g, fs within %.2g\n", what.c_str(),
              worst_count, worst_mean, worst_fs);
  for (size_t i = 0; i < ref.segments.size(); ++i) {
    const SegmentMetrics &e = exact.segments[i], &r = ref.segments[i];
    SCOPED_TRACE(what + " segment " + std::to_string(i));
    EXPECT_LE(std::labs(e.switch_count - r.switch_count), count_tol) << e.switch_count << " vs " << r.switch_count;
    EXPECT_LE(rel(e.vo_mean, r.vo_mean), mean_tol) << e.vo_mean << " vs " << r.vo_mean;
    EXPECT_LE(rel(e.iL_mean, r.iL_mean), mean_tol) << e.iL_mean << " vs " << r.iL_mean;
    if (r.fs_avg == 0.0) EXPECT_EQ(e.fs_avg, 0.0);
    else EXPECT_LE(rel(e.fs_avg, r.fs_avg), fs_tol) << e.fs_avg << " vs " << r.fs_avg;
  }
}

}  // namespace boostdesign::testing
