#include <gtest/gtest.h>

#include <cmath>

#include "boostdesign/model.hpp"
#include "estimator.hpp"
#include "paper_circuit.hpp"
#include "tolerances.hpp"

using namespace boostdesign;
using boostdesign::testing::paper_circuit;

namespace {

// Characteristic polynomial of M by Faddeev–LeVerrier, an independent route from the
// eigen-solver: (s + λ)^m has coefficients binom(m, k) λ^k.
std::vector<double> characteristic_polynomial(const Eigen::MatrixXd& M) {
  const Eigen::Index m = M.rows();
  std::vector<double> c(static_cast<size_t>(m + 1));
  c[0] = 1.0;
  Eigen::MatrixXd Mk = Eigen::MatrixXd::Identity(m, m);
  for (Eigen::Index k = 1; k <= m; ++k) {
    const Eigen::MatrixXd AM = M * Mk;
    c[static_cast<size_t>(k)] = -AM.trace() / static_cast<double>(k);
    Mk = AM + c[static_cast<size_t>(k)] * Eigen::MatrixXd::Identity(m, m);
  }
  return c;
}

void expect_all_poles_at(const ExoModel& exo, const Eigen::Matrix2d& G, const Eigen::MatrixXd& kappa,
                         double lambda) {
  const Eigen::MatrixXd closed = exo.A_p - kappa * G * exo.C_p;
  const auto coeffs = characteristic_polynomial(closed / lambda);  // (s+1)^m in unit time
  const size_t m = coeffs.size() - 1;
  double binom = 1.0;
  for (size_t k = 0; k <= m; ++k) {
    EXPECT_NEAR(coeffs[k], binom, 1e-8 * binom) << "coefficient " << k;
    binom = binom * static_cast<double>(m - k) / static_cast<double>(k + 1);
  }
  // Roots have multiplicity ≤ m (each decoupled chain gives m/2): m bounds the sensitivity.
  const double multiplicity = static_cast<double>(m);
  const double pole_tol = lambda * std::pow(tol::kPolePerturbation, 1.0 / multiplicity);
  for (const auto& z : estimator_poles(exo, G, kappa)) {
    EXPECT_NEAR(z.real(), -lambda, pole_tol);
    EXPECT_NEAR(z.imag(), 0.0, pole_tol);
  }
}

}  // namespace

TEST(Estimator, ConstantModelGainIsLambdaTimesGInverse) {
  const Circuit c = paper_circuit();
  const Eigen::Matrix2d G = input_matrix(c);
  const EstimatorGain g = estimator_gain(constant_exo_model(), G, 4000.0);
  ASSERT_EQ(g.status, GainStatus::Ok);
  // DESIGN.md §5: κ = λ G^-1 = diag(λ L, -λ C).
  EXPECT_NEAR(g.kappa(0, 0), 4000.0 * 1e-3, 1e-12);
  EXPECT_NEAR(g.kappa(1, 1), -4000.0 * 50e-6, 1e-15);
  EXPECT_NEAR(g.kappa(0, 1), 0.0, 1e-15);
  EXPECT_NEAR(g.kappa(1, 0), 0.0, 1e-15);
  expect_all_poles_at(constant_exo_model(), G, g.kappa, 4000.0);
}

class PolynomialOrder : public ::testing::TestWithParam<int> {};

TEST_P(PolynomialOrder, EveryPoleAtMinusLambda) {
  const Eigen::Matrix2d G = input_matrix(paper_circuit());
  const ExoModel exo = polynomial_exo_model(GetParam());
  ASSERT_EQ(exo.A_p.rows(), 2 * (GetParam() + 1));
  const EstimatorGain g = estimator_gain(exo, G, 4000.0);
  ASSERT_EQ(g.status, GainStatus::Ok) << g.message;
  expect_all_poles_at(exo, G, g.kappa, 4000.0);
}
INSTANTIATE_TEST_SUITE_P(Orders, PolynomialOrder, ::testing::Values(0, 1, 2, 3));

TEST(Estimator, CoupledGeneralModelByOutputReduction) {
  // A constant p1 and a sinusoidal iLoad at 50 Hz sharing nothing would decouple; couple the
  // channels through the output instead: p = [ζ1 + ζ2, ζ2].
  ExoModel exo;
  const double w = 2 * M_PI * 50.0;
  exo.A_p = Eigen::MatrixXd::Zero(3, 3);
  exo.A_p(1, 2) = w;
  exo.A_p(2, 1) = -w;
  exo.C_p = Eigen::MatrixXd::Zero(2, 3);
  exo.C_p << 1, 1, 0, 0, 1, 0;
  const Eigen::Matrix2d G = input_matrix(paper_circuit());
  const EstimatorGain g = estimator_gain(exo, G, 3000.0);
  ASSERT_EQ(g.status, GainStatus::Ok) << g.message;
  expect_all_poles_at(exo, G, g.kappa, 3000.0);
}

TEST(Estimator, UnobservableModelIsReported) {
  // A state that no output sees: ζ3 integrates into nothing.
  ExoModel exo;
  exo.A_p = Eigen::MatrixXd::Zero(3, 3);
  exo.C_p = Eigen::MatrixXd::Zero(2, 3);
  exo.C_p << 1, 0, 0, 0, 1, 0;
  const Eigen::Matrix2d G = input_matrix(paper_circuit());
  EXPECT_FALSE(is_observable(exo, G));
  const EstimatorGain g = estimator_gain(exo, G, 4000.0);
  EXPECT_EQ(g.status, GainStatus::Unobservable);
  EXPECT_NE(g.message.find("not observable"), std::string::npos);
}

TEST(Estimator, FilterGain) {
  const Eigen::Matrix2d theta = filter_gain(4000.0, 2.5);
  EXPECT_DOUBLE_EQ(theta(0, 0), 10000.0);
  EXPECT_DOUBLE_EQ(theta(1, 1), 10000.0);
  EXPECT_DOUBLE_EQ(theta(0, 1), 0.0);
}
