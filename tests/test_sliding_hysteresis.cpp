#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>

#include "hysteresis.hpp"
#include "paper_circuit.hpp"
#include "sliding.hpp"
#include "tolerances.hpp"

using namespace boostdesign;
using boostdesign::testing::paper_circuit;

namespace {

// Two positive definite matrices with different shapes; the formulas hold for any P ≻ 0.
std::vector<Matrix2> sample_P() {
  Matrix2 a, b;
  a << 2.0e-3, 1.0e-4, 1.0e-4, 1.2e-4;
  b << 1.0, -0.02, -0.02, 0.004;
  return {a, b};
}

}  // namespace

TEST(Sliding, PoleMatchesTheReducedOneDimensionalMotion) {
  const Circuit c = paper_circuit();
  const Matrix2 D = switch_difference(c);
  for (const Matrix2& P : sample_P())
    for (const Vector2& p : report_points(c)) {
      // Independent route: on the line δx = t v with w'v = 0, and u ⊥ D x*, u'δx' = u'A v t.
      const Vector2 x_star = equilibrium(c, p);
      const Vector2 w = P * D * x_star;
      const Vector2 v(w(1), -w(0));
      const Vector2 Dx = D * x_star;
      const Vector2 u(Dx(1), -Dx(0));
      const Matrix2 A = averaged_matrix(c, sigma_star(c, p(0)), c.Ro_ohm.nominal);
      const double reduced = u.dot(A * v) / u.dot(v);
      EXPECT_NEAR(sliding_pole(c, P, p), reduced, 1e-9 * std::fabs(reduced));

      // And the full 2×2 eigenvalues: one is 0, the other is the pole.
      const Matrix2 M = (Matrix2::Identity() - Dx * w.transpose() / w.dot(Dx)) * A;
      const Eigen::Vector2cd ev = Eigen::EigenSolver<Matrix2>(M).eigenvalues();
      const double e0 = ev(0).real(), e1 = ev(1).real();
      const double nonzero = std::fabs(e0) > std::fabs(e1) ? e0 : e1;
      EXPECT_NEAR(std::min(std::fabs(e0), std::fabs(e1)), 0.0, 1e-9 * std::fabs(nonzero));
      EXPECT_NEAR(sliding_pole(c, P, p), nonzero, 1e-9 * std::fabs(nonzero));
    }
}

TEST(Sliding, SettlingTimeIsFourTimeConstants) {
  EXPECT_DOUBLE_EQ(settling_time_2pct(-400.0), 0.01);
  EXPECT_DOUBLE_EQ(settling_time_2pct(-80.0), 0.05);
}

TEST(Sliding, SurfaceVanishesAtTheEquilibrium) {
  const Circuit c = paper_circuit();
  const Vector2 x_star = equilibrium(c, nominal_parameters(c));
  const Matrix2 P = sample_P()[0];
  EXPECT_EQ(switching_surface(P, switch_difference(c), x_star, x_star), 0.0);
  // Below the equilibrium current the law asks for σ = 1 (charge the inductor): s < 0.
  const Vector2 low = x_star - Vector2(5.0, 0.0);
  const Matrix2 D = switch_difference(c);
  const double s = switching_surface(P, D, low, x_star);
  EXPECT_NEAR(s, (low - x_star).dot(P * D * low), 1e-12 * std::fabs(s));
}

