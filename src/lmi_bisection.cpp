// ᾱ, the largest decay rate with a common P (DESIGN.md §3), by bisection on the phase-1
// feasibility problem. The problem's own alpha_per_s is ignored: α is the bisection variable.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "lmi.hpp"
#include "lmi_barrier.hpp"

namespace boostdesign {

namespace {

constexpr double kMinRelTol = 1e-12;  // below double-precision resolution of the test itself

FeasibilityResult feasibility_at(const LmiProblem& problem, double alpha_per_s, const MatrixXd* warm_start) {
  LmiProblem p = problem;
  p.alpha_per_s = alpha_per_s;
  return detail::phase1(detail::make_scaled_lmi(p), detail::Phase1Goal::AnyPoint, warm_start);
}

}  // namespace

DecayRateBound max_decay_rate(const LmiProblem& problem, double rel_tol) {
  DecayRateBound bound;
  std::string reason;
  if (!detail::problem_is_well_formed(problem, reason)) {
    bound.conclusive = false;
    bound.message = reason;
    return bound;
  }
  if (!(rel_tol > kMinRelTol)) rel_tol = kMinRelTol;

  // Upper bracket: vertex v alone admits a P exactly for α < -max Re λ(A_v) (Lyapunov).
  double single = std::numeric_limits<double>::infinity();
  for (const MatrixXd& A : problem.vertices) {
    Eigen::EigenSolver<MatrixXd> es(A, false);
    single = std::min(single, -es.eigenvalues().real().maxCoeff());
  }
  bound.alpha_single_vertex_per_s = single;
  if (!(single > 0.0)) {
    bound.alpha_upper_per_s = 0.0;
    bound.message = "a vertex matrix is not Hurwitz (max Re eigenvalue " +
                    std::to_string(-single) + " 1/s): no P exists even for alpha = 0";
    return bound;
  }

  const FeasibilityResult at_zero = feasibility_at(problem, 0.0, nullptr);
  bound.newton_steps += at_zero.iterations;
  bound.conclusive = at_zero.conclusive;
  if (!at_zero.feasible) {
    bound.alpha_upper_per_s = 0.0;
    bound.message = "no common P exists even for alpha = 0: " + at_zero.message;
    return bound;
  }
  bound.feasible_at_zero = true;

  double lo = 0.0;     // proven feasible
  double hi = single;  // proven infeasible
  // Each test starts from the last feasible P̃ (a normalised P̃ ≻ 0, near the next answer).
  MatrixXd warm = at_zero.P_scaled;
  while (hi - lo > rel_tol * hi) {
    const double mid = 0.5 * (lo + hi);
    const FeasibilityResult r = feasibility_at(problem, mid, &warm);
    ++bound.bisection_steps;
    bound.newton_steps += r.iterations;
    if (!r.conclusive) bound.conclusive = false;
    // An inconclusive test counts as infeasible, so alpha_max stays a proven value.
    if (r.feasible) {
      lo = mid;
      warm = r.P_scaled;
    } else
      hi = mid;
  }
  bound.alpha_max_per_s = lo;
  bound.alpha_upper_per_s = hi;
  bound.message = bound.conclusive ? "bisection converged"
                                   : "bisection converged; some phase-1 tests were inconclusive";
  return bound;
}

}  // namespace boostdesign
