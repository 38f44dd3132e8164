// The polytopic LMI module (DESIGN.md §3): analytic center by Ipopt and NLopt, phase 1,
// ᾱ bisection, certificates. Every figure is checked by an independent computation in
// this file: eigenvalues of 2×2 symmetric matrices from trace and determinant, vertex
// matrices rebuilt from the circuit formulas, the barrier from Eigen determinants, ᾱ
// from a grid search over P, general eigenvalues for the 3-state case.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>
#include <thread>
#include <vector>

#include "boost_lmi.hpp"
#include "lmi.hpp"
#include "lmi_barrier.hpp"
#include "solver_module.hpp"
#include "paper_circuit.hpp"
#include "tolerances.hpp"

namespace boostdesign {
namespace {

struct NamedCircuit {
  std::string name;
  Circuit c;
};

using testing::fixed;
using testing::make_circuit;

// The paper's circuit and five others spanning orders of magnitude (vin.max < vo* always).
std::vector<NamedCircuit> circuits() {
  return {
      {"paper 300-400 V -> 450 V", testing::paper_circuit()},
      // 12 V -> 24 V at 100 W: Ro = 24²/100.
      {"12 V -> 24 V, 100 W", make_circuit(22e-6, 470e-6, fixed(24.0 * 24.0 / 100.0), {12, 10, 14}, {0, 0, 2}, 24)},
      // 48 V -> 400 V at 2 kW: Ro = 400²/2000 = 80 Ω.
      {"48 V -> 400 V, 2 kW", make_circuit(470e-6, 100e-6, fixed(80.0), {48, 40, 56}, {0, 0, 2}, 400)},
      // 400 V -> 800 V at 50 kW: Ro = 800²/50000 = 12.8 Ω.
      {"400 V -> 800 V, 50 kW", make_circuit(200e-6, 500e-6, fixed(12.8), {400, 350, 450}, {0, 0, 10}, 800)},
      // µH / mF low-voltage: 3.7 V cell to 5 V at 10 W.
      {"3.7 V -> 5 V, uH/mF", make_circuit(4.7e-6, 2.2e-3, fixed(2.5), {3.7, 3.0, 4.2}, {0, 0, 1}, 5)},
      // Ro uncertain: 4 vertices (Remark 2).
      {"paper, Ro in [8, 12]", make_circuit(1e-3, 50e-6, {10, 8, 12}, {350, 300, 400}, {0, 0, 20}, 450)},
  };
}

// A(σ) = [[0, -(1-σ)/L], [(1-σ)/C, -1/(Ro C)]] at σ = 1 - vin/vo*, written out here from
// DESIGN.md §1-§3, for vin ∈ {max, min} and Ro ∈ {min, max}.
std::vector<Matrix2> independent_vertices(const Circuit& c) {
  std::vector<Matrix2> out;
  const bool ro_range = c.Ro_ohm.min != c.Ro_ohm.max;
  for (double vin : {c.vin_V.max, c.vin_V.min}) {
    const double off = vin / c.vo_ref_V;  // 1 - σ*
    for (double Ro : ro_range ? std::vector<double>{c.Ro_ohm.min, c.Ro_ohm.max}
                              : std::vector<double>{c.Ro_ohm.nominal}) {
      Matrix2 A;
      A << 0.0, -off / c.L_H, off / c.C_F, -1.0 / (Ro * c.C_F);
      out.push_back(A);
    }
  }
  return out;
}

// Eigenvalues of a 2×2 symmetric matrix from its trace and determinant, the small one by
// det/large to avoid cancellation. Returns {min, max}.
std::pair<double, double> sym2_eigenvalues(const Matrix2& S) {
  const double half_trace = 0.5 * (S(0, 0) + S(1, 1));
  const double det = S(0, 0) * S(1, 1) - S(0, 1) * S(1, 0);
  const double diff = 0.5 * (S(0, 0) - S(1, 1));
  const double r = std::sqrt(diff * diff + S(0, 1) * S(1, 0));
  const double large = half_trace >= 0.0 ? half_trace + r : half_trace - r;
  const double small = large != 0.0 ? det / large : 0.0;
  return {std::min(large, small), std::max(large, small)};
}

// Independent certificate: λ_min(P) > 0 and λ_max(A'P + PA + 2αP) < 0 at every vertex.
// Returns the worst LMI eigenvalue relative to the LMI matrix's size (negative when valid).
double expect_independently_certified(const Circuit& c, const MatrixXd& P_dyn, double alpha,
                                      const std::string& what) {
  EXPECT_EQ(P_dyn.rows(), 2);
  EXPECT_EQ(P_dyn.cols(), 2);
  const Matrix2 P = P_dyn;
  EXPECT_EQ(P(0, 1), P(1, 0)) << what;
  EXPECT_GT(sym2_eigenvalues(P).first, 0.0) << what;
  double worst_rel = -1.0;
  for (const Matrix2& A : independent_vertices(c)) {
    const Matrix2 M = A.transpose() * P + P * A + 2.0 * alpha * P;
    const auto [lmin, lmax] = sym2_eigenvalues(M);
    EXPECT_LT(lmax, 0.0) << what;
    worst_rel = std::max(worst_rel, lmax / std::max(std::fabs(lmin), std::fabs(lmax)));
  }
  return worst_rel;
}

// The barrier written out with Eigen determinants (no Cholesky, no basis matrices):
// -log det P̃ - Σ_v log det(-(Â_v'P̃ + P̃Â_v)), Â_v = T^-1 (A_v + αI) T / ω.
double independent_barrier(const LmiProblem& problem, const MatrixXd& P_scaled) {
  const Eigen::Index n = P_scaled.rows();
  const MatrixXd T = problem.state_scale.asDiagonal();
  double value = -std::log(P_scaled.determinant());
  for (const MatrixXd& A : problem.vertices) {
    const MatrixXd Ah = T.inverse() * (A + problem.alpha_per_s * MatrixXd::Identity(n, n)) * T /
                        problem.time_scale_per_s;
    value -= std::log((-(Ah.transpose() * P_scaled + P_scaled * Ah)).determinant());
  }
  return value;
}

// Largest α for which this particular P works: min_v λ_min(P^-1 M_v)/2, M_v = -(A_v'P + PA_v)
// (generalised eigenvalues; P^-1 M_v is similar to a symmetric matrix, so they are real).
double alpha_of(const std::vector<Matrix2>& vertices, const Matrix2& P) {
  double alpha = std::numeric_limits<double>::infinity();
  const Matrix2 Pinv = P.inverse();
  for (const Matrix2& A : vertices) {
    const Matrix2 G = Pinv * (-(A.transpose() * P + P * A));
    const double half_trace = 0.5 * G.trace();
    const double disc = std::max(0.0, half_trace * half_trace - G.determinant());
    alpha = std::min(alpha, 0.5 * (half_trace - std::sqrt(disc)));
  }
  return alpha;
}

// ᾱ by brute force: maximise alpha_of over the normalised P̃ = [[t, b], [b, 1-t]] on a grid,
// zooming in around the best point.
double alpha_max_by_grid(const Circuit& c, const LmiProblem& problem) {
  const std::vector<Matrix2> vertices = independent_vertices(c);
  const Eigen::Vector2d Tinv = problem.state_scale.cwiseInverse();
  double best = -std::numeric_limits<double>::infinity();
  double t0 = 0.5, b0 = 0.0, half_width_t = 0.5, half_width_b = 0.5;
  for (int level = 0; level < 5; ++level) {
    const int N = 200;
    double bt = t0, bb = b0;
    for (int i = 0; i <= N; ++i)
      for (int j = 0; j <= N; ++j) {
        const double t = t0 + half_width_t * (2.0 * i / N - 1.0);
        const double b = b0 + half_width_b * (2.0 * j / N - 1.0);
        if (t <= 0.0 || t >= 1.0 || t * (1.0 - t) <= b * b) continue;  // P̃ ≻ 0
        Matrix2 Ps;
        Ps << t, b, b, 1.0 - t;
        const Matrix2 P = Tinv.asDiagonal() * Ps * Tinv.asDiagonal();
        const double a = alpha_of(vertices, P);
        if (a > best) {
          best = a;
          bt = t;
          bb = b;
        }
      }
    t0 = bt;
    b0 = bb;
    half_width_t *= 0.05;
    half_width_b *= 0.05;
  }
  return best;
}

// The tests link the library, not the CLI: the solver module comes from the build tree, the
// last place the loader looks (solver_module.hpp), and the solvers are the module's.
TEST(SolverModule, LoadsFromTheBuildTreeAndSolves) {
#ifdef BOOSTDESIGN_SOLVERS_LINKED
  GTEST_SKIP() << "this build links the solvers in (BOOSTDESIGN_SOLVER_MODULE off)";
#endif
  if (std::getenv("BOOSTDESIGN_SOLVER_MODULE") != nullptr) GTEST_SKIP() << "BOOSTDESIGN_SOLVER_MODULE is set";
  EXPECT_EQ(load_solver_module(), "");
  const std::filesystem::path path = solver_module_path();
  EXPECT_EQ(path.filename(), solvers::kModuleFileName);
  EXPECT_TRUE(std::filesystem::is_regular_file(path)) << path;
  const LmiSolution sol = solve_analytic_center_ipopt(boost_lmi_problem(testing::paper_circuit(), 40.0));
  EXPECT_EQ(sol.status, LmiStatus::Solved) << sol.message;
  EXPECT_EQ(sol.solver.name, "ipopt");
}

TEST(Lmi, PaperCircuitAnalyticCenterIsCertifiedAndNormalised) {
  const Circuit c = testing::paper_circuit();
  const LmiProblem problem = boost_lmi_problem(c, 40.0);
  const LmiSolution sol = solve_analytic_center_ipopt(problem);
  ASSERT_EQ(sol.status, LmiStatus::Solved) << sol.message;
  EXPECT_TRUE(sol.certificate.valid);
  EXPECT_GT(sol.solver.iterations, 0);
  expect_independently_certified(c, sol.P, 40.0, "paper");

  // Per-unit bases recomputed here: I_base = vo*/sqrt(L/C), V_base = vo*.
  const double I_base = c.vo_ref_V / std::sqrt(c.L_H / c.C_F);
  const double V_base = c.vo_ref_V;
  const Matrix2 T = Eigen::Vector2d(I_base, V_base).asDiagonal();
  const Matrix2 P = sol.P;
  const Matrix2 P_scaled = T * P * T;
  EXPECT_NEAR((T * P * T).trace(), 1.0, tol::kAlgebraRel);
  EXPECT_LT((P_scaled - Matrix2(sol.P_scaled)).norm(), tol::kAlgebraRel);
  EXPECT_NE(sol.normalization.find("trace(T' P T) = 1"), std::string::npos) << sol.normalization;

  // The reported certificate is the physical-unit eigenvalue computation.
  const auto [pmin, pmax] = sym2_eigenvalues(P);
  (void)pmax;
  EXPECT_NEAR(sol.certificate.min_eig_P, pmin, 1e-9 * std::fabs(pmin));
  const std::vector<Matrix2> vertices = independent_vertices(c);
  ASSERT_EQ(sol.certificate.max_eig_lmi.size(), vertices.size());
  for (size_t v = 0; v < vertices.size(); ++v) {
    const Matrix2 M = vertices[v].transpose() * P + P * vertices[v] + 80.0 * P;
    const double lmax = sym2_eigenvalues(M).second;
    EXPECT_NEAR(sol.certificate.max_eig_lmi[v], lmax, 1e-9 * std::fabs(lmax));
  }
  std::printf("[ figures  ] paper alpha=40: P = [[%.9e, %.9e], [%.9e, %.9e]], P_scaled = [[%.9f, %.9f], [., %.9f]], "
              "Ipopt %d iterations (+%d phase-1 Newton steps), min eig P %.4e, max eig LMI %.4e / %.4e\n",
              P(0, 0), P(0, 1), P(1, 0), P(1, 1), sol.P_scaled(0, 0), sol.P_scaled(0, 1), sol.P_scaled(1, 1),
              sol.solver.iterations,
              sol.solver.phase1_iterations, sol.certificate.min_eig_P, sol.certificate.max_eig_lmi[0],
              sol.certificate.max_eig_lmi[1]);
}

TEST(Lmi, PaperCircuitAlphaMaxBracketsTheFeasibilityBoundary) {
  const Circuit c = testing::paper_circuit();
  const LmiProblem problem = boost_lmi_problem(c, 40.0);
  const DecayRateBound bound = max_decay_rate(problem);
  ASSERT_TRUE(bound.feasible_at_zero) << bound.message;
  EXPECT_TRUE(bound.conclusive);
  const double one_vertex = 1.0 / (2.0 * c.Ro_ohm.nominal * c.C_F);  // 1000 1/s
  EXPECT_NEAR(bound.alpha_single_vertex_per_s, one_vertex, tol::kAlgebraRel * one_vertex);
  EXPECT_NEAR(bound.alpha_max_per_s, tol::kPaperAlphaMax, tol::kPaperAlphaMaxAbs);  // measured, < one_vertex
  EXPECT_LT(bound.alpha_upper_per_s, one_vertex);
  EXPECT_LE(bound.alpha_upper_per_s - bound.alpha_max_per_s, kDecayRateRelTolDefault * bound.alpha_upper_per_s);

  // Independent: the best P on a zooming grid reaches ᾱ from below and never beats the
  // proven-infeasible upper end.
  const double grid = alpha_max_by_grid(c, problem);
  EXPECT_LE(grid, bound.alpha_upper_per_s);
  EXPECT_NEAR(grid, bound.alpha_max_per_s, tol::kAlphaMaxRel * bound.alpha_max_per_s);

  const double below = bound.alpha_max_per_s * (1.0 - 2e-3);
  const double above = bound.alpha_max_per_s * (1.0 + 2e-3);
  const LmiSolution ok = solve_analytic_center_ipopt(boost_lmi_problem(c, below));
  ASSERT_EQ(ok.status, LmiStatus::Solved) << ok.message;
  expect_independently_certified(c, ok.P, below, "just below alpha_max");
  const LmiSolution ok_nlopt = solve_analytic_center_nlopt(boost_lmi_problem(c, below));
  ASSERT_EQ(ok_nlopt.status, LmiStatus::Solved) << ok_nlopt.message;
  EXPECT_LE(relative_difference(ok_nlopt.P, ok.P), tol::kAnalyticCenterAgreementRel);

  const LmiSolution no = solve_analytic_center_ipopt(boost_lmi_problem(c, above));
  EXPECT_EQ(no.status, LmiStatus::Infeasible) << no.message;
  EXPECT_FALSE(no.message.empty());
  EXPECT_EQ(solve_analytic_center_nlopt(boost_lmi_problem(c, above)).status, LmiStatus::Infeasible);
  const FeasibilityResult f = find_feasible_point(boost_lmi_problem(c, above));
  EXPECT_FALSE(f.feasible);
  EXPECT_TRUE(f.conclusive);
  EXPECT_GE(f.max_eig, 0.0);
  std::printf("[ figures  ] paper alpha_max = %.6f 1/s (proven infeasible at %.6f, grid search %.6f), "
              "%d bisection steps, %d phase-1 Newton steps\n",
              bound.alpha_max_per_s, bound.alpha_upper_per_s, grid, bound.bisection_steps, bound.newton_steps);
}

TEST(Lmi, SingleVertexAlphaMaxIsHalfOverRoC) {
  const Circuit c = testing::paper_circuit();
  LmiProblem problem = boost_lmi_problem(c, 0.0);
  const Matrix2 A = independent_vertices(c).front();
  problem.vertices = {A};
  // A has complex eigenvalues (discriminant < 0), so -max Re λ = -trace/2 = 1/(2 Ro C).
  const double disc = 0.25 * A.trace() * A.trace() - A.determinant();
  ASSERT_LT(disc, 0.0);
  const double expected = 1.0 / (2.0 * c.Ro_ohm.nominal * c.C_F);
  const DecayRateBound bound = max_decay_rate(problem);
  ASSERT_TRUE(bound.feasible_at_zero);
  EXPECT_NEAR(bound.alpha_max_per_s, expected, tol::kAlphaMaxRel * expected);
  problem.alpha_per_s = expected * (1.0 - 2e-3);
  const LmiSolution sol = solve_analytic_center_ipopt(problem);
  ASSERT_EQ(sol.status, LmiStatus::Solved) << sol.message;
  const Matrix2 P = sol.P;
  EXPECT_GT(sym2_eigenvalues(P).first, 0.0);
  EXPECT_LT(sym2_eigenvalues(A.transpose() * P + P * A + 2.0 * problem.alpha_per_s * P).second, 0.0);
  problem.alpha_per_s = expected * (1.0 + 2e-3);
  EXPECT_EQ(solve_analytic_center_ipopt(problem).status, LmiStatus::Infeasible);
}

TEST(Lmi, CertifiedAcrossCircuitsSpanningOrdersOfMagnitude) {
  for (const NamedCircuit& nc : circuits()) {
    const LmiProblem probe = boost_lmi_problem(nc.c, 0.0);
    ASSERT_EQ(probe.vertices.size(), independent_vertices(nc.c).size()) << nc.name;
    for (size_t v = 0; v < probe.vertices.size(); ++v)
      EXPECT_LT((probe.vertices[v] - MatrixXd(independent_vertices(nc.c)[v])).norm(),
                tol::kAlgebraRel * probe.vertices[v].norm())
          << nc.name;
    const DecayRateBound bound = max_decay_rate(probe);
    ASSERT_TRUE(bound.feasible_at_zero) << nc.name << ": " << bound.message;
    EXPECT_GT(bound.alpha_max_per_s, 0.0) << nc.name;
    EXPECT_LE(bound.alpha_max_per_s, bound.alpha_single_vertex_per_s) << nc.name;
    for (double fraction : {0.0, 0.5, 0.9}) {
      const double alpha = fraction * bound.alpha_max_per_s;
      const std::string what = nc.name + " at alpha = " + std::to_string(alpha);
      const LmiProblem problem = boost_lmi_problem(nc.c, alpha);
      const LmiSolution ip = solve_analytic_center_ipopt(problem);
      ASSERT_EQ(ip.status, LmiStatus::Solved) << what << ": " << ip.message;
      EXPECT_TRUE(ip.certificate.valid) << what;
      const double worst = expect_independently_certified(nc.c, ip.P, alpha, what);
      const LmiSolution nl = solve_analytic_center_nlopt(problem);
      ASSERT_EQ(nl.status, LmiStatus::Solved) << what << ": " << nl.message;
      expect_independently_certified(nc.c, nl.P, alpha, what + " (nlopt)");
      const double diff = relative_difference(nl.P, ip.P);
      EXPECT_LE(diff, tol::kAnalyticCenterAgreementRel) << what;
      if (fraction == 0.5)
        std::printf("[ figures  ] %-24s alpha_max %.6g 1/s; at alpha_max/2: Ipopt %d it, NLopt %d evals, "
                    "rel diff %.2e, worst LMI eig / |eig| %.3f\n",
                    nc.name.c_str(), bound.alpha_max_per_s, ip.solver.iterations, nl.solver.iterations, diff,
                    worst);
    }
  }
}

TEST(Lmi, AlphaMaxMatchesGridSearchAndBracketsFeasibilityOnEveryCircuit) {
  for (const NamedCircuit& nc : circuits()) {
    const LmiProblem probe = boost_lmi_problem(nc.c, 0.0);
    const DecayRateBound bound = max_decay_rate(probe);
    ASSERT_TRUE(bound.feasible_at_zero) << nc.name;
    const double grid = alpha_max_by_grid(nc.c, probe);
    EXPECT_LE(grid, bound.alpha_upper_per_s) << nc.name;
    EXPECT_NEAR(grid, bound.alpha_max_per_s, tol::kAlphaMaxRel * bound.alpha_max_per_s) << nc.name;
    const double below = bound.alpha_max_per_s * (1.0 - 2e-3);
    const LmiSolution ok = solve_analytic_center_ipopt(boost_lmi_problem(nc.c, below));
    ASSERT_EQ(ok.status, LmiStatus::Solved) << nc.name << ": " << ok.message;
    expect_independently_certified(nc.c, ok.P, below, nc.name + " just below alpha_max");
    const LmiSolution no = solve_analytic_center_ipopt(boost_lmi_problem(nc.c, bound.alpha_max_per_s * (1.0 + 2e-3)));
    EXPECT_EQ(no.status, LmiStatus::Infeasible) << nc.name << ": " << no.message;
  }
}

TEST(Lmi, BarrierDerivativesMatchFiniteDifferences) {
  const LmiProblem problem = boost_lmi_problem(testing::paper_circuit(), 40.0);
  const LmiSolution sol = solve_analytic_center_ipopt(problem);
  ASSERT_EQ(sol.status, LmiStatus::Solved);
  // A point away from the center (where the gradient is not just the multiplier).
  VectorXd x = symmetric_entries(sol.P_scaled);
  x += Eigen::Vector3d(0.05, 0.03, -0.02);
  const BarrierDerivatives b = analytic_center_barrier(problem, x);
  ASSERT_TRUE(b.in_domain);
  EXPECT_NEAR(b.value, independent_barrier(problem, symmetric_from_entries(x, 2)),
              1e-12 * std::fabs(b.value));
  const double h = 1e-6;
  for (int k = 0; k < 3; ++k) {
    VectorXd xp = x, xm = x;
    xp(k) += h;
    xm(k) -= h;
    const double fd = (independent_barrier(problem, symmetric_from_entries(xp, 2)) -
                       independent_barrier(problem, symmetric_from_entries(xm, 2))) /
                      (2.0 * h);
    EXPECT_NEAR(b.gradient(k), fd, tol::kBarrierFiniteDifferenceRel * b.gradient.norm()) << "entry " << k;
    const VectorXd fd_h =
        (analytic_center_barrier(problem, xp).gradient - analytic_center_barrier(problem, xm).gradient) / (2.0 * h);
    for (int l = 0; l < 3; ++l)
      EXPECT_NEAR(b.hessian(l, k), fd_h(l), tol::kBarrierFiniteDifferenceRel * b.hessian.norm())
          << "entry " << l << "," << k;
  }
  EXPECT_LT((b.hessian - b.hessian.transpose()).norm(), tol::kAlgebraRel * b.hessian.norm());
  // Outside the domain (P̃ indefinite) the barrier reports it instead of a value.
  EXPECT_FALSE(analytic_center_barrier(problem, Eigen::Vector3d(1.0, 0.0, -0.5)).in_domain);
}

TEST(Lmi, AnalyticCenterIsStationaryOnTheTracePlane) {
  for (const NamedCircuit& nc : circuits()) {
    const double alpha = 0.5 * max_decay_rate(boost_lmi_problem(nc.c, 0.0)).alpha_max_per_s;
    const LmiProblem problem = boost_lmi_problem(nc.c, alpha);
    const LmiSolution sol = solve_analytic_center_ipopt(problem);
    ASSERT_EQ(sol.status, LmiStatus::Solved) << nc.name;
    const VectorXd x = symmetric_entries(sol.P_scaled);
    const BarrierDerivatives b = analytic_center_barrier(problem, x);
    ASSERT_TRUE(b.in_domain);
    // The barrier is -log det of n(V+1) = ν rows in total, homogeneous in P̃: Euler's identity
    // gives ∇φ·x = -ν, so at the center ∇φ = -ν a with a = ∇ trace = (1, 0, 1).
    const double nu = 2.0 * static_cast<double>(problem.vertices.size() + 1);
    EXPECT_NEAR(b.gradient(0), -nu, tol::kCenterStationarityRel * nu) << nc.name;
    EXPECT_NEAR(b.gradient(1), 0.0, tol::kCenterStationarityRel * nu) << nc.name;
    EXPECT_NEAR(b.gradient(2), -nu, tol::kCenterStationarityRel * nu) << nc.name;
    // And it is a minimum along the plane (independent determinant barrier).
    const double f0 = independent_barrier(problem, sol.P_scaled);
    const std::vector<Eigen::Vector3d> tangents = {Eigen::Vector3d(1, 0, -1), Eigen::Vector3d(0, 1, 0)};
    for (const Eigen::Vector3d& d : tangents) {
      const double step = 1e-3 * sol.P_scaled.norm();
      EXPECT_GT(independent_barrier(problem, symmetric_from_entries(x + step * d, 2)), f0) << nc.name;
      EXPECT_GT(independent_barrier(problem, symmetric_from_entries(x - step * d, 2)), f0) << nc.name;
    }
    EXPECT_NEAR(sol.barrier_value, f0, 1e-12 * std::max(1.0, std::fabs(f0))) << nc.name;
    EXPECT_LE(sol.centrality, 1e-16) << nc.name;
  }
}

TEST(Lmi, InfeasibleProblemsAreReportedNotCrashed) {
  LmiProblem unstable;
  unstable.vertices = {(Matrix2() << 0.5, 1.0, 0.0, -1.0).finished()};
  unstable.state_scale = Eigen::Vector2d(1.0, 1.0);
  const LmiSolution u = solve_analytic_center_ipopt(unstable);
  EXPECT_EQ(u.status, LmiStatus::Infeasible) << u.message;
  EXPECT_EQ(solve_analytic_center_nlopt(unstable).status, LmiStatus::Infeasible);
  const DecayRateBound ub = max_decay_rate(unstable);
  EXPECT_FALSE(ub.feasible_at_zero);
  EXPECT_DOUBLE_EQ(ub.alpha_max_per_s, 0.0);
  EXPECT_NEAR(ub.alpha_single_vertex_per_s, -0.5, tol::kAlgebraRel);

  // Both vertices Hurwitz, but their average [[-1, 5], [5, -1]] has eigenvalue 4 > 0, so no
  // common P exists: phase 1 has to prove it (the single-vertex bracket cannot).
  LmiProblem no_common;
  no_common.vertices = {(Matrix2() << -1.0, 10.0, 0.0, -1.0).finished(),
                        (Matrix2() << -1.0, 0.0, 10.0, -1.0).finished()};
  no_common.state_scale = Eigen::Vector2d(1.0, 1.0);
  const LmiSolution nc = solve_analytic_center_ipopt(no_common);
  EXPECT_EQ(nc.status, LmiStatus::Infeasible) << nc.message;
  const DecayRateBound nb = max_decay_rate(no_common);
  EXPECT_FALSE(nb.feasible_at_zero);
  EXPECT_NEAR(nb.alpha_single_vertex_per_s, 1.0, tol::kAlgebraRel);
  const FeasibilityResult f = find_feasible_point(no_common);
  EXPECT_FALSE(f.feasible);
  EXPECT_TRUE(f.conclusive);
  EXPECT_GT(f.max_eig, 0.0);

  const LmiSolution huge = solve_analytic_center_ipopt(boost_lmi_problem(testing::paper_circuit(), 1e6));
  EXPECT_EQ(huge.status, LmiStatus::Infeasible) << huge.message;
  EXPECT_FALSE(huge.message.empty());

  LmiProblem empty;
  EXPECT_EQ(solve_analytic_center_ipopt(empty).status, LmiStatus::SolverFailure);
  EXPECT_EQ(solve_analytic_center_nlopt(empty).status, LmiStatus::SolverFailure);
  EXPECT_FALSE(max_decay_rate(empty).conclusive);
  EXPECT_FALSE(certify(MatrixXd(), {}, 0.0).valid);
}

TEST(Lmi, ThreeStatesGeneralDimension) {
  LmiProblem problem;
  MatrixXd A1(3, 3), A2(3, 3);
  A1 << -1.0, 2.0, 0.0, -2.0, -1.0, 1.0, 0.0, -1.0, -3.0;
  A2 << -2.0, 1.0, 0.5, -1.0, -1.5, 0.0, 0.3, -0.5, -2.0;
  problem.vertices = {A1, A2};
  problem.state_scale = Eigen::Vector3d(1.0, 10.0, 100.0);
  problem.time_scale_per_s = 2.0;
  const DecayRateBound bound = max_decay_rate(problem);
  ASSERT_TRUE(bound.feasible_at_zero) << bound.message;
  problem.alpha_per_s = 0.5 * bound.alpha_max_per_s;
  const LmiSolution ip = solve_analytic_center_ipopt(problem);
  ASSERT_EQ(ip.status, LmiStatus::Solved) << ip.message;
  const LmiSolution nl = solve_analytic_center_nlopt(problem);
  ASSERT_EQ(nl.status, LmiStatus::Solved) << nl.message;
  EXPECT_LE(relative_difference(nl.P, ip.P), tol::kAnalyticCenterAgreementRel);
  // Independent check through the general (non-symmetric) eigen solver.
  const MatrixXd& P = ip.P;
  EXPECT_GT(Eigen::EigenSolver<MatrixXd>(P).eigenvalues().real().minCoeff(), 0.0);
  for (const MatrixXd& A : problem.vertices) {
    const MatrixXd M = A.transpose() * P + P * A + 2.0 * problem.alpha_per_s * P;
    EXPECT_LT(Eigen::EigenSolver<MatrixXd>(M).eigenvalues().real().maxCoeff(), 0.0);
  }
  const Eigen::Vector3d T = problem.state_scale;
  EXPECT_NEAR((T.asDiagonal() * P * T.asDiagonal()).trace(), 1.0, tol::kAlgebraRel);
  problem.alpha_per_s = bound.alpha_max_per_s * (1.0 - 2e-3);
  EXPECT_EQ(solve_analytic_center_ipopt(problem).status, LmiStatus::Solved);
  problem.alpha_per_s = bound.alpha_max_per_s * (1.0 + 2e-3);
  EXPECT_EQ(solve_analytic_center_ipopt(problem).status, LmiStatus::Infeasible);
}

// Vertices A_v = -c I + S + ε R_v with S skew: P = I gives A_v' + A_v = -2c I + ε (R_v + R_v'),
// so a common P exists and ᾱ is near c. Deterministic entries, n states, two vertices.
LmiProblem skew_problem(int n) {
  LmiProblem problem;
  MatrixXd S = MatrixXd::Zero(n, n);
  for (int i = 0; i + 1 < n; ++i) {
    S(i, i + 1) = 1.0 + 0.5 * i;
    S(i + 1, i) = -S(i, i + 1);
  }
  for (int v = 0; v < 2; ++v) {
    MatrixXd R(n, n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) R(i, j) = std::sin(1.0 + 3.0 * i + 7.0 * j + 11.0 * v);
    problem.vertices.push_back(-1.5 * MatrixXd::Identity(n, n) + S + 0.4 * R);
  }
  problem.state_scale = VectorXd::LinSpaced(n, 1.0, 2.0);
  problem.time_scale_per_s = 1.0;
  return problem;
}

// The barrier's gradient and Hessian by their trace formulas with Eigen inverses, from both
// evaluators, for the block sizes the unrolled one fixes (n = 2, 3) and run-time ones (4, 5).
TEST(Lmi, BarrierDerivativesMatchTraceFormulasInEveryDimension) {
  for (int n = 2; n <= 5; ++n) {
    LmiProblem problem = skew_problem(n);
    problem.alpha_per_s = 0.3;
    const int m = n * (n + 1) / 2;
    // P̃ = I/n + a small symmetric perturbation: inside the domain, away from the center.
    MatrixXd P_scaled = MatrixXd::Identity(n, n) / n;
    for (int i = 0; i < n; ++i)
      for (int j = 0; j < n; ++j) P_scaled(i, j) += 0.01 * std::cos(1.0 + i + j);
    const VectorXd x = symmetric_entries(P_scaled);
    const BarrierDerivatives b = analytic_center_barrier(problem, x);
    ASSERT_TRUE(b.in_domain) << "n = " << n;
    // Independent: Â_v = T^-1 (A_v + α I) T / ω, blocks P̃ and -(Â_v'P̃ + P̃Â_v), E_k by entry.
    const MatrixXd T = problem.state_scale.asDiagonal();
    std::vector<MatrixXd> Ahat;
    for (const MatrixXd& A : problem.vertices)
      Ahat.push_back(T.inverse() * (A + problem.alpha_per_s * MatrixXd::Identity(n, n)) * T / problem.time_scale_per_s);
    std::vector<MatrixXd> E;
    for (int j = 0; j < n; ++j)
      for (int i = 0; i <= j; ++i) {
        MatrixXd e = MatrixXd::Zero(n, n);
        e(i, j) = e(j, i) = 1.0;
        E.push_back(e);
      }
    ASSERT_EQ(static_cast<int>(E.size()), m);
    double value = -std::log(P_scaled.determinant());
    VectorXd gradient = VectorXd::Zero(m);
    MatrixXd hessian = MatrixXd::Zero(m, m);
    auto add_block = [&](const MatrixXd& F, const std::vector<MatrixXd>& Fk) {
      const MatrixXd Finv = F.inverse();
      for (int k = 0; k < m; ++k) {
        gradient(k) -= (Finv * Fk[static_cast<size_t>(k)]).trace();
        for (int l = 0; l < m; ++l)
          hessian(k, l) += (Finv * Fk[static_cast<size_t>(k)] * Finv * Fk[static_cast<size_t>(l)]).trace();
      }
    };
    add_block(P_scaled, E);
    for (const MatrixXd& Ah : Ahat) {
      const MatrixXd F = -(Ah.transpose() * P_scaled + P_scaled * Ah);
      value -= std::log(F.determinant());
      std::vector<MatrixXd> Fk;
      for (const MatrixXd& e : E) Fk.push_back(-(Ah.transpose() * e + e * Ah));
      add_block(F, Fk);
    }
    EXPECT_NEAR(b.value, value, tol::kAlgebraRel * std::fabs(value)) << "n = " << n;
    EXPECT_LT((b.gradient - gradient).norm(), tol::kAlgebraRel * gradient.norm()) << "n = " << n;
    EXPECT_LT((b.hessian - hessian).norm(), tol::kAlgebraRel * hessian.norm()) << "n = " << n;
    // The unrolled kernel of the bisection's feasibility tests, on the same blocks.
    detail::BarrierEval u;
    detail::BarrierWorkspace ws;
    ASSERT_TRUE(detail::evaluate_barrier_unrolled(detail::center_blocks(detail::make_scaled_lmi(problem)), x, 2, u, ws))
        << "n = " << n;
    EXPECT_NEAR(u.value, value, tol::kAlgebraRel * std::fabs(value)) << "n = " << n;
    EXPECT_LT((u.gradient - gradient).norm(), tol::kAlgebraRel * gradient.norm()) << "n = " << n;
    EXPECT_LT((u.hessian - hessian).norm(), tol::kAlgebraRel * hessian.norm()) << "n = " << n;
  }
}

// The bracket's ends are proven whatever moved them (a feasible test's certified α_P, an
// infeasibility proof's bound): phase 1 from scratch finds a strictly feasible P at the lower
// end (certified in physical units) and none at the upper one, in every dimension.
TEST(Lmi, AlphaMaxBracketEndsAreProvenInEveryDimension) {
  for (int n = 2; n <= 5; ++n) {
    LmiProblem problem = skew_problem(n);
    const DecayRateBound bound = max_decay_rate(problem);
    ASSERT_TRUE(bound.feasible_at_zero) << "n = " << n << ": " << bound.message;
    EXPECT_TRUE(bound.conclusive) << "n = " << n;
    EXPECT_GT(bound.alpha_max_per_s, 0.0) << "n = " << n;
    EXPECT_LE(bound.alpha_upper_per_s - bound.alpha_max_per_s, kDecayRateRelTolDefault * bound.alpha_upper_per_s)
        << "n = " << n;
    EXPECT_LE(bound.alpha_upper_per_s, bound.alpha_single_vertex_per_s) << "n = " << n;
    problem.alpha_per_s = bound.alpha_max_per_s;
    const FeasibilityResult at_lo = find_feasible_point(problem);
    EXPECT_TRUE(at_lo.feasible) << "n = " << n << ": " << at_lo.message;
    if (at_lo.feasible) {
      const MatrixXd Tinv = problem.state_scale.cwiseInverse().asDiagonal();
      const MatrixXd P = Tinv * at_lo.P_scaled * Tinv;
      EXPECT_TRUE(certify(0.5 * (P + P.transpose()), problem.vertices, problem.alpha_per_s).valid) << "n = " << n;
    }
    // At the upper end itself min max λ is within rounding of 0 and phase 1 from scratch may
    // stop inconclusive, but it must not find a P; 1e-4 above, it proves infeasibility.
    problem.alpha_per_s = bound.alpha_upper_per_s;
    EXPECT_FALSE(find_feasible_point(problem).feasible) << "n = " << n;
    problem.alpha_per_s = bound.alpha_upper_per_s * (1.0 + 1e-4);
    const FeasibilityResult above = find_feasible_point(problem);
    EXPECT_FALSE(above.feasible) << "n = " << n;
    EXPECT_TRUE(above.conclusive) << "n = " << n << ": " << above.message;
    std::printf("[ figures  ] skew n = %d: alpha_max %.9g 1/s, upper %.9g 1/s, %d bisection steps, %d Newton steps\n",
                n, bound.alpha_max_per_s, bound.alpha_upper_per_s, bound.bisection_steps, bound.newton_steps);
  }
}

TEST(Lmi, OneStateHasTheClosedFormCenter) {
  LmiProblem problem;
  problem.vertices = {MatrixXd::Constant(1, 1, -3.0), MatrixXd::Constant(1, 1, -5.0)};
  problem.state_scale = VectorXd::Constant(1, 2.0);
  problem.alpha_per_s = 1.0;
  const LmiSolution sol = solve_analytic_center_ipopt(problem);
  ASSERT_EQ(sol.status, LmiStatus::Solved) << sol.message;
  EXPECT_NEAR(sol.P(0, 0), 0.25, tol::kAlgebraRel);  // trace(T' P T) = 1 → P = 1/T²
  const DecayRateBound bound = max_decay_rate(problem);
  EXPECT_NEAR(bound.alpha_max_per_s, 3.0, tol::kAlphaMaxRel * 3.0);
  problem.alpha_per_s = 3.5;
  EXPECT_EQ(solve_analytic_center_ipopt(problem).status, LmiStatus::Infeasible);
}

TEST(Lmi, ConcurrentSolvesAreIdenticalToSequentialOnes) {
  const std::vector<NamedCircuit> cs = circuits();
  std::vector<LmiProblem> problems;
  for (const NamedCircuit& nc : cs) problems.push_back(boost_lmi_problem(nc.c, 10.0));
  std::vector<MatrixXd> reference;
  std::vector<double> reference_alpha;
  for (const LmiProblem& p : problems) {
    reference.push_back(solve_analytic_center_ipopt(p).P);
    reference_alpha.push_back(max_decay_rate(p).alpha_max_per_s);
  }
  constexpr int kThreads = 4;
  std::vector<std::vector<MatrixXd>> got(kThreads), got_nlopt(kThreads);
  std::vector<std::vector<double>> got_alpha(kThreads);
  // Odd threads go through the problems backwards, so each thread's reused Ipopt instance
  // has a different history: results must not depend on it.
  auto problem_index = [&](int t, size_t k) {
    const size_t i = k % problems.size();
    return t % 2 == 0 ? i : problems.size() - 1 - i;
  };
  std::vector<std::thread> threads;
  for (int t = 0; t < kThreads; ++t)
    threads.emplace_back([&, t] {
      for (size_t k = 0; k < 2 * problems.size(); ++k) {
        const LmiProblem& p = problems[problem_index(t, k)];
        got[t].push_back(solve_analytic_center_ipopt(p).P);
        got_nlopt[t].push_back(solve_analytic_center_nlopt(p).P);
        got_alpha[t].push_back(max_decay_rate(p).alpha_max_per_s);
      }
    });
  for (std::thread& th : threads) th.join();
  for (int t = 0; t < kThreads; ++t) {
    ASSERT_EQ(got[t].size(), 2 * problems.size());
    for (size_t k = 0; k < got[t].size(); ++k) {
      const size_t i = problem_index(t, k);
      EXPECT_EQ(got[t][k], reference[i]) << "thread " << t << ", " << cs[i].name;  // bit-identical
      EXPECT_EQ(got_alpha[t][k], reference_alpha[i]) << "thread " << t << ", " << cs[i].name;
      EXPECT_LE(relative_difference(got_nlopt[t][k], reference[i]), tol::kAnalyticCenterAgreementRel);
    }
  }
}

TEST(Lmi, RelativeDifferenceAndStatusNames) {
  const Matrix2 a = Matrix2::Identity();
  const Matrix2 b = 2.0 * Matrix2::Identity();
  EXPECT_NEAR(relative_difference(a, b), 0.5, tol::kAlgebraRel);  // ‖I‖/‖2I‖
  EXPECT_STREQ(to_string(LmiStatus::Solved), "solved");
  EXPECT_STREQ(to_string(LmiStatus::Infeasible), "infeasible");
  EXPECT_STREQ(to_string(LmiStatus::SolverFailure), "solver_failure");
  // A non-symmetric "P" is never certified.
  Matrix2 P;
  P << 1.0, 0.1, 0.0, 1.0;
  EXPECT_FALSE(certify(P, {-Matrix2::Identity()}, 0.0).valid);
  EXPECT_TRUE(certify(Matrix2::Identity(), {-Matrix2::Identity()}, 0.5).valid);
  EXPECT_FALSE(certify(Matrix2::Identity(), {-Matrix2::Identity()}, 1.0).valid);  // boundary: not strict
}

}  // namespace
}  // namespace boostdesign
