// The whole pipeline on real configs: every emitted number re-checked independently.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <string>

#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"
#include "boostdesign/report.hpp"
#include "cli_runner.hpp"
#include "estimator.hpp"
#include "sliding.hpp"
#include "tolerances.hpp"

using namespace boostdesign;
using boostdesign::testing::source_dir;

namespace {

Config load(const std::string& name) { return load_config(source_dir() + "/configs/" + name); }

// λ_max of a symmetric 2×2 matrix by its closed form (independent of Eigen's solvers).
double max_eig_sym2(const Eigen::Matrix2d& M) {
  const double m = 0.5 * (M(0, 0) + M(1, 1));
  const double d = 0.5 * (M(0, 0) - M(1, 1));
  return m + std::sqrt(d * d + M(0, 1) * M(1, 0));
}
double min_eig_sym2(const Eigen::Matrix2d& M) { return -max_eig_sym2(-M); }

void expect_certified(const Design& d) {
  const Eigen::Matrix2d P = d.P;
  EXPECT_NEAR(P(0, 1), P(1, 0), 1e-12 * P.cwiseAbs().maxCoeff());
  EXPECT_GT(min_eig_sym2(P), 0.0);
  EXPECT_NEAR(min_eig_sym2(P), d.lmi.certificate.min_eig_P, 1e-9 * P.norm());
  const double alpha = d.config.controller.alpha_per_s;
  ASSERT_EQ(d.lmi.certificate.max_eig_lmi.size(), d.vertices.size());
  for (size_t v = 0; v < d.vertices.size(); ++v) {
    const Eigen::Matrix2d A = averaged_matrix(d.config.circuit, d.vertices[v].sigma, d.vertices[v].Ro_ohm);
    const Eigen::Matrix2d M = A.transpose() * P + P * A + 2 * alpha * P;
    EXPECT_LT(max_eig_sym2(M), 0.0) << "vertex " << v;
    EXPECT_NEAR(max_eig_sym2(M), d.lmi.certificate.max_eig_lmi[v], 1e-9 * M.norm());
  }
  EXPECT_TRUE(d.lmi.certificate.valid);
}

}  // namespace

TEST(Synth, PaperConfigIsCertifiedAndCrossChecked) {
  const DesignResult r = synthesize(load("paper.json"));
  ASSERT_EQ(r.status, DesignStatus::Done) << r.message;
  const Design& d = r.design;
  expect_certified(d);
  EXPECT_NEAR(d.x_star(0), 57.857, 1e-3);
  EXPECT_LT(d.x_star_residual.norm(), 1e-9);
  // ᾱ: its measured value (below the single-vertex bound 1/(2 Ro C) = 1000 1/s).
  EXPECT_NEAR(d.alpha_bound.alpha_max_per_s, tol::kPaperAlphaMax, tol::kPaperAlphaMaxAbs);
  EXPECT_LT(d.alpha_bound.alpha_upper_per_s, 1000.0);
  EXPECT_LE(d.alpha_bound.alpha_upper_per_s - d.alpha_bound.alpha_max_per_s,
            tol::kAlphaMaxRel * d.alpha_bound.alpha_max_per_s);
  EXPECT_EQ(d.analytic_center.solver.name, "ipopt");
  EXPECT_GE(d.crosscheck_rel_diff, 0.0);  // -1 would mean "no cross-check"
  EXPECT_LT(d.crosscheck_rel_diff, tol::kSolverAgreementRel);
  // κ = diag(λL, -λC) and θ = γλ (DESIGN.md §5).
  EXPECT_NEAR(d.kappa(0, 0), 4.0, 1e-12);
  EXPECT_NEAR(d.kappa(1, 1), -0.2, 1e-12);
  EXPECT_NEAR(d.theta(0, 0), 10000.0, 1e-9);
}

