// The switching controller and its estimator (controller.hpp): exact ZOH discretisation against
// an independent RK4 integration of DESIGN.md §5, convergence at the rate λ sets, noise
// attenuation of the filtered form, surface and schedule against the library's own formulas.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <map>
#include <vector>

#include "boostdesign/config.hpp"
#include "boostdesign/controller.hpp"
#include "boostdesign/design.hpp"
#include "boostdesign/noise.hpp"
#include "boostdesign/sim_loop.hpp"
#include "boostdesign/sliding.hpp"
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

// The continuous estimator of DESIGN.md §5 written out directly (not through the controller's
// F, B matrices): state [ζ̂ (m); η; z_2 … z_r] for the filtered form, ẑ for the basic one.
struct ReferenceEstimator {
  MatrixXd Ap, Cp, K, G, th, A[2];
  int r = 1;
  bool filtered = true;
  VectorXd s;
  int m() const { return static_cast<int>(Ap.rows()); }
  VectorXd f(const VectorXd& st, const Eigen::Vector2d& x, int sg) const {
    VectorXd d = VectorXd::Zero(st.size());
    if (!filtered) {
      const MatrixXd H = Ap - K * G * Cp;
      d = H * st + H * K * x - K * A[sg] * x;
      return d;
    }
    // The reference carries z_1 = η + θx instead of η (|η| ~ θ|x| ~ 5e6 would cost digits): with
    // x held, z_1' = η' = θ[-(A_σ + θ)x - G C_p ζ̂ - η] = θ[-A_σ x - G C_p ζ̂ - z_1], and z_1 jumps
    // by θ Δx when the held x changes (η is continuous).
    const int mm = m();
    const VectorXd zeta = st.head(mm);
    std::vector<Eigen::Vector2d> z(static_cast<size_t>(r + 1));
    z[1] = st.segment(mm, 2);
    for (int i = 2; i <= r; ++i) z[static_cast<size_t>(i)] = st.segment(mm + 2 * (i - 1), 2);
    d.head(mm) = Ap * zeta + K * z[static_cast<size_t>(r)];
    d.segment(mm, 2) = th * (-A[sg] * x - G * Cp * zeta - z[1]);
    for (int i = 2; i <= r; ++i)
      d.segment(mm + 2 * (i - 1), 2) = th * (z[static_cast<size_t>(i - 1)] - z[static_cast<size_t>(i)]);
    return d;
  }
  Eigen::Vector2d p_hat(const Eigen::Vector2d& x) const {
    return filtered ? Eigen::Vector2d(Cp * s.head(m())) : Eigen::Vector2d(Cp * (s + K * x));
  }
};

ReferenceEstimator reference_for(const bd::Design& d, bool filtered, const Eigen::Vector2d& p0,
                                 const Eigen::Vector2d& x0) {
  const bd::Circuit& c = d.config.circuit;
  ReferenceEstimator e;
  e.Ap = d.exo.A_p;
  e.Cp = d.exo.C_p;
  e.K = d.kappa;
  e.G = bd::input_matrix(c);
  e.th = d.theta;
  e.A[0] = bd::mode_matrix(c, 0, c.Ro_ohm.nominal);
  e.A[1] = bd::mode_matrix(c, 1, c.Ro_ohm.nominal);
  e.r = d.config.estimator.r;
  e.filtered = filtered;
  const VectorXd zeta0 = e.Cp.completeOrthogonalDecomposition().solve(p0);
  if (filtered) {
    e.s = VectorXd::Zero(e.m() + 2 * e.r);
    e.s.head(e.m()) = zeta0;
    // z_1 = 0 at the first sample (η = -θ x0).
  } else {
    e.s = zeta0 - e.K * x0;
  }
  return e;
}

// Exact ZOH estimator vs RK4 (100 substeps per period: truncation (θT/100)^5 is negligible and
// fewer additions keep the rounding of the large η = z_1 - θx small) on a rippling input and a PWM mode
// pattern, over 2000 periods.
void check_discretisation(bd::Design d, bd::EstimatorForm form, double period_s) {
  d.config.simulation.controller_period_s = period_s;
  bd::SwitchingController ctrl(d, form);
  const Eigen::Vector2d p0(340.0, 4.0);
  ctrl.init(p0(0), p0(1));
  auto x_at = [](int k) { return Eigen::Vector2d(60.0 + 5.0 * std::sin(0.3 * k), 450.0 + 2.0 * std::cos(0.17 * k)); };
  ReferenceEstimator ref = reference_for(d, form == bd::EstimatorForm::Filtered, p0, x_at(0));
  const int sub = 100;
  const double h = period_s / sub;
  double worst = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const Eigen::Vector2d x = x_at(k);
    const int sg = (k % 7) < 2 ? 1 : 0;
    if (k > 0 && form == bd::EstimatorForm::Filtered)
      ref.s.segment(ref.m(), 2) += ref.th * (x - x_at(k - 1));  // z_1 = η + θx jumps with the held x
    ctrl.step(x(0), x(1));
    ctrl.set_applied_duty(sg);  // the mode held over [t_k, t_k+1] for the next update
    const Eigen::Vector2d pr = ref.p_hat(x);
    worst = std::max(worst, (ctrl.estimate() - pr).cwiseAbs().maxCoeff() / 350.0);
    for (int j = 0; j < sub; ++j) {  // RK4 with x and σ held
      const VectorXd k1 = ref.f(ref.s, x, sg), k2 = ref.f(ref.s + 0.5 * h * k1, x, sg),
                     k3 = ref.f(ref.s + 0.5 * h * k2, x, sg), k4 = ref.f(ref.s + h * k3, x, sg);
      ref.s += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
    }
  }
  std::cout << "[figure] estimator (n = " << ctrl.estimator_states() << ", T = " << period_s
            << " s) vs RK4: worst error / 350 V = " << worst << "\n";
  EXPECT_LE(worst, bd::tol::kSimEstimatorRel);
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
  const bd::Vector2 xs = bd::equilibrium(c, bd::nominal_parameters(c));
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
