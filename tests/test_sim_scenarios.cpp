// Scenarios, outputs and run control: custom scenarios (schema, errors, ramps), S3, CSV and
// metrics JSON, determinism, chattering guard.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iostream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"
#include "boostdesign/scenario.hpp"
#include "boostdesign/simulate.hpp"
#include "sim_loop.hpp"

#include "paper_design.hpp"

namespace bd = boostdesign;
using nlohmann::json;

namespace {

const bd::Design& paper() { return bd::testing::paper_design(); }

bd::Config with_scenarios(const json& scenarios) {
  bd::Config c = paper().config;
  c.extra["scenarios"] = scenarios;
  return c;
}

std::string error_path(const json& scenarios) {
  try {
    bd::custom_scenarios(with_scenarios(scenarios));
  } catch (const bd::ConfigError& e) {
    return e.path();
  }
  return "(no error)";
}

}  // namespace

TEST(SimScenario, CustomScenarioSchemaAndErrorsNameTheJsonPath) {
  const json ok = {{"ramp_down",
                    {{"t_end", 0.06},
                     {"estimator", true},
                     {"vin", json::array({{{"t", 0}, {"value", 350}}, {{"t", 0.02}, {"value", 350}},
                                          {{"t", 0.04}, {"value", 320}, {"ramp", true}}})},
                     {"iload", json::array({{{"t", 0}, {"value", 0}}, {{"t", 0.05}, {"value", 5}}})}}}};
  const std::vector<bd::Scenario> s = bd::custom_scenarios(with_scenarios(ok));
  ASSERT_EQ(s.size(), 1u);
  EXPECT_EQ(s[0].name, "ramp_down");
  EXPECT_DOUBLE_EQ(s[0].vin.value(0.01), 350.0);
  EXPECT_DOUBLE_EQ(s[0].vin.value(0.03), 335.0);
  EXPECT_DOUBLE_EQ(s[0].vin.value(0.05), 320.0);
  EXPECT_DOUBLE_EQ(s[0].iload.value(0.049), 0.0);
  EXPECT_DOUBLE_EQ(s[0].iload.value(0.05), 5.0);
  EXPECT_EQ(s[0].events_s, (std::vector<double>{0.02, 0.04, 0.05}));
  EXPECT_EQ(bd::scenario_names(with_scenarios(ok)), (std::vector<std::string>{"S1", "S2", "S3", "ramp_down"}));
  EXPECT_EQ(bd::scenario_by_name(with_scenarios(ok), "ramp_down").t_end_s, 0.06);

  EXPECT_EQ(error_path({{"x", {{"vin", json::array({{{"t", 0}, {"value", 350}}})}}}}), "scenarios.x.t_end");
  EXPECT_EQ(error_path({{"x", {{"t_end", -1}}}}), "scenarios.x.t_end");
  EXPECT_EQ(error_path({{"x", {{"t_end", 0.1}, {"estimator", "yes"}}}}), "scenarios.x.estimator");
  EXPECT_EQ(error_path({{"x", {{"t_end", 0.1}, {"speed", 1}}}}), "scenarios.x.speed");
  EXPECT_EQ(error_path({{"x", {{"t_end", 0.1}, {"vin", json::array({{{"t", 0.01}, {"value", 350}}})}}}}),
            "scenarios.x.vin[0].t");
  EXPECT_EQ(error_path({{"x",
                         {{"t_end", 0.1},
                          {"vin", json::array({{{"t", 0}, {"value", 350}}, {{"t", 0.05}, {"value", -2}}})}}}}),
            "scenarios.x.vin[1].value");
  EXPECT_EQ(error_path({{"x",
                         {{"t_end", 0.1},
                          {"iload", json::array({{{"t", 0}, {"value", 1}}, {{"t", 0}, {"value", 2}}})}}}}),
            "scenarios.x.iload[1].t");
  EXPECT_EQ(error_path({{"S2", {{"t_end", 0.1}}}}), "scenarios.S2");
  EXPECT_EQ(error_path({{"a/b", {{"t_end", 0.1}}}}), "scenarios.a/b");
  EXPECT_THROW(bd::scenario_by_name(paper().config, "nope"), bd::ConfigError);
}

