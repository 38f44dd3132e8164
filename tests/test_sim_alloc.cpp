// The simulator's step loop allocates nothing (issue 3: "keep the inner loop free of allocation";
// memory flat in the horizon): this executable replaces the global operator new and the C
// allocator (malloc, calloc, realloc and the aligned forms, glibc's __libc_* underneath) to count
// heap allocations of either kind, and a run four times as long makes exactly as many as a short
// one, for the constant-model (paper) and the polynomial-model estimators, on the step engines and
// on the exact event-driven engine.
#include <gtest/gtest.h>

#include <atomic>
#include <cstdlib>
#include <iostream>
#include <new>
#include <string>

#include "boostdesign/config.hpp"
#include "boostdesign/scenario.hpp"
#include "boostdesign/simulate.hpp"

#include "paper_design.hpp"

// Sanitizer builds own malloc (ASan intercepts it): there the C allocator is not replaced and
// only operator new is counted.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define BOOSTDESIGN_COUNT_MALLOC 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define BOOSTDESIGN_COUNT_MALLOC 0
#endif
#endif
#ifndef BOOSTDESIGN_COUNT_MALLOC
#define BOOSTDESIGN_COUNT_MALLOC 1
#endif

namespace {
std::atomic<long> g_new{0};     // operator new
std::atomic<long> g_malloc{0};  // malloc, calloc, realloc, aligned allocations
}  // namespace

#if BOOSTDESIGN_COUNT_MALLOC
// glibc's allocator proper, so that the replacements below can count and forward.
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void __libc_free(void*);

void* malloc(std::size_t n) {
  g_malloc.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}
void* calloc(std::size_t n, std::size_t size) {
  g_malloc.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t n) {
  g_malloc.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, n);
}
void* aligned_alloc(std::size_t alignment, std::size_t n) {
  g_malloc.fetch_add(1, std::memory_order_relaxed);
  return __libc_memalign(alignment, n);
}
int posix_memalign(void** out, std::size_t alignment, std::size_t n) {
  g_malloc.fetch_add(1, std::memory_order_relaxed);
  *out = __libc_memalign(alignment, n);
  return *out != nullptr || n == 0 ? 0 : 12;  // ENOMEM
}
void free(void* p) { __libc_free(p); }
}
#define BOOSTDESIGN_RAW_MALLOC __libc_malloc
#define BOOSTDESIGN_RAW_FREE __libc_free
#else
#define BOOSTDESIGN_RAW_MALLOC std::malloc
#define BOOSTDESIGN_RAW_FREE std::free
#endif

