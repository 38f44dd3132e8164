// ᾱ, the largest decay rate with a common P (DESIGN.md §3), by bisection on the phase-1
// feasibility problem. The problem's own alpha_per_s is ignored: α is the bisection variable.
// A test may move an end of the bracket beyond the tested α: a feasible P̃ raises the lower
// end to (nearly) the α it certifies, an infeasibility proof lowers the upper end by what its
// bound implies; both ends stay proven.
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "lmi.hpp"
#include "lmi_barrier.hpp"

namespace boostdesign {

namespace {

constexpr double kMinRelTol = 1e-12;  // below double-precision resolution of the test itself

// The phase-1 test at any α for one problem: the scaled LMI and the phase-1 blocks are built
// once at α = 0 and shifted in place, since Â_v(α) = Â_v(0) + (α/ω) I changes every LMI
// block's coefficients by -(2α/ω) E_k and nothing else.
class ShiftedPhase1 {
 public:
  explicit ShiftedPhase1(const LmiProblem& problem) : omega_per_s_(problem.time_scale_per_s) {
    LmiProblem at_zero = problem;
    at_zero.alpha_per_s = 0.0;
    base_ = detail::make_scaled_lmi(at_zero);
    base_blocks_ = detail::phase1_blocks(base_);
    s_ = base_;
    blocks_ = base_blocks_;
  }

  FeasibilityResult test(double alpha_per_s, const MatrixXd* warm_start) {
    set_alpha(alpha_per_s);
    return detail::phase1(s_, blocks_, detail::Phase1Goal::AnyPoint, warm_start, ws_);
  }

  // The largest α that P̃ certifies, α_P = ω min_v λ_min(-(Â_v(0)'P̃ + P̃ Â_v(0)), 2 P̃)
  // (generalized eigenvalues: -(Â_v(α)'P̃ + P̃ Â_v(α)) ≻ 0 exactly for α < α_P).
  double certified_alpha(const MatrixXd& P_scaled) const {
    double alpha = std::numeric_limits<double>::infinity();
    for (const MatrixXd& Ah : base_.shifted) {
      const MatrixXd minus_lmi = -(Ah.transpose() * P_scaled + P_scaled * Ah);
      Eigen::GeneralizedSelfAdjointEigenSolver<MatrixXd> ges(minus_lmi, 2.0 * P_scaled, Eigen::EigenvaluesOnly);
      if (ges.info() != Eigen::Success) return -std::numeric_limits<double>::infinity();
      alpha = std::min(alpha, omega_per_s_ * ges.eigenvalues().minCoeff());
    }
    return alpha;
  }

  // Whether P̃ is strictly feasible at α by the eigenvalue check phase 1 uses itself.
  bool strictly_feasible(double alpha_per_s, const MatrixXd& P_scaled) {
    set_alpha(alpha_per_s);
    const std::vector<double> mins = detail::block_min_eigenvalues(s_, detail::to_vector(s_, P_scaled));
    return *std::min_element(mins.begin(), mins.end()) > 0.0;
  }

 private:
  void set_alpha(double alpha_per_s) {
    const double shift = alpha_per_s / omega_per_s_;
    for (size_t v = 0; v < base_.shifted.size(); ++v) {
      s_.shifted[v] = base_.shifted[v];
      s_.shifted[v].diagonal().array() += shift;
      for (int k = 0; k < base_.m; ++k)
        blocks_.coefficient[1 + v][static_cast<size_t>(k)] =
            base_blocks_.coefficient[1 + v][static_cast<size_t>(k)] - (2.0 * shift) * base_.basis[static_cast<size_t>(k)];
    }
  }

  double omega_per_s_;
  detail::ScaledLmi base_, s_;
  detail::AffineBlocks base_blocks_, blocks_;
  detail::Phase1Workspace ws_;
};

// How far a test moves an end of the bracket beyond the tested α, as a fraction of what its
// bound allows (the rest is margin against rounding; a raised lower end is re-proven by
// eigenvalues regardless).
constexpr double kCertifiedStepFraction = 0.999;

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

  ShiftedPhase1 feasibility(problem);
  const FeasibilityResult at_zero = feasibility.test(0.0, nullptr);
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
  // A feasible P̃ certifies every α below its own α_P, often well beyond the tested α.
  auto raise_lo = [&](const MatrixXd& P_scaled) {
    const double alpha_P = feasibility.certified_alpha(P_scaled);
    const double candidate = lo + kCertifiedStepFraction * (alpha_P - lo);
    if (candidate > lo && candidate < hi && feasibility.strictly_feasible(candidate, P_scaled)) lo = candidate;
  };
  // An infeasibility proof at α bounds min_P̃ max_v λ_max(Â_v(α)'P̃ + P̃Â_v(α)) ≥ s_lb > 0;
  // since P̃ ⪯ I on trace P̃ = 1, lowering α by δ lowers that maximum by at most 2δ/ω, so
  // every α > hi - ω s_lb / 2 is infeasible too.
  auto lower_hi = [&](double s_lb) {
    if (!(s_lb > 0.0) || !std::isfinite(s_lb)) return;
    const double candidate = hi - kCertifiedStepFraction * 0.5 * problem.time_scale_per_s * s_lb;
    if (candidate > lo) hi = candidate;
  };
  raise_lo(warm);
  while (hi - lo > rel_tol * hi) {
    const double mid = 0.5 * (lo + hi);
    const FeasibilityResult r = feasibility.test(mid, &warm);
    ++bound.bisection_steps;
    bound.newton_steps += r.iterations;
    if (!r.conclusive) bound.conclusive = false;
    // An inconclusive test counts as infeasible, so alpha_max stays a proven value.
    if (r.feasible) {
      lo = mid;
      warm = r.P_scaled;
      raise_lo(warm);
    } else {
      hi = mid;
      lower_hi(r.min_max_eig_lower);
    }
  }
  bound.alpha_max_per_s = lo;
  bound.alpha_upper_per_s = hi;
  bound.message = bound.conclusive ? "bisection converged"
                                   : "bisection converged; some phase-1 tests were inconclusive";
  return bound;
}

}  // namespace boostdesign