// A constant exo-model estimator following a ramp of slope ṗ lags by ṗ/λ (basic: e' = -λe - ṗ;
// filtered r = 1: e'' + θe' + θλe = -θṗ, the same steady lag).
TEST(SimScenario, RampIsTrackedWithTheConstantModelLag) {
  const json sc = {{"ramp",
                    {{"t_end", 0.05},
                     {"vin", json::array({{{"t", 0}, {"value", 350}}, {{"t", 0.01}, {"value", 350}},
                                          {{"t", 0.04}, {"value", 320}, {"ramp", true}}})}}}};
  bd::SimOptions o;
  o.noise = false;
  o.event_located = true;
  const bd::SimResult r = bd::simulate(paper(), bd::scenario_by_name(with_scenarios(sc), "ramp"), o);
  ASSERT_EQ(r.status, bd::SimStatus::Completed) << r.message;
  ASSERT_EQ(r.segments.size(), 3u);
  const double slope = -30.0 / 0.03, lambda = paper().config.estimator.lambda_per_s;
  const bd::SegmentMetrics& ramp = r.segments[1];
  std::cout << "[figure] ramp lag: p1_hat - vin = " << ramp.p1_hat_error << " V, -ṗ/λ = " << -slope / lambda << " V\n";
  EXPECT_NEAR(ramp.p1_hat_error, -slope / lambda, 0.05 * std::fabs(slope / lambda));
  EXPECT_LE(std::fabs(ramp.vo_error), 5e-3 * paper().config.circuit.vo_ref_V);
}

TEST(SimScenario, S3KeepsVinInRangeAndTracksVoWhileChargingTheBattery) {
  const bd::Design& d = paper();
  const bd::Scenario s3 = bd::scenario_s3(d.config.circuit);
  std::cout << "[figure] S3 array: " << s3.pv.array.n_series() << " series x " << s3.pv.array.n_parallel()
            << " parallel KC200GT, vin0 = " << s3.pv.vin0_V << " V\n";
  std::ostringstream csv;
  bd::SimOptions o;
  o.decimation = 4000;
  const bd::SimResult r = bd::simulate_to_csv(d, s3, csv, o);
  ASSERT_EQ(r.status, bd::SimStatus::Completed) << r.message;
  ASSERT_TRUE(r.pv_battery.has_value());
  const bd::PvBatteryMetrics& m = *r.pv_battery;
  std::cout << "[figure] S3: vin in [" << m.vin_min << ", " << m.vin_max << "] V, battery " << m.v_bat_end << " V, "
            << m.i_bat_end << " A at the end, SOC " << m.soc_start << " -> " << m.soc_end << "\n";
  EXPECT_TRUE(m.vin_in_range);
  EXPECT_GE(m.vin_min, d.config.circuit.vin_V.min);
  EXPECT_LE(m.vin_max, d.config.circuit.vin_V.max);
  EXPECT_NEAR(m.i_bat_max, 10.0, 1e-9);  // CC level reached
  EXPECT_GT(m.soc_end, m.soc_start);
  // Charge balance: 0.1 s ramp to 10 A (0.5 A·s), 0.1 s at 10 A, 0.1 s CV near 10 A ≈ 2.5 A·s.
  EXPECT_NEAR((m.soc_end - m.soc_start) * 50.0 * 3600.0, 2.5, 0.05);
  for (const bd::SegmentMetrics& s : r.segments) {
    std::cout << "[figure] S3 [" << s.t_start << ", " << s.t_end << "): vo error " << s.vo_error << " V, p̂ errors "
              << s.p1_hat_error << " V, " << s.p2_hat_error << " A\n";
    EXPECT_LE(std::fabs(s.vo_error), 5e-3 * d.config.circuit.vo_ref_V);
  }
  std::string header;
  std::istringstream in(csv.str());
  std::getline(in, header);
  EXPECT_EQ(header, "t,iL,vo,vin,iload,sigma,p1_hat,p2_hat,s,h,irradiance,v_pv,i_pv,i_bat,v_bat,soc");
  long rows = 0;
  for (std::string line; std::getline(in, line);) ++rows;
  EXPECT_EQ(rows, (r.steps + o.decimation - 1) / o.decimation);
}

