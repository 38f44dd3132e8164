// Numerical agreement of the generated C controller with the design (STYLE.md items 9–10).
//
// A closed-loop trajectory is recorded with the exact switched plant (ExactModes, the mode
// exponentials) driven by the double-precision reference controller (SwitchingController,
// written independently from DESIGN.md), with parameter steps and measurement noise. The
// generated controller, compiled by the host C compiler as a separate program, replays the
// recorded measurements; per step it prints σ, p̂, s and h. Checked against
//   (a) the reference controller on the same measurements (whole pipeline: estimator,
//       x*(p̂), h(p̂), hysteresis), and
//   (b) the closed forms evaluated in the test at the C controller's own p̂: x*(p̂) by
//       equilibrium() = -A(σ*)⁻¹ G p (not the generated c0/c1 form), s by switching_surface(),
//       h by HysteresisSchedule::lookup().
// For (a) the reference replays the same measurements in lockstep and is made to follow the C
// controller's switch decisions (set_mode / set_applied_duty): a decision that differs at a
// near-tie (float) then does not send the two estimators on different transients, and every
// decision is checked on its own against the reference's s and h.
// Double build: agreement to 1e-9 relative. Float build: tolerances in tests/tolerances.hpp.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "codegen/support.hpp"
#include "controller.hpp"
#include "design_detail.hpp"
#include "sim_loop.hpp"
#include "sliding.hpp"
#include "tolerances.hpp"

using namespace boostdesign;
using namespace boostdesign::testing;

