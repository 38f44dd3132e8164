// CSV rows at a requested period (issue 12 §1 "the CSV is sampled at a requested period",
// SimOptions::output_period_s, `simulate --output-period`): the exact engine's continuous loop
// writes rows at any instants k·period, checked against the closed form of the first on-phase and
// against the same run at twice the period; the step engines and the exact engine's sampled
// controller write them on their grid, as --decimation does; and the refusals. And the CSV
// writer's rows: format_number's text for every value, whatever repeats from row to row.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"
#include "boostdesign/scenario.hpp"
#include "boostdesign/simulate.hpp"
#include "io.hpp"
#include "csv_rows.hpp"
#include "units.hpp"

namespace bd = boostdesign;

namespace {

bd::Design design_of(const std::string& file, double f_ctrl_per_fs = 0.0) {
  nlohmann::json j = nlohmann::json::parse(bd::read_file(std::string(BOOSTDESIGN_SOURCE_DIR) + "/configs/" + file));
  if (f_ctrl_per_fs > 0.0) {
    const double f_ctrl = f_ctrl_per_fs * bd::parse_config(j).controller.fs_Hz;
    j["firmware"] = {{"f_ctrl", f_ctrl}};
    j["simulation"]["Ts"] = 1.0 / f_ctrl;
  }
  const bd::DesignResult r = bd::synthesize(bd::parse_config(j));
  EXPECT_EQ(r.status, bd::DesignStatus::Done) << r.message;
  return r.design;
}

const bd::Design& paper_exact() {
  static const bd::Design d = design_of("paper_exact.json");
  return d;
}

struct Csv {
  std::string text;
  std::vector<std::vector<double>> rows;  // t, iL, vo, ...
};
Csv csv_of(const bd::Design& d, const bd::Scenario& sc, const bd::SimOptions& o) {
  std::ostringstream out;
  const bd::SimResult r = bd::simulate_to_csv(d, sc, out, o);
  EXPECT_EQ(r.status, bd::SimStatus::Completed) << r.message;
  Csv c;
  c.text = out.str();
  c.rows = bd::testing::parse_csv_rows(c.text).rows;
  return c;
}

bd::SimOptions exact_options(double period_s, double t_end_s) {
  bd::SimOptions o;
  o.engine = bd::SimEngine::Exact;
  o.noise = false;
  o.output_period_s = period_s;
  o.t_end_s = t_end_s;
  return o;
}

std::string refusal(const bd::Design& d, const bd::Scenario& sc, const bd::SimOptions& o) {
  std::ostringstream out;
  try {
    bd::simulate_to_csv(d, sc, out, o);
  } catch (const bd::ConfigError& e) {
    EXPECT_EQ(e.path(), "--output-period") << e.what();
    EXPECT_TRUE(out.str().empty()) << "rows written before the refusal";
    return e.what();
  }
  ADD_FAILURE() << "not refused";
  return {};
}

}  // namespace

// S1 starts from rest at vo = vin with the switch on: until the first switch iL = vin t / L and
// vo = vin e^(-t/(Ro C)) exactly. A period that is no multiple of anything in the run (1.234e-5 s)
// puts every row inside a piece; they must sit at k·period and match the closed form to 1e-12.
TEST(OutputPeriod, ExactEngineRowsAtAnyPeriodMatchTheClosedForm) {
  const bd::Design& d = paper_exact();
  const bd::Circuit& c = d.config.circuit;
  const bd::Scenario s1 = bd::scenario_s1(c);
  const double period = 1.234e-5, t_end = 1e-3;
  const Csv csv = csv_of(d, s1, exact_options(period, t_end));
  ASSERT_EQ(csv.rows.size(), static_cast<size_t>(std::ceil(t_end / period)));  // rows at k·period < t_end
  for (size_t k = 0; k < csv.rows.size(); ++k) EXPECT_EQ(csv.rows[k][0], static_cast<double>(k) * period) << k;
  const double vin = s1.vin.points.front().value;
  int checked = 0;
  for (const std::vector<double>& row : csv.rows) {
    if (row[5] != 1.0) break;  // sigma: the first on-phase only
    const double t = row[0];
    EXPECT_NEAR(row[1], vin * t / c.L_H, 1e-12 * std::max(1.0, vin * t / c.L_H)) << t;
    const double vo = vin * std::exp(-t / (c.Ro_ohm.nominal * c.C_F));
    EXPECT_NEAR(row[2], vo, 1e-12 * vo) << t;
    ++checked;
  }
  EXPECT_GE(checked, 3);  // the on-phase lasts several periods from rest
  EXPECT_LT(checked, static_cast<int>(csv.rows.size()));
}

