// Private: the interface between the library and its solver module, libboostdesign_solvers.so
// (Ipopt, NLopt and the code that calls them: lmi_ipopt.cpp, lmi_nlopt.cpp, fast_sliding.cpp).
// The executable does not link the solver stack (Ipopt, MUMPS, LAPACK, BLAS, gfortran, scotch
// ... about 15 shared libraries): the library dlopens the module on the first solve
// (solver_loader.cpp), so a command that solves no LMI (--version, --help, simulate) starts
// without mapping or relocating any of them.
//
// The public entry points keep their names and declarations (lmi.hpp, fast_sliding.hpp); they
// forward through the module's table below. When the module cannot be loaded they return
// LmiStatus::SolverFailure with a message that starts with kModuleNotLoaded and says why, so
// the CLI exits 4 (solver failure).
//
// Where the module is looked for, first found wins:
//   1. $BOOSTDESIGN_SOLVER_MODULE, when set and not empty (a path; then only there);
//   2. the executable's own directory (readlink /proc/self/exe), where the build puts it;
//   3. the build tree's path compiled in by CMake (tests and benchmarks live in subdirectories).
//
// With the CMake option BOOSTDESIGN_SOLVER_MODULE off (the sanitizer builds' default) there is no
// module: the solvers are linked in and solver_linked.cpp calls them directly.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

#include "boostdesign/design_types.hpp"
#include "boostdesign/model.hpp"
#include "fast_sliding.hpp"
#include "lmi.hpp"

namespace boostdesign {

namespace solvers {

// The implementations, compiled into the module only.
LmiSolution analytic_center_ipopt(const LmiProblem& problem);
LmiSolution analytic_center_nlopt(const LmiProblem& problem);
FastSlidingResult fast_sliding(const Circuit& c, const LmiProblem& problem, const LmiSolution& center,
                               const std::vector<Vector2>& points, double margin_rel);

// Raised whenever the table or a type that crosses it changes. The loader also compares the
// sizes of those types, so a module left over from another build is refused, not called.
inline constexpr int kModuleAbiVersion = 1;

struct ModuleApi {
  int abi_version;
  std::size_t sizeof_problem;
  std::size_t sizeof_solution;
  std::size_t sizeof_fast_sliding;
  std::size_t sizeof_circuit;
  LmiSolution (*analytic_center_ipopt)(const LmiProblem&);
  LmiSolution (*analytic_center_nlopt)(const LmiProblem&);
  FastSlidingResult (*fast_sliding)(const Circuit&, const LmiProblem&, const LmiSolution&,
                                    const std::vector<Vector2>&, double);
};

inline constexpr const char* kModuleFileName = "libboostdesign_solvers.so";
// The one symbol the module exports (a const ModuleApi).
inline constexpr const char* kModuleSymbol = "boostdesign_solver_module_api";
inline constexpr const char* kModuleNotLoaded = "solver module not loaded";

}  // namespace solvers

// Loads the module now if it is not loaded yet (thread-safe, once per process: a failure is
// not retried). Returns "" when it is loaded, else the reason. The sweep calls it before it
// forks its workers, so they inherit the mapping instead of each loading it.
const std::string& load_solver_module();
// The path the module was loaded from ("" when it is not loaded).
const std::string& solver_module_path();

}  // namespace boostdesign