namespace {

struct Row {
  int sigma = 0;
  double vin_hat = 0, iload_hat = 0, s = 0, h = 0;
  double h_used = 0;  // the threshold of the decision: h (1 + dither), 0 when stalled
  double center = 0;  // band centre of the timing-error shaping after the step, times v (V/s)
  double v = 0;       // max(p̂1, p1_floor) of the step (V)
};

struct Recording {
  std::vector<Eigen::Vector2d> meas;  // what the controller saw
  std::vector<Row> ref;               // the reference controller's output
  Eigen::Vector2d p_guess;
  int switches = 0;
};

// The design with the simulation's controller period set to the firmware period 1/f_ctrl,
// which is what the reference controller discretises for.
Design at_firmware_rate(const Design& d) {
  Design r = d;
  r.config.simulation.controller_period_s = 1.0 / control_rate_Hz(d);
  return r;
}

// True parameters over the run: nominal, then a vin step, then an iLoad step (inside the box).
Eigen::Vector2d true_p(const Circuit& c, long k, long n) {
  Eigen::Vector2d p = nominal_parameters(c);
  if (k >= n / 10) p(0) = c.vin_V.min + 0.25 * (c.vin_V.max - c.vin_V.min);
  if (k >= n / 2) p(1) = c.iload_A.min + 0.6 * (c.iload_A.max - c.iload_A.min);
  return p;
}

Recording record(const Design& d, long n) {
  const Design dr = at_firmware_rate(d);
  const Circuit& c = d.config.circuit;
  const double T = dr.config.simulation.controller_period_s;
  SwitchingController ref(dr, EstimatorForm::Filtered);
  const ExactModes<2> modes = converter_modes(c, T);
  Recording rec;
  // A wrong initial guess (5 % low on vin) that the estimator must correct.
  rec.p_guess = nominal_parameters(c);
  rec.p_guess(0) *= 0.95;
  ref.init(rec.p_guess(0), rec.p_guess(1));
  Eigen::Vector2d x = equilibrium(c, nominal_parameters(c));
  std::mt19937_64 rng(2024);
  std::normal_distribution<double> noise(0.0, 0.05);  // A and V
  int sigma_prev = 0;
  for (long k = 0; k < n; ++k) {
    const Eigen::Vector2d m(x(0) + noise(rng), x(1) + noise(rng));
    const int sigma = ref.step(m(0), m(1));
    rec.meas.push_back(m);
    rec.ref.push_back({sigma, ref.estimate()(0), ref.estimate()(1), ref.surface(), ref.width()});
    rec.switches += sigma != sigma_prev;
    sigma_prev = sigma;
    x = modes.step(sigma, x, true_p(c, k, n));
  }
  return rec;
}

// Compiles trajectory_main.c against the generated headers and replays the measurements.
std::vector<Row> replay(const Design& d, Precision precision, const Recording& rec) {
  TempDir dir("numeric");
  write_consumer(d, precision, dir.path());
  const CommandResult build = run_command(std::string("'") + BOOSTDESIGN_C_COMPILER + "' -std=c99 -O2 " +
                                              strict_flags(true) + " -I'" + dir.path() + "' '" +
                                              dir.file("trajectory_main.c") + "' -o '" + dir.file("replay") + "'",
                                          dir.path());
  EXPECT_EQ(build.exit_code, 0) << build.output;
  {
    std::ofstream in(dir.file("input.txt"));
    char buf[128];
    std::snprintf(buf, sizeof buf, "%zu %.17g %.17g\n", rec.meas.size(), rec.p_guess(0), rec.p_guess(1));
    in << buf;
    for (const Eigen::Vector2d& m : rec.meas) {
      std::snprintf(buf, sizeof buf, "%.17g %.17g\n", m(0), m(1));
      in << buf;
    }
  }
  const CommandResult run = run_command("'" + dir.file("replay") + "' '" + dir.file("input.txt") + "' '" +
                                            dir.file("output.txt") + "'",
                                        dir.path());
  EXPECT_EQ(run.exit_code, 0) << run.output;
  std::vector<Row> rows;
  std::ifstream out(dir.file("output.txt"));
  Row r;
  while (out >> r.sigma >> r.vin_hat >> r.iload_hat >> r.s >> r.h >> r.h_used >> r.center >> r.v) rows.push_back(r);
  return rows;
}

struct Tolerances {
  double p_rel;   // |Δp̂| / scale of that parameter
  double s_rel;   // |Δs| / h_nominal, beyond what the p̂ difference explains
  double h_rel;   // |Δh| / h
  double tie_rel; // σ may differ only where the reference is this close to a threshold (× h)
};

void compare(const Design& d, const Recording& rec, const std::vector<Row>& c_rows, const Tolerances& tol,
             const std::string& what) {
  const Circuit& c = d.config.circuit;
  ASSERT_EQ(c_rows.size(), rec.meas.size()) << what;
  SwitchingController shadow(at_firmware_rate(d), EstimatorForm::Filtered);
  shadow.init(rec.p_guess(0), rec.p_guess(1));
  const double scale_p1 = c.vin_V.nominal;
  const double scale_p2 = std::max({1.0, std::fabs(c.iload_A.nominal), c.iload_A.max - c.iload_A.min});  // A
  const Matrix2 D = switch_difference(c);
  const double floor = 0.01 * c.vin_V.min;
  double max_dp1 = 0, max_dp2 = 0, max_ds = 0, max_dh = 0, max_ds_closed = 0;
  long sigma_mismatches = 0, c_switches = 0;
  int prev_sigma = 0;
  const bool shaping = d.realization.dither_rel > 0.0;  // timing-error shaping (controller.hpp step 6)
  double prev_center = 0, mean_error_up = 0, mean_error_down = 0, max_dcenter = 0;
  for (size_t k = 0; k < c_rows.size(); ++k) {
    const Row& cr = c_rows[k];
    const int sigma_ref = shadow.step(rec.meas[k](0), rec.meas[k](1));
    const Row rr{sigma_ref, shadow.estimate()(0), shadow.estimate()(1), shadow.surface(), shadow.width()};
    shadow.set_mode(cr.sigma);  // follow the C controller's decision (identical unless at a tie)
    shadow.set_applied_duty(cr.sigma);
    // (a) the reference controller.
    max_dp1 = std::max(max_dp1, std::fabs(cr.vin_hat - rr.vin_hat) / scale_p1);
    max_dp2 = std::max(max_dp2, std::fabs(cr.iload_hat - rr.iload_hat) / scale_p2);
    // s differs by what the p̂ difference moves x*(p̂) (Δs = -ΔiL* (PD x)_0, ΔiL* from
    // iL* = (c0 + c1 p̂2)/p̂1), plus rounding: the excess over that is what is bounded.
    {
      const EquilibriumCoefficients eq = equilibrium_coefficients(c);
      const double v = std::max(rr.vin_hat, floor);
      const double iL_star = (eq.c0 + eq.c1 * rr.iload_hat) / v;
      const double y0 = (d.P * D * rec.meas[k])(0);
      const double moved = std::fabs(y0) * (eq.c1 * std::fabs(cr.iload_hat - rr.iload_hat) +
                                            std::fabs(iL_star) * std::fabs(cr.vin_hat - rr.vin_hat)) / v;
      max_ds = std::max(max_ds, std::max(0.0, std::fabs(cr.s - rr.s) - 2.0 * moved) / d.h_nominal);
    }
    max_dh = std::max(max_dh, std::fabs(cr.h - rr.h) / rr.h);
    if (cr.sigma != rr.sigma) {
      ++sigma_mismatches;
      // A tie: the reference within tie_rel h of the C's threshold, widened by how far the two
      // band centres have drifted apart. Replaying fixed measurements, the centre difference has
      // a neutral mode (o = s - threshold absorbs it, and s does not answer the controller as in
      // the closed loop), so the float s rounding at each switch accumulates in it; the closed
      // loop has no such mode (SIL: switch counts and vo). Bounded below and reported.
      const double dc = std::fabs(prev_center / cr.v - shadow.decision_center());
      max_dcenter = std::max(max_dcenter, dc / rr.h);
      const double margin = std::min(std::fabs(rr.s - prev_center / cr.v - cr.h_used),
                                     std::fabs(rr.s - prev_center / cr.v + cr.h_used));
      EXPECT_LE(margin, tol.tie_rel * rr.h + dc) << what << ": σ differs at step " << k << " away from a threshold";
    }
    // (b) closed forms at the C controller's own p̂ and its previous σ.
    const Vector2 p_used(std::max(cr.vin_hat, floor), cr.iload_hat);
    Circuit shifted = c;  // x* for the calibrated reference v_r = vo* + vo_offset(p̂)
    shifted.vo_ref_V += d.config.simulation.h_scheduled ? d.schedule.offset(cr.vin_hat, cr.iload_hat) : d.vo_offset_nominal_V;
    const Vector2 x_star = equilibrium(shifted, p_used);
    const double s_closed = switching_surface(d.P, D, rec.meas[k], x_star);
    const double h_closed = d.config.simulation.h_scheduled ? d.schedule.lookup(cr.vin_hat, cr.iload_hat) : d.h_nominal;
    max_ds_closed = std::max(max_ds_closed, std::fabs(cr.s - s_closed) / d.h_nominal);
    EXPECT_LE(std::fabs(cr.h - h_closed), tol.h_rel * h_closed) << what << " step " << k;
    // The hysteresis rule itself, about the band centre the step started with (controller.hpp
    // steps 5 and 6, in the state's units: times v).
    const double s_v = cr.s * cr.v, h_v = cr.h_used * cr.v;
    const int expected_sigma = s_v <= prev_center - h_v ? 1 : (s_v >= prev_center + h_v ? 0 : prev_sigma);
    EXPECT_EQ(cr.sigma, expected_sigma) << what << " step " << k;
    // The shaping rule: after a switch, c = -(last up + last down half-overshoot past c ± v h).
    double expected_center = prev_center;
    if (shaping && cr.sigma != prev_sigma) {
      (cr.sigma == 0 ? mean_error_up : mean_error_down) =
          0.5 * (s_v - (cr.sigma == 0 ? prev_center + cr.h * cr.v : prev_center - cr.h * cr.v));
      expected_center = -(mean_error_up + mean_error_down);
    }
    EXPECT_NEAR(cr.center, expected_center, tol.h_rel * cr.h * cr.v) << what << " step " << k;
    if (!shaping) {
      EXPECT_EQ(cr.center, 0.0) << what << " step " << k;
    }
    prev_center = cr.center;
    // The threshold is h (1 + a (u - 1/2)) with u ∈ [0, 1), or 0 after a stall.
    if (cr.h_used != 0.0) {
      EXPECT_LE(std::fabs(cr.h_used / cr.h - 1.0), 0.5 * d.realization.dither_rel * (1.0 + 1e-6) + 1e-6)
          << what << " step " << k;
    }
    c_switches += cr.sigma != prev_sigma;
    prev_sigma = cr.sigma;
  }
  std::printf("[ agree    ] %s: band centres C vs reference at ties max %.3g h\n", what.c_str(), max_dcenter);
  std::printf("[ agree    ] %s: max |dp1|/p1 %.3g, |dp2|/scale %.3g, excess |ds|/h %.3g (closed form %.3g), |dh|/h %.3g, "
              "sigma decisions at a tie %ld of %zu steps, switches C %ld (recorded closed loop %d)\n",
              what.c_str(), max_dp1, max_dp2, max_ds, max_ds_closed, max_dh, sigma_mismatches, c_rows.size(),
              c_switches, rec.switches);
  EXPECT_LE(max_dp1, tol.p_rel) << what;
  EXPECT_LE(max_dp2, tol.p_rel) << what;
  EXPECT_LE(max_ds, tol.s_rel) << what;
  EXPECT_LE(max_ds_closed, tol.s_rel) << what;
  EXPECT_LE(max_dh, tol.h_rel) << what;
  EXPECT_GT(rec.switches, 100) << what;  // the trajectory exercises the hysteresis
  // The estimator converged towards the true p after the steps (the run is meaningful).
  const Eigen::Vector2d p_end = true_p(c, static_cast<long>(c_rows.size()) - 1, static_cast<long>(c_rows.size()));
  EXPECT_LT(std::fabs(c_rows.back().vin_hat - p_end(0)), 0.05 * scale_p1) << what;
}

}  // namespace

