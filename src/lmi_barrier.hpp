// Private: the scaled LMI as an affine matrix function and its log-barrier (DESIGN.md §3).
//
// Unknowns: the n(n+1)/2 entries x of the symmetric per-unit matrix P̃, in the order
// (0,0), (0,1), (1,1), (0,2), (1,2), (2,2), ... (column by column, upper triangle), so
// P̃ = Σ_k x_k E_k with E_k = e_i e_j' + e_j e_i' (i < j) or e_i e_i' (i = j).
// Blocks that must be positive definite:
//   block 0:     P̃
//   block 1+v:   -(Â_v' P̃ + P̃ Â_v),  Â_v = T^-1 (A_v + α I) T / ω_base
// Each block is F_j(y) = F_j0 + Σ_k y_k F_jk, and the barrier is φ(y) = -Σ_j log det F_j(y).
#pragma once

#include <Eigen/Dense>
#include <vector>

#include "lmi.hpp"

namespace boostdesign::detail {

// F_j(y) = constant[j] + Σ_k y_k coefficient[j][k]; every F_j symmetric.
struct AffineBlocks {
  int num_vars = 0;
  std::vector<MatrixXd> constant;                  // F_j0
  std::vector<std::vector<MatrixXd>> coefficient;  // F_jk
  // Σ_j dim(F_j): the barrier parameter ν (gap bound ν/t of the barrier method).
  int barrier_degree() const;
};

struct BarrierEval {
  bool in_domain = false;  // every F_j(y) ≻ 0 (Cholesky succeeded)
  double value = 0.0;      // φ(y)
  VectorXd gradient;       // ∂φ/∂y_k = -Σ_j tr(F_j^-1 F_jk)
  MatrixXd hessian;        // ∂²φ/∂y_k∂y_l = Σ_j tr(F_j^-1 F_jk F_j^-1 F_jl)
};

// Scratch storage reused between evaluations (no allocation once sized).
struct BarrierWorkspace {
  // evaluate_barrier (Eigen kernels)
  MatrixXd Fm, L, Linv, Xm;
  std::vector<MatrixXd> Wm;
  Eigen::LLT<MatrixXd> llt;
  // evaluate_barrier_unrolled (column-major arrays)
  std::vector<double> F;  // F_j(y), then its Cholesky factor L (lower triangle)
  std::vector<double> X;  // L^-1 F_jk
  std::vector<double> W;  // W_k = L^-1 F_jk L^-T for every k (K blocks of n×n)
};

// order 0: value; 1: value and gradient; 2: value, gradient and Hessian. Returns in_domain.
bool evaluate_barrier(const AffineBlocks& blocks, const VectorXd& y, int order, BarrierEval& out,
                      BarrierWorkspace& ws);
// The same in plain loops, unrolled for n = 2 and 3, where Eigen's dynamic kernels spend more
// on set-up than on arithmetic; equal up to rounding. The bisection's feasibility tests use it
// (the solvers keep evaluate_barrier: their answers reach the golden headers bit for bit).
bool evaluate_barrier_unrolled(const AffineBlocks& blocks, const VectorXd& y, int order, BarrierEval& out,
                               BarrierWorkspace& ws);
BarrierEval evaluate_barrier(const AffineBlocks& blocks, const VectorXd& y, int order);

// The problem in per-unit coordinates.
struct ScaledLmi {
  int n = 0;                       // state dimension
  int m = 0;                       // n(n+1)/2 unknowns
  std::vector<MatrixXd> basis;     // E_k
  std::vector<MatrixXd> shifted;   // Â_v
  VectorXd trace_row;              // trace(P̃) = trace_row' x (1 on diagonal entries)
  VectorXd T;                      // state_scale
};
ScaledLmi make_scaled_lmi(const LmiProblem& problem);

// Index of entry (i, j), i ≤ j, in the unknown vector.
int entry_index(int i, int j);

MatrixXd to_matrix(const ScaledLmi& s, const VectorXd& x);
VectorXd to_vector(const ScaledLmi& s, const MatrixXd& P_scaled);

// Scaled LMI matrix of vertex v: Â_v' P̃ + P̃ Â_v (negative definite when feasible).
MatrixXd scaled_lmi_matrix(const ScaledLmi& s, int v, const MatrixXd& P_scaled);

// Blocks of the analytic-center barrier in the unknowns x.
AffineBlocks center_blocks(const ScaledLmi& s);
// Blocks of phase 1 in (x, s): P̃ ≻ 0 and s I - (Â_v' P̃ + P̃ Â_v) ≻ 0.
AffineBlocks phase1_blocks(const ScaledLmi& s);

// P = T^-T P̃ T^-1 (physical units).
MatrixXd to_physical(const ScaledLmi& s, const MatrixXd& P_scaled);

// The normalization stated in every solution, with the scale written exactly.
std::string normalization_text(const ScaledLmi& s);

// Whether the problem is well formed (sizes, finite entries, positive scales); the reason
// otherwise.
bool problem_is_well_formed(const LmiProblem& problem, std::string& reason);

// Phase 1 (DESIGN.md §3, strictly feasible start) by the barrier method:
//   minimize s over (x, s)   s.t.  trace P̃ = 1,  P̃ ≻ 0,  Â_v' P̃ + P̃ Â_v ≺ s I  (all v),
// with centering by equality-constrained damped Newton and t ← 20 t. Infeasible when the
// duality-gap bound proves s* ≥ s - ν/t ≥ 0, or when the gap falls below kPhase1GapTol
// (then s* ≥ -kPhase1GapTol: no strictly feasible P with a usable margin).
//   Phase1Goal::AnyPoint: stops at the first iterate with s < 0 (strictly feasible,
//     re-checked by eigenvalues): the bisection's feasibility test.
//   Phase1Goal::DeepPoint: goes on along the central path until s is within
//     kDeepGapRel·|s| of s*, so the start of the analytic-center solvers has nearly the
//     largest possible margin (and is itself a central point).
enum class Phase1Goal { AnyPoint, DeepPoint };
// warm_start: an optional normalised P̃ ≻ 0 to start from (else P̃ = I/n).
FeasibilityResult phase1(const ScaledLmi& s, Phase1Goal goal = Phase1Goal::AnyPoint,
                         const MatrixXd* warm_start = nullptr);

// Everything phase 1 allocates, kept between calls on problems of one size.
struct Phase1Workspace {
  BarrierWorkspace barrier;
  BarrierEval e, et;
  VectorXd y, a, d, trial, Hr, Ha;
  std::vector<double> H;  // Cholesky factor of the Newton system
};
// The same with the blocks given (blocks == phase1_blocks(s), possibly updated in place by
// the caller for a new α) and the scratch storage of the caller.
FeasibilityResult phase1(const ScaledLmi& s, const AffineBlocks& blocks, Phase1Goal goal,
                         const MatrixXd* warm_start, Phase1Workspace& ws);

inline constexpr double kDeepGapRel = 0.1;

inline constexpr double kPhase1GapTol = 1e-13;  // per-unit
inline constexpr int kNewtonMaxSteps = 500;     // total Newton steps, phase 1

// Smallest eigenvalue of every block at x (block 0: P̃, block 1+v: -LMI_v), by Eigen's
// self-adjoint eigen solver.
std::vector<double> block_min_eigenvalues(const ScaledLmi& s, const VectorXd& x);

}  // namespace boostdesign::detail