TEST(Synth, SlidingPolesAndHysteresisAgreeWithTheirDefinitions) {
  const DesignResult r = synthesize(load("paper.json"));
  ASSERT_EQ(r.status, DesignStatus::Done);
  const Design& d = r.design;
  const Circuit& c = d.config.circuit;
  ASSERT_EQ(d.sliding.size(), 5u);
  for (const SlidingPoint& s : d.sliding) {
    // Direct eigenvalue computation of the sliding dynamics (DESIGN.md §4b).
    const Vector2 p(s.vin_V, s.iload_A);
    const Vector2 xs = equilibrium(c, p);
    const Matrix2 D = switch_difference(c);
    const Vector2 w = d.P * D * xs, Dx = D * xs;
    const Matrix2 M = (Matrix2::Identity() - Dx * w.transpose() / w.dot(Dx)) *
                      averaged_matrix(c, sigma_star(c, p(0)), c.Ro_ohm.nominal);
    const Eigen::Vector2cd ev = Eigen::EigenSolver<Matrix2>(M).eigenvalues();
    const double pole = std::fabs(ev(0).real()) > std::fabs(ev(1).real()) ? ev(0).real() : ev(1).real();
    EXPECT_NEAR(s.pole_per_s, pole, 1e-8 * std::fabs(pole));
    EXPECT_LT(s.pole_per_s, 0.0);
    EXPECT_NEAR(s.settling_time_s, 4.0 / std::fabs(pole), 1e-8 * s.settling_time_s);
  }
  // The schedule's h against DESIGN.md §4's width written out here from the circuit values (A_σ,
  // G, x* by hand), not through hysteresis_width/switching_frequency, which invert each other.
  auto h_by_hand = [&](double vin, double iload) {
    const double L = c.L_H, C = c.C_F, Ro = c.Ro_ohm.nominal, vo = c.vo_ref_V;
    const Vector2 xs(vo * (vo / Ro + iload) / vin, vo);
    Matrix2 A0, A1, G;
    A0 << 0, -1 / L, 1 / C, -1 / (Ro * C);
    A1 << 0, 0, 0, -1 / (Ro * C);
    G << 1 / L, 0, 0, -1 / C;
    const Vector2 p(vin, iload);
    const Vector2 b0 = A0 * xs + G * p, b1 = A1 * xs + G * p;
    const Vector2 w = d.P * (A1 - A0) * xs;  // P D x*
    return std::fabs(b0.dot(w) * b1.dot(w)) / (2.0 * 200e3 * (std::fabs(b0.dot(w)) + std::fabs(b1.dot(w))));
  };
  for (size_t i = 0; i < d.schedule.vin_V.size(); ++i)
    for (size_t j = 0; j < d.schedule.iload_A.size(); ++j) {
      const double h = d.schedule_formula.h[i * d.schedule.iload_A.size() + j];
      const double expected = h_by_hand(d.schedule.vin_V[i], d.schedule.iload_A[j]);
      EXPECT_NEAR(h, expected, tol::kHandFormulaRel * expected) << i << "," << j;
    }
  EXPECT_NEAR(d.h_formula_nominal, h_by_hand(350.0, 0.0), tol::kHandFormulaRel * d.h_formula_nominal);
  EXPECT_LE(d.fs_range_fixed_h.min_Hz, 200e3);
  EXPECT_GE(d.fs_range_fixed_h.max_Hz, 200e3);
}

class ShippedConfig : public ::testing::TestWithParam<const char*> {};

TEST_P(ShippedConfig, SynthesizesACertifiedDesign) {
  const DesignResult r = synthesize(load(GetParam()));
  ASSERT_EQ(r.status, DesignStatus::Done) << r.message;
  expect_certified(r.design);
  // rel_diff = -1 means "no cross-check", which a bare `< tol` would pass: state it instead.
  if (std::string(GetParam()) == "lv_12to24.json") {
    // Known gap: NLopt LD_LBFGS returns NLOPT_SUCCESS after 4 iterations away from the center on
    // this circuit, so the report has no cross-check. When that is fixed, drop this branch.
    EXPECT_EQ(r.design.crosscheck_rel_diff, -1.0);
  } else {
    EXPECT_GE(r.design.crosscheck_rel_diff, 0.0);
    EXPECT_LT(r.design.crosscheck_rel_diff, tol::kSolverAgreementRel);
  }
  for (const SlidingPoint& s : r.design.sliding) EXPECT_LT(s.pole_per_s, 0.0);
}
INSTANTIATE_TEST_SUITE_P(Configs, ShippedConfig,
                         ::testing::Values("paper.json", "lv_12to24.json", "ev_400to800.json", "ro_range.json",
                                           "polynomial.json"));

