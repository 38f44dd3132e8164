// Parasitics given as ranges (issue 10 §1 "with their uncertainty ranges", §4 "simulated at their
// extremes"; docs/plant.md "Parasitics given as ranges"): the duty bounds against a brute-force
// scan, the LMI certificate by eigenvalues at the new vertices and inside them, the reachability
// check at the worst corner, the scalar config reproduced by a range of one value, and p̂ on a
// plant at the range ends against its equivalent parameters.
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>

#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"
#include "boostdesign/report.hpp"
#include "boostdesign/scenario.hpp"
#include "boostdesign/simulate.hpp"
#include "boostdesign/validation.hpp"

namespace bd = boostdesign;
using nlohmann::json;

namespace {

std::string source_path(const std::string& relative) { return std::string(BOOSTDESIGN_SOURCE_DIR) + "/" + relative; }

json asbuilt_json() {
  std::ifstream in(source_path("configs/asbuilt_12to24.json"));
  return json::parse(in);
}

// asbuilt_12to24 with every parasitic that enters the diode converter's model as a range.
bd::Config every_parasitic_ranged() {
  json j = asbuilt_json();
  j["circuit"]["parasitics"] = {{"r_L", {{"nominal", 0.05}, {"min", 0.03}, {"max", 0.08}}},
                                {"r_C", {{"nominal", 0.02}, {"min", 0.005}, {"max", 0.04}}},
                                {"r_on", {{"nominal", 0.02}, {"min", 0.01}, {"max", 0.03}}},
                                {"rectifier", "diode"},
                                {"v_f", {{"nominal", 0.4}, {"min", 0.3}, {"max", 0.6}}},
                                {"r_d", {{"nominal", 0.02}, {"min", 0.01}, {"max", 0.05}}}};
  return bd::parse_config(j);
}

// n points from lo to hi, both ends included.
std::vector<double> grid(double lo, double hi, int n) {
  std::vector<double> v;
  for (int i = 0; i < n; ++i) v.push_back(lo + (hi - lo) * i / (n - 1));
  return v;
}

double max_eig_lmi(const bd::Matrix2& A, const bd::Matrix2& P, double alpha) {
  const bd::Matrix2 M = A.transpose() * P + P * A + 2.0 * alpha * P;
  return Eigen::SelfAdjointEigenSolver<bd::Matrix2>(0.5 * (M + M.transpose())).eigenvalues().maxCoeff();
}

}  // namespace

// σ* over vin × iLoad × Ro × the five parasitic ranges: duty_bounds (range ends only) against a
// scan of 5 points per parasitic range, 3 per vin and iLoad (ends and interior): the extremes
// agree to 1e-12 and no interior point lies outside them (losses raise σ* monotonically).
TEST(ParasiticRanges, DutyBoundsMatchABruteForceScanOfTheRanges) {
  const bd::Config cfg = every_parasitic_ranged();
  const bd::Circuit& c = cfg.circuit;
  ASSERT_TRUE(bd::parasitics_spread(c));
  EXPECT_EQ(bd::parasitic_corners(c).size(), 32u);
  const bd::DutyBounds d = bd::duty_bounds(c);
  const auto& r = c.parasitic_ranges;
  double lo = HUGE_VAL, hi = -HUGE_VAL;
  long points = 0;
  for (double r_L : grid(r.r_L_ohm->min, r.r_L_ohm->max, 5))
    for (double r_C : grid(r.r_C_ohm->min, r.r_C_ohm->max, 5))
      for (double r_on : grid(r.r_on_ohm->min, r.r_on_ohm->max, 5))
        for (double v_f : grid(r.v_f_V->min, r.v_f_V->max, 5))
          for (double r_d : grid(r.r_d_ohm->min, r.r_d_ohm->max, 5)) {
            bd::Parasitics q = c.parasitics;
            q.r_L_ohm = r_L;
            q.r_C_ohm = r_C;
            q.r_on_ohm = r_on;
            q.v_f_V = v_f;
            q.r_d_ohm = r_d;
            const bd::Circuit cq = bd::with_parasitics(c, q);
            for (double vin : grid(c.vin_V.min, c.vin_V.max, 3))
              for (double iload : grid(c.iload_A.min, c.iload_A.max, 3)) {
                const double s = bd::sigma_star(cq, bd::Vector2(vin, iload), c.Ro_ohm.nominal);
                ASSERT_TRUE(std::isfinite(s));
                lo = std::min(lo, s);
                hi = std::max(hi, s);
                ++points;
              }
          }
  std::cout << "sigma* over the ranges [" << d.sigma_star_min << ", " << d.sigma_star_max << "], scan of " << points
            << " points [" << lo << ", " << hi << "]\n";
  EXPECT_NEAR(d.sigma_star_min, lo, 1e-12);
  EXPECT_NEAR(d.sigma_star_max, hi, 1e-12);
  // The ranges matter: the nominal plant alone spans a strictly smaller interval.
  const bd::DutyBounds nominal = bd::duty_bounds(bd::with_parasitics(c, c.parasitics));
  EXPECT_EQ(d.sigma_star_nominal, nominal.sigma_star_nominal);
  EXPECT_LT(d.sigma_star_min, nominal.sigma_star_min - 1e-3);
  EXPECT_GT(d.sigma_star_max, nominal.sigma_star_max + 1e-3);
  // The least lossy plant gives the smallest σ*, the most lossy the largest.
  EXPECT_EQ(d.sigma_star_min, bd::duty_bounds(bd::with_parasitics(c, bd::parasitic_extreme(c, false))).sigma_star_min);
  EXPECT_EQ(d.sigma_star_max, bd::duty_bounds(bd::with_parasitics(c, bd::parasitic_extreme(c, true))).sigma_star_max);
}