// S3 with a user's irradiance CSV: header, comments, CRLF and a time scale are read as documented;
// the run sees the file's values (linear between points, at each step's midpoint) and sizes the
// array for the file's lowest irradiance.
TEST(SimScenario, S3FollowsAnIrradianceCsv) {
  const std::string path = ::testing::TempDir() + "irradiance_ok.csv";
  {
    std::ofstream f(path, std::ios::binary);
    f << "# roof sensor, 1 s resolution\r\ntime_s,G_W_m2\r\n\r\n0,820\r\n100,830\r\n150,400\r\n"
         "200,420\r\n260,900\r\n400,950\r\n";
  }
  const bd::IrradianceProfile p = bd::load_irradiance_csv(path, 1e-3);
  ASSERT_EQ(p.t_s.size(), 6u);
  EXPECT_DOUBLE_EQ(p.t_s[2], 0.15);
  EXPECT_EQ(p.G_W_m2[2], 400.0);
  EXPECT_DOUBLE_EQ(p.value(0.125), 615.0);  // halfway between 830 and 400
  const bd::Design& d = paper();
  const bd::Scenario s3 = bd::scenario_s3(d.config.circuit, p);
  const bd::Scenario synthetic = bd::scenario_s3(d.config.circuit);
  // 400 W/m² at the bottom instead of the synthetic 650: more strings in parallel.
  EXPECT_GT(s3.pv.array.n_parallel(), synthetic.pv.array.n_parallel());
  bd::SimOptions o;
  o.decimation = 20000;
  o.noise = false;
  std::ostringstream csv;
  const bd::SimResult r = bd::simulate_to_csv(d, s3, csv, o);
  ASSERT_EQ(r.status, bd::SimStatus::Completed) << r.message;
  const double Ts = d.config.simulation.Ts_s;
  std::istringstream in(csv.str());
  std::string line;
  std::getline(in, line);
  long rows = 0;
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::istringstream ls(line);
    for (std::string cell; std::getline(ls, cell, ',');) v.push_back(std::stod(cell));
    ASSERT_EQ(v.size(), 16u);
    EXPECT_NEAR(v[10], p.value(v[0] + 0.5 * Ts), 1e-9) << "t = " << v[0];
    ++rows;
  }
  EXPECT_EQ(rows, (r.steps + o.decimation - 1) / o.decimation);
  ASSERT_TRUE(r.pv_battery.has_value());
  EXPECT_NEAR(r.pv_battery->irradiance_min, 400.0, 1e-3);
  EXPECT_NEAR(r.pv_battery->irradiance_max, 950.0, 1e-3);
  EXPECT_TRUE(r.pv_battery->vin_in_range);
  for (const bd::SegmentMetrics& m : r.segments) EXPECT_LE(std::fabs(m.vo_error), 5e-3 * d.config.circuit.vo_ref_V);
}

// S3 on the EV-charger config (vin 350–450 V): the strings of 13 modules have their MPP below
// vin.min at 650 W/m², so the sizing adds strings until the operating point at the lowest
// irradiance and full demand sits above vin.min; a 10–14 V circuit cannot be fed by any string of
// these modules and is refused with the rule.
TEST(SimScenario, S3SizesTheArrayForOtherVinRangesOrSaysWhyNot) {
  const bd::DesignResult ev =
      bd::synthesize(bd::load_config(std::string(BOOSTDESIGN_SOURCE_DIR) + "/configs/ev_400to800.json"));
  ASSERT_EQ(ev.status, bd::DesignStatus::Done) << ev.message;
  const bd::Circuit& c = ev.design.config.circuit;
  const bd::Scenario s3 = bd::scenario_s3(c);
  EXPECT_EQ(s3.pv.array.n_series(), 13);
  EXPECT_LT(s3.pv.array.max_power_point(650.0).v_V, c.vin_V.min);  // MPP alone would not do
  bd::SimOptions o;
  o.noise = false;
  o.decimation = 100000;
  const bd::SimResult r = bd::simulate(ev.design, s3, o);
  ASSERT_EQ(r.status, bd::SimStatus::Completed) << r.message;
  ASSERT_TRUE(r.pv_battery.has_value());
  std::cout << "[figure] S3 ev_400to800: " << s3.pv.array.n_series() << " x " << s3.pv.array.n_parallel()
            << ", vin in [" << r.pv_battery->vin_min << ", " << r.pv_battery->vin_max << "] V\n";
  EXPECT_TRUE(r.pv_battery->vin_in_range);
  for (const bd::SegmentMetrics& m : r.segments) EXPECT_LE(std::fabs(m.vo_error), 5e-3 * c.vo_ref_V) << m.t_start;
  const bd::Circuit lv =
      bd::load_config(std::string(BOOSTDESIGN_SOURCE_DIR) + "/configs/lv_12to24.json").circuit;
  try {
    bd::scenario_s3(lv);
    FAIL() << "S3 accepted a 10-14 V input";
  } catch (const bd::ConfigError& e) {
    EXPECT_EQ(e.path(), "circuit.vin");
    EXPECT_NE(std::string(e.what()).find("open-circuit voltage"), std::string::npos) << e.what();
  }
}

