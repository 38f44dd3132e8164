// Simulator plant numerics: exact mode propagation against closed forms, the series used for
// event location, open-loop averaging, the noise generator, the PV and battery models, and the
// S3 integration method against a fine reference (issue 3, "Tests").
#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <iostream>
#include <unsupported/Eigen/FFT>
#include <vector>

#include "boostdesign/scenario.hpp"
#include "battery.hpp"
#include "noise.hpp"
#include "pv.hpp"
#include "sim_loop.hpp"
#include "tolerances.hpp"

#include "paper_circuit.hpp"

namespace bd = boostdesign;

namespace {

using bd::testing::paper_circuit;

constexpr double kTs = 50e-9;

// Mode 1 (switch on): iL integrates vin/L, vo is an RC decay towards -Ro iLoad.
Eigen::Vector2d mode1_closed_form(const bd::Circuit& c, const Eigen::Vector2d& x0, const Eigen::Vector2d& p,
                                  double t) {
  const double R = c.Ro_ohm.nominal;
  return {x0(0) + p(0) / c.L_H * t, -R * p(1) + (x0(1) + R * p(1)) * std::exp(-t / (R * c.C_F))};
}

// Mode 0 (switch off): a damped LC oscillator around xe = [vin/Ro + iLoad, vin].
Eigen::Vector2d mode0_closed_form(const bd::Circuit& c, const Eigen::Vector2d& x0, const Eigen::Vector2d& p,
                                  double t) {
  const double R = c.Ro_ohm.nominal, L = c.L_H, C = c.C_F;
  const double a = 1.0 / (R * C);
  const double w = std::sqrt(1.0 / (L * C) - 0.25 * a * a);
  const double xe0 = p(0) / R + p(1), xe1 = p(0);
  const double e0 = x0(0) - xe0, e1 = x0(1) - xe1;
  // e(t) = exp(-a t/2) [cos(wt) e0 + sin(wt)/w (A0 + a/2 I) e0], A0 = [[0, -1/L], [1/C, -a]].
  const double cs = std::cos(w * t), sn = std::sin(w * t) / w, d = std::exp(-0.5 * a * t);
  const double m00 = 0.5 * a, m01 = -1.0 / L, m10 = 1.0 / C, m11 = -0.5 * a;
  return {xe0 + d * (cs * e0 + sn * (m00 * e0 + m01 * e1)), xe1 + d * (cs * e1 + sn * (m10 * e0 + m11 * e1))};
}

double rel_err(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return (a - b).norm() / b.norm(); }

}  // namespace

TEST(SimPlant, EachModeMatchesItsClosedFormOverOneStepAnd1e5Steps) {
  const bd::Circuit c = paper_circuit();
  const bd::ExactModes<2> modes = bd::converter_modes(c, kTs);
  const Eigen::Vector2d p(350.0, 7.0);
  const Eigen::Vector2d x0(12.0, 420.0);
  for (int sigma = 0; sigma < 2; ++sigma) {
    auto closed = [&](double t) { return sigma ? mode1_closed_form(c, x0, p, t) : mode0_closed_form(c, x0, p, t); };
    EXPECT_LE(rel_err(modes.step(sigma, x0, p), closed(kTs)), bd::tol::kSimModeRel) << "sigma " << sigma;
    Eigen::Vector2d x = x0;
    const long n = 100000;
    for (long k = 0; k < n; ++k) x = modes.step(sigma, x, p);
    std::cout << "[figure] mode " << sigma << ": rel. error 1 step " << rel_err(modes.step(sigma, x0, p), closed(kTs))
              << ", 1e5 steps " << rel_err(x, closed(n * kTs)) << "\n";
    EXPECT_LE(rel_err(x, closed(n * kTs)), bd::tol::kSimModeRel) << "sigma " << sigma;
  }
}