// The shipped example: r_L 40–60 mΩ, r_C 10–30 mΩ. The LMI has 2 σ* × 4 parasitic corners = 8
// vertices; P is checked here by our own eigenvalues at each of them (built independently from
// the range ends), and on a 7 × 7 × 7 grid of (σ, r_L, r_C) inside the box.
TEST(ParasiticRanges, CertificateHoldsAtEveryVertexAndInsideTheBox) {
  const bd::Config cfg = bd::load_config(source_path("configs/asbuilt_range_12to24.json"));
  const bd::DesignResult r = bd::synthesize(cfg);
  ASSERT_EQ(r.status, bd::DesignStatus::Done) << r.message;
  const bd::Design& d = r.design;
  const bd::Circuit& c = cfg.circuit;
  ASSERT_EQ(d.vertices.size(), 8u);
  ASSERT_EQ(d.lmi.certificate.max_eig_lmi.size(), 8u);
  EXPECT_TRUE(d.lmi.certificate.valid);
  const double alpha = cfg.controller.alpha_per_s;
  EXPECT_GT(Eigen::SelfAdjointEigenSolver<bd::Matrix2>(d.P).eigenvalues().minCoeff(), 0.0);
  int found = 0;
  double worst_vertex = -HUGE_VAL;
  for (double sigma : {d.duty.sigma_star_min, d.duty.sigma_star_max})
    for (double r_L : {0.04, 0.06})
      for (double r_C : {0.01, 0.03}) {
        bd::Parasitics q = c.parasitics;
        q.r_L_ohm = r_L;
        q.r_C_ohm = r_C;
        const bd::Matrix2 A = bd::averaged_matrix(bd::with_parasitics(c, q), sigma, c.Ro_ohm.nominal);
        const double e = max_eig_lmi(A, d.P, alpha);
        EXPECT_LT(e, 0.0) << "sigma " << sigma << " r_L " << r_L << " r_C " << r_C;
        worst_vertex = std::max(worst_vertex, e);
        for (const bd::LmiVertex& v : d.vertices)
          found += v.sigma == sigma && std::fabs(v.parasitics.r_L_ohm - r_L) < 1e-15 &&
                   std::fabs(v.parasitics.r_C_ohm - r_C) < 1e-15;
      }
  EXPECT_EQ(found, 8);  // the design's vertices are exactly these
  double worst_inside = -HUGE_VAL;
  for (double sigma : grid(d.duty.sigma_star_min, d.duty.sigma_star_max, 7))
    for (double r_L : grid(0.04, 0.06, 7))
      for (double r_C : grid(0.01, 0.03, 7)) {
        bd::Parasitics q = c.parasitics;
        q.r_L_ohm = r_L;
        q.r_C_ohm = r_C;
        const double e = max_eig_lmi(bd::averaged_matrix(bd::with_parasitics(c, q), sigma, c.Ro_ohm.nominal), d.P, alpha);
        worst_inside = std::max(worst_inside, e);
      }
  std::cout << "asbuilt_range: worst max eig LMI at the 8 vertices " << worst_vertex << ", on the interior grid "
            << worst_inside << "\n";
  EXPECT_LT(worst_inside, 0.0);
  // The vertices' worst is the box's worst: A is multi-affine in (σ, r_L, 1/(Ro + r_C)) at a fixed Ro,
  // and the largest eigenvalue of an affine matrix function is convex along each axis.
  EXPECT_LE(worst_inside, worst_vertex + 1e-9 * std::fabs(worst_vertex));
}

