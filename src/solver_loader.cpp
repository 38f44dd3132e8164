// Loads the solver module on first use and forwards the solver entry points to it
// (solver_module.hpp says why and where it is looked for).
#include <dlfcn.h>
#include <unistd.h>

#include <climits>
#include <cstdlib>
#include <string>
#include <vector>

#include "solver_module.hpp"

#ifndef BOOSTDESIGN_SOLVER_MODULE_BUILD_PATH
#error "BOOSTDESIGN_SOLVER_MODULE_BUILD_PATH (the build tree's libboostdesign_solvers.so) is set by CMake"
#endif

namespace boostdesign {

namespace {

struct LoadedModule {
  const solvers::ModuleApi* api = nullptr;
  std::string path;
  std::string error;  // "" when loaded
};

std::string executable_dir() {
  char buf[PATH_MAX];
  const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof buf);
  if (n <= 0 || static_cast<std::size_t>(n) >= sizeof buf) return {};
  const std::string exe(buf, static_cast<std::size_t>(n));
  const std::size_t slash = exe.rfind('/');
  return slash == std::string::npos ? std::string() : exe.substr(0, slash);
}

std::vector<std::string> candidate_paths() {
  const char* env = std::getenv("BOOSTDESIGN_SOLVER_MODULE");
  if (env != nullptr && *env != '\0') return {env};
  std::vector<std::string> paths;
  const std::string dir = executable_dir();
  if (!dir.empty()) paths.push_back(dir + "/" + solvers::kModuleFileName);
  const std::string built = BOOSTDESIGN_SOLVER_MODULE_BUILD_PATH;
  if (paths.empty() || built != paths.front()) paths.push_back(built);
  return paths;
}

// Why the table is unusable ("" when it is usable).
std::string check_api(const solvers::ModuleApi& api) {
  if (api.abi_version != solvers::kModuleAbiVersion)
    return "interface version " + std::to_string(api.abi_version) + ", expected " +
           std::to_string(solvers::kModuleAbiVersion) + " (a module from another build)";
  if (api.sizeof_problem != sizeof(LmiProblem) || api.sizeof_solution != sizeof(LmiSolution) ||
      api.sizeof_fast_sliding != sizeof(FastSlidingResult) || api.sizeof_circuit != sizeof(Circuit))
    return "its types differ in size from this program's (a module from another build)";
  if (api.analytic_center_ipopt == nullptr || api.analytic_center_nlopt == nullptr || api.fast_sliding == nullptr)
    return "its table has empty entries";
  return {};
}

LoadedModule load() {
  LoadedModule m;
  std::string tried;
  for (const std::string& path : candidate_paths()) {
    if (!tried.empty()) tried += "; ";
    if (::access(path.c_str(), F_OK) != 0) {
      tried += path + ": no such file";
      continue;
    }
    // A missing dependency (libipopt.so.1 ...) fails here in either mode, and the module itself is
    // linked with -z now, so a symbol it lacks fails here too. RTLD_LAZY leaves the solver stack's
    // own internal calls (Ipopt, MUMPS, gfortran, BLAS: thousands) to be bound on first use: a
    // third of synth's start-up instructions (docs, README "Process start").
    void* handle = ::dlopen(path.c_str(), RTLD_LAZY | RTLD_LOCAL);
    if (handle == nullptr) {
      const char* why = ::dlerror();
      tried += why != nullptr ? std::string(why) : path + ": dlopen failed";
      continue;
    }
    const auto* api = static_cast<const solvers::ModuleApi*>(::dlsym(handle, solvers::kModuleSymbol));
    const std::string bad = api == nullptr ? std::string("no symbol ") + solvers::kModuleSymbol : check_api(*api);
    if (!bad.empty()) {
      tried += path + ": " + bad;
      ::dlclose(handle);
      continue;
    }
    // Never closed: the solvers keep thread_local state and Ipopt's MUMPS global state.
    m.api = api;
    m.path = path;
    return m;
  }
  m.error = std::string(solvers::kModuleNotLoaded) + " (" + solvers::kModuleFileName + "; set " +
            "BOOSTDESIGN_SOLVER_MODULE to its path): " + tried;
  return m;
}

const LoadedModule& module() {
  static const LoadedModule m = load();
  return m;
}

LmiSolution unavailable(const char* solver_name) {
  LmiSolution sol;
  sol.status = LmiStatus::SolverFailure;
  sol.solver.name = solver_name;
  sol.solver.status = solvers::kModuleNotLoaded;
  sol.message = module().error;
  return sol;
}

}  // namespace

const std::string& load_solver_module() { return module().error; }
const std::string& solver_module_path() { return module().path; }

LmiSolution solve_analytic_center_ipopt(const LmiProblem& problem) {
  const solvers::ModuleApi* api = module().api;
  return api != nullptr ? api->analytic_center_ipopt(problem) : unavailable("ipopt");
}

LmiSolution solve_analytic_center_nlopt(const LmiProblem& problem) {
  const solvers::ModuleApi* api = module().api;
  return api != nullptr ? api->analytic_center_nlopt(problem) : unavailable("nlopt:LD_LBFGS");
}

FastSlidingResult optimize_fast_sliding(const Circuit& c, const LmiProblem& problem, const LmiSolution& center,
                                        const std::vector<Vector2>& points, double margin_rel) {
  const solvers::ModuleApi* api = module().api;
  if (api != nullptr) return api->fast_sliding(c, problem, center, points, margin_rel);
  FastSlidingResult out;
  out.status = LmiStatus::SolverFailure;
  out.margin_rel = margin_rel;
  out.solution = unavailable("nlopt:LN_COBYLA");
  out.message = module().error;
  return out;
}

}  // namespace boostdesign