struct BadIrradiance {
  const char* text;
  const char* rule;  // a part of the message
};
class IrradianceCsvRejected : public ::testing::TestWithParam<BadIrradiance> {};

TEST_P(IrradianceCsvRejected, NamesTheLineAndTheRule) {
  // One file per case and process: ctest runs the cases as parallel processes.
  std::string name = ::testing::UnitTest::GetInstance()->current_test_info()->name();  // "…/caseN"
  for (char& ch : name)
    if (ch == '/') ch = '_';
  const std::string path = ::testing::TempDir() + "irradiance_bad_" + std::to_string(getpid()) + "_" + name + ".csv";
  {
    std::ofstream f(path, std::ios::binary);
    f << GetParam().text;
  }
  try {
    bd::scenario_s3(paper().config.circuit, bd::load_irradiance_csv(path));
    FAIL() << "accepted: " << GetParam().text;
  } catch (const bd::ConfigError& e) {
    EXPECT_EQ(e.path(), "irradiance");
    EXPECT_NE(std::string(e.what()).find(GetParam().rule), std::string::npos) << e.what();
  }
}
INSTANTIATE_TEST_SUITE_P(
    Files, IrradianceCsvRejected,
    ::testing::Values(BadIrradiance{"t,G\n0,900\n0.1,abc\n", "line 3: '0.1,abc'"},
                      BadIrradiance{"0,900\n0.2,800\n0.1,700\n", "strictly increasing"},
                      BadIrradiance{"0,900\n0.2,1600\n", "[0, 1500] W/m²"},
                      BadIrradiance{"0,900\n0.2,-5\n", "[0, 1500] W/m²"},
                      BadIrradiance{"-1,900\n", ">= 0 s"},
                      BadIrradiance{"t,G\n0,900,7\n", "two numbers"},
                      BadIrradiance{"t,G\n# nothing\n", "holds no data line"},
                      BadIrradiance{"0,900\n0.2,20\n", "at least 50 W/m²"}),
    // Named by index: the default name prints the pointers' bytes, which change with every build
    // (a name ctest discovered would then be missing at run time).
    [](const ::testing::TestParamInfo<BadIrradiance>& case_info) { return "case" + std::to_string(case_info.index); });

TEST(SimScenario, IrradianceCsvMissingFileOrBadScaleIsAConfigError) {
  EXPECT_THROW(bd::load_irradiance_csv(::testing::TempDir() + "no_such_irradiance.csv"), bd::ConfigError);
  EXPECT_THROW(bd::load_irradiance_csv(::testing::TempDir() + "irradiance_ok.csv", 0.0), bd::ConfigError);
}

TEST(SimScenario, MetricsJsonUsesTheDocumentedNames) {
  bd::SimOptions o;
  o.t_end_s = 0.02;
  const bd::SimResult r = bd::simulate(paper(), bd::scenario_s2(paper().config.circuit), o);
  const json j = bd::metrics_json(r);
  ASSERT_EQ(j.at("segments").size(), 1u);
  for (const char* key : {"t_start", "t_end", "vo_mean", "vo_error", "vo_ripple_pp", "iL_mean", "fs_avg",
                          "settling_time", "p1_hat_error", "p2_hat_error", "switch_count"})
    EXPECT_TRUE(j["segments"][0].contains(key)) << key;
  EXPECT_EQ(j.at("status"), "completed");
  EXPECT_EQ(j.at("steps"), 400000);
  // Every key the JSON holds is documented in README.md (as `key`).
  std::ifstream readme_file(std::string(BOOSTDESIGN_SOURCE_DIR) + "/README.md");
  const std::string readme((std::istreambuf_iterator<char>(readme_file)), std::istreambuf_iterator<char>());
  for (auto it = j.begin(); it != j.end(); ++it)
    EXPECT_NE(readme.find("`" + it.key() + "`"), std::string::npos) << it.key();
  for (auto it = j["segments"][0].begin(); it != j["segments"][0].end(); ++it)
    EXPECT_NE(readme.find("`" + it.key() + "`"), std::string::npos) << it.key();
  const bd::SimResult r3 = bd::simulate(paper(), bd::scenario_s3(paper().config.circuit), o);
  const json j3 = bd::metrics_json(r3);
  for (auto it = j3.at("pv_battery").begin(); it != j3.at("pv_battery").end(); ++it)
    EXPECT_NE(readme.find("`" + it.key() + "`"), std::string::npos) << it.key();
}

