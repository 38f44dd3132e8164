// The "fast-sliding" P objective (DESIGN.md §4b). Checked independently here: the sliding
// poles from Eigen's general eigen solver on the projected sliding dynamics (built from
// the circuit formulas in this file), the certificate from 2×2 trace/determinant
// eigenvalues, and the optimum against a dense grid search of the normalised P̃.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include "boost_lmi.hpp"
#include "fast_sliding.hpp"
#include "lmi.hpp"
#include "paper_circuit.hpp"
#include "sliding.hpp"
#include "tolerances.hpp"

namespace boostdesign {
namespace {

// Sliding pole at p = [vin, iLoad], from the definitions of DESIGN.md §2 and §4b:
// x* = [vo*(vo*/Ro + iLoad)/vin, vo*], w = P D x*, pole = the non-zero eigenvalue of
// (I - D x* w'/(w' D x*)) A(σ*).
double independent_pole(const Circuit& c, const Matrix2& P, const Vector2& p) {
  const double vo = c.vo_ref_V, Ro = c.Ro_ohm.nominal;
  const Vector2 x_star(vo * (vo / Ro + p(1)) / p(0), vo);
  Matrix2 D;
  D << 0.0, 1.0 / c.L_H, -1.0 / c.C_F, 0.0;
  const double off = p(0) / vo;  // 1 - σ*
  Matrix2 A;
  A << 0.0, -off / c.L_H, off / c.C_F, -1.0 / (Ro * c.C_F);
  const Vector2 Dx = D * x_star;
  const Vector2 w = P * Dx;
  const Matrix2 M = (Matrix2::Identity() - Dx * w.transpose() / w.dot(Dx)) * A;
  const Eigen::Vector2cd ev = Eigen::EigenSolver<Matrix2>(M).eigenvalues();
  const int big = std::abs(ev(0)) > std::abs(ev(1)) ? 0 : 1;
  EXPECT_LT(std::abs(ev(1 - big)), 1e-9 * std::abs(ev(big)));  // the other one is 0
  EXPECT_LT(std::fabs(ev(big).imag()), 1e-9 * std::abs(ev(big)));
  return ev(big).real();
}

double independent_slowest(const Circuit& c, const Matrix2& P, const std::vector<Vector2>& points) {
  double slowest = -std::numeric_limits<double>::infinity();
  for (const Vector2& p : points) slowest = std::max(slowest, independent_pole(c, P, p));
  return slowest;
}

std::pair<double, double> sym2_eigenvalues(const Matrix2& S) {
  const double half_trace = 0.5 * S.trace();
  const double diff = 0.5 * (S(0, 0) - S(1, 1));
  const double r = std::sqrt(diff * diff + S(0, 1) * S(1, 0));
  const double large = half_trace >= 0.0 ? half_trace + r : half_trace - r;
  const double small = large != 0.0 ? S.determinant() / large : 0.0;
  return {std::min(large, small), std::max(large, small)};
}

// λ_min(P) > 0 and λ_max(A'P + PA + 2αP) < 0 at the duty (and Ro) vertices, A from the formulas.
bool independently_certified(const Circuit& c, const Matrix2& P, double alpha) {
  if (!(sym2_eigenvalues(P).first > 0.0)) return false;
  const bool ro_range = c.Ro_ohm.min != c.Ro_ohm.max;
  for (double vin : {c.vin_V.min, c.vin_V.max})
    for (double Ro : {ro_range ? c.Ro_ohm.min : c.Ro_ohm.nominal, ro_range ? c.Ro_ohm.max : c.Ro_ohm.nominal}) {
      const double off = vin / c.vo_ref_V;
      Matrix2 A;
      A << 0.0, -off / c.L_H, off / c.C_F, -1.0 / (Ro * c.C_F);
      if (!(sym2_eigenvalues(A.transpose() * P + P * A + 2.0 * alpha * P).second < 0.0)) return false;
    }
  return true;
}

struct DesignCase {
  Circuit c;
  LmiProblem problem;
  LmiSolution center;
  std::vector<Vector2> points;
};

DesignCase make_case(const Circuit& c, double alpha) {
  DesignCase s{c, boost_lmi_problem(c, alpha), {}, report_points(c)};
  s.center = solve_analytic_center_ipopt(s.problem);
  return s;
}

TEST(FastSliding, PaperCircuitSlowestPoleIsFasterAndCertified) {
  const DesignCase s = make_case(testing::paper_circuit(), 40.0);
  ASSERT_EQ(s.center.status, LmiStatus::Solved);
  const FastSlidingResult r = optimize_fast_sliding(s.c, s.problem, s.center, s.points, 1e-6);
  ASSERT_EQ(r.status, LmiStatus::Solved) << r.message;
  ASSERT_TRUE(r.solution.certificate.valid);
  const Matrix2 P = r.solution.P;
  EXPECT_TRUE(independently_certified(s.c, P, 40.0));

  const double center_slowest = independent_slowest(s.c, Matrix2(s.center.P), s.points);
  const double slowest = independent_slowest(s.c, P, s.points);
  EXPECT_NEAR(r.slowest_pole_center_per_s, center_slowest, 1e-9 * std::fabs(center_slowest));
  EXPECT_NEAR(r.slowest_pole_per_s, slowest, 1e-9 * std::fabs(slowest));
  ASSERT_EQ(r.poles_per_s.size(), s.points.size());
  for (size_t i = 0; i < s.points.size(); ++i)
    EXPECT_NEAR(r.poles_per_s[i], independent_pole(s.c, P, s.points[i]), 1e-9 * std::fabs(slowest));
  // Strictly faster: at least 25 % (the figures are about -994 1/s and -1775 1/s).
  EXPECT_LT(slowest, 1.25 * center_slowest);

  // Margins: every scaled block keeps at least margin_rel of the center's own margin.
  ASSERT_EQ(r.margins_scaled.size(), r.min_eig_scaled.size());
  for (size_t j = 0; j < r.margins_scaled.size(); ++j) EXPECT_GE(r.min_eig_scaled[j], r.margins_scaled[j]);
  EXPECT_NEAR(r.solution.P_scaled.trace(), 1.0, tol::kAlgebraRel);

  // Dense grid over the normalised P̃ = [[t, b], [b, 1-t]]: the best certified grid point is
  // no better than the optimiser's answer (beyond the grid's resolution).
  const Eigen::Vector2d Tinv = s.problem.state_scale.cwiseInverse();
  double grid_best = std::numeric_limits<double>::infinity();
  const int N = 400;
  for (int i = 1; i < N; ++i)
    for (int j = -N / 2 + 1; j < N / 2; ++j) {
      const double t = static_cast<double>(i) / N, b = static_cast<double>(j) / N;
      if (t * (1.0 - t) <= b * b) continue;
      Matrix2 Ps;
      Ps << t, b, b, 1.0 - t;
      const Matrix2 Pg = Tinv.asDiagonal() * Ps * Tinv.asDiagonal();
      if (!independently_certified(s.c, Pg, 40.0)) continue;
      grid_best = std::min(grid_best, slowest_sliding_pole(s.c, Pg, s.points));
    }
  EXPECT_LE(slowest, grid_best * (1.0 - tol::kFastSlidingGridRel));  // poles < 0: "no slower"
  EXPECT_GE(slowest, grid_best * (1.0 + tol::kFastSlidingGridRel));
  std::printf("[ figures  ] paper alpha=40: slowest sliding pole %.2f 1/s (analytic center) -> %.2f 1/s "
              "(fast-sliding, %d COBYLA evaluations, pull-back %.3f); grid best %.2f 1/s; "
              "P_scaled = [[%.6f, %.6f], [., %.6f]]\n",
              center_slowest, slowest, r.solution.solver.iterations, r.pullback, grid_best,
              r.solution.P_scaled(0, 0), r.solution.P_scaled(0, 1), r.solution.P_scaled(1, 1));
}

TEST(FastSliding, OtherCircuitsStayCertifiedAndAreNeverSlower) {
  const std::vector<Circuit> cs = {
      // Ro uncertain (4 vertices).
      [] {
        Circuit c = testing::paper_circuit();
        c.Ro_ohm = {10.0, 8.0, 12.0};
        return c;
      }(),
      // 48 V -> 400 V at 2 kW.
      testing::make_circuit(470e-6, 100e-6, testing::fixed(80.0), {48.0, 40.0, 56.0}, {0.0, 0.0, 2.0}, 400.0),
  };
  for (const Circuit& c : cs) {
    const double alpha = 0.3 * max_decay_rate(boost_lmi_problem(c, 0.0)).alpha_max_per_s;
    const DesignCase s = make_case(c, alpha);
    ASSERT_EQ(s.center.status, LmiStatus::Solved);
    const FastSlidingResult r = optimize_fast_sliding(s.c, s.problem, s.center, s.points, 1e-6);
    ASSERT_EQ(r.status, LmiStatus::Solved) << r.message;
    EXPECT_TRUE(independently_certified(c, Matrix2(r.solution.P), alpha));
    const double center_slowest = independent_slowest(c, Matrix2(s.center.P), s.points);
    const double slowest = independent_slowest(c, Matrix2(r.solution.P), s.points);
    EXPECT_LT(slowest, center_slowest);
    std::printf("[ figures  ] Ro %g..%g, L %g, C %g, alpha %.3g: slowest pole %.2f -> %.2f 1/s\n", c.Ro_ohm.min,
                c.Ro_ohm.max, c.L_H, c.C_F, alpha, center_slowest, slowest);
  }
}

TEST(FastSliding, LargerMarginKeepsMoreOfTheCenterMargin) {
  const DesignCase s = make_case(testing::paper_circuit(), 40.0);
  const FastSlidingResult tight = optimize_fast_sliding(s.c, s.problem, s.center, s.points, 1e-6);
  const FastSlidingResult wide = optimize_fast_sliding(s.c, s.problem, s.center, s.points, 0.2);
  ASSERT_EQ(wide.status, LmiStatus::Solved) << wide.message;
  for (size_t j = 0; j < wide.margins_scaled.size(); ++j) {
    EXPECT_GE(wide.min_eig_scaled[j], wide.margins_scaled[j]);
    EXPECT_NEAR(wide.margins_scaled[j], 0.2 / 1e-6 * tight.margins_scaled[j], 1e-9 * wide.margins_scaled[j]);
  }
  // A smaller set cannot do better (up to the optimiser's tolerance), and still beats the center.
  EXPECT_GE(wide.slowest_pole_per_s, tight.slowest_pole_per_s * (1.0 + tol::kFastSlidingGridRel));
  EXPECT_LT(wide.slowest_pole_per_s, wide.slowest_pole_center_per_s);
}

TEST(FastSliding, BadInputsAreFailuresNotCrashes) {
  const DesignCase s = make_case(testing::paper_circuit(), 40.0);
  EXPECT_EQ(optimize_fast_sliding(s.c, s.problem, s.center, s.points, 2.0).status, LmiStatus::SolverFailure);
  EXPECT_EQ(optimize_fast_sliding(s.c, s.problem, s.center, {}, 1e-6).status, LmiStatus::SolverFailure);
  const LmiProblem infeasible = boost_lmi_problem(s.c, 5000.0);
  const LmiSolution none = solve_analytic_center_ipopt(infeasible);
  ASSERT_EQ(none.status, LmiStatus::Infeasible);
  const FastSlidingResult r = optimize_fast_sliding(s.c, infeasible, none, s.points, 1e-6);
  EXPECT_EQ(r.status, LmiStatus::Infeasible);
  EXPECT_FALSE(r.message.empty());
}

}  // namespace
}  // namespace boostdesign
