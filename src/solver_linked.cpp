// The solver entry points with the solvers linked into the library (CMake option
// BOOSTDESIGN_SOLVER_MODULE off, the default of sanitizer builds): direct calls, nothing to load.
// solver_loader.cpp is the default, which loads them from the module (solver_module.hpp).
#include "solver_module.hpp"

namespace boostdesign {

namespace {
const std::string& nothing() {
  static const std::string empty;
  return empty;
}
}  // namespace

const std::string& load_solver_module() { return nothing(); }
const std::string& solver_module_path() { return nothing(); }

LmiSolution solve_analytic_center_ipopt(const LmiProblem& problem) { return solvers::analytic_center_ipopt(problem); }

LmiSolution solve_analytic_center_nlopt(const LmiProblem& problem) { return solvers::analytic_center_nlopt(problem); }

FastSlidingResult optimize_fast_sliding(const Circuit& c, const LmiProblem& problem, const LmiSolution& center,
                                        const std::vector<Vector2>& points, double margin_rel) {
  return solvers::fast_sliding(c, problem, center, points, margin_rel);
}

}  // namespace boostdesign