// The streamed metrics against the same quantities computed from every step of the CSV
// (decimation 1): window means, ripple, p̂ errors and the switch counts, for a run with two
// segments whose window starts inside a settling block (noise on, so nothing lines up).
TEST(SimScenario, StreamedMetricsEqualTheirFullResolutionValues) {
  bd::Scenario sc;
  sc.name = "two_steps";
  sc.t_end_s = 0.006;
  sc.vin.points = {{0.0, 350.0, false}, {0.0037, 330.0, false}};
  sc.iload.points = {{0.0, 5.0, false}};
  sc.events_s = {0.0037};
  bd::SimOptions o;
  o.decimation = 1;
  o.steady_fraction = 0.37;
  std::ostringstream csv;
  const bd::SimResult r = bd::simulate_to_csv(paper(), sc, csv, o);
  ASSERT_EQ(r.status, bd::SimStatus::Completed) << r.message;
  ASSERT_EQ(r.segments.size(), 2u);
  struct Row { double vo, iL, vin, iload, p1h, p2h; int sigma; };
  std::vector<Row> rows;
  std::istringstream in(csv.str());
  std::string line;
  std::getline(in, line);
  while (std::getline(in, line)) {
    std::vector<double> v;
    std::istringstream ls(line);
    for (std::string cell; std::getline(ls, cell, ',');) v.push_back(std::stod(cell));
    rows.push_back({v[2], v[1], v[3], v[4], v[6], v[7], static_cast<int>(v[5])});
  }
  ASSERT_EQ(static_cast<long>(rows.size()), r.steps);
  const double Ts = paper().config.simulation.Ts_s;
  const long bounds[3] = {0, std::lround(0.0037 / Ts), r.steps};
  for (int seg = 0; seg < 2; ++seg) {
    const long k0 = bounds[seg], k1 = bounds[seg + 1];
    const long w0 = k1 - std::max(1L, std::lround(o.steady_fraction * static_cast<double>(k1 - k0)));
    double vo = 0, iL = 0, e1 = 0, e2 = 0, lo = HUGE_VAL, hi = -HUGE_VAL;
    long sw_window = 0, sw_segment = 0;
    for (long k = k0; k < k1; ++k) {
      const Row& q = rows[static_cast<size_t>(k)];
      const int prev = k > 0 ? rows[static_cast<size_t>(k - 1)].sigma : 0;
      sw_segment += q.sigma != prev;
      if (k < w0) continue;
      vo += q.vo;
      iL += q.iL;
      e1 += q.p1h - q.vin;
      e2 += q.p2h - q.iload;
      lo = std::min(lo, q.vo);
      hi = std::max(hi, q.vo);
      sw_window += q.sigma != prev;
    }
    const double n = static_cast<double>(k1 - w0);
    const bd::SegmentMetrics& m = r.segments[static_cast<size_t>(seg)];
    EXPECT_NEAR(m.vo_mean, vo / n, 1e-12 * 450.0) << seg;
    EXPECT_NEAR(m.iL_mean, iL / n, 1e-11 * 60.0) << seg;
    EXPECT_NEAR(m.p1_hat_error, e1 / n, 1e-9) << seg;
    EXPECT_NEAR(m.p2_hat_error, e2 / n, 1e-10) << seg;
    EXPECT_EQ(m.vo_ripple_pp, hi - lo) << seg;
    EXPECT_EQ(m.switch_count, sw_segment) << seg;
    EXPECT_DOUBLE_EQ(m.fs_avg, static_cast<double>(sw_window) / (2.0 * n * Ts)) << seg;
  }
}

TEST(SimScenario, SameSeedGivesIdenticalBytesOtherSeedDiffers) {
  const bd::Scenario s2 = bd::scenario_s2(paper().config.circuit);
  auto run = [&](unsigned seed) {
    bd::SimOptions o;
    o.t_end_s = 0.01;
    o.seed = seed;
    o.decimation = 50;
    std::ostringstream csv;
    const bd::SimResult r = bd::simulate_to_csv(paper(), s2, csv, o);
    return csv.str() + bd::metrics_json(r).dump();
  };
  const std::string a = run(3), b = run(3), c = run(4);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  EXPECT_GT(a.size(), 100000u);
}

