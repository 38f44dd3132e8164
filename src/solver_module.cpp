// The solver module's entry point (solver_module.hpp): the table the loader reads. Compiled
// into libboostdesign_solvers.so only, whose version script exports this symbol alone.
#include "solver_module.hpp"

extern "C" {
__attribute__((visibility("default"))) extern const boostdesign::solvers::ModuleApi boostdesign_solver_module_api;
const boostdesign::solvers::ModuleApi boostdesign_solver_module_api = {
    boostdesign::solvers::kModuleAbiVersion,
    sizeof(boostdesign::LmiProblem),
    sizeof(boostdesign::LmiSolution),
    sizeof(boostdesign::FastSlidingResult),
    sizeof(boostdesign::Circuit),
    &boostdesign::solvers::analytic_center_ipopt,
    &boostdesign::solvers::analytic_center_nlopt,
    &boostdesign::solvers::fast_sliding,
};
}
