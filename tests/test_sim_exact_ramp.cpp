// Ramps in a profile on the exact engine's continuous loop (issue 12: every plant mode, the
// engine's coverage; docs/simulator.md "Exact engine"): inside a piece u(τ) = u + du τ, the flow's
// series carries the drive's slope in d_2 = (A d_1 + B du) / 2. Against the event-located engine at
// a short step (which holds a ramp at each step's midpoint value), against the closed form of the
// first on-phase from rest, on the plant modes with ESR, diode and dead time; and the refusals that
// remain (noise, a control rate).
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"
#include "boostdesign/errors.hpp"
#include "boostdesign/scenario.hpp"
#include "boostdesign/simulate.hpp"
#include "csv_rows.hpp"
#include "exact_agreement.hpp"
#include "io.hpp"

namespace bd = boostdesign;
using bd::testing::at_step;
using bd::testing::continuous_design;
using bd::testing::expect_agreement;
using bd::testing::rel;
using bd::testing::run_on;

namespace {

// 30 ms from power-up: vin held at vin0 to 5 ms, then a ramp to vin1 at 25 ms; iLoad held at il0
// to 10 ms, then a ramp to il1 at 20 ms. Segments at every breakpoint: a vin ramp alone, both ramps,
// the vin ramp alone again, and the held end.
bd::Scenario ramps(double vin0, double vin1, double il0, double il1, bool estimator) {
  bd::Scenario s;
  s.name = "ramps";
  s.t_end_s = 0.03;
  s.estimator = estimator;
  s.vin.points = {{0.0, vin0, false}, {0.005, vin0, false}, {0.025, vin1, true}};
  s.iload.points = {{0.0, il0, false}, {0.01, il0, false}, {0.02, il1, true}};
  s.events_s = bd::profile_events(s.vin, s.iload, s.t_end_s);
  return s;
}

// ∫ p dt / (t1 - t0) of a profile: the trapezoid rule on its breakpoints inside [t0, t1], exact for
// a piecewise-linear profile (the values just left of a step are its previous value).
double profile_mean(const bd::Profile& p, double t0, double t1) {
  std::vector<double> knots = {t0};
  for (const bd::ProfilePoint& q : p.points)
    if (q.t_s > t0 && q.t_s < t1) knots.push_back(q.t_s);
  knots.push_back(t1);
  double area = 0.0;
  for (size_t i = 0; i + 1 < knots.size(); ++i) {
    const double a = knots[i], b = knots[i + 1];
    const double left = p.value(a), right = p.value(std::nextafter(b, a));
    area += 0.5 * (left + right) * (b - a);
  }
  return area / (t1 - t0);
}

const bd::Design& paper_exact() {
  static const bd::Design d = continuous_design("paper_exact.json");
  return d;
}

bd::testing::CsvRows csv_rows(const bd::Design& d, const bd::Scenario& sc, double period_s, double t_end_s) {
  bd::SimOptions o;
  o.engine = bd::SimEngine::Exact;
  o.noise = false;
  o.output_period_s = period_s;
  o.t_end_s = t_end_s;
  std::ostringstream out;
  const bd::SimResult r = bd::simulate_to_csv(d, sc, out, o);
  EXPECT_EQ(r.status, bd::SimStatus::Completed) << r.message;
  bd::testing::CsvRows c = bd::testing::parse_csv_rows(out.str());
  EXPECT_EQ(c.header.rfind("t,iL,vo,vin,iload,sigma", 0), 0u) << c.header;
  return c;
}

}  // namespace