// The rows do not shape the pieces: at twice the period the run writes every other row of the
// first run, value for value (the same bytes per row).
TEST(OutputPeriod, ExactEngineRowsDoNotChangeTheRun) {
  const bd::Design& d = paper_exact();
  const bd::Scenario s2 = bd::scenario_s2(d.config.circuit);
  const double period = 3.3e-6, t_end = 2e-3;
  const Csv fine = csv_of(d, s2, exact_options(period, t_end));
  const Csv coarse = csv_of(d, s2, exact_options(2.0 * period, t_end));
  ASSERT_EQ(coarse.rows.size(), (fine.rows.size() + 1) / 2);
  for (size_t k = 0; k < coarse.rows.size(); ++k) {
    const std::vector<double>& a = coarse.rows[k];
    const std::vector<double>& b = fine.rows[2 * k];
    ASSERT_EQ(a.size(), b.size());
    EXPECT_EQ(a[0], 2.0 * static_cast<double>(k) * period);
    for (size_t i = 1; i < a.size(); ++i) EXPECT_EQ(a[i], b[i]) << "row " << k << " column " << i;
  }
}

// On a grid the period is that many steps: the same bytes as --decimation, for the fixed-step
// engine (Ts) and the exact engine's sampled controller (the control period).
TEST(OutputPeriod, OnTheGridItIsTheDecimation) {
  const bd::Design& d = paper_exact();
  const bd::Scenario s2 = bd::scenario_s2(d.config.circuit);
  bd::SimOptions by_period, by_decimation;
  by_period.engine = by_decimation.engine = bd::SimEngine::FixedStep;
  by_period.noise = by_decimation.noise = false;
  by_period.t_end_s = by_decimation.t_end_s = 1e-3;
  by_decimation.decimation = 37;
  by_period.output_period_s = 37 * d.config.simulation.Ts_s;
  EXPECT_EQ(csv_of(d, s2, by_period).text, csv_of(d, s2, by_decimation).text);

  const bd::Design sampled = design_of("paper.json", 50.0);
  ASSERT_TRUE(sampled.config.simulation.sampled_controller);
  bd::SimOptions e_period = exact_options(7 * sampled.config.simulation.controller_period_s, 1e-3);
  bd::SimOptions e_decimation = exact_options(0.0, 1e-3);
  e_decimation.decimation = 7;  // Ts = the control period here
  const Csv a = csv_of(sampled, s2, e_period);
  EXPECT_EQ(a.text, csv_of(sampled, s2, e_decimation).text);
  EXPECT_EQ(a.rows.size(), static_cast<size_t>(std::ceil(1e-3 / (7 * sampled.config.simulation.controller_period_s) - 1e-9)));
}

// With the sample half a control period in (Ts = T/10), the exact sampled loop steps half periods
// (exact_sampled_stride): rows at any whole number of its steps, 1.5 periods here, which a loop of
// whole periods refuses.
TEST(OutputPeriod, ExactSampledRowsFollowItsSteps) {
  bd::Design d = design_of("paper.json", 50.0);
  const double T = d.config.simulation.controller_period_s;
  d.config.simulation.Ts_s = T / 10;
  d.config.measurement.given = true;
  d.config.measurement.delay_s = T;
  d.config.measurement.sample_phase = 0.5;
  EXPECT_NEAR(bd::output_grid_s(d, bd::scenario_s1(d.config.circuit), exact_options(1.5 * T, 1e-4)), 0.5 * T, 1e-20);
  const Csv c = csv_of(d, bd::scenario_s1(d.config.circuit), exact_options(1.5 * T, 1e-4));
  ASSERT_EQ(c.rows.size(), static_cast<size_t>(std::ceil(1e-4 / (1.5 * T) - 1e-9)));
  for (size_t k = 0; k < c.rows.size(); ++k) EXPECT_NEAR(c.rows[k][0], 1.5 * T * static_cast<double>(k), 1e-12 * T) << k;
  d.config.measurement.sample_phase = 0.0;
  EXPECT_NE(refusal(d, bd::scenario_s1(d.config.circuit), exact_options(1.5 * T, 1e-4)).find("sampled controller"),
            std::string::npos);
}