TEST(SimPlant, SeriesSolutionAgreesWithExactStepAndClosedFormInsideTheStep) {
  const bd::Circuit c = paper_circuit();
  const bd::ExactModes<2> modes = bd::converter_modes(c, kTs);
  ASSERT_TRUE(modes.supports_series());
  const Eigen::Vector2d p(300.0, 20.0), x0(80.0, 455.0);
  bd::ExactModes<2>::Series s;
  for (int sigma = 0; sigma < 2; ++sigma) {
    modes.series(sigma, x0, p, s);
    EXPECT_LE(rel_err(bd::ExactModes<2>::eval(s, kTs), modes.step(sigma, x0, p)), bd::tol::kSimSeriesRel);
    const double tau = kTs / 3.0;
    const Eigen::Vector2d ref = sigma ? mode1_closed_form(c, x0, p, tau) : mode0_closed_form(c, x0, p, tau);
    EXPECT_LE(rel_err(bd::ExactModes<2>::eval(s, tau), ref), bd::tol::kSimModeRel);
    // The derivative of the series is the vector field A x + G p at τ = 0.
    const Eigen::Vector2d f = modes.A(sigma) * x0 + modes.B() * p;
    EXPECT_LE((bd::ExactModes<2>::derivative(s, 0.0) - f).norm(), 1e-12 * f.norm());
  }
  EXPECT_EQ(bd::series_terms(5.0), -1);  // too long a step is refused, not silently wrong
}

// Open loop at a fixed duty d: the cycle average converges to the averaged-model equilibrium
// x̄ = -A(d)^-1 G p, with an O(T²) averaging error (halving the period divides it by ~4).
TEST(SimPlant, OpenLoopCycleAverageConvergesToAveragedEquilibrium) {
  const bd::Circuit c = paper_circuit();
  const bd::ExactModes<2> modes = bd::converter_modes(c, kTs);
  const Eigen::Vector2d p(350.0, 5.0);
  const double d = bd::sigma_star(c, p(0));
  const Eigen::Vector2d xbar = -bd::averaged_matrix(c, d, c.Ro_ohm.nominal).inverse() * bd::input_matrix(c) * p;
  auto cycle_average_error = [&](int period_steps) {
    const int on = static_cast<int>(std::lround(d * period_steps));
    const double d_real = static_cast<double>(on) / period_steps;  // realised duty on the step grid
    const Eigen::Vector2d xbar_real =
        -bd::averaged_matrix(c, d_real, c.Ro_ohm.nominal).inverse() * bd::input_matrix(c) * p;
    Eigen::Vector2d x = xbar_real;
    const long settle_cycles = static_cast<long>(0.03 / (period_steps * kTs));  // 30 ms ≫ 1/(a/2) = 1 ms
    for (long cyc = 0; cyc < settle_cycles; ++cyc)
      for (int k = 0; k < period_steps; ++k) x = modes.step(k < on ? 1 : 0, x, p);
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    for (int k = 0; k < period_steps; ++k) {
      const Eigen::Vector2d x1 = modes.step(k < on ? 1 : 0, x, p);
      sum += 0.5 * (x + x1);  // trapezoid on the exact samples
      x = x1;
    }
    const Eigen::Vector2d avg = sum / period_steps;
    return std::pair<double, double>{(avg - xbar_real).cwiseQuotient(xbar_real).cwiseAbs().maxCoeff(),
                                     (xbar_real - xbar).norm() / xbar.norm()};
  };
  const auto [e100, q100] = cycle_average_error(200);  // 100 kHz
  const auto [e50, q50] = cycle_average_error(100);    // 200 kHz
  std::cout << "[figure] open loop: cycle-average error " << e50 << " at 200 kHz, " << e100
            << " at 100 kHz (ratio " << e100 / e50 << ")\n";
  EXPECT_LE(e50, 1e-5) << "cycle average vs averaged equilibrium at 200 kHz (measured 2.7e-6)";
  EXPECT_GT(e100 / e50, 3.5) << "averaging error should fall ~4x when the period halves";
  EXPECT_LT(e100 / e50, 4.5);
  EXPECT_LE(q50, 1e-2);  // duty quantisation to 1/100 moves x̄ by at most ~1 %
  (void)q100;
}

