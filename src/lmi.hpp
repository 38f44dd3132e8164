// Polytopic Lyapunov LMI (DESIGN.md §3): find P = P' ≻ 0 with
//   A_v' P + P A_v + 2 α P ≺ 0   for every vertex matrix A_v,
// as the analytic center of the feasible set (log-barrier), solved with Ipopt, cross-checked
// with NLopt, and certified by an independent eigenvalue computation.
// General in the state dimension n and the number of vertices.
//
// Scaled formulation. With T = diag(state_scale) and ω = time_scale_per_s the solvers work on
//   Â_v = T^-1 (A_v + α I) T / ω,   P̃ = T' P T,
// because (A+αI)'P + P(A+αI) = T^-T (Â_v' P̃ + P̃ Â_v) T^-1 · ω (a congruence and a positive
// factor: same signs of eigenvalues). The unknowns are the n(n+1)/2 entries of P̃, the
// normalization is trace(P̃) = 1, and the answer is mapped back as P = T^-T P̃ T^-1.
//
// Thread safety: every function is reentrant. The one mutable state is per thread: the phase-1
// deep point of the last problem (lmi_barrier.cpp deep_start), a pure function of the problem,
// so a solve's result does not depend on what ran before it. Ipopt 3.11's MUMPS
// linear solver is not reentrant, so the Ipopt solve itself is serialised by one mutex;
// everything else (phase 1, bisection, NLopt, certificates) runs concurrently.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

#include "boostdesign/design_types.hpp"

namespace boostdesign {

// Independent check in physical units (Eigen's self-adjoint eigen solver).
Certificate certify(const MatrixXd& P, const std::vector<MatrixXd>& vertices, double alpha_per_s);

// The two solvers below and optimize_fast_sliding run in the solver module, loaded on the first
// call (solver_module.hpp); without it they return SolverFailure saying why.
// Analytic center with Ipopt (TNLP, exact gradient and Hessian), started from phase 1.
LmiSolution solve_analytic_center_ipopt(const LmiProblem& problem);
// The same barrier problem solved independently with NLopt (LD_LBFGS; the normalization is
// eliminated by writing the last diagonal entry of P̃ as 1 minus the others).
LmiSolution solve_analytic_center_nlopt(const LmiProblem& problem);

// Phase 1 (the strictly feasible start, DESIGN.md §3): the barrier method on
//   min s over (P̃, s)  s.t.  trace P̃ = 1,  P̃ ≻ 0,  Â_v'P̃ + P̃Â_v ≺ s I  for all v.
// Feasible iff s* < 0. It stops at the first iterate with s < 0 (re-checked by eigenvalues)
// or when the duality-gap bound proves s* ≥ 0.
struct FeasibilityResult {
  bool feasible = false;
  bool conclusive = false; // false: numerical trouble, neither feasibility nor infeasibility shown
  double max_eig = 0.0;    // max_v λ_max(Â_v'P̃ + P̃Â_v) at P_scaled (< 0 when feasible)
  // When phase 1 proves infeasibility: its lower bound on min over P̃ (trace 1) of that
  // maximum (> 0); 0 otherwise.
  double min_max_eig_lower = 0.0;
  MatrixXd P_scaled;       // a strictly feasible point when feasible (trace 1)
  int iterations = 0;      // Newton steps
  std::string message;
};
FeasibilityResult find_feasible_point(const LmiProblem& problem);

// Largest feasible α (ᾱ) by bisection on the feasibility problem (phase 1 above).
// Bracket: α = 0 below (if infeasible there, feasible_at_zero = false and ᾱ = 0), and
// above the smallest single-vertex bound min_v(-max Re λ(A_v)): for α at or beyond it
// some A_v + αI has an eigenvalue with Re ≥ 0, so no P exists (Lyapunov). The bisection
// stops when (upper - lower) ≤ rel_tol · upper.
inline constexpr double kDecayRateRelTolDefault = 1e-5;
DecayRateBound max_decay_rate(const LmiProblem& problem, double rel_tol = kDecayRateRelTolDefault);

// ‖P_a - P_b‖_F / ‖P_b‖_F.
double relative_difference(const MatrixXd& P_a, const MatrixXd& P_b);

// Diagnostics of the scaled barrier (tests and reports). The unknown vector lists the
// entries of P̃ column by column over the upper triangle: (0,0), (0,1), (1,1), (0,2), ...
struct BarrierDerivatives {
  bool in_domain = false;  // P̃ ≻ 0 and every scaled LMI ≺ 0
  double value = 0.0;      // -log det P̃ - Σ_v log det(-(Â_v'P̃ + P̃Â_v))
  VectorXd gradient;       // n(n+1)/2
  MatrixXd hessian;        // n(n+1)/2 square
};
BarrierDerivatives analytic_center_barrier(const LmiProblem& problem, const VectorXd& entries);
VectorXd symmetric_entries(const MatrixXd& S);                 // upper triangle, order above
MatrixXd symmetric_from_entries(const VectorXd& entries, int n);

}  // namespace boostdesign