TEST(OutputPeriod, RefusalsNameTheOptionAndTheRule) {
  const bd::Design& d = paper_exact();
  const bd::Scenario s1 = bd::scenario_s1(d.config.circuit);
  bd::SimOptions off_grid = exact_options(1.234e-5, 1e-3);
  off_grid.engine = bd::SimEngine::FixedStep;
  EXPECT_NE(refusal(d, s1, off_grid).find("whole multiple"), std::string::npos);

  bd::SimOptions both = exact_options(1e-5, 1e-3);
  both.decimation = 3;
  EXPECT_NE(refusal(d, s1, both).find("not both"), std::string::npos);

  EXPECT_NE(refusal(d, s1, exact_options(2e-3, 1e-3)).find("at most the horizon"), std::string::npos);
  EXPECT_NE(refusal(d, s1, exact_options(1e-13, 1e-3)).find("rows: the bound is"), std::string::npos);
  EXPECT_NE(refusal(d, s1, exact_options(NAN, 1e-3)).find("finite"), std::string::npos);

  const bd::Design sampled = design_of("paper.json", 50.0);
  const std::string msg = refusal(sampled, s1, exact_options(1.5 * sampled.config.simulation.controller_period_s, 1e-3));
  EXPECT_NE(msg.find("sampled controller"), std::string::npos) << msg;
}

// CsvWriter keeps each column's last text and formats a value again only when its bits change:
// every row must still read as format_number of each value, through repeats, a value coming back,
// -0 after 0, NaN and infinities.
TEST(CsvWriter, RowsAreFormatNumberWhateverRepeats) {
  const std::vector<double> values = {0.0, 0.0, -0.0, 1.5, 1.5, 0.1 + 0.2, 0.3, NAN, NAN, HUGE_VAL, -HUGE_VAL,
                                      5e-324, 1.7976931348623157e308, 1.5, -2.25e-17};
  std::ostringstream out;
  std::string expected = "t,iL,vo,vin,iload,sigma,p1_hat,p2_hat,s,h,irradiance,v_pv,i_pv,i_bat,v_bat,soc\n";
  {
    bd::CsvWriter writer(out, true);
    for (size_t k = 0; k < values.size(); ++k) {
      bd::Sample s;
      // Column c holds values[(k + c) % n] or, in the odd columns, values[k]: repeats and changes mix.
      auto v = [&](size_t c) { return values[(c % 2 == 0 ? k + c : k) % values.size()]; };
      s.t_s = v(0), s.iL_A = v(1), s.vo_V = v(2), s.vin_V = v(3), s.iload_A = v(4);
      s.sigma = static_cast<int>(k % 2);
      s.p1_hat_V = v(5), s.p2_hat_A = v(6), s.s = v(7), s.h = v(8);
      s.irradiance_W_m2 = v(9), s.v_pv_V = v(10), s.i_pv_A = v(11), s.i_bat_A = v(12), s.v_bat_V = v(13), s.soc = v(14);
      writer(s);
      std::string line;
      for (size_t c = 0; c < 5; ++c) line += bd::format_number(v(c)) + ",";
      line += s.sigma ? "1" : "0";
      for (size_t c = 5; c < 15; ++c) line += "," + bd::format_number(v(c));
      expected += line + "\n";
    }
  }
  EXPECT_EQ(out.str(), expected);
  EXPECT_NE(expected.find(",-0,"), std::string::npos);  // the cases are really in it
  EXPECT_NE(expected.find("nan"), std::string::npos);
}