namespace boostdesign::detail {

// Fills P_scaled, P, normalization, barrier value and the certificate from the unknowns x,
// and downgrades status to SolverFailure when the certificate fails (DESIGN.md §3: a P that
// fails its certificate is never returned as Solved).
void finish_solution(const LmiProblem& problem, const ScaledLmi& s, const VectorXd& x,
                     LmiSolution& solution);

// Basis of the plane trace P̃ = 0 in the unknowns: x = e_last + N z (z: x without its last
// entry, the (n-1, n-1) diagonal one), so trace P̃ = 1 for every z. m × (m-1).
MatrixXd trace_plane_basis(const ScaledLmi& s);

// Squared Newton decrement λ² = g_z' H_z^-1 g_z of the analytic-center barrier on the plane
// trace P̃ = 1 at x (g_z = N'∇φ, H_z = N'∇²φ N). 0 exactly at the analytic center; +∞ outside
// the domain. ‖x - x_center‖ in the Hessian norm is ≈ λ when λ is small.
double centering_decrement2(const ScaledLmi& s, const VectorXd& x);
// A solution counts as the analytic center when λ² ≤ this.
inline constexpr double kCenteredDecrement2 = 1e-16;

// Seconds since `start` on the steady clock (SolverInfo::time_s only).
// The common start of every analytic-center solve (Ipopt and NLopt alike): input checks,
// per-unit scaling, the phase-1 deep point, and the n = 1 closed form. When `done`, `sol` is
// final (not well formed, infeasible, or n = 1); otherwise the solver starts from x0.
struct CenterStart {
  LmiSolution sol;
  ScaledLmi s;
  VectorXd x0;
  bool done = false;
  long long t0_ns = 0;
};
CenterStart start_center_solve(const LmiProblem& problem, const std::string& solver_name);

double seconds_since(long long start_ns);
long long now_ns();

}  // namespace boostdesign::detail
