#include <gtest/gtest.h>

#include <cmath>

#include "boostdesign/model.hpp"
#include "boost_lmi.hpp"
#include "paper_circuit.hpp"
#include "tolerances.hpp"

using namespace boostdesign;
using boostdesign::testing::paper_circuit;

TEST(Model, DutyBoundsOfThePaperCircuit) {
  const DutyBounds d = duty_bounds(paper_circuit());
  EXPECT_NEAR(d.sigma_star_min, 1.0 - 400.0 / 450.0, 1e-15);
  EXPECT_NEAR(d.sigma_star_max, 1.0 - 300.0 / 450.0, 1e-15);
  EXPECT_NEAR(d.sigma_star_nominal, 0.2222, 1e-4);  // DESIGN.md §2
}

TEST(Model, NominalEquilibriumMatchesDesignNumbers) {
  const Circuit c = paper_circuit();
  const Vector2 x = equilibrium(c, nominal_parameters(c));
  EXPECT_NEAR(x(0), 57.857, 1e-3);  // DESIGN.md §2: iL* = 57.857 A (the paper's formula gives 0 A)
  EXPECT_NEAR(x(1), 450.0, 450.0 * tol::kAlgebraRel);
}

TEST(Model, EquilibriumResidualVanishesOverTheOperatingBox) {
  Circuit c = paper_circuit();
  for (double vin : {300.0, 350.0, 400.0})
    for (double iload : {0.0, 10.0, 20.0})
      for (double Ro : {5.0, 10.0, 40.0}) {
        const Vector2 p(vin, iload);
        const Vector2 x = equilibrium(c, p, Ro);
        const Vector2 res = equilibrium_residual(c, p, x, Ro);
        // Residual relative to the size of the terms it balances (G p ~ vin/L).
        EXPECT_LT(res.lpNorm<Eigen::Infinity>(), 1e-12 * vin / c.L_H);
        // Closed form of DESIGN.md §2: iL* = vo*(vo*/Ro + iLoad)/vin.
        EXPECT_NEAR(x(0), 450.0 * (450.0 / Ro + iload) / vin, 1e-12 * x(0));
        EXPECT_NEAR(x(1), 450.0, 1e-12 * 450.0);
      }
}

TEST(Model, ModeMatricesAndDifference) {
  const Circuit c = paper_circuit();
  const Matrix2 A0 = mode_matrix(c, 0, 10.0), A1 = mode_matrix(c, 1, 10.0);
  EXPECT_DOUBLE_EQ(A0(0, 1), -1000.0);
  EXPECT_DOUBLE_EQ(A0(1, 0), 20000.0);
  EXPECT_DOUBLE_EQ(A0(1, 1), -2000.0);
  EXPECT_DOUBLE_EQ(A1(0, 1), 0.0);
  EXPECT_DOUBLE_EQ(A1(1, 0), 0.0);
  EXPECT_TRUE((A1 - A0).isApprox(switch_difference(c), 1e-15));
  EXPECT_TRUE(averaged_matrix(c, 0.25, 10.0).isApprox(0.25 * A1 + 0.75 * A0, 1e-15));
}

TEST(Model, LmiVerticesOverTheDutyAndLoadBox) {
  Circuit c = paper_circuit();
  EXPECT_EQ(lmi_vertices(c).size(), 2u);
  c.Ro_ohm = {10.0, 8.0, 12.0};
  const auto v = lmi_vertices(c);
  ASSERT_EQ(v.size(), 4u);
  EXPECT_DOUBLE_EQ(v[0].Ro_ohm, 8.0);
  EXPECT_DOUBLE_EQ(v[3].Ro_ohm, 12.0);
  EXPECT_DOUBLE_EQ(v[3].sigma, 1.0 - 300.0 / 450.0);
}

TEST(Model, PerUnitScalingMakesTheAveragedModelOrderOne) {
  const Circuit c = paper_circuit();
  const LmiProblem problem = boost_lmi_problem(c, 40.0);
  const Eigen::Matrix2d T = problem.state_scale.asDiagonal();
  for (const auto& A : problem.vertices) {
    const Eigen::Matrix2d scaled = T.inverse() * A * T / problem.time_scale_per_s;
    EXPECT_LE(scaled.cwiseAbs().maxCoeff(), 1.0 + 1e-12);
    EXPECT_GE(scaled.cwiseAbs().maxCoeff(), 0.1);
  }
}