// h = 0: the ideal law slides at unbounded frequency; the guard stops the run.
TEST(SimScenario, ChatteringDesignStopsWithTheGuardStatus) {
  bd::Design d = paper();
  d.realization.h_nominal = 0.0;  // the controller reads its realization
  d.realization.h_scheduled = false;
  for (bool ev : {false, true}) {
    bd::SimOptions o;
    o.event_located = ev;
    const bd::SimResult r = bd::simulate(d, bd::scenario_s2(d.config.circuit), o);
    std::cout << "[figure] h = 0, event_located " << ev << ": " << bd::to_string(r.status) << " at t = " << r.t_stop_s
              << " s: " << r.message << "\n";
    EXPECT_EQ(r.status, bd::SimStatus::ChatteringGuard);
    EXPECT_LT(r.t_stop_s, 0.02);
    EXPECT_EQ(bd::metrics_json(r).at("status"), "chattering_guard");
  }
}

// The software-in-the-loop contract (sim_loop.hpp): a controller with only the required members
// runs the same loop; with the reference controller inside it gives the same bytes as
// simulate(), and settings that need the optional members are refused, not run wrongly.
namespace {
class MinimalController {
 public:
  explicit MinimalController(const bd::Design& d) : inner_(d, bd::SwitchingController::configured_form(d)) {}
  void init(double vin0, double iload0) { inner_.init(vin0, iload0); }
  int step(double iL, double vo) { return inner_.step(iL, vo); }
  bd::Vector2 estimate() const { return inner_.estimate(); }
  double surface() const { return inner_.surface(); }
  double width() const { return inner_.width(); }

 private:
  bd::SwitchingController inner_;
};

// A controller that is not the reference one: the switch stays open (σ = 0).
class OpenSwitch {
 public:
  void init(double vin0, double iload0) { p_ = {vin0, iload0}; }
  int step(double, double) { return 0; }
  bd::Vector2 estimate() const { return p_; }
  double surface() const { return 0.0; }
  double width() const { return 0.0; }

 private:
  bd::Vector2 p_ = bd::Vector2::Zero();
};
}  // namespace

TEST(SimScenario, SoftwareInTheLoopContractRunsAnyControllerType) {
  const bd::Scenario s2 = bd::scenario_s2(paper().config.circuit);
  bd::SimOptions o;
  o.t_end_s = 0.01;
  o.decimation = 100;
  std::ostringstream a, b;
  const bd::SimResult ra = bd::simulate_to_csv(paper(), s2, a, o);
  MinimalController mc(paper());
  bd::CsvWriter w(b, false);
  const bd::SimResult rb = bd::simulate_with(mc, paper(), s2, o, [&](const bd::Sample& smp) { w(smp); });
  // Detecting the optional members does not change the loop's path (same controller inside).
  EXPECT_EQ(a.str(), b.str());
  EXPECT_EQ(bd::metrics_json(ra).dump(), bd::metrics_json(rb).dump());
  // Independent of the reference controller: with the switch held open the loop must reach the
  // closed-form equilibrium of mode 0, A0 x + G p = 0: vo = vin = 350 V, iL = vin / Ro = 35 A
  // (the LC transient decays with 2 Ro C = 1 ms, so it is gone by the window at 8–10 ms).
  OpenSwitch open;
  bd::SimOptions quiet = o;
  quiet.noise = false;
  const bd::SimResult ro = bd::simulate_with(open, paper(), s2, quiet, {});
  ASSERT_EQ(ro.status, bd::SimStatus::Completed) << ro.message;
  ASSERT_EQ(ro.segments.size(), 1u);
  EXPECT_EQ(ro.switch_count, 0);
  EXPECT_NEAR(ro.segments[0].vo_mean, 350.0, 1e-3 * 350.0);
  EXPECT_NEAR(ro.segments[0].iL_mean, 35.0, 1e-3 * 35.0);
  o.event_located = true;
  MinimalController mc2(paper());
  EXPECT_EQ(bd::simulate_with(mc2, paper(), s2, o, {}).status, bd::SimStatus::Unsupported);
  bd::Design split = paper();
  split.config.simulation.noise.seen_by = bd::NoiseSeenBy::Estimator;
  o.event_located = false;
  MinimalController mc3(split);
  EXPECT_EQ(bd::simulate_with(mc3, split, s2, o, {}).status, bd::SimStatus::Unsupported);
}
