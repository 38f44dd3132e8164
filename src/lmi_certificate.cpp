// Certificates, diagnostics and the phase-1 entry point of the LMI module (DESIGN.md §3).
#include <chrono>
#include <cmath>
#include <limits>

#include "lmi.hpp"
#include "lmi_barrier.hpp"

namespace boostdesign {

namespace {
// P must be symmetric to this relative Frobenius accuracy to be certified.
constexpr double kSymmetryTolRel = 1e-12;
}  // namespace

const char* to_string(LmiStatus s) {
  switch (s) {
    case LmiStatus::Solved: return "solved";
    case LmiStatus::Infeasible: return "infeasible";
    case LmiStatus::SolverFailure: return "solver_failure";
  }
  return "unknown";
}

Certificate certify(const MatrixXd& P, const std::vector<MatrixXd>& vertices, double alpha_per_s) {
  Certificate cert;
  const Eigen::Index n = P.rows();
  if (n == 0 || P.cols() != n || !P.allFinite()) return cert;
  const double asym = (P - P.transpose()).norm();
  const bool symmetric = asym <= kSymmetryTolRel * P.norm();
  Eigen::SelfAdjointEigenSolver<MatrixXd> es_P(0.5 * (P + P.transpose()), Eigen::EigenvaluesOnly);
  cert.min_eig_P = es_P.eigenvalues().minCoeff();
  bool ok = symmetric && cert.min_eig_P > 0.0 && !vertices.empty();
  for (const MatrixXd& A : vertices) {
    if (A.rows() != n || A.cols() != n) {
      cert.max_eig_lmi.push_back(std::numeric_limits<double>::quiet_NaN());
      ok = false;
      continue;
    }
    // Physical units: A'P + PA + 2αP (DESIGN.md §3), symmetrised against rounding.
    const MatrixXd M = A.transpose() * P + P * A + 2.0 * alpha_per_s * P;
    Eigen::SelfAdjointEigenSolver<MatrixXd> es(0.5 * (M + M.transpose()), Eigen::EigenvaluesOnly);
    const double lmax = es.eigenvalues().maxCoeff();
    cert.max_eig_lmi.push_back(lmax);
    ok = ok && std::isfinite(lmax) && lmax < 0.0;
  }
  cert.valid = ok;
  return cert;
}

double relative_difference(const MatrixXd& P_a, const MatrixXd& P_b) {
  if (P_a.rows() != P_b.rows() || P_a.cols() != P_b.cols() || P_b.size() == 0)
    return std::numeric_limits<double>::infinity();
  return (P_a - P_b).norm() / P_b.norm();
}

FeasibilityResult find_feasible_point(const LmiProblem& problem) {
  std::string reason;
  if (!detail::problem_is_well_formed(problem, reason)) {
    FeasibilityResult r;
    r.message = reason;
    return r;
  }
  return detail::phase1(detail::make_scaled_lmi(problem));
}

VectorXd symmetric_entries(const MatrixXd& S) {
  const int n = static_cast<int>(S.rows());
  VectorXd x(n * (n + 1) / 2);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i <= j; ++i) x(detail::entry_index(i, j)) = 0.5 * (S(i, j) + S(j, i));
  return x;
}

MatrixXd symmetric_from_entries(const VectorXd& entries, int n) {
  MatrixXd S(n, n);
  for (int j = 0; j < n; ++j)
    for (int i = 0; i <= j; ++i) S(i, j) = S(j, i) = entries(detail::entry_index(i, j));
  return S;
}

BarrierDerivatives analytic_center_barrier(const LmiProblem& problem, const VectorXd& entries) {
  BarrierDerivatives out;
  std::string reason;
  if (!detail::problem_is_well_formed(problem, reason)) return out;
  const detail::ScaledLmi s = detail::make_scaled_lmi(problem);
  if (entries.size() != s.m) return out;
  const detail::BarrierEval e = detail::evaluate_barrier(detail::center_blocks(s), entries, 2);
  out.in_domain = e.in_domain;
  out.value = e.value;
  out.gradient = e.gradient;
  out.hessian = e.hessian;
  return out;
}

namespace detail {

void finish_solution(const LmiProblem& problem, const ScaledLmi& s, const VectorXd& x,
                     LmiSolution& solution) {
  solution.P_scaled = to_matrix(s, x);
  solution.P = to_physical(s, solution.P_scaled);
  solution.normalization = normalization_text(s);
  const BarrierEval e = evaluate_barrier(center_blocks(s), x, 0);
  solution.barrier_value = e.in_domain ? e.value : std::numeric_limits<double>::infinity();
  solution.centrality = centering_decrement2(s, x);
  solution.certificate = certify(solution.P, problem.vertices, problem.alpha_per_s);
  if (solution.status == LmiStatus::Solved && !solution.certificate.valid) {
    solution.status = LmiStatus::SolverFailure;
    solution.message = "the solver's P failed its certificate in physical units";
  }
}

long long now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

double seconds_since(long long start_ns) { return 1e-9 * static_cast<double>(now_ns() - start_ns); }

}  // namespace detail

}  // namespace boostdesign