TEST(CodegenNumeric, DoubleBuildAgreesWithReferenceAndClosedForms) {
  for (const std::string& json : variant_configs()) {
    const Design& d = design_from_json(json);
    const Recording rec = record(d, 30000);
    const std::vector<Row> rows = replay(d, Precision::Double, rec);
    // Double: σ identical at every step (no tie within 1e-9 h happens on this trajectory).
    compare(d, rec, rows, {tol::kCodegenDoubleRel, tol::kCodegenDoubleRel, tol::kCodegenDoubleRel, 0.0},
            d.config.name + " double");
  }
}

// Float on the formula's law (no dither, no timing-error shaping): replaying fixed measurements,
// the shaping's band centre has a neutral mode (see compare), so float rounding moves the float
// controller's decisions off the recorded ones and its estimator off the recorded σ. The float
// build with shaping is checked in the closed loop instead (test_codegen_sil.cpp).
TEST(CodegenNumeric, FloatBuildAgreesWithinFloatTolerance) {
  for (const std::string& base : variant_configs()) {
    nlohmann::json j = nlohmann::json::parse(base);
    j["hysteresis"]["calibration"] = "formula";
    const std::string json = j.dump();
    const Design& d = design_from_json(json);
    ASSERT_EQ(d.realization.dither_rel, 0.0);
    const Recording rec = record(d, 30000);
    const std::vector<Row> rows = replay(d, Precision::Float, rec);
    compare(d, rec, rows,
            {tol::kCodegenFloatParamRel, tol::kCodegenFloatSurfaceRel, tol::kCodegenFloatWidthRel,
             tol::kCodegenFloatSurfaceRel},
            d.config.name + " float");
  }
}