// A range of one value (min == max == nominal) is the scalar config: the same vertices, P, h
// schedule and every design number, bit for bit; only the resolved config writes the range form.
TEST(ParasiticRanges, RangeOfOneValueReproducesTheScalarConfig) {
  const bd::Config scalar = bd::parse_config(asbuilt_json());
  json j = asbuilt_json();
  for (const char* key : {"r_L", "r_C", "r_on", "v_f", "r_d"}) {
    const json v = j["circuit"]["parasitics"][key];
    j["circuit"]["parasitics"][key] = {{"nominal", v}, {"min", v}, {"max", v}};
  }
  const bd::Config ranged = bd::parse_config(j);
  EXPECT_TRUE(ranged.circuit.parasitic_ranges.any());
  EXPECT_FALSE(bd::parasitics_spread(ranged.circuit));
  const bd::DesignResult a = bd::synthesize(scalar);
  const bd::DesignResult b = bd::synthesize(ranged);
  ASSERT_EQ(a.status, bd::DesignStatus::Done) << a.message;
  ASSERT_EQ(b.status, bd::DesignStatus::Done) << b.message;
  const bd::Design &da = a.design, &db = b.design;
  EXPECT_EQ(da.duty.sigma_star_min, db.duty.sigma_star_min);
  EXPECT_EQ(da.duty.sigma_star_max, db.duty.sigma_star_max);
  ASSERT_EQ(da.vertices.size(), db.vertices.size());
  for (size_t k = 0; k < da.vertices.size(); ++k) {
    EXPECT_EQ(da.vertices[k].sigma, db.vertices[k].sigma);
    EXPECT_EQ(da.vertices[k].Ro_ohm, db.vertices[k].Ro_ohm);
  }
  EXPECT_EQ(da.alpha_bound.alpha_max_per_s, db.alpha_bound.alpha_max_per_s);
  EXPECT_TRUE(da.P == db.P) << da.P << "\nvs\n" << db.P;
  EXPECT_EQ(da.schedule.h, db.schedule.h);
  EXPECT_EQ(da.schedule.vo_offset, db.schedule.vo_offset);
  EXPECT_EQ(da.h_nominal, db.h_nominal);
  // The whole report (it does not echo the config) is the same bytes.
  EXPECT_EQ(bd::design_report(a).dump(), bd::design_report(b).dump());
  // The resolved config keeps the range form as given and reads back to the same ranges.
  const json resolved = bd::resolved_config(ranged);
  EXPECT_TRUE(resolved["circuit"]["parasitics"]["r_L"].is_object());
  EXPECT_TRUE(bd::resolved_config(scalar)["circuit"]["parasitics"]["r_L"].is_number());
  EXPECT_EQ(bd::resolved_config(bd::parse_config(resolved)).dump(2), resolved.dump(2));
}

// vo* within reach at the nominal DCR but not at its max: synthesis refuses (exit 3 in the CLI)
// naming the worst corner, the largest losses: vin.min, iLoad.max and r_L.max.
TEST(ParasiticRanges, ReachabilityIsCheckedAtTheMostLossyCorner) {
  json j = asbuilt_json();
  j["circuit"]["parasitics"]["r_L"] = {{"nominal", 0.05}, {"min", 0.05}, {"max", 0.3}};
  const bd::Config cfg = bd::parse_config(j);
  const bd::ReachCheck nominal = bd::check_reachable(bd::with_parasitics(cfg.circuit, cfg.circuit.parasitics));
  EXPECT_TRUE(nominal.reachable);
  const bd::ReachCheck reach = bd::check_reachable(cfg.circuit);
  EXPECT_FALSE(reach.reachable);
  EXPECT_EQ(reach.vin_V, 10.0);
  EXPECT_EQ(reach.iload_A, 2.0);
  EXPECT_EQ(reach.parasitics.r_L_ohm, 0.3);
  EXPECT_LT(reach.vo_max_V, 24.0);
  const bd::DesignResult r = bd::synthesize(cfg);
  EXPECT_EQ(r.status, bd::DesignStatus::Infeasible);
  EXPECT_NE(r.message.find("at vin = 10 V, iload = 2 A, Ro = 5.76 ohm, r_L = 0.3 ohm: the largest reachable vo"),
            std::string::npos)
      << r.message;
}