TEST(SimNoise, VarianceMatchesBandLimitedWhiteNoiseThroughTheHighPass) {
  const double power = 1e-10, fc = 100e3;
  bd::NoiseGenerator gen(power, fc, kTs, 7);
  const double sigma2 = power / kTs;  // DESIGN.md §6
  const double a = std::exp(-2.0 * M_PI * fc * kTs);
  const double expected = 2.0 * sigma2 / (1.0 + a);  // Var of (1 - z^-1)/(1 - a z^-1) applied to white noise
  const long n = 2000000;
  double s = 0.0, s2 = 0.0;
  for (long k = 0; k < n; ++k) {
    const double v = gen.next();
    s += v;
    s2 += v * v;
  }
  const double mean = s / n, var = s2 / n - mean * mean;
  // Standard error of a variance estimate ≈ var sqrt(2/n) (the output is nearly white).
  std::cout << "[figure] noise variance " << var << " expected " << expected << "\n";
  EXPECT_NEAR(var, expected, bd::tol::kStatisticalSigmas * expected * std::sqrt(2.0 / n) * 1.5);
  EXPECT_NEAR(mean, 0.0, bd::tol::kStatisticalSigmas * std::sqrt(expected / n));
  EXPECT_NEAR(gen.sample_std(), std::sqrt(sigma2), 1e-15);
}

TEST(SimNoise, SpectrumFollowsTheFirstOrderHighPass) {
  const double power = 1e-10, fc = 100e3;
  bd::NoiseGenerator gen(power, fc, kTs, 11);
  const double sigma2 = power / kTs, a = gen.pole();
  const int N = 1024, blocks = 1500;
  Eigen::FFT<double> fft;
  std::vector<double> psd(N / 2 + 1, 0.0), w(N), buf(N);
  double w2 = 0.0;
  for (int i = 0; i < N; ++i) {
    w[i] = 0.5 - 0.5 * std::cos(2.0 * M_PI * i / N);  // Hann window against leakage
    w2 += w[i] * w[i];
  }
  for (int i = 0; i < 10000; ++i) gen.next();  // past the filter's start-up
  std::vector<std::complex<double>> spec;
  for (int b = 0; b < blocks; ++b) {
    for (int i = 0; i < N; ++i) buf[i] = w[i] * gen.next();
    fft.fwd(spec, buf);
    for (int j = 0; j <= N / 2; ++j) psd[j] += std::norm(spec[j]) / (w2 * blocks);
  }
  // Theory: E|X_j|² / Σw² = σ² |H(e^{jω})|², H(z) = (1 - z^-1)/(1 - a z^-1). Averaged over bands of
  // 8 bins (8 × 1500 ≈ 12000 periodogram values: relative standard error ≈ 1 % after the
  // Hann window's correlation between neighbouring bins).
  for (int j0 : {3, 12, 40, 150, 400}) {
    double meas = 0.0, theory = 0.0;
    for (int j = j0; j < j0 + 8; ++j) {
      const std::complex<double> z = std::polar(1.0, -2.0 * M_PI * j / N);
      theory += sigma2 * std::norm((1.0 - z) / (1.0 - a * z));
      meas += psd[j];
    }
    std::cout << "[figure] noise PSD band " << j0 << ": measured/theory " << meas / theory << "\n";
    EXPECT_NEAR(meas / theory, 1.0, 0.06) << "band starting at bin " << j0 << " (" << j0 / (N * kTs) << " Hz)";
  }
  // The high-pass removes the low frequencies: bin 3 (59 kHz) has ~0.26 of the white level.
  EXPECT_LT(psd[3], 0.4 * sigma2);
}

// The uniform word source: SplitMix64's published first outputs from state 0, and every bit of
// xoshiro256** set half the time (binomial tolerance).
TEST(SimNoise, UniformWordsMatchSplitMixAndHaveBalancedBits) {
  std::uint64_t x = 0;
  EXPECT_EQ(bd::Xoshiro256::splitmix64(x), 0xe220a8397b1dcdafULL);
  EXPECT_EQ(bd::Xoshiro256::splitmix64(x), 0x6e789e6aa1b965f4ULL);
  bd::Xoshiro256 rng(7);
  const long n = 200000;
  long ones[64] = {};
  for (long i = 0; i < n; ++i) {
    const std::uint64_t w = rng();
    for (int b = 0; b < 64; ++b) ones[b] += static_cast<long>((w >> b) & 1u);
  }
  for (int b = 0; b < 64; ++b)
    EXPECT_NEAR(static_cast<double>(ones[b]) / n, 0.5, bd::tol::kStatisticalSigmas * 0.5 / std::sqrt(n)) << "bit " << b;
}