TEST(Hysteresis, WidthReproducesTheTargetFrequencyByTheClosedForm) {
  const Circuit c = paper_circuit();
  const Matrix2 D = switch_difference(c);
  for (const Matrix2& P : sample_P())
    for (const Vector2& p : report_points(c)) {
      const double h = hysteresis_width(c, P, p, 200e3);
      // DESIGN.md §4, eq. switchingFrequency written out with b0, b1 and x* from scratch.
      const double vin = p(0), iload = p(1);
      const Vector2 xs(450.0 * (450.0 / 10.0 + iload) / vin, 450.0);
      Matrix2 A0, A1, G;
      A0 << 0, -1 / c.L_H, 1 / c.C_F, -1 / (10.0 * c.C_F);
      A1 << 0, 0, 0, -1 / (10.0 * c.C_F);
      G << 1 / c.L_H, 0, 0, -1 / c.C_F;
      const Vector2 b0 = A0 * xs + G * p, b1 = A1 * xs + G * p;
      const double num = std::fabs(b0.dot(P * D * xs) * xs.dot(D.transpose() * P * b1));
      const double den = std::fabs(b0.dot(P * D * xs)) + std::fabs(b1.dot(P * D * xs));
      const double fs = num / (2 * h * den);
      EXPECT_NEAR(fs, 200e3, 200e3 * 1e-12);
      EXPECT_NEAR(switching_frequency(c, P, p, h), 200e3, 200e3 * 1e-12);
      EXPECT_NEAR(switching_frequency(c, P, p, 2 * h), 100e3, 100e3 * 1e-12);
    }
}

TEST(Hysteresis, ScheduleIsExactAtNodesAndBilinearBetween) {
  const Circuit c = paper_circuit();
  const Matrix2 P = sample_P()[0];
  const HysteresisSchedule s = hysteresis_schedule(c, P, 200e3, 9, 5);
  ASSERT_EQ(s.vin_V.size(), 9u);
  ASSERT_EQ(s.iload_A.size(), 5u);
  ASSERT_EQ(s.h.size(), 45u);
  EXPECT_DOUBLE_EQ(s.vin_V.front(), 300.0);
  EXPECT_DOUBLE_EQ(s.vin_V.back(), 400.0);
  EXPECT_DOUBLE_EQ(s.iload_A[2], 10.0);
  for (size_t i = 0; i < 9; ++i)
    for (size_t j = 0; j < 5; ++j) {
      const double h = hysteresis_width(c, P, {s.vin_V[i], s.iload_A[j]}, 200e3);
      EXPECT_NEAR(s.lookup(s.vin_V[i], s.iload_A[j]), h, 1e-14 * h);
    }
  // Midpoint of a cell is the mean of its four corners.
  const double mid = s.lookup(0.5 * (s.vin_V[2] + s.vin_V[3]), 0.5 * (s.iload_A[1] + s.iload_A[2]));
  const double mean = 0.25 * (s.h[2 * 5 + 1] + s.h[2 * 5 + 2] + s.h[3 * 5 + 1] + s.h[3 * 5 + 2]);
  EXPECT_NEAR(mid, mean, 1e-14 * mean);
  // Clamped outside the box.
  EXPECT_DOUBLE_EQ(s.lookup(100.0, -5.0), s.h[0]);
  EXPECT_DOUBLE_EQ(s.lookup(1000.0, 50.0), s.h.back());
  // The scheduled h is interpolated, so between nodes fs stays close to the target (< 1 %).
  const double fs_mid = switching_frequency(c, P, {325.0 + 3.125, 12.5}, s.lookup(328.125, 12.5));
  EXPECT_NEAR(fs_mid, 200e3, 0.01 * 200e3);
}

TEST(Hysteresis, FixedWidthFrequencyRangeBracketsTheNominal) {
  const Circuit c = paper_circuit();
  const Matrix2 P = sample_P()[0];
  const HysteresisSchedule s = hysteresis_schedule(c, P, 200e3, 9, 5);
  const double h = hysteresis_width(c, P, nominal_parameters(c), 200e3);
  const FrequencyRange r = fixed_h_frequency_range(c, P, h, s);
  EXPECT_LE(r.min_Hz, 200e3 * (1 + 1e-12));
  EXPECT_GE(r.max_Hz, 200e3 * (1 - 1e-12));
  double lo = HUGE_VAL, hi = 0;
  for (double vin : s.vin_V)
    for (double il : s.iload_A) {
      const double f = switching_frequency(c, P, {vin, il}, h);
      lo = std::min(lo, f);
      hi = std::max(hi, f);
    }
  EXPECT_DOUBLE_EQ(r.min_Hz, lo);
  EXPECT_DOUBLE_EQ(r.max_Hz, hi);
}