// p̂ on the most and the least lossy plant of asbuilt_range_12to24, noise-free, at vin = 11 V,
// iLoad = 1.5 A: the controller keeps the nominal model, the estimator reads the loss difference
// as an equivalent vin (Δ1, docs/plant.md) and no equivalent iLoad (Δ2 = 0 at Ro.nominal). A DCR
// off its nominal leaves vo at vo* (x*(p̂) is the plant's equilibrium in the controller's model);
// an ESR off its nominal moves the regulated mean vo (the comparator's vC = vo/ρ - r_C (iD - p̂2)
// uses the nominal r_C, so it sees the ESR's jumps at the switching instants wrongly): ±10 mΩ costs
// about ±0.2 % here, which the example's validation.vo_tol_noisy (0.4 %) states.
TEST(ParasiticRanges, EstimatorSettlesToTheEquivalentParametersOfThePlant) {
  const bd::Config cfg = bd::load_config(source_path("configs/asbuilt_range_12to24.json"));
  const bd::DesignResult r = bd::synthesize(cfg);
  ASSERT_EQ(r.status, bd::DesignStatus::Done) << r.message;
  bd::Scenario sc;
  sc.name = "constant";
  sc.t_end_s = 0.06;
  sc.vin.points = {{0.0, 11.0, false}};
  sc.iload.points = {{0.0, 1.5, false}};
  auto run = [&](const bd::Parasitics& q) {
    bd::SimOptions o;
    o.noise = false;
    o.plant_parasitics = q;
    const bd::SimResult res = bd::simulate(r.design, sc, o);
    EXPECT_EQ(res.status, bd::SimStatus::Completed) << res.message;
    return res.segments.back();
  };
  for (const bool high : {false, true}) {
    const std::optional<bd::Parasitics> q = bd::parasitic_extreme(cfg.circuit, high);
    const bd::SegmentMetrics m = run(*q);
    const bd::Vector2 delta = bd::equivalent_parameter_offset(cfg.circuit, 0.0, q, 11.0, 1.5, m.vo_mean);
    std::cout << (high ? "most" : "least") << " lossy plant: p1_hat_error " << m.p1_hat_error << " V (predicted "
              << delta(0) << "), p2_hat_error " << m.p2_hat_error << " A, vo_error " << m.vo_error << " V, fs "
              << m.fs_avg << " Hz\n";
    // r_L ± 10 mΩ at iL* ≈ 12.5 A: Δ1 ≈ ∓0.13 V, its sign from the loss difference.
    EXPECT_GT(std::fabs(delta(0)), 0.1);
    EXPECT_EQ(delta(0) < 0.0, high);
    EXPECT_EQ(delta(1), 0.0);
    // The averaged derivation to 1.5 % of Δ1 (the rest: ripple correlations, the ESR's jumps).
    EXPECT_NEAR(m.p1_hat_error, delta(0), 0.015 * std::fabs(delta(0)));
    EXPECT_NEAR(m.p2_hat_error, 0.0, 1e-4);
    EXPECT_LT(std::fabs(m.vo_error), 0.0025 * 24.0);
    EXPECT_NEAR(m.fs_avg, 100e3, cfg.validation.fs_tol_noisy_rel * 100e3);
  }
  // The DCR alone at its range ends: vo* within the noise-free criterion, p̂1 as derived.
  for (const double r_L : {0.04, 0.06}) {
    std::optional<bd::Parasitics> q = cfg.circuit.parasitics;
    q->r_L_ohm = r_L;
    const bd::SegmentMetrics m = run(*q);
    const bd::Vector2 delta = bd::equivalent_parameter_offset(cfg.circuit, 0.0, q, 11.0, 1.5, m.vo_mean);
    std::cout << "r_L = " << r_L << " ohm: p1_hat_error " << m.p1_hat_error << " V (predicted " << delta(0)
              << "), vo_error " << m.vo_error << " V\n";
    EXPECT_NEAR(m.p1_hat_error, delta(0), 0.002 * std::fabs(delta(0)));
    EXPECT_LT(std::fabs(m.vo_error), cfg.validation.vo_tol_rel * 24.0);
  }
}
