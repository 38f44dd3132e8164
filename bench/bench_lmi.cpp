// LMI module speed on the paper circuit (DESIGN.md §3, §4b; issue 2 target: the whole synth,
// ᾱ included, under 5 ms): analytic center by Ipopt and by NLopt, phase 1 alone, the ᾱ
// bisection, fast-sliding, and the LMI part of synth in the order design.cpp runs it.
// Run: boostdesign_bench --benchmark_filter=Lmi
#include <benchmark/benchmark.h>

#include "boost_lmi.hpp"
#include "fast_sliding.hpp"
#include "lmi.hpp"
#include "paper_circuit.hpp"
#include "sliding.hpp"

namespace {

using namespace boostdesign;

using boostdesign::testing::paper_circuit;

constexpr double kPaperAlpha = 40.0;  // 1/s

void BM_LmiIpoptAnalyticCenter(benchmark::State& state) {
  const LmiProblem problem = boost_lmi_problem(paper_circuit(), kPaperAlpha);
  int iterations = 0;
  for (auto _ : state) {
    const LmiSolution sol = solve_analytic_center_ipopt(problem);
    iterations = sol.solver.iterations;
    benchmark::DoNotOptimize(sol.P.data());
  }
  state.counters["ipopt_iterations"] = iterations;
}
BENCHMARK(BM_LmiIpoptAnalyticCenter)->Unit(benchmark::kMicrosecond);

void BM_LmiNloptAnalyticCenter(benchmark::State& state) {
  const LmiProblem problem = boost_lmi_problem(paper_circuit(), kPaperAlpha);
  int evaluations = 0;
  for (auto _ : state) {
    const LmiSolution sol = solve_analytic_center_nlopt(problem);
    evaluations = sol.solver.iterations;
    benchmark::DoNotOptimize(sol.P.data());
  }
  state.counters["nlopt_evaluations"] = evaluations;
}
BENCHMARK(BM_LmiNloptAnalyticCenter)->Unit(benchmark::kMicrosecond);

void BM_LmiPhase1(benchmark::State& state) {
  const LmiProblem problem = boost_lmi_problem(paper_circuit(), kPaperAlpha);
  int steps = 0;
  for (auto _ : state) {
    const FeasibilityResult f = find_feasible_point(problem);
    steps = f.iterations;
    benchmark::DoNotOptimize(f.max_eig);
  }
  state.counters["newton_steps"] = steps;
}
BENCHMARK(BM_LmiPhase1)->Unit(benchmark::kMicrosecond);

void BM_LmiAlphaMaxBisection(benchmark::State& state) {
  const LmiProblem problem = boost_lmi_problem(paper_circuit(), kPaperAlpha);
  DecayRateBound bound;
  for (auto _ : state) {
    bound = max_decay_rate(problem);
    benchmark::DoNotOptimize(bound.alpha_max_per_s);
  }
  state.counters["bisection_steps"] = bound.bisection_steps;
  state.counters["newton_steps"] = bound.newton_steps;
}
BENCHMARK(BM_LmiAlphaMaxBisection)->Unit(benchmark::kMicrosecond);

void BM_LmiFastSliding(benchmark::State& state) {
  const Circuit c = paper_circuit();
  const LmiProblem problem = boost_lmi_problem(c, kPaperAlpha);
  const LmiSolution center = solve_analytic_center_ipopt(problem);
  const std::vector<Vector2> points = report_points(c);
  int evaluations = 0;
  for (auto _ : state) {
    const FastSlidingResult r = optimize_fast_sliding(c, problem, center, points, 1e-6);
    evaluations = r.solution.solver.iterations;
    benchmark::DoNotOptimize(r.slowest_pole_per_s);
  }
  state.counters["cobyla_evaluations"] = evaluations;
}
BENCHMARK(BM_LmiFastSliding)->Unit(benchmark::kMicrosecond);

// ᾱ, Ipopt center, NLopt cross-check and fast-sliding, as synth does them.
void BM_LmiSynthPart(benchmark::State& state) {
  const Circuit c = paper_circuit();
  const std::vector<Vector2> points = report_points(c);
  for (auto _ : state) {
    const LmiProblem problem = boost_lmi_problem(c, kPaperAlpha);
    const DecayRateBound bound = max_decay_rate(problem);
    const LmiSolution center = solve_analytic_center_ipopt(problem);
    const LmiSolution cross = solve_analytic_center_nlopt(problem);
    const FastSlidingResult fast = optimize_fast_sliding(c, problem, center, points, 1e-6);
    benchmark::DoNotOptimize(bound.alpha_max_per_s);
    benchmark::DoNotOptimize(relative_difference(cross.P, center.P));
    benchmark::DoNotOptimize(fast.slowest_pole_per_s);
  }
}
BENCHMARK(BM_LmiSynthPart)->Unit(benchmark::kMicrosecond);

}  // namespace