// The paper_exact design (the constant model's estimator: the 6-state joint system) through a vin
// ramp 350 -> 300 V over 20 ms and an iLoad ramp 0 -> 10 A over 10 ms, against the event-located
// engine at Ts = 5 ns (6 M steps): the bar, switch counts within ±2 per segment, means of vo
// and iL within 1e-6, fs within 1e-5. Measured: counts equal, means within 2.3e-7 (the reference's
// error: 4.7e-7 at 10 ns, 1.2e-7 at 2.5 ns, first order in its step, as its sampled estimator's
// lag on the ramp), fs within 4e-14; without B du in d_2 (checked) the iL means are 4.1e-5 off.
// The segment means of vin and iLoad are the profile's exact means over the window (the ramps'
// midpoint values per piece), to 1e-12 (checked: the pieces' start values fail).
TEST(SimExactRamp, PaperExactRampsAgreeWithEventLocatedAtFiveNanoseconds) {
  const bd::Design& d = paper_exact();
  ASSERT_EQ(d.config.estimator.model, bd::ExoModelKind::Constant);
  const bd::Scenario sc = ramps(350.0, 300.0, 0.0, 10.0, true);
  const bd::SimResult e = run_on(d, sc, bd::SimEngine::Exact);
  const bd::SimResult r = run_on(at_step(d, 5e-9), sc, bd::SimEngine::EventLocated);
  ASSERT_EQ(e.engine, bd::SimEngine::Exact);
  ASSERT_EQ(e.segments.size(), 5u);
  expect_agreement(e, r, 2, 1e-6, 1e-5, "paper_exact ramps");
  for (const bd::SegmentMetrics& s : e.segments) {
    SCOPED_TRACE("segment at t = " + std::to_string(s.t_start));
    EXPECT_NEAR(s.vin_mean, profile_mean(sc.vin, s.t_window_start, s.t_end), 1e-12 * 350.0);
    EXPECT_NEAR(s.iload_mean, profile_mean(sc.iload, s.t_window_start, s.t_end), 1e-12 * 10.0);
  }
  // The windows of the ramp segments see the ramps (not a held value).
  EXPECT_LT(e.segments[1].vin_mean, 350.0 - 1.0);
  EXPECT_GT(e.segments[2].iload_mean, 1.0);
  // The exact engine's pieces are still the events: a ramp adds no grid.
  EXPECT_LE(e.steps, e.switch_count * 1.02 + 200);
}

// The plant alone (S1's form: p known, the 2-state series) from rest with the switch on: until the
// first switch the inductor sees vin(t) = vin0 + v̇ t and the capacitor feeds Ro and iLoad(t) = i̇ t,
//   iL(t) = (vin0 t + v̇ t²/2) / L,
//   vC(t) = vin0 e^{-t/T} - Ro i̇ (t + T expm1(-t/T)),   T = (Ro + r_C) C,
//   vo(t) = ρ (vC - r_C i̇ t),   ρ = Ro / (Ro + r_C),
// the exact integrals of the ramps (r_C = 0 and with ESR, where vo's output equation reads iLoad(τ)).
// Rows at 1.234e-5 s (inside the pieces) must match them to 1e-12 relative; the rows' vin and
// iLoad columns are the profile. Dropping B du from d_2 holds u within each piece (it is re-read
// at the next): iL then drifts by about v̇ t τ_piece / (2L), 4e-5 A (1e-5 of iL) at the first row
// (checked: the iL and vo rows fail); the rows' vin, iLoad and vo read at the piece's start
// instead of τ fail the same way (checked).
TEST(SimExactRamp, OnPhaseFromRestIsTheClosedFormOfTheRamps) {
  for (const double r_C : {0.0, 0.1}) {
    SCOPED_TRACE("r_C = " + std::to_string(r_C));
    const bd::Design d =
        r_C == 0.0 ? paper_exact()
                   : continuous_design("paper_exact.json", [&](bd::Config& c) { c.circuit.parasitics.r_C_ohm = r_C; });
    const bd::Circuit& c = d.config.circuit;
    bd::Scenario sc;
    sc.name = "ramps_from_rest";
    sc.t_end_s = 1e-3;
    sc.estimator = false;
    sc.vin.points = {{0.0, 350.0, false}, {0.02, 300.0, true}};
    sc.iload.points = {{0.0, 0.0, false}, {0.01, 10.0, true}};
    const double vin0 = 350.0, vin_slope = -50.0 / 0.02, il_slope = 10.0 / 0.01;
    const double Ro = c.Ro_ohm.nominal, T = (Ro + r_C) * c.C_F, rho = Ro / (Ro + r_C);
    const double period = 1.234e-5;
    const bd::testing::CsvRows csv = csv_rows(d, sc, period, sc.t_end_s);
    ASSERT_EQ(csv.rows.size(), static_cast<size_t>(std::ceil(sc.t_end_s / period)));
    int checked = 0;
    for (const std::vector<double>& row : csv.rows) {
      if (row[5] != 1.0) break;  // sigma: the first on-phase only
      const double t = row[0];
      const double iL = (vin0 * t + 0.5 * vin_slope * t * t) / c.L_H;
      const double vC = vin0 * std::exp(-t / T) - Ro * il_slope * (t + T * std::expm1(-t / T));
      const double vo = rho * (vC - r_C * il_slope * t);
      EXPECT_NEAR(row[1], iL, 1e-12 * std::max(1.0, iL)) << t;
      EXPECT_NEAR(row[2], vo, 1e-12 * vo) << t;
      EXPECT_NEAR(row[3], vin0 + vin_slope * t, 1e-12 * vin0) << t;
      EXPECT_NEAR(row[4], il_slope * t, 1e-12 * 10.0) << t;
      ++checked;
    }
    EXPECT_GE(checked, 3);  // the on-phase lasts several periods from rest
    EXPECT_LT(checked, static_cast<int>(csv.rows.size()));
  }
}

