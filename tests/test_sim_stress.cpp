// Component stress (issue 10 §3) and validation at the Ro extremes (§4): the per-segment peaks
// vo_peak, vo_min, iL_peak against an independent pass over every sample, circuit.ratings judged
// by validation, the S2 overshoot of the paper's design, and the plant's load at Ro.min/Ro.max.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <string>
#include <vector>

#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"
#include "boostdesign/errors.hpp"
#include "boostdesign/scenario.hpp"
#include "boostdesign/simulate.hpp"
#include "boostdesign/validation.hpp"

#include "paper_design.hpp"

namespace bd = boostdesign;

namespace {

const bd::Design& paper() { return bd::testing::paper_design(); }

// S2 segment 3 peak of the paper design (measured, see PaperS2VinStepOvershoot).
constexpr double kS2StepPeak_V = 530.89;

struct Extremes {
  double vo_max = -HUGE_VAL, vo_min = HUGE_VAL, iL_abs_max = 0.0;
};

// Runs the scenario with decimation 1 and takes the extremes of each segment from the samples
// themselves: sample k is the plant state at t = k Ts, and segment j holds the steps k with
// t_start ≤ k Ts < t_end (its bounds from the simulator's own metrics, snapped to the grid).
std::vector<Extremes> extremes_from_samples(const bd::Design& d, const bd::Scenario& sc, bd::SimResult& r) {
  std::vector<double> vo, iL;
  bd::SimOptions o;
  o.decimation = 1;
  r = bd::simulate(d, sc, o, [&](const bd::Sample& s) {
    vo.push_back(s.vo_V);
    iL.push_back(s.iL_A);
  });
  const double Ts = d.config.simulation.Ts_s;
  std::vector<Extremes> out;
  for (const bd::SegmentMetrics& m : r.segments) {
    const long k0 = std::lround(m.t_start / Ts), k1 = std::lround(m.t_end / Ts);
    Extremes e;
    for (long k = k0; k < k1 && k < static_cast<long>(vo.size()); ++k) {
      e.vo_max = std::max(e.vo_max, vo[static_cast<size_t>(k)]);
      e.vo_min = std::min(e.vo_min, vo[static_cast<size_t>(k)]);
      e.iL_abs_max = std::max(e.iL_abs_max, std::fabs(iL[static_cast<size_t>(k)]));
    }
    out.push_back(e);
  }
  return out;
}

// The largest vo_peak / iL_peak over every run and segment of a validation, and where.
struct Worst {
  double value = -HUGE_VAL;
  std::string run;
  int segment = -1;
  double t_start = 0, t_end = 0;
};
Worst worst_of(const bd::ValidationResult& v, double bd::SegmentMetrics::*field) {
  Worst w;
  for (const bd::ValidationRunSummary& r : v.runs)
    for (size_t i = 0; i < r.segments.size(); ++i)
      if (r.segments[i].*field > w.value) w = {r.segments[i].*field, r.name, static_cast<int>(i),
                                               r.segments[i].t_start, r.segments[i].t_end};
  return w;
}

std::string fmt6(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

}  // namespace

// The streamed peaks (BlockSums, whole segment) equal the extremes of every sample on the same
// grid, exactly: both are max/min over the same doubles. S2 time-scaled to 0.25 (the validation's
// horizon for this design), with the config's noise, fixed-step.
TEST(SimStress, SegmentPeaksEqualTheExtremesOfEverySample) {
  const bd::Scenario sc = bd::time_scaled(bd::scenario_s2(paper().config.circuit), 0.25);
  bd::SimResult r;
  const std::vector<Extremes> e = extremes_from_samples(paper(), sc, r);
  ASSERT_EQ(r.status, bd::SimStatus::Completed) << r.message;
  ASSERT_EQ(r.segments.size(), 6u);
  for (size_t i = 0; i < e.size(); ++i) {
    const bd::SegmentMetrics& m = r.segments[i];
    EXPECT_EQ(m.vo_peak, e[i].vo_max) << "segment " << i;
    EXPECT_EQ(m.vo_min, e[i].vo_min) << "segment " << i;
    EXPECT_EQ(m.iL_peak, e[i].iL_abs_max) << "segment " << i;
    // The whole segment contains its steady-state window.
    EXPECT_GE(m.vo_peak - m.vo_min, m.vo_ripple_pp) << "segment " << i;
  }
  // In the JSON under their names.
  const nlohmann::json j = bd::metrics_json(r);
  EXPECT_EQ(j["segments"][3]["vo_peak"].get<double>(), r.segments[3].vo_peak);
  EXPECT_EQ(j["segments"][3]["vo_min"].get<double>(), r.segments[3].vo_min);
  EXPECT_EQ(j["segments"][3]["iL_peak"].get<double>(), r.segments[3].iL_peak);
}

// Event-located switching: the peaks are still those of the step grid (docs/simulator.md).
TEST(SimStress, EventLocatedPeaksAreOnTheStepGrid) {
  bd::Design d = paper();
  d.config.simulation.event_located = true;
  const bd::Scenario sc = bd::time_scaled(bd::scenario_s2(d.config.circuit), 0.1);
  bd::SimResult r;
  const std::vector<Extremes> e = extremes_from_samples(d, sc, r);
  ASSERT_EQ(r.status, bd::SimStatus::Completed) << r.message;
  ASSERT_TRUE(r.event_located);
  for (size_t i = 0; i < e.size(); ++i) {
    EXPECT_EQ(r.segments[i].vo_peak, e[i].vo_max) << "segment " << i;
    EXPECT_EQ(r.segments[i].iL_peak, e[i].iL_abs_max) << "segment " << i;
  }
}

// The paper's S2 (configs/paper.json, its noise, the full 0.4 s): the vin step 300 -> 400 V at
// 0.2 s (segment 3, with iLoad = 20 A) drives vo up to the figure below before the sliding motion
// brings it back to 450 V: 530.89 V, +18.0 % of vo* (DESIGN.md gives no figure for it).
// Tolerance ±0.5 V: the measurement noise (seeded, so the figure is reproducible) moves the peak
// by 0.007 V between seeds (measured, checked below), so ±0.5 V is 70× that and fails only on a
// change of the loop's transient itself (0.6 % of the 80.9 V overshoot).
TEST(SimStress, PaperS2VinStepOvershoot) {
  const bd::SimResult r = bd::simulate(paper(), bd::scenario_s2(paper().config.circuit));
  ASSERT_EQ(r.status, bd::SimStatus::Completed) << r.message;
  ASSERT_EQ(r.segments.size(), 6u);
  const bd::SegmentMetrics& s = r.segments[3];
  EXPECT_DOUBLE_EQ(s.t_start, 0.2);
  const double vo_ref = paper().config.circuit.vo_ref_V;
  std::cout << "[figure] S2 vin 300 -> 400 V: vo_peak " << s.vo_peak << " V (+" << 100 * (s.vo_peak / vo_ref - 1)
            << " % of vo*), vo_min " << s.vo_min << " V, iL_peak " << s.iL_peak << " A\n";
  for (size_t i = 0; i < r.segments.size(); ++i)
    std::cout << "[figure] S2 segment " << i << ": vo_peak " << r.segments[i].vo_peak << " V, vo_min "
              << r.segments[i].vo_min << " V, iL_peak " << r.segments[i].iL_peak << " A\n";
  EXPECT_NEAR(s.vo_peak, kS2StepPeak_V, 0.5);
  // Another seed: the same peak within the tolerance (the noise is not what sets it).
  bd::SimOptions o;
  o.seed = 12345;
  const bd::SimResult other = bd::simulate(paper(), bd::scenario_s2(paper().config.circuit), o);
  std::cout << "[figure] the same with seed 12345: vo_peak " << other.segments[3].vo_peak << " V\n";
  EXPECT_NEAR(other.segments[3].vo_peak, s.vo_peak, 0.5);
}

// A rating just below the largest peak of the validation runs fails validation on exactly that
// run and segment, naming the run, the segment and its times, the quantity, the peak and the
// rating; just above, it passes. Same for iL_max. The runs are seeded: the peaks repeat exactly.
TEST(SimStress, RatingJustBelowThePeakFailsJustAbovePasses) {
  const bd::ValidationResult base = bd::validate_design(paper());
  ASSERT_TRUE(base.pass) << base.reason;
  struct Case {
    const char* quantity;
    double bd::SegmentMetrics::*field;
    double bd::Ratings::*rating;
    const char* key;
  };
  for (const Case& c : {Case{"vo_peak", &bd::SegmentMetrics::vo_peak, &bd::Ratings::vo_max_V, "vo_max"},
                        Case{"iL_peak", &bd::SegmentMetrics::iL_peak, &bd::Ratings::iL_max_A, "iL_max"}}) {
    const Worst w = worst_of(base, c.field);
    std::cout << "[figure] largest " << c.quantity << " of the validation: " << w.value << " in " << w.run
              << " segment " << w.segment << "\n";
    bd::Design d = paper();
    d.config.circuit.ratings.*c.rating = w.value * (1.0 - 1e-9);
    const bd::ValidationResult below = bd::validate_design(d);
    EXPECT_FALSE(below.pass);
    int failed = 0;
    for (const bd::ValidationCheck& ch : below.checks)
      if (!ch.pass) {
        ++failed;
        EXPECT_EQ(ch.quantity, c.quantity);
        EXPECT_EQ(ch.run, w.run);
        EXPECT_EQ(ch.segment, w.segment);
        EXPECT_EQ(ch.value, w.value);
      }
    EXPECT_EQ(failed, 1) << below.reason;
    for (const std::string& part :
         {w.run + " segment " + std::to_string(w.segment), fmt6(w.t_start) + " .. " + fmt6(w.t_end) + " s",
          std::string(c.quantity) + " = " + fmt6(w.value), std::string("circuit.ratings.") + c.key})
      EXPECT_NE(below.reason.find(part), std::string::npos) << part << " in: " << below.reason;
    d.config.circuit.ratings.*c.rating = w.value * (1.0 + 1e-9);
    const bd::ValidationResult above = bd::validate_design(d);
    EXPECT_TRUE(above.pass) << above.reason;
    // One rating check per segment of every completed run.
    EXPECT_EQ(above.checks.size(), base.checks.size() + 10u);
  }
}

// The worst overshoot and undershoot over the validation runs, with where they came from: the
// undershoot is S2's start from the power-up state (iL = 0, vo = vin = 350 V), reported as it is.
TEST(SimStress, ValidationReportsTheWorstExcursionsAndTheirRun) {
  const bd::ValidationResult v = bd::validate_design(paper());
  const double vo_ref = paper().config.circuit.vo_ref_V;
  const Worst peak = worst_of(v, &bd::SegmentMetrics::vo_peak);
  EXPECT_EQ(v.worst_overshoot.deviation_V, peak.value - vo_ref);
  EXPECT_EQ(v.worst_overshoot.run, peak.run);
  EXPECT_EQ(v.worst_overshoot.segment, peak.segment);
  EXPECT_EQ(v.worst_undershoot.run, "S2");
  EXPECT_EQ(v.worst_undershoot.segment, 0);
  EXPECT_TRUE(v.worst_undershoot.from_power_up);
  // From vo = vin = 350 V the switch closes first (iL must rise) and C discharges into Ro: vo dips
  // well below vin before it rises (measured 264.6 V, -41 % of vo*).
  double vo_min = HUGE_VAL;
  for (const bd::ValidationRunSummary& r : v.runs)
    for (const bd::SegmentMetrics& s : r.segments) vo_min = std::min(vo_min, s.vo_min);
  EXPECT_EQ(v.worst_undershoot.deviation_V, vo_ref - vo_min);
  EXPECT_LT(vo_min, paper().config.circuit.vin_V.nominal);
  const std::string text = bd::excursion_summary(v);
  std::cout << "[figure]\n" << text;
  EXPECT_NE(text.find("  overshoot     vo - vo* = +"), std::string::npos) << text;
  EXPECT_NE(text.find("in " + peak.run + " segment " + std::to_string(peak.segment)), std::string::npos) << text;
  EXPECT_NE(text.find("  undershoot    vo - vo* = -"), std::string::npos) << text;
  EXPECT_NE(text.find("in S2 segment 0 (0 .. "), std::string::npos) << text;
  EXPECT_NE(text.find("the start-up from the power-up state"), std::string::npos) << text;
  const nlohmann::json j = bd::validation_json(v);
  EXPECT_EQ(j["worst_undershoot"]["run"], "S2");
  EXPECT_EQ(j["worst_overshoot"]["segment"].get<int>(), peak.segment);
}

// SimOptions::plant_Ro_ohm: a negative or non-finite load is refused before the first step.
TEST(SimStress, PlantRoMustBePositive) {
  bd::SimOptions o;
  o.plant_Ro_ohm = -1.0;
  const bd::Scenario sc = bd::time_scaled(bd::scenario_s2(paper().config.circuit), 0.01);
  EXPECT_THROW(bd::simulate(paper(), sc, o), bd::ConfigError);
  o.plant_Ro_ohm = NAN;
  EXPECT_THROW(bd::simulate(paper(), sc, o), bd::ConfigError);
}

// configs/ro_range.json (Ro 8 … 10 … 12 Ω): validation runs the 4 corners at the nominal Ro and
// again with the plant at Ro.min and Ro.max, and the plant really draws that load: in steady
// state the lossless power balance vin iL = vo (vo/Ro + iLoad) gives iL_mean = vo*(vo*/Ro +
// iLoad)/vin = (vo*/Ro + iLoad)/(1 - σ*). Tolerance 0.5 %: vo is within the validation's 0.1 %
// of vo* (it enters squared: 0.2 %), and the window's cut switching cycle and the vo ripple bias
// the mean by < 0.01 % (600 cycles in the window, ripple ~1 V of 450 V).
TEST(SimStress, RoRangeValidatesAtRoMinAndRoMax) {
  const bd::DesignResult dr = bd::synthesize(bd::load_config(std::string(BOOSTDESIGN_SOURCE_DIR) + "/configs/ro_range.json"));
  ASSERT_EQ(dr.status, bd::DesignStatus::Done) << dr.message;
  const bd::Design& d = dr.design;
  const bd::Circuit& c = d.config.circuit;
  const bd::ValidationResult v = bd::validate_design(d);
  ASSERT_EQ(v.runs.size(), 13u);  // S2 + 4 corners × {Ro.nominal, Ro.min, Ro.max}
  EXPECT_EQ(v.checks.size(), 90u);  // (6 + 12 segments) × 5
  std::cout << "[figure] ro_range validation: " << v.reason << "\n";
  for (const bd::ValidationCheck& ch : v.checks)
    if (ch.run.find("Ro=") != std::string::npos && ch.quantity != "settled")
      std::cout << "[figure]   " << ch.run << " " << ch.quantity << " = " << ch.value << " " << ch.unit
                << " (limit " << ch.limit << ")\n";
  // The h schedule's iLoad axis covers the load the estimator reads at the Ro ends (31.25 A at
  // Ro.min and iLoad = 20 A, -7.5 A at Ro.max and iLoad = 0: scheduled_load_range), so fs holds
  // its tolerance there too: every check passes.
  EXPECT_TRUE(v.pass) << v.reason;
  for (const bd::ValidationCheck& ch : v.checks) EXPECT_TRUE(ch.pass) << ch.run << " " << ch.quantity << " = " << ch.value;
  auto run_named = [&](const std::string& name) -> const bd::ValidationRunSummary* {
    for (const bd::ValidationRunSummary& r : v.runs)
      if (r.name == name) return &r;
    return nullptr;
  };
  const std::string corner = "corner vin=300 V iload=20 A";
  for (const auto& [Ro, suffix] : {std::pair<double, std::string>{c.Ro_ohm.nominal, ""},
                                   {c.Ro_ohm.min, " Ro=8 \u03a9 (min)"}, {c.Ro_ohm.max, " Ro=12 \u03a9 (max)"}}) {
    const bd::ValidationRunSummary* r = run_named(corner + suffix);
    ASSERT_NE(r, nullptr) << corner + suffix;
    ASSERT_EQ(r->segments.size(), 1u);
    const bd::SegmentMetrics& s = r->segments[0];
    const double vo = c.vo_ref_V, vin = 300.0, iload = 20.0;
    const double iL_expected = vo * (vo / Ro + iload) / vin;
    std::cout << "[figure] " << r->name << ": iL_mean " << s.iL_mean << " A (expected " << iL_expected
              << " A), vo_mean " << s.vo_mean << " V, p2_hat_error " << s.p2_hat_error << " A, fs " << s.fs_avg
              << " Hz, vo_peak " << s.vo_peak << " V, iL_peak " << s.iL_peak << " A\n";
    EXPECT_NEAR(s.iL_mean, iL_expected, 5e-3 * iL_expected) << r->name;
  }
  // Ro.min and nominal differ by vo*²/vin (1/8 - 1/10) = 16.9 A: the plant's load, not the controller's.
  EXPECT_GT(run_named(corner + " Ro=8 \u03a9 (min)")->segments[0].iL_mean - run_named(corner)->segments[0].iL_mean,
            15.0);
}
