// Polytopic Lyapunov LMI (DESIGN.md §3): find P = P' ≻ 0 with
//   A_v' P + P A_v + 2 α P ≺ 0   for every vertex matrix A_v,
// as the analytic center of the feasible set (log-barrier), solved with Ipopt, cross-checked
// with NLopt, and certified by an independent eigenvalue computation.
// General in the state dimension n and the number of vertices.
#pragma once

#include <Eigen/Dense>
#include <string>
#include <vector>

namespace boostdesign {

using Eigen::MatrixXd;
using Eigen::VectorXd;

struct LmiProblem {
  std::vector<MatrixXd> vertices;  // A_v, n×n, physical units
  double alpha_per_s = 0.0;        // required decay rate α ≥ 0
  VectorXd state_scale;            // T = diag(state_scale): per-unit bases (n), e.g. [I_base, V_base]
  double time_scale_per_s = 1.0;   // ω_base: the scaled problem uses (A + αI)/ω_base
};

enum class LmiStatus {
  Solved,          // analytic center found and certified
  Infeasible,      // no P exists for this α (phase 1 proved it: min max-eig ≥ 0)
  SolverFailure,   // the solver stopped without an answer (iterations, numerical trouble)
};
const char* to_string(LmiStatus s);

// Independent check in physical units (Eigen's self-adjoint eigen solver).
struct Certificate {
  double min_eig_P = 0.0;             // λ_min(P) (> 0 required)
  std::vector<double> max_eig_lmi;    // λ_max(A_v'P + P A_v + 2αP), one per vertex (< 0 required)
  bool valid = false;                 // every condition strictly satisfied
};
Certificate certify(const MatrixXd& P, const std::vector<MatrixXd>& vertices, double alpha_per_s);

struct SolverInfo {
  std::string name;       // "ipopt" or "nlopt:<algorithm>"
  std::string status;     // solver's own status text
  int iterations = 0;
  double time_s = 0.0;    // wall time of the solve (report only, never in outputs that must be byte-stable)
};

struct LmiSolution {
  LmiStatus status = LmiStatus::SolverFailure;
  MatrixXd P;             // physical units; normalization: trace(T' P T) = 1
  MatrixXd P_scaled;      // P̃ = T' P T, per-unit coordinates
  Certificate certificate;
  SolverInfo solver;
  double barrier_value = 0.0;  // objective at the solution (scaled problem)
  std::string message;         // human explanation on failure
};

// Analytic center with Ipopt (TNLP, exact gradient and Hessian). Phase 1 first.
LmiSolution solve_analytic_center_ipopt(const LmiProblem& problem);
// The same barrier problem solved independently with NLopt (normalization eliminated).
LmiSolution solve_analytic_center_nlopt(const LmiProblem& problem);

// Phase 1: min over P (trace-normalised, P ≻ 0) of max_v λ_max(scaled LMI). Feasible iff < 0.
struct FeasibilityResult {
  bool feasible = false;
  double max_eig = 0.0;    // best max eigenvalue found (scaled problem)
  MatrixXd P_scaled;       // a strictly feasible point when feasible
  int iterations = 0;
};
FeasibilityResult find_feasible_point(const LmiProblem& problem);

// Largest feasible α (ᾱ) by bisection on the feasibility problem, relative accuracy rel_tol.
struct DecayRateBound {
  double alpha_max_per_s = 0.0;
  double alpha_upper_per_s = 0.0;  // smallest α proven infeasible in the bisection
  int bisection_steps = 0;
};
DecayRateBound max_decay_rate(const LmiProblem& problem, double rel_tol = 1e-4);

// ‖P_a - P_b‖_F / ‖P_b‖_F.
double relative_difference(const MatrixXd& P_a, const MatrixXd& P_b);

}  // namespace boostdesign
