// "fast-sliding" P objective (DESIGN.md §4b); the method is described in fast_sliding.hpp.
#include "fast_sliding.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "lmi_barrier.hpp"
#include "lmi_nlopt.hpp"
#include "sliding.hpp"
#include "solver_module.hpp"

namespace boostdesign {

namespace {

constexpr double kCobylaXtolRel = 1e-9;
constexpr double kCobylaFtolRel = 1e-12;
constexpr int kCobylaMaxEval = 4000;
constexpr double kCobylaInitialStep = 0.05;  // in P̃ entries (trace 1) and in |τ| relative
constexpr int kPullbackBisections = 60;
constexpr double kMaxMarginRel = 0.5;        // margin fractions must be in [0, kMaxMarginRel]

struct SearchData {
  const Circuit* circuit = nullptr;
  const detail::ScaledLmi* s = nullptr;
  const std::vector<Vector2>* points = nullptr;
  MatrixXd N;                 // x = e_last + N z
  std::vector<double> margins;  // required λ_min per block
  std::vector<double> scales;   // the center's λ_min per block (constraint scaling)
  double omega = 1.0;           // poles are searched as pole/ω (O(1))
  int evaluations = 0;

  VectorXd entries(const double* z) const {
    VectorXd x = N * Eigen::Map<const VectorXd>(z, N.cols());
    x(s->m - 1) += 1.0;
    return x;
  }
  Matrix2 physical(const VectorXd& x) const { return detail::to_physical(*s, detail::to_matrix(*s, x)); }
};

// Objective: τ (the last variable).
double objective(unsigned dim, const double* v, double* grad, void* data) {
  auto* d = static_cast<SearchData*>(data);
  ++d->evaluations;
  if (grad != nullptr)
    for (unsigned k = 0; k < dim; ++k) grad[k] = (k + 1 == dim) ? 1.0 : 0.0;
  return v[dim - 1];
}

// Constraints (≤ 0): pole_i/ω - τ for every point, then (margin_j - λ_min_j)/scale_j per block.
void constraints(unsigned, double* result, unsigned dim, const double* v, double*, void* data) {
  auto* d = static_cast<SearchData*>(data);
  const VectorXd x = d->entries(v);
  const double tau = v[dim - 1];
  const std::vector<double> mins = detail::block_min_eigenvalues(*d->s, x);
  unsigned r = 0;
  const bool positive = mins.front() > 0.0;
  const Matrix2 P = d->physical(x);
  for (const Vector2& p : *d->points) {
    // Outside P ≻ 0 the pole formula loses its meaning; the block constraints are violated
    // there anyway, so the pole constraint is just kept finite.
    const double pole = positive ? sliding_pole(*d->circuit, P, p) / d->omega : 0.0;
    result[r++] = std::isfinite(pole) ? pole - tau : 1.0;
  }
  for (size_t j = 0; j < mins.size(); ++j) result[r++] = (d->margins[j] - mins[j]) / d->scales[j];
}

bool satisfies_margins(const SearchData& d, const VectorXd& x) {
  const std::vector<double> mins = detail::block_min_eigenvalues(*d.s, x);
  for (size_t j = 0; j < mins.size(); ++j)
    if (!(mins[j] >= d.margins[j]) || !(mins[j] > 0.0)) return false;
  return true;
}

}  // namespace

FastSlidingResult solvers::fast_sliding(const Circuit& c, const LmiProblem& problem,
                                       const LmiSolution& center, const std::vector<Vector2>& points,
                                       double margin_rel) {
  const long long t0 = detail::now_ns();
  FastSlidingResult out;
  out.margin_rel = margin_rel;
  out.solution = center;
  out.solution.solver = SolverInfo{};
  out.solution.solver.name = "nlopt:LN_COBYLA";
  auto fail = [&](LmiStatus status, const std::string& why) {
    out.status = status;
    out.solution.status = status;
    out.message = why;
    out.solution.message = why;
    out.solution.solver.time_s = detail::seconds_since(t0);
    return out;
  };

  std::string reason;
  if (!detail::problem_is_well_formed(problem, reason)) return fail(LmiStatus::SolverFailure, reason);
  if (problem.vertices.front().rows() != 2)
    return fail(LmiStatus::SolverFailure, "fast-sliding needs the 2-state boost LMI");
  if (center.status != LmiStatus::Solved || center.P_scaled.rows() != 2 || center.P_scaled.cols() != 2)
    return fail(center.status == LmiStatus::Infeasible ? LmiStatus::Infeasible : LmiStatus::SolverFailure,
                "fast-sliding starts from a solved analytic center");
  if (points.empty()) return fail(LmiStatus::SolverFailure, "fast-sliding needs at least one operating point");
  if (!(margin_rel >= 0.0 && margin_rel <= kMaxMarginRel))
    return fail(LmiStatus::SolverFailure, "margin_rel must be in [0, 0.5]");

  const detail::ScaledLmi s = detail::make_scaled_lmi(problem);
  const VectorXd xc = detail::to_vector(s, center.P_scaled);
  SearchData d;
  d.circuit = &c;
  d.s = &s;
  d.points = &points;
  d.N = detail::trace_plane_basis(s);
  d.omega = problem.time_scale_per_s;
  d.scales = detail::block_min_eigenvalues(s, xc);
  for (double mu : d.scales) {
    if (!(mu > 0.0)) return fail(LmiStatus::SolverFailure, "the analytic center is not strictly feasible");
    d.margins.push_back(margin_rel * mu);
  }
  out.margins_scaled = d.margins;
  out.slowest_pole_center_per_s = slowest_sliding_pole(c, center.P, points);

  // Variables v = (z, τ), z: the entries of P̃ without the last diagonal one.
  const int nz = s.m - 1;
  const detail::BarrierEval e = detail::evaluate_barrier(detail::center_blocks(s), xc, 2);
  if (!e.in_domain) return fail(LmiStatus::SolverFailure, "the analytic center is outside the barrier's domain");
  const MatrixXd hz = d.N.transpose() * e.hessian * d.N;
  const unsigned dim = static_cast<unsigned>(nz + 1);
  std::vector<double> v(dim), lower(dim), upper(dim), step(dim);
  for (int k = 0; k < nz; ++k) {
    v[static_cast<size_t>(k)] = xc(k);
    const bool diagonal = s.trace_row(k) > 0.0;
    // Trace 1 and P̃ ⪰ 0 give 0 ≤ P̃_ii ≤ 1 and |P̃_ij| ≤ 1/2.
    lower[static_cast<size_t>(k)] = diagonal ? 0.0 : -0.5;
    upper[static_cast<size_t>(k)] = diagonal ? 1.0 : 0.5;
    // Inside the Dikin ellipsoid of the center ({z : dz' H_z dz ≤ 1} lies in the feasible
    // set): a first step that does not leave the set even when the set is thin (α near ᾱ).
    step[static_cast<size_t>(k)] = std::min(kCobylaInitialStep, 0.5 / std::sqrt(hz(k, k)));
  }
  const double tau0 = out.slowest_pole_center_per_s / d.omega;
  v[dim - 1] = tau0;
  lower[dim - 1] = -HUGE_VAL;
  upper[dim - 1] = HUGE_VAL;
  step[dim - 1] = kCobylaInitialStep * std::max(std::fabs(tau0), 1e-3);

  detail::NloptHandle opt(nlopt_create(NLOPT_LN_COBYLA, dim));
  if (!opt) return fail(LmiStatus::SolverFailure, "NLopt could not create LN_COBYLA");
  const unsigned num_constraints = static_cast<unsigned>(points.size() + d.scales.size());
  const std::vector<double> ctol(num_constraints, 0.0);
  nlopt_set_min_objective(opt.get(), objective, &d);
  nlopt_add_inequality_mconstraint(opt.get(), num_constraints, constraints, &d, ctol.data());
  nlopt_set_lower_bounds(opt.get(), lower.data());
  nlopt_set_upper_bounds(opt.get(), upper.data());
  nlopt_set_initial_step(opt.get(), step.data());
  nlopt_set_xtol_rel(opt.get(), kCobylaXtolRel);
  nlopt_set_ftol_rel(opt.get(), kCobylaFtolRel);
  nlopt_set_maxeval(opt.get(), kCobylaMaxEval);
  double fmin = HUGE_VAL;
  const nlopt_result r = nlopt_optimize(opt.get(), v.data(), &fmin);
  out.solution.solver.iterations = d.evaluations;
  out.solution.solver.status = detail::nlopt_result_text(r);

  // COBYLA's answer, pulled back toward the center until every margin holds (convex set).
  VectorXd x = xc;
  if (r > 0 || r == NLOPT_ROUNDOFF_LIMITED) {
    const VectorXd xs = d.entries(v.data());
    if (xs.allFinite() && satisfies_margins(d, xs)) {
      x = xs;
    } else if (xs.allFinite()) {
      double ok = 0.0, bad = 1.0;
      for (int b = 0; b < kPullbackBisections; ++b) {
        const double mid = 0.5 * (ok + bad);
        if (satisfies_margins(d, xc + mid * (xs - xc)))
          ok = mid;
        else
          bad = mid;
      }
      out.pullback = ok;
      x = xc + ok * (xs - xc);
    }
  }
  double slowest = slowest_sliding_pole(c, d.physical(x), points);
  if (!(slowest < out.slowest_pole_center_per_s)) {
    // Never worse than the center: keep it when the search found nothing faster.
    x = xc;
    slowest = out.slowest_pole_center_per_s;
    out.message = "no faster P found; the analytic center is kept";
  } else {
    out.message = "a faster certified P found inside the LMI set";
  }

  out.solution.status = LmiStatus::Solved;
  out.solution.message = out.message;
  detail::finish_solution(problem, s, x, out.solution);
  out.min_eig_scaled = detail::block_min_eigenvalues(s, x);
  out.slowest_pole_per_s = slowest;
  for (const Vector2& p : points) out.poles_per_s.push_back(sliding_pole(c, Matrix2(out.solution.P), p));
  out.status = out.solution.status;
  if (out.status != LmiStatus::Solved) out.message = out.solution.message;
  out.solution.solver.time_s = detail::seconds_since(t0);
  return out;
}

}  // namespace boostdesign
