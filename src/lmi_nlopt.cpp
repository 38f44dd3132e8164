// The analytic center again, by an independent route (DESIGN.md §3, cross-check and
// fallback): NLopt's LD_LBFGS on the same barrier with the normalization eliminated,
//   P̃_{n-1,n-1} = 1 - Σ_{i<n-1} P̃_ii,
// so the search is unconstrained in the other n(n+1)/2 - 1 entries, preconditioned by the
// exact Hessian at the phase-1 start. Outside the barrier's domain the objective is +∞,
// which LBFGS's line search treats as a failed step and backs off from. The answer is
// accepted only when its Newton decrement shows it is the center.
#include <cmath>
#include <vector>

#include "lmi.hpp"
#include "lmi_barrier.hpp"
#include "lmi_nlopt.hpp"
#include "solver_module.hpp"

namespace boostdesign {

namespace {

// In the preconditioned coordinates u the Hessian is ≈ I, so |Δu| is ≈ the Newton decrement.
constexpr double kNloptXtolAbs = 1e-11;
constexpr double kNloptFtolRel = 1e-15;
constexpr int kNloptMaxEval = 5000;

struct EliminatedBarrier {
  const detail::ScaledLmi* s = nullptr;
  detail::AffineBlocks blocks;
  MatrixXd N;   // x = e_last + N z: z is x without its last entry, the (n-1, n-1) diagonal one
  VectorXd z0;  // start
  MatrixXd R;   // z = z0 + R u with R = L^-T, L L' = N' ∇²φ(x0) N: unit Hessian at the start
  int evaluations = 0;
  detail::BarrierEval eval;     // of the last objective call
  detail::BarrierWorkspace ws;  // its scratch storage

  VectorXd full(const double* u) const {
    const int dim = static_cast<int>(z0.size());
    const VectorXd z = z0 + R * Eigen::Map<const VectorXd>(u, dim);
    VectorXd x = N * z;
    x(s->m - 1) += 1.0;
    return x;
  }
};

double objective(unsigned dim, const double* u, double* grad, void* data) {
  auto* p = static_cast<EliminatedBarrier*>(data);
  ++p->evaluations;
  const VectorXd x = p->full(u);
  detail::BarrierEval& e = p->eval;
  detail::evaluate_barrier(p->blocks, x, grad != nullptr ? 1 : 0, e, p->ws);
  if (!e.in_domain) {
    if (grad != nullptr)
      for (unsigned k = 0; k < dim; ++k) grad[k] = 0.0;
    return HUGE_VAL;
  }
  if (grad != nullptr) Eigen::Map<VectorXd>(grad, dim) = p->R.transpose() * (p->N.transpose() * e.gradient);
  return e.value;
}

}  // namespace

LmiSolution solvers::analytic_center_nlopt(const LmiProblem& problem) {
  const detail::CenterStart start = detail::start_center_solve(problem, "nlopt:LD_LBFGS");
  if (start.done) return start.sol;
  LmiSolution sol = start.sol;
  const detail::ScaledLmi& s = start.s;
  const VectorXd& x0 = start.x0;
  const long long t0 = start.t0_ns;

  EliminatedBarrier f;
  f.s = &s;
  f.blocks = detail::center_blocks(s);
  const int dim = s.m - 1;
  f.N = detail::trace_plane_basis(s);
  f.z0 = x0.head(dim);
  // Preconditioning by the exact Hessian at the (central) phase-1 point: LBFGS is not
  // affine invariant and the barrier's Hessian spans orders of magnitude near ᾱ.
  const detail::BarrierEval e0 = detail::evaluate_barrier(f.blocks, x0, 2);
  Eigen::LLT<MatrixXd> llt(f.N.transpose() * e0.hessian * f.N);
  if (!e0.in_domain || llt.info() != Eigen::Success) {
    sol.message = "the barrier's Hessian at the phase-1 point is not positive definite";
    sol.solver.status = "not run";
    detail::finish_solution(problem, s, x0, sol);
    sol.solver.time_s = detail::seconds_since(t0);
    return sol;
  }
  f.R = llt.matrixU().solve(MatrixXd::Identity(dim, dim));  // L^-T = U^-1
  detail::NloptHandle opt(nlopt_create(NLOPT_LD_LBFGS, static_cast<unsigned>(dim)));
  std::vector<double> u(static_cast<size_t>(dim), 0.0);
  nlopt_result r = NLOPT_FAILURE;
  double fmin = HUGE_VAL;
  if (opt) {
    nlopt_set_min_objective(opt.get(), objective, &f);
    nlopt_set_xtol_abs1(opt.get(), kNloptXtolAbs);
    nlopt_set_ftol_rel(opt.get(), kNloptFtolRel);
    nlopt_set_maxeval(opt.get(), kNloptMaxEval);
    r = nlopt_optimize(opt.get(), u.data(), &fmin);
  }
  sol.solver.status = detail::nlopt_result_text(r);
  sol.solver.iterations = f.evaluations;
  // NLopt's own stop reason (ROUNDOFF_LIMITED is common at a barrier's minimum) is not
  // trusted alone: the point must also be centered (Newton decrement, DESIGN.md §3).
  const VectorXd x = f.full(u.data());
  const double decrement2 = detail::centering_decrement2(s, x);
  const bool converged = (r > 0 || r == NLOPT_ROUNDOFF_LIMITED) && std::isfinite(fmin) &&
                         decrement2 <= detail::kCenteredDecrement2;
  sol.status = converged ? LmiStatus::Solved : LmiStatus::SolverFailure;
  sol.message = converged ? "analytic center found"
                          : std::string("NLopt stopped away from the center: ") + sol.solver.status;
  detail::finish_solution(problem, s, converged ? x : x0, sol);
  sol.solver.time_s = detail::seconds_since(t0);
  return sol;
}

namespace detail {

const char* nlopt_result_text(nlopt_result r) {
  switch (r) {
    case NLOPT_SUCCESS: return "NLOPT_SUCCESS";
    case NLOPT_STOPVAL_REACHED: return "NLOPT_STOPVAL_REACHED";
    case NLOPT_FTOL_REACHED: return "NLOPT_FTOL_REACHED";
    case NLOPT_XTOL_REACHED: return "NLOPT_XTOL_REACHED";
    case NLOPT_MAXEVAL_REACHED: return "NLOPT_MAXEVAL_REACHED";
    case NLOPT_MAXTIME_REACHED: return "NLOPT_MAXTIME_REACHED";
    case NLOPT_FAILURE: return "NLOPT_FAILURE";
    case NLOPT_INVALID_ARGS: return "NLOPT_INVALID_ARGS";
    case NLOPT_OUT_OF_MEMORY: return "NLOPT_OUT_OF_MEMORY";
    case NLOPT_ROUNDOFF_LIMITED: return "NLOPT_ROUNDOFF_LIMITED";
    case NLOPT_FORCED_STOP: return "NLOPT_FORCED_STOP";
    default: return "unknown";
  }
}

}  // namespace detail

}  // namespace boostdesign