void* operator new(std::size_t n) {
  g_new.fetch_add(1, std::memory_order_relaxed);
  if (void* p = BOOSTDESIGN_RAW_MALLOC(n > 0 ? n : 1)) return p;  // not counted twice as a malloc
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { BOOSTDESIGN_RAW_FREE(p); }
void operator delete(void* p, std::size_t) noexcept { BOOSTDESIGN_RAW_FREE(p); }

namespace bd = boostdesign;

namespace {

struct Counts {
  long news = 0, mallocs = 0;
};

const bd::Design& polynomial_design() {
  static const bd::Design d = [] {
    const bd::DesignResult r =
        bd::synthesize(bd::load_config(std::string(BOOSTDESIGN_SOURCE_DIR) + "/configs/polynomial.json"));
    EXPECT_EQ(r.status, bd::DesignStatus::Done) << r.message;
    return r.design;
  }();
  return d;
}

// The paper's design with the whole measurement chain (docs/plant.md "Measurement chain"): ADCs,
// a mid-period sample, a two-period decision delay (the ring of pending decisions), a comparator
// delay for the event-located runs and per-channel density noise.
const bd::Design& measured_design() {
  static const bd::Design d = [] {
    bd::Design m = bd::testing::paper_design();
    bd::MeasurementSettings& ms = m.config.measurement;
    ms.given = true;
    ms.iL = {12, 128.0};
    ms.vo = {12, 512.0};
    ms.sample_phase = 0.5;
    ms.delay_s = 2.0 * m.config.simulation.controller_period_s;
    ms.comparator_delay_s = 130e-9;
    ms.noise_density_iL = 1e-5;
    ms.noise_density_vo = 1e-5;
    ms.bandwidth_Hz = 1e6;
    return m;
  }();
  return d;
}

// The same with a 100 ns dead time and 0.7 V body diodes (docs/plant.md §1): the dead time's end and
// the body diodes' events are located out of line, twice a switching period.
const bd::Design& dead_time_design() {
  static const bd::Design d = [] {
    bd::Design m = measured_design();
    m.config.circuit.parasitics.t_dead_s = 100e-9;
    m.config.circuit.parasitics.v_f_V = 0.7;
    return m;
  }();
  return d;
}

// Heap allocations made by one simulate() of S2 over t_end (no output sink).
Counts allocations_for(const bd::Design& d, double t_end_s, bool noise, bool event_located,
                       bd::SimEngine engine = bd::SimEngine::FixedStep) {
  const bd::Scenario s2 = bd::scenario_s2(d.config.circuit);
  bd::SimOptions o;
  o.t_end_s = t_end_s;
  o.noise = noise;
  o.event_located = event_located;
  if (engine == bd::SimEngine::Exact) o.engine = engine;
  const long new0 = g_new.load(), malloc0 = g_malloc.load();
  const bd::SimResult r = bd::simulate(d, s2, o);
  const Counts n{g_new.load() - new0, g_malloc.load() - malloc0};
  EXPECT_EQ(r.status, bd::SimStatus::Completed) << r.message;
  return n;
}

}  // namespace

TEST(SimAllocation, StepLoopAllocatesNothingWhateverTheHorizon) {
  // Synthesize outside the counted region.
  const std::pair<const char*, const bd::Design*> designs[] = {{"paper (constant model)", &bd::testing::paper_design()},
                                                               {"polynomial model", &polynomial_design()},
                                                               {"paper with measurement chain", &measured_design()},
                                                               {"paper with measurement chain and dead time", &dead_time_design()}};
  for (const auto& [name, design] : designs)
    for (const bool noise : {false, true})
      for (const bool event_located : {false, true}) {
        // 0.02 s and 0.08 s stay inside S2's first segment (0.1 s), so the segment list is the same.
        const Counts short_run = allocations_for(*design, 0.02, noise, event_located);
        const Counts long_run = allocations_for(*design, 0.08, noise, event_located);
        std::cout << "[figure] allocations, " << name << ", noise " << noise << ", event-located " << event_located
                  << ": new " << short_run.news << " / malloc " << short_run.mallocs << " for 0.4 M steps, new "
                  << long_run.news << " / malloc " << long_run.mallocs << " for 1.6 M steps\n";
        const std::string what = std::string(name) + ", noise " + std::to_string(noise) + ", event-located " +
                                 std::to_string(event_located);
        EXPECT_EQ(long_run.news, short_run.news) << what;
        EXPECT_EQ(long_run.mallocs, short_run.mallocs) << what;
        EXPECT_GT(short_run.news, 0) << what;  // the counter does count (set-up allocates)
      }
  // The exact engine (noise-free: it refuses noise), on its 6-state path (constant model) and its
  // dynamic-size path (polynomial model).
  for (const auto& [name, design] : {designs[0], designs[1]}) {
    const Counts short_run = allocations_for(*design, 0.02, false, true, bd::SimEngine::Exact);
    const Counts long_run = allocations_for(*design, 0.08, false, true, bd::SimEngine::Exact);
    std::cout << "[figure] allocations, " << name << ", exact engine: new " << short_run.news << " / malloc "
              << short_run.mallocs << " for 0.02 s, new " << long_run.news << " / malloc " << long_run.mallocs
              << " for 0.08 s\n";
    EXPECT_EQ(long_run.news, short_run.news) << name << ", exact engine";
    EXPECT_EQ(long_run.mallocs, short_run.mallocs) << name << ", exact engine";
    EXPECT_GT(short_run.news, 0) << name << ", exact engine";
  }
  if (!BOOSTDESIGN_COUNT_MALLOC) GTEST_SKIP() << "skipped: malloc counting under a sanitizer (it owns malloc)";
  // The malloc counter counts too: a direct call is seen.
  const long before = g_malloc.load();
  void* volatile p = std::malloc(16);
  std::free(p);
  EXPECT_EQ(g_malloc.load() - before, 1);
}