// The ziggurat normal source: moments and tail probabilities of N(0, 1).
TEST(SimNoise, NormalSourceHasStandardNormalMomentsAndTails) {
  bd::NormalSource src(2024);
  const long n = 4000000;
  double s1 = 0, s2 = 0, s4 = 0;
  long over2 = 0, over35 = 0;
  for (long i = 0; i < n; ++i) {
    const double x = src.next();
    s1 += x;
    s2 += x * x;
    s4 += x * x * x * x;
    over2 += std::fabs(x) > 2.0;
    over35 += std::fabs(x) > 3.5;
  }
  const double k = bd::tol::kStatisticalSigmas;
  EXPECT_NEAR(s1 / n, 0.0, k * std::sqrt(1.0 / n));
  EXPECT_NEAR(s2 / n, 1.0, k * std::sqrt(2.0 / n));
  EXPECT_NEAR(s4 / n, 3.0, k * std::sqrt(96.0 / n));  // Var(x⁴) = 105 - 9
  const double p2 = std::erfc(2.0 / std::sqrt(2.0)), p35 = std::erfc(3.5 / std::sqrt(2.0));
  EXPECT_NEAR(static_cast<double>(over2) / n, p2, k * std::sqrt(p2 * (1 - p2) / n));
  EXPECT_NEAR(static_cast<double>(over35) / n, p35, k * std::sqrt(p35 * (1 - p35) / n));  // the tail branch
}

TEST(SimNoise, SameSeedSameSequenceOtherSeedOtherSequence) {
  bd::NoiseGenerator a(1e-10, 1e5, kTs, 42), b(1e-10, 1e5, kTs, 42), c(1e-10, 1e5, kTs, 43);
  bool differs = false;
  for (int i = 0; i < 1000; ++i) {
    const double va = a.next(), vb = b.next(), vc = c.next();
    EXPECT_EQ(va, vb);
    differs = differs || va != vc;
  }
  EXPECT_TRUE(differs);
}

TEST(SimPv, Kc200gtModelReproducesItsDatasheetWithin1Percent) {
  const bd::PvModuleParams m = bd::kyocera_kc200gt();
  const bd::PvArray one(m, 1, 1);
  EXPECT_NEAR(one.open_circuit_voltage(1000.0), m.Voc_V, 0.01 * m.Voc_V);
  EXPECT_NEAR(one.short_circuit_current(1000.0), m.Isc_A, 0.01 * m.Isc_A);
  const bd::PvPoint mpp = one.max_power_point(1000.0);
  EXPECT_NEAR(mpp.v_V, m.Vmp_V, 0.01 * m.Vmp_V);
  EXPECT_NEAR(mpp.i_A, m.Imp_A, 0.01 * m.Imp_A);
  EXPECT_NEAR(mpp.p_W, m.Vmp_V * m.Imp_A, 0.01 * m.Vmp_V * m.Imp_A);  // 200.1 W datasheet
}

TEST(SimPv, ImplicitCurrentSatisfiesTheSingleDiodeEquationAndScalesWithTheArray) {
  const bd::PvModuleParams m = bd::kyocera_kc200gt();
  const bd::PvArray arr(m, 12, 24);
  const double vta = m.a * m.cells_series * 1.380649e-23 * m.T_K / 1.602176634e-19;
  for (double G : {200.0, 650.0, 1000.0})
    for (double v : {0.0, 100.0, 300.0, 360.0, 390.0, 420.0}) {
      const double i = arr.current(v, G);
      const double vm = v / 12.0, im = i / 24.0;
      const double ipv = m.Ipv_A * G / 1000.0;
      const double residual = ipv - m.I0_A * std::expm1((vm + im * m.Rs_ohm) / vta) - (vm + im * m.Rs_ohm) / m.Rp_ohm - im;
      EXPECT_LE(std::fabs(residual), 1e-11 * (1.0 + ipv)) << "v " << v << " G " << G;
      // Warm start converges to the same root.
      EXPECT_NEAR(arr.current(v, G, i + 3.0), i, 1e-10 * (1.0 + std::fabs(i)));
      // Conductance against a central difference.
      const double dv = 1e-4;
      const double fd = (arr.current(v + dv, G) - arr.current(v - dv, G)) / (2 * dv);
      EXPECT_NEAR(arr.conductance(v, G, i), fd, 1e-5 * (1.0 + std::fabs(fd)));
    }
}

TEST(SimBattery, TremblayParametersReproduceTheirDefiningPoints) {
  const bd::BatteryDatasheet d = bd::pack_300V_50Ah();
  const bd::BatteryParams p = bd::tremblay_parameters(d);
  EXPECT_GT(p.K, 0.0);
  EXPECT_GT(p.A_V, 0.0);
  // Steady discharge at i_nom (i* = i): Tremblay's discharge curve written out independently.
  auto v_at = [&](double it) {
    return p.E0_V - p.R_ohm * d.i_nom_A - p.K * p.Q_Ah / (p.Q_Ah - it) * (it + d.i_nom_A) +
           p.A_V * std::exp(-p.B_per_Ah * it);
  };
  EXPECT_NEAR(v_at(0.0), d.V_full_V, 1e-9 * d.V_full_V);
  EXPECT_NEAR(v_at(d.Q_exp_Ah), d.V_exp_V, 1e-9 * d.V_full_V);
  EXPECT_NEAR(v_at(d.Q_nom_Ah), d.V_nom_V, 1e-9 * d.V_full_V);
  EXPECT_NEAR(p.B_per_Ah * d.Q_exp_Ah, 3.0, 1e-15);
  // The model object: at rest V = the open-circuit curve; CV inverse; charge raises the SOC.
  bd::Battery b(p, 0.5);
  const double v_rest = b.voltage(0.0);
  EXPECT_GT(v_rest, d.V_nom_V);
  EXPECT_LT(v_rest, d.V_full_V);
  EXPECT_NEAR(b.current_for_voltage(b.voltage(-10.0)), -10.0, 1e-9);
  b.advance(-10.0, 360.0);  // 10 A for 6 min = 1 Ah
  EXPECT_NEAR(b.soc(), 0.5 + 1.0 / 50.0, 1e-12);
  EXPECT_NEAR(b.filtered_current_A(), -10.0 * (1.0 - std::exp(-360.0 / p.tau_s)), 1e-9);
}

// S3 integration: exact linear part with the PV current held over each 50 ns step, against RK4
// at Ts/50 on the nonlinear 3-state ODE, open loop at a fixed switching pattern.
TEST(SimPv, HeldPvCurrentIntegrationMatchesFineReference) {
  const bd::Circuit c = paper_circuit();
  const bd::Scenario s3 = bd::scenario_s3(c);
  const bd::PvArray& arr = s3.pv.array;
  const double G = 800.0, Cin = s3.pv.Cin_F, R = c.Ro_ohm.nominal, iload = 5.0;
  const bd::ExactModes<3> modes = bd::pv_converter_modes(c, Cin, kTs);
  Eigen::Vector3d x(s3.iL0_A, s3.vo0_V, s3.pv.vin0_V), xr = x;
  auto f = [&](const Eigen::Vector3d& z, int sg) {
    const double off = sg ? 0.0 : 1.0;
    return Eigen::Vector3d((z(2) - off * z(1)) / c.L_H, (off * z(0) - z(1) / R - iload) / c.C_F,
                           (arr.current(z(2), G) - z(0)) / Cin);
  };
  const int sub = 50;
  const double h = kTs / sub;
  double worst = 0.0;
  for (int k = 0; k < 4000; ++k) {  // 0.2 ms, 40 switching periods (vin moves by several V)
    const int sg = (k % 100) < 20 ? 1 : 0;
    x = modes.step(sg, x, Eigen::Vector2d(arr.current(x(2), G), iload));
    for (int j = 0; j < sub; ++j) {
      const Eigen::Vector3d k1 = f(xr, sg), k2 = f(xr + 0.5 * h * k1, sg), k3 = f(xr + 0.5 * h * k2, sg),
                            k4 = f(xr + h * k3, sg);
      xr += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
    worst = std::max(worst, ((x - xr).cwiseQuotient(xr.cwiseAbs() + Eigen::Vector3d(1, 1, 1))).cwiseAbs().maxCoeff());
  }
  std::cout << "[figure] S3 held-PV-current integration vs RK4/50: worst relative error " << worst << "\n";
  EXPECT_LE(worst, 1e-4) << "held PV current vs RK4 reference";
  EXPECT_GT(std::fabs(xr(2) - s3.pv.vin0_V), 1.0);  // the test exercises a real vin transient
}