// The plant modes through ramps against the event-located engine at Ts = 4.85 ns: ESR with the
// diode rectifier (vo's iLoad term, the diode's events on the ramp) with p known and with the
// constant model's estimator (its input reads vo, so its rows of B du carry the iLoad ramp), and
// the dead time's body-diode modes with p known. Measured: counts equal, means within 4.7e-7 (the
// reference's: its ESR jumps seen up to a step late, its sampled estimator's lag; 1.1e-6 at
// 9.7 ns), fs within 2.1e-6 (the reference's segment windows start on its grid: 10 ns in 5 ms).
TEST(SimExactRamp, PlantModesThroughRampsAgreeWithEventLocated) {
  struct Case {
    const char* config;
    bool estimator;
  };
  for (const Case& k : {Case{"asbuilt_12to24.json", false}, Case{"asbuilt_12to24.json", true},
                        Case{"deadtime_12to24.json", false}}) {
    const bd::Design d = continuous_design(k.config);
    const bd::Scenario sc = ramps(12.0, 10.0, 0.0, 2.0, k.estimator);
    const bd::SimResult e = run_on(d, sc, bd::SimEngine::Exact);
    const bd::SimResult r = run_on(at_step(d, 4.85e-9), sc, bd::SimEngine::EventLocated);
    expect_agreement(e, r, 2, 1e-6, 1e-5, std::string(k.config) + (k.estimator ? " ramps, estimator" : " ramps, p known"));
  }
}