TEST(Synth, RoRangeUsesFourVertices) {
  const DesignResult r = synthesize(load("ro_range.json"));
  ASSERT_EQ(r.status, DesignStatus::Done);
  EXPECT_EQ(r.design.vertices.size(), 4u);
  EXPECT_EQ(r.design.lmi.certificate.max_eig_lmi.size(), 4u);
}

TEST(Synth, AlphaAboveTheBoundIsInfeasibleAndSaysSo) {
  Config cfg = load("paper.json");
  const DesignResult ok = synthesize(cfg);
  ASSERT_EQ(ok.status, DesignStatus::Done);
  const double alpha_max = ok.design.alpha_bound.alpha_max_per_s;
  cfg.controller.alpha_per_s = alpha_max * (1 + 5 * tol::kAlphaMaxRel);
  const DesignResult bad = synthesize(cfg);
  EXPECT_EQ(bad.status, DesignStatus::Infeasible);
  EXPECT_NE(bad.message.find("alpha_max"), std::string::npos) << bad.message;
  cfg.controller.alpha_per_s = alpha_max * (1 - 5 * tol::kAlphaMaxRel);
  const DesignResult near = synthesize(cfg);
  ASSERT_EQ(near.status, DesignStatus::Done) << near.message;
  expect_certified(near.design);
}

TEST(Synth, FastSlidingIsFasterAndStillCertified) {
  Config cfg = load("paper.json");
  cfg.lmi.objective = LmiObjective::FastSliding;
  const DesignResult r = synthesize(cfg);
  ASSERT_EQ(r.status, DesignStatus::Done) << r.message;
  expect_certified(r.design);
  double slow_center = -HUGE_VAL, slow_fast = -HUGE_VAL;
  for (const auto& s : r.design.sliding_analytic_center) slow_center = std::max(slow_center, s.pole_per_s);
  for (const auto& s : r.design.sliding) slow_fast = std::max(slow_fast, s.pole_per_s);
  // Strictly faster: at least 20 % further left than the analytic center's slowest pole.
  EXPECT_LT(slow_fast, 1.2 * slow_center) << "analytic center " << slow_center << ", fast " << slow_fast;
}

TEST(Synth, SameInputGivesTheSameReport) {
  const Config cfg = load("paper.json");
  const std::string a = design_report(synthesize(cfg)).dump();
  const std::string b = design_report(synthesize(cfg)).dump();
  EXPECT_EQ(a, b);
}

TEST(Synth, UnstableFilteredEstimatorIsRejected) {
  // A_p - κGC_p is placed at -λ, but 2 filters with γ = 2.5 on a 2nd-order polynomial model
  // destabilise the whole estimator (a pole near +1019 1/s): a config error, not a design.
  Config cfg = load("paper.json");
  const ExoModel exo = polynomial_exo_model(2);
  cfg.estimator.model = ExoModelKind::Polynomial;
  cfg.estimator.order = 2;
  cfg.estimator.A_p = exo.A_p;
  cfg.estimator.C_p = exo.C_p;
  cfg.estimator.r = 2;
  try {
    synthesize(cfg);
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.path(), "estimator");
    EXPECT_NE(std::string(e.what()).find("unstable"), std::string::npos) << e.what();
  }
  cfg.estimator.r = 1;
  const DesignResult ok = synthesize(cfg);
  ASSERT_EQ(ok.status, DesignStatus::Done);
  EXPECT_LT(ok.design.estimator_max_real_part, 0.0);
}
