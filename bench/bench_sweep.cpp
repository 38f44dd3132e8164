// Sweep throughput (issue 5): points per second for a prefix of configs/sweeps/tolerance_1000.json
// (Monte Carlo samples of the paper circuit), with and without validation, at -j 1 (in process) and
// -j 2 (two worker processes), on the paper's config (sampled comparator with noise: its
// calibration simulates the noisy loop, ~0.5 s a point) and on its exact-engine variant.
// Run: boostdesign_bench --benchmark_filter=Sweep   (docs/sweeps.md "Speed" has the figures)
#include <benchmark/benchmark.h>
#include <sys/resource.h>

#include <filesystem>
#include <string>

#include "boostdesign/sweep.hpp"

namespace {

using namespace boostdesign;

// The study with its first `samples` samples: each sample's draw depends only on
// (seed, sample, key), so a shorter study is an exact prefix of the full one.
// CPU seconds (user + system) of this process and of its reaped children: run_sweep's -j N > 1
// workers are child processes, reaped before it returns.
double cpu_seconds() {
  double s = 0.0;
  for (int who : {RUSAGE_SELF, RUSAGE_CHILDREN}) {
    rusage u{};
    getrusage(who, &u);
    s += static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
  }
  return s;
}

SweepSpec study_prefix(std::uint64_t samples) {
  SweepSpec spec = load_sweep(std::string(BOOSTDESIGN_SOURCE_DIR) + "/configs/sweeps/tolerance_1000.json");
  spec.monte_carlo.samples = samples;
  return spec;
}

// Args: {threads, validate (0/1), points, exact (0/1)}. exact = 1: the base is the paper's
// design for the continuous comparator without noise on the exact engine (configs/paper_exact.json:
// periodic-orbit calibration, validation on the exact engine, issue 12).
void BM_Sweep(benchmark::State& state) {
  const auto threads = static_cast<unsigned>(state.range(0));
  const bool validate = state.range(1) != 0;
  const auto points = static_cast<std::uint64_t>(state.range(2));
  SweepSpec spec = study_prefix(points);
  if (state.range(3) != 0) {
    spec.name += "_exact";
    spec.base["name"] = "paper_exact";
    spec.base["simulation"] = {{"engine", "exact"}, {"noise", {{"power", 0}}}};
  }
  SweepOptions options;
  options.threads = threads;
  options.validate = validate;
  options.out_dir = (std::filesystem::temp_directory_path() / "boostdesign_bench_sweep").string();
  std::uint64_t passed = 0;
  // CPU time of this process and its workers: points per CPU second is the per-core figure,
  // robust to other load on a shared machine.
  const double cpu0 = cpu_seconds();
  for (auto _ : state) passed = run_sweep(spec, options).counts.passed;
  const double cpu_s = cpu_seconds() - cpu0;
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * points));
  state.counters["points_per_cpu_s"] = static_cast<double>(state.iterations() * points) / cpu_s;
  state.counters["points"] = static_cast<double>(points);
  state.counters["passed"] = static_cast<double>(passed);
  std::filesystem::remove_all(options.out_dir);
}

BENCHMARK(BM_Sweep)
    ->ArgNames({"threads", "validate", "points", "exact"})
    ->Args({1, 0, 40, 0})
    ->Args({2, 0, 40, 0})
    ->Args({1, 1, 10, 0})
    ->Args({2, 1, 10, 0})
    ->Args({1, 0, 1000, 1})
    ->Args({2, 0, 1000, 1})
    ->Args({1, 1, 200, 1})
    ->Args({2, 1, 200, 1})
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace
