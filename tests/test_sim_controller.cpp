// The switching controller and its estimator (controller.hpp): exact ZOH discretisation against
// an independent RK4 integration of DESIGN.md §5, convergence at the rate λ sets, noise
// attenuation of the filtered form, surface and schedule against the library's own formulas.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <map>
#include <vector>

#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"
#include "controller.hpp"
#include "noise.hpp"
#include "sim_loop.hpp"
#include "sliding.hpp"
#include "tolerances.hpp"

namespace bd = boostdesign;
using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

const bd::Design& design_of(const std::string& file) {
  static std::map<std::string, bd::Design> cache;
  auto it = cache.find(file);
  if (it == cache.end()) {
    const bd::DesignResult r = bd::synthesize(bd::load_config(std::string(BOOSTDESIGN_SOURCE_DIR) + "/configs/" + file));
    EXPECT_EQ(r.status, bd::DesignStatus::Done) << r.message;
    it = cache.emplace(file, r.design).first;
  }
  return it->second;
}

// The sampled estimator against the continuous estimator of DESIGN.md §5 driven by the plant's
// exact continuous trajectory: RK4 (100 substeps per period) on the joint system [x; reference
// estimator] with the true p held and a PWM mode pattern, the reference written in the error form
// of DESIGN.md §5 (z_1' = θ (G (p - C_p ζ̂) - z_1), ζ̂' = A_p ζ̂ + κ z_r) for the filtered estimator,
// and as ẑ' = H ẑ + (Hκ - κA_σ) x for the basic one. Because the sampled form integrates the
// estimator along the plant's own motion between samples, the two agree to rounding at every
// sample (a zero-order hold of x would differ by O(T) instead), over 2000 periods.
double check_discretisation(bd::Design d, bd::EstimatorForm form, double period_s) {
  d.config.simulation.controller_period_s = period_s;
  bd::SwitchingController ctrl(d, form);
  const bd::Circuit& c = d.config.circuit;
  const Eigen::Vector2d p0(340.0, 4.0), p(352.0, 3.0);  // guess and truth
  ctrl.init(p0(0), p0(1));
  const bool filtered = form == bd::EstimatorForm::Filtered;
  const MatrixXd& Ap = d.exo.A_p;
  const MatrixXd& Cp = d.exo.C_p;
  const MatrixXd& K = d.kappa;
  const Eigen::Matrix2d G = bd::input_matrix(c);
  const Eigen::Matrix2d A[2] = {bd::mode_matrix(c, 0, c.Ro_ohm.nominal), bd::mode_matrix(c, 1, c.Ro_ohm.nominal)};
  const int m = static_cast<int>(Ap.rows()), r = d.config.estimator.r;
  const int n_ref = filtered ? m + 2 * r : m;
  Eigen::Vector2d x(60.0, 447.0);
  VectorXd ref = VectorXd::Zero(n_ref);
  const VectorXd zeta0 = Cp.completeOrthogonalDecomposition().solve(p0);
  if (filtered) ref.head(m) = zeta0;  // z_1 = 0 at the first sample
  else ref = zeta0 - K * x;
  auto ref_p_hat = [&](const VectorXd& st, const Eigen::Vector2d& xv) {
    return filtered ? Eigen::Vector2d(Cp * st.head(m)) : Eigen::Vector2d(Cp * (st + K * xv));
  };
  // Joint derivative of [x; ref] in mode sg.
  const MatrixXd H = Ap - K * G * Cp;
  const MatrixXd B_basic[2] = {H * K - K * A[0], H * K - K * A[1]};
  auto f = [&](const VectorXd& z, int sg, VectorXd& dz) {
    const Eigen::Vector2d xv = z.head<2>();
    dz.head<2>() = A[sg] * xv + G * p;
    if (filtered) {
      const Eigen::Vector2d z_r = z.segment(2 + m + 2 * (r - 1), 2);
      dz.segment(2, m).noalias() = Ap * z.segment(2, m);
      dz.segment(2, m).noalias() += K * z_r;
      Eigen::Vector2d p_hat;
      p_hat.noalias() = Cp * z.segment(2, m);
      const Eigen::Vector2d z1 = z.segment(2 + m, 2);
      dz.segment(2 + m, 2) = d.theta * (G * (p - p_hat) - z1);
      for (int i = 2; i <= r; ++i)
        dz.segment(2 + m + 2 * (i - 1), 2) =
            d.theta * (z.segment(2 + m + 2 * (i - 2), 2) - z.segment(2 + m + 2 * (i - 1), 2));
    } else {
      dz.tail(n_ref).noalias() = H * z.tail(n_ref);
      dz.tail(n_ref).noalias() += B_basic[sg] * xv;
    }
  };
  const int sub = 100;
  const double h = period_s / sub;
  double worst = 0.0;
  VectorXd z(2 + n_ref), k1(2 + n_ref), k2(2 + n_ref), k3(2 + n_ref), k4(2 + n_ref), zt(2 + n_ref);
  z << x, ref;
  for (int k = 0; k < 2000; ++k) {
    const int sg = (k % 7) < 2 ? 1 : 0;
    ctrl.step(z(0), z(1));
    ctrl.set_applied_duty(sg);  // the mode held over [t_k, t_k+1] for the next update
    const Eigen::Vector2d pr = ref_p_hat(z.tail(n_ref), z.head<2>());
    worst = std::max(worst, (ctrl.estimate() - pr).cwiseAbs().maxCoeff() / 350.0);
    for (int j = 0; j < sub; ++j) {
      f(z, sg, k1);
      zt = z + 0.5 * h * k1;
      f(zt, sg, k2);
      zt = z + 0.5 * h * k2;
      f(zt, sg, k3);
      zt = z + h * k3;
      f(zt, sg, k4);
      z += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
  }
  std::cout << "[figure] sampled estimator (n = " << ctrl.estimator_states() << ", T = " << period_s
            << " s) vs the continuous one on the exact plant (RK4): worst error / 350 V = " << worst << "\n";
  EXPECT_LE(worst, bd::tol::kSimEstimatorRel);
  return worst;
}

// An exact open-loop PWM trajectory at duty σ*(p) from x*(p), sampled every Ts.
struct PwmPlant {
  bd::ExactModes<2> modes;
  Eigen::Vector2d x, p;
  int on = 0, k = 0;
  PwmPlant(const bd::Circuit& c, const Eigen::Vector2d& p_, double Ts)
      : modes(bd::converter_modes(c, Ts)), x(bd::equilibrium(c, p_)), p(p_),
        on(static_cast<int>(std::lround(100 * bd::sigma_star(c, p_(0))))) {}
  int advance() {
    const int sg = (k % 100) < on ? 1 : 0;
    x = modes.step(sg, x, p);
    ++k;
    return sg;
  }
};

}  // namespace

TEST(SimController, ScheduleLookupMatchesTheLibrarySchedule) {
  const bd::Design& d = design_of("paper.json");
  const bd::SwitchingController ctrl(d, bd::EstimatorForm::Filtered);
  for (double vin = 280.0; vin <= 420.0; vin += 3.7)
    for (double il = -3.0; il <= 24.0; il += 1.3) {
      const double ref = d.schedule.lookup(vin, il);
      EXPECT_NEAR(ctrl.lookup_h(vin, il), ref, 1e-12 * ref) << vin << " " << il;
    }
}

TEST(SimController, SurfaceAndEquilibriumMatchTheModel) {
  const bd::Design& d = design_of("paper.json");
  bd::SwitchingController ctrl(d, bd::EstimatorForm::None);
  const bd::Circuit& c = d.config.circuit;
  ctrl.step(40.0, 430.0);
  // x*(p) of DESIGN.md §2 for the calibrated reference v_r = vo* + vo_offset(p) at the nominal p.
  const bd::Vector2 p = bd::nominal_parameters(c);
  const double v_r = c.vo_ref_V + d.schedule.offset(p(0), p(1));
  bd::Circuit shifted = c;
  shifted.vo_ref_V = v_r;
  const bd::Vector2 xs = bd::equilibrium(shifted, p);
  EXPECT_NEAR(ctrl.equilibrium_estimate()(0), xs(0), 1e-12 * xs(0));
  for (const bd::Vector2& x : {bd::Vector2(40.0, 430.0), bd::Vector2(70.0, 455.0), bd::Vector2(0.0, 350.0)}) {
    const double ref = bd::switching_surface(d.P, bd::switch_difference(c), x, xs);
    EXPECT_NEAR(ctrl.surface_at(x(0), x(1)), ref, 1e-10 * (std::fabs(ref) + 1.0));
  }
  EXPECT_NEAR(ctrl.width(), d.schedule.lookup(c.vin_V.nominal, c.iload_A.nominal), 1e-12 * d.h_nominal);
}

TEST(SimController, EstimatorDiscretisationIsExactForEveryForm) {
  bd::Design d = design_of("paper.json");
  const double Ts = d.config.simulation.Ts_s;
  check_discretisation(d, bd::EstimatorForm::Filtered, Ts);
  check_discretisation(d, bd::EstimatorForm::Basic, Ts);
  check_discretisation(d, bd::EstimatorForm::Filtered, 20 * Ts);  // firmware slower than the simulation
  d.config.estimator.r = 3;  // κ and θ do not depend on r
  check_discretisation(d, bd::EstimatorForm::Filtered, Ts);
  check_discretisation(design_of("polynomial.json"), bd::EstimatorForm::Filtered, Ts);
}

// Issue 9's bias test: the sampled estimator's error against the continuous one at the sample
// periods T, 2T, 4T and 10T (T the paper's firmware period). A zero-order hold of x would give an
// error growing as T (slope 1 in log-log); this one sits at rounding level at all four, so no
// slope is fitted: each is within kSimEstimatorRel (5e-12 of 350 V).
TEST(SimController, SampledEstimatorErrorIsAtRoundingLevelAtT2T4T10T) {
  const bd::Design& d = design_of("paper.json");
  const double T = d.realization.period_s;
  for (const double k : {1.0, 2.0, 4.0, 10.0}) {
    const double worst = check_discretisation(d, bd::EstimatorForm::Filtered, k * T);
    EXPECT_LE(worst, bd::tol::kSimEstimatorRel) << k << " T";
  }
}

// Estimation error after a parameter mismatch Δ, on an exact plant trajectory: the basic form
// decays as e^{-λt}; the filtered r = 1 form as e^{-θt/2}(cos βt + (θ/2β) sin βt),
// β = sqrt(θλ - θ²/4) (its error obeys e'' + θ e' + θλ e = 0 with e'(0) = 0).
TEST(SimController, EstimatorConvergesAtTheRateLambdaSets) {
  const bd::Design& d = design_of("paper.json");
  const bd::Circuit& c = d.config.circuit;
  const double lambda = d.config.estimator.lambda_per_s, theta = d.theta(0, 0), Ts = d.config.simulation.Ts_s;
  const Eigen::Vector2d p(350.0, 10.0), delta(-20.0, 5.0);
  for (bd::EstimatorForm form : {bd::EstimatorForm::Basic, bd::EstimatorForm::Filtered}) {
    bd::SwitchingController ctrl(d, form);
    PwmPlant plant(c, p, Ts);
    ctrl.init(p(0) + delta(0), p(1) + delta(1));
    double worst = 0.0;
    for (int k = 0; k <= 40000; ++k) {  // 2 ms = 8/λ
      ctrl.step(plant.x(0), plant.x(1));
      const int sg = plant.advance();
      ctrl.set_applied_duty(sg);
      const double t = k * Ts;
      double shape = std::exp(-lambda * t);
      if (form == bd::EstimatorForm::Filtered) {
        const double a = 0.5 * theta, b = std::sqrt(theta * lambda - a * a);
        shape = std::exp(-a * t) * (std::cos(b * t) + a / b * std::sin(b * t));
      }
      for (int i = 0; i < 2; ++i)
        worst = std::max(worst, std::fabs((ctrl.estimate()(i) - p(i)) / delta(i) - shape));
    }
    std::cout << "[figure] estimator " << (form == bd::EstimatorForm::Basic ? "basic" : "filtered")
              << ": worst |e(t)/Δ - closed form| = " << worst << "\n";
    EXPECT_LE(worst, 2e-3);  // ZOH of x over 50 ns biases p̂ by ~1e-5 of p
  }
}

// Measurement noise ν (DESIGN.md §6) on both states: the basic estimate carries κν directly
// (p̂1 noise ≈ λL σν); one filter (r = 1) makes p̂ relative degree 1 in ν and removes two
// orders of magnitude or more of that noise.
TEST(SimController, FilteredEstimateIsMuchLessNoisyThanTheBasicOne) {
  const bd::Design& d = design_of("paper.json");
  const bd::Circuit& c = d.config.circuit;
  const bd::NoiseSettings& nz = d.config.simulation.noise;
  const double Ts = d.config.simulation.Ts_s;
  const Eigen::Vector2d p(350.0, 0.0);
  double std_dev[2] = {0.0, 0.0};
  double nu_std = 0.0;
  int idx = 0;
  for (bd::EstimatorForm form : {bd::EstimatorForm::Basic, bd::EstimatorForm::Filtered}) {
    bd::SwitchingController ctrl(d, form);
    bd::NoiseGenerator noise(nz.power, nz.highpass_Hz, Ts, 5);
    PwmPlant plant(c, p, Ts);
    ctrl.init(p(0), p(1));
    double s = 0.0, s2 = 0.0, n2 = 0.0;
    long n = 0;
    for (int k = 0; k < 400000; ++k) {
      const double nu = noise.next();
      ctrl.step(plant.x(0) + nu, plant.x(1) + nu);
      ctrl.set_applied_duty(plant.advance());
      if (k >= 100000) {
        const double e = ctrl.estimate()(0) - p(0);
        s += e;
        s2 += e * e;
        n2 += nu * nu;
        ++n;
      }
    }
    std_dev[idx++] = std::sqrt(s2 / n - (s / n) * (s / n));
    nu_std = std::sqrt(n2 / n);
  }
  const double lambda = d.config.estimator.lambda_per_s;
  std::cout << "[figure] p1_hat noise std: basic " << std_dev[0] << " V (λLσν = " << lambda * c.L_H * nu_std
            << " V), filtered " << std_dev[1] << " V, ratio " << std_dev[0] / std_dev[1] << "\n";
  EXPECT_NEAR(std_dev[0], lambda * c.L_H * nu_std, 0.1 * lambda * c.L_H * nu_std);
  EXPECT_LE(std_dev[1], std_dev[0] / 100.0);
}