// vo's term in u inside a piece: with ESR vo = ρ (vC + r_C (iD - iLoad)), so on an iLoad ramp the
// comparator, the means and the extremes read -ρ r_C i̇ τ more than at the piece's start. A sawtooth
// iLoad (0 -> 2 A in 200 µs, back to 0 at once, 50 teeth; i̇ = 1e4 A/s always up) on the as-built
// design, p known, against the event-located engine at Ts = 4.85 ns over two segments. Measured:
// counts equal, means within 2.6e-7, fs within 2.1e-6. Checked: with vo's u term held at the
// piece's start in the means the vo means are off by 2.5e-5 (ρ r_C i̇ τ/2), in the comparator the
// iL means by 2.8e-5.
TEST(SimExactRamp, EsrSawtoothLoadAgreesWithEventLocated) {
  const bd::Design d = continuous_design("asbuilt_12to24.json");
  ASSERT_GT(d.config.circuit.parasitics.r_C_ohm, 0.0);
  bd::Scenario sc;
  sc.name = "sawtooth";
  sc.t_end_s = 0.01;
  sc.estimator = false;
  sc.vin.points = {{0.0, 12.0, false}};
  sc.iload.points = {{0.0, 0.0, false}};
  for (int tooth = 1; tooth <= 50; ++tooth) {
    const double t = 2e-4 * tooth;
    sc.iload.points.push_back({t, 2.0, true});
    if (tooth < 50) sc.iload.points.push_back({std::nextafter(t, 1.0), 0.0, false});
  }
  sc.events_s = {0.005};
  const bd::SimResult e = run_on(d, sc, bd::SimEngine::Exact);
  const bd::SimResult r = run_on(at_step(d, 4.85e-9), sc, bd::SimEngine::EventLocated);
  expect_agreement(e, r, 2, 1e-6, 1e-5, "asbuilt_12to24 sawtooth iLoad");
  // The located extremes of vo against the reference's step ends: within 1e-4 V (measured 2.1e-5 V;
  // with vo's u term at the piece's start at the piece's end and in the interior search, checked,
  // 1.1e-3 V off).
  for (size_t i = 0; i < r.segments.size(); ++i) {
    EXPECT_NEAR(e.segments[i].vo_peak, r.segments[i].vo_peak, 1e-4) << i;
    EXPECT_NEAR(e.segments[i].vo_min, r.segments[i].vo_min, 1e-4) << i;
  }
}

// What still refuses a ramp, before the first step and naming simulation.engine: measurement
// noise with the continuous controller (no sample instants), and a control rate (the sampled
// controller's exact map a period holds p), whose message names the ramp, its channel and time.
TEST(SimExactRamp, RampsWithNoiseOrAControlRateAreRefused) {
  const bd::Scenario sc = ramps(350.0, 300.0, 0.0, 10.0, true);
  auto refusal = [&](const bd::Design& d, bool noise) {
    bd::SimOptions o;
    o.engine = bd::SimEngine::Exact;
    o.noise = noise;
    try {
      (void)bd::simulate(d, sc, o);
    } catch (const bd::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("simulation.engine"), std::string::npos) << e.what();
      return std::string(e.what());
    }
    ADD_FAILURE() << "not refused";
    return std::string();
  };
  bd::Design noisy = paper_exact();
  noisy.config.simulation.noise.power = 1e-6;
  EXPECT_NE(refusal(noisy, true).find("measurement noise on"), std::string::npos);

  nlohmann::json j = nlohmann::json::parse(bd::read_file(bd::testing::config_path("paper_exact.json")));
  const double f_ctrl = 50.0 * bd::parse_config(j).controller.fs_Hz;
  j["firmware"] = {{"f_ctrl", f_ctrl}};
  j["simulation"]["Ts"] = 1.0 / f_ctrl;
  const bd::DesignResult sampled = bd::synthesize(bd::parse_config(j));
  ASSERT_EQ(sampled.status, bd::DesignStatus::Done) << sampled.message;
  ASSERT_TRUE(sampled.design.config.simulation.sampled_controller);
  const std::string why = refusal(sampled.design, false);
  EXPECT_NE(why.find("a ramp in the vin profile (to t = 0.025 s) with a control rate"), std::string::npos) << why;
  EXPECT_NE(why.find("ramps run on its continuous loop"), std::string::npos) << why;
  // Without the ramps the same design runs (the refusal is the ramp's, not the control rate's).
  bd::Scenario held = sc;
  for (bd::ProfilePoint& q : held.vin.points) q.ramp = false;
  for (bd::ProfilePoint& q : held.iload.points) q.ramp = false;
  bd::SimOptions o;
  o.engine = bd::SimEngine::Exact;
  o.noise = false;
  o.t_end_s = 1e-3;
  EXPECT_EQ(bd::simulate(sampled.design, held, o).status, bd::SimStatus::Completed);
}
