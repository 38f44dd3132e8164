// The simulator's step loop allocates nothing (issue 3: "keep the inner loop free of allocation";
// memory flat in the horizon): this executable replaces the global operator new to count heap
// allocations, and a run four times as long makes exactly as many as a short one.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <iostream>
#include <new>

#include "boostdesign/scenario.hpp"
#include "boostdesign/simulate.hpp"

#include "paper_design.hpp"

namespace {
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t n) {
  g_allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n > 0 ? n : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace bd = boostdesign;

namespace {

// Heap allocations made by one simulate() of S2 over t_end (no output sink).
long allocations_for(double t_end_s, bool noise, bool event_located) {
  const bd::Design& d = bd::testing::paper_design_formula();
  const bd::Scenario s2 = bd::scenario_s2(d.config.circuit);
  bd::SimOptions o;
  o.t_end_s = t_end_s;
  o.noise = noise;
  o.event_located = event_located;
  const long before = g_allocations.load();
  const bd::SimResult r = bd::simulate(d, s2, o);
  const long n = g_allocations.load() - before;
  EXPECT_EQ(r.status, bd::SimStatus::Completed) << r.message;
  return n;
}

}  // namespace

TEST(SimAllocation, StepLoopAllocatesNothingWhateverTheHorizon) {
  (void)bd::testing::paper_design_formula();  // synthesize outside the counted region
  for (const bool noise : {false, true})
    for (const bool event_located : {false, true}) {
      // 0.02 s and 0.08 s stay inside S2's first segment (0.1 s), so the segment list is the same.
      const long short_run = allocations_for(0.02, noise, event_located);
      const long long_run = allocations_for(0.08, noise, event_located);
      std::cout << "[figure] allocations, noise " << noise << ", event-located " << event_located << ": "
                << short_run << " for 0.4 M steps, " << long_run << " for 1.6 M steps\n";
      EXPECT_EQ(long_run, short_run) << "noise " << noise << ", event-located " << event_located;
      EXPECT_GT(short_run, 0);  // the counter does count (set-up allocates)
    }
}
