// The ngspice export (issue 10 §5, docs/spice.md): the netlist runs in ngspice, and its steady
// state agrees with the built-in simulator on the same model and operating point.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"
#include "boostdesign/simulate.hpp"
#include "boostdesign/spice.hpp"
#include "cli_runner.hpp"
#include "controller.hpp"
#include "environment.hpp"
#include "sim_loop.hpp"
#include "tolerances.hpp"

using namespace boostdesign;
using namespace boostdesign::testing;
namespace fs = std::filesystem;

namespace {

Config shipped(const std::string& file) { return load_config(source_dir() + "/configs/" + file); }

Design synthesized(const Config& cfg) {
  const DesignResult r = synthesize(cfg);
  EXPECT_EQ(r.status, DesignStatus::Done) << r.message;
  return r.design;
}

// The paper's design calibrated for the loop both simulators run: continuous comparator, no noise
// (the calibration's periodic orbit, docs/calibration.md §2).
const Design& ideal_paper() {
  static const Design d = [] {
    Config cfg = shipped("paper.json");
    cfg.simulation.event_located = true;
    cfg.simulation.noise.power = 0.0;
    return synthesized(cfg);
  }();
  return d;
}

struct SpiceRun {
  int exit_code = -1;
  std::string log;
  std::map<std::string, double> results;  // name = value lines of <name>_results.txt
};

// Writes the netlist into dir and runs ngspice there.
SpiceRun run_ngspice(const Design& d, const SpiceExport& e, const std::string& dir) {
  std::ofstream(dir + "/" + spice_netlist_name(d)) << e.netlist;
  const std::string cmd = "cd '" + dir + "' && ngspice -b '" + spice_netlist_name(d) + "' >ngspice.log 2>&1";
  const int status = std::system(cmd.c_str());
  SpiceRun r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.log = slurp(dir + "/ngspice.log");
  std::istringstream in(slurp(dir + "/" + spice_results_name(d)));
  std::string line;
  while (std::getline(in, line)) {
    const size_t eq = line.find(" = ");
    if (eq == std::string::npos) continue;
    std::string key = line.substr(0, eq);
    key.erase(key.find_last_not_of(' ') + 1);
    r.results[key] = std::strtod(line.c_str() + eq + 3, nullptr);
  }
  return r;
}

// The built-in simulator on the same loop: p known (form None at p), continuous comparator,
// event-located, noise-free, the same initial state and the same steady-state window.
SimResult builtin_run(const Design& d, const SpiceExport& e, bool from_equilibrium) {
  Scenario sc;
  sc.name = "spice_point";
  sc.t_end_s = e.t_end_s;
  sc.estimator = false;
  sc.vin.points = {{0.0, e.vin_V, false}};
  sc.iload.points = {{0.0, e.iload_A, false}};
  sc.has_initial_state = true;
  sc.iL0_A = from_equilibrium ? e.x_star(0) : 0.0;
  sc.vo0_V = from_equilibrium ? e.x_star(1) : e.vin_V;
  SwitchingController ctrl(d, EstimatorForm::None);
  ctrl.set_known_parameters(e.vin_V, e.iload_A);
  ctrl.use_continuous_comparator();
  SimOptions o;
  o.noise = false;
  o.event_located = true;
  o.steady_fraction = (e.t_end_s - e.t_window_start_s) / e.t_end_s;
  return simulate_with(ctrl, d, sc, o, {});
}

// ngspice against the built-in simulator on the same window: mean vo, fs and vo ripple within the
// issue's tolerances (tests/tolerances.hpp), the figures printed for the record.
void expect_agreement(const SpiceRun& s, const SimResult& b, const std::string& label) {
  ASSERT_EQ(b.status, SimStatus::Completed) << b.message;
  ASSERT_EQ(b.segments.size(), 1u);
  const SegmentMetrics& m = b.segments[0];
  const double dvo = s.results.at("vo_mean") / m.vo_mean - 1.0;
  const double dfs = s.results.at("fs") / m.fs_avg - 1.0;
  const double dpp = s.results.at("vo_pp") / m.vo_ripple_pp - 1.0;
  std::printf("[ spice    ] %s: vo_mean %.6f / %.6f V (%+.2e), fs %.1f / %.1f Hz (%+.2e), vo_pp %.5f / %.5f V (%+.2e)\n",
              label.c_str(), s.results.at("vo_mean"), m.vo_mean, dvo, s.results.at("fs"), m.fs_avg, dfs,
              s.results.at("vo_pp"), m.vo_ripple_pp, dpp);
  EXPECT_LT(std::fabs(dvo), tol::kSpiceVoMeanRel);
  EXPECT_LT(std::fabs(dfs), tol::kSpiceFsRel);
  EXPECT_LT(std::fabs(dpp), tol::kSpiceRippleRel);
}

// Waveform rows (time, iL, vo, sig) of wrdata, header skipped.
std::vector<std::array<double, 4>> waveform(const Design& d, const std::string& dir) {
  std::vector<std::array<double, 4>> rows;
  std::ifstream in(dir + "/" + spice_waveform_name(d));
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::array<double, 4> r{};
    std::istringstream ss(line);
    if (ss >> r[0] >> r[1] >> r[2] >> r[3]) rows.push_back(r);
  }
  return rows;
}

}  // namespace

TEST(Spice, NetlistStatesTheOperatingPointAndTheLaw) {
  const Design& d = ideal_paper();
  const SpiceExport e = export_spice(d, {});
  EXPECT_DOUBLE_EQ(e.vin_V, 350.0);
  EXPECT_DOUBLE_EQ(e.iload_A, 0.0);
  // h and the correction as the controller takes them at p̂ = p (the schedule, bilinear).
  EXPECT_NEAR(e.h, d.realization.schedule.lookup(350.0, 0.0), 1e-12 * e.h);
  EXPECT_NEAR(e.vo_offset_V, d.realization.schedule.offset(350.0, 0.0), 1e-12);
  EXPECT_NEAR(e.x_star(0), d.x_star(0) * std::pow((450.0 + e.vo_offset_V) / 450.0, 2), 1e-9);
  for (const char* text : {"Vin in 0 DC 350", "S1 sw 0 gm 0 SWPOWER", "S2 sw out gr 0 SWPOWER", "SWLATCH",
                           "estimator is left out", "Ro out 0 10", "\ntran ", "RON=1e-06"})
    EXPECT_NE(e.netlist.find(text), std::string::npos) << text;
  EXPECT_EQ(e.netlist.find("D1 "), std::string::npos);  // no diode in the ideal converter
  EXPECT_EQ(e.netlist.find("RL "), std::string::npos);
  EXPECT_THROW(export_spice(d, {450.0, std::nullopt}), ConfigError);
  EXPECT_THROW(export_spice(d, {std::nullopt, -1.0}), ConfigError);
}

// Three operating points of the ideal paper design, from x*, and the nominal one from power-up
// (start-up through the first decision without a band): ngspice against the built-in simulator.
TEST(Spice, IdealPaperAgreesWithTheBuiltInSimulator) {
  BOOSTDESIGN_REQUIRE(Prerequisite::Ngspice);
  const Design& d = ideal_paper();
  const std::string dir = fresh_dir("spice_ideal");
  const struct {
    double vin, iload;
    bool from_equilibrium;
  } points[] = {{350.0, 0.0, true}, {300.0, 20.0, true}, {400.0, 0.0, true}, {350.0, 0.0, false}};
  for (const auto& p : points) {
    SCOPED_TRACE("vin = " + std::to_string(p.vin) + " V, iLoad = " + std::to_string(p.iload) + " A" +
                 (p.from_equilibrium ? ", from x*" : ", from power-up"));
    SpiceExportOptions o;
    o.vin_V = p.vin;
    o.iload_A = p.iload;
    o.start_at_equilibrium = p.from_equilibrium;
    const SpiceExport e = export_spice(d, o);
    const SpiceRun s = run_ngspice(d, e, dir);
    ASSERT_EQ(s.exit_code, 0) << s.log;
    ASSERT_TRUE(s.results.count("vo_mean") && s.results.count("fs") && s.results.count("vo_pp")) << s.log;
    char label[96];
    std::snprintf(label, sizeof label, "vin %g V, iLoad %g A, %s", p.vin, p.iload,
                  p.from_equilibrium ? "from x*" : "from power-up");
    expect_agreement(s, builtin_run(d, e, p.from_equilibrium), label);
  }
}

// The paper's converter as built with DCR and on-resistance (synchronous, no ESR: the netlist's
// comparator reads v(out) = vC), designed with them (lossy σ*, x*, LMI, calibration): three
// operating points from x*, ngspice against the built-in simulator on the same lossy plant.
TEST(Spice, LossyPaperAgreesWithTheBuiltInSimulator) {
  BOOSTDESIGN_REQUIRE(Prerequisite::Ngspice);
  Config cfg = shipped("paper.json");
  cfg.simulation.event_located = true;
  cfg.simulation.noise.power = 0.0;
  cfg.circuit.parasitics.r_L_ohm = 0.1;
  cfg.circuit.parasitics.r_on_ohm = 0.05;
  const Design d = synthesized(cfg);
  const std::string dir = fresh_dir("spice_lossy");
  const struct {
    double vin, iload;
  } points[] = {{350.0, 0.0}, {300.0, 20.0}, {400.0, 0.0}};
  for (const auto& p : points) {
    SCOPED_TRACE("vin = " + std::to_string(p.vin) + " V, iLoad = " + std::to_string(p.iload) + " A");
    SpiceExportOptions o;
    o.vin_V = p.vin;
    o.iload_A = p.iload;
    o.start_at_equilibrium = true;
    const SpiceExport e = export_spice(d, o);
    EXPECT_NE(e.netlist.find("RL nl nil 0.1"), std::string::npos);
    const SpiceRun s = run_ngspice(d, e, dir);
    ASSERT_EQ(s.exit_code, 0) << s.log;
    ASSERT_TRUE(s.results.count("vo_mean") && s.results.count("fs") && s.results.count("vo_pp")) << s.log;
    const SimResult b = builtin_run(d, e, true);
    char label[96];
    std::snprintf(label, sizeof label, "lossy (r_L 0.1, r_on 0.05 Ohm) vin %g V, iLoad %g A", p.vin, p.iload);
    expect_agreement(s, b, label);
    // The lossy design regulates: mean vo at vo* in both.
    ASSERT_FALSE(b.segments.empty());
    EXPECT_NEAR(b.segments[0].vo_mean, 450.0, 1e-3 * 450.0);
  }
}

// A light-load converter with every parasitic and a diode rectifier: the netlist holds the device
// models, ngspice runs it, and the diode clamps iL at 0 for part of each period (DCM).
TEST(Spice, DiodeAndParasiticsRunAndEnterDcmAtLightLoad) {
  Config cfg = shipped("usb_3v3to5.json");
  cfg.circuit.Ro_ohm = {50.0, 50.0, 50.0};  // 0.1 A: the inductor ripple exceeds twice the mean current
  cfg.controller.alpha_per_s = 50.0;        // below 1/(2 Ro C) = 213 1/s of the lighter load
  cfg.simulation.noise.power = 0.0;
  cfg.simulation.event_located = true;
  const Design d = synthesized(cfg);
  Design plant = d;
  Parasitics& par = plant.config.circuit.parasitics;
  par.r_L_ohm = 0.03;
  par.r_C_ohm = 0.01;
  par.r_on_ohm = 0.02;
  par.rectifier = Rectifier::Diode;
  par.v_f_V = 0.3;
  par.r_d_ohm = 0.02;
  // From x*: the light load's sliding pole is slow (tens of ms from power-up), and at power-up the
  // mode-0 rest point lies inside the band, where the controller's stall rule (not in the netlist)
  // would be needed.
  SpiceExportOptions o;
  o.iload_A = 0.0;
  o.start_at_equilibrium = true;
  o.t_end_s = 600.0 / d.fs_target_Hz;
  o.window_s = 200.0 / d.fs_target_Hz;
  const SpiceExport e = export_spice(plant, o);
  for (const char* text : {"D1 sw out DRECT", ".model DRECT D(", "RS=0.02", "RL nl nil 0.03", "RC out nc 0.01",
                           "RON=0.02", "C1 nc 0"})
    EXPECT_NE(e.netlist.find(text), std::string::npos) << text;
  EXPECT_EQ(e.netlist.find("S2 "), std::string::npos);  // no synchronous switch
  EXPECT_NE(e.netlist.find("Bt0 0 t0"), std::string::npos);  // the stall rule, which DCM needs

  BOOSTDESIGN_REQUIRE(Prerequisite::Ngspice);
  const std::string dir = fresh_dir("spice_diode");
  const SpiceRun s = run_ngspice(plant, e, dir);
  ASSERT_EQ(s.exit_code, 0) << s.log;
  ASSERT_TRUE(s.results.count("il_min") && s.results.count("il_max") && s.results.count("fs")) << s.log;
  const double il_max = s.results.at("il_max");
  EXPECT_GT(il_max, 0.0);
  // The diode blocks: iL never goes (measurably) negative.
  EXPECT_GT(s.results.at("il_min"), -1e-3 * il_max);
  // iL reaches 0 and stays there: the share of the window with iL below 1e-3 of its peak.
  const auto rows = waveform(plant, dir);
  ASSERT_FALSE(rows.empty());
  double t_zero = 0.0, t_total = 0.0;
  for (size_t k = 1; k < rows.size(); ++k) {
    if (rows[k][0] < e.t_window_start_s) continue;
    const double dt = rows[k][0] - rows[k - 1][0];
    t_total += dt;
    if (std::fabs(rows[k][1]) < 1e-3 * il_max && std::fabs(rows[k - 1][1]) < 1e-3 * il_max) t_zero += dt;
  }
  std::printf("[ spice    ] diode, light load: fs %.1f Hz, vo_mean %.5f V, iL in [%.3g, %.4g] A, iL = 0 for %.1f %% "
              "of the window\n",
              s.results.at("fs"), s.results.at("vo_mean"), s.results.at("il_min"), il_max, 100.0 * t_zero / t_total);
  EXPECT_GT(t_zero / t_total, 0.05);
  EXPECT_GT(s.results.at("fs"), 0.0);
}

// A synchronous rectifier with a dead time: the export refuses it (ngspice 39 did not converge with
// body diodes beside the switches, docs/spice.md), naming the key and the value; with t_dead = 0
// the same converter exports.
TEST(Spice, DeadTimeIsRefused) {
  Design d = ideal_paper();
  Parasitics& par = d.config.circuit.parasitics;
  par.r_on_ohm = 0.005;
  par.r_L_ohm = 0.02;
  par.t_dead_s = 50e-9;
  SpiceExportOptions o;
  o.start_at_equilibrium = true;
  try {
    export_spice(d, o);
    ADD_FAILURE() << "a dead time was exported";
  } catch (const ConfigError& err) {
    const std::string what = err.what();
    EXPECT_NE(what.find("circuit.parasitics.t_dead = 5e-08 s"), std::string::npos) << what;
    EXPECT_NE(what.find("does not model the dead time"), std::string::npos) << what;
  }
  par.t_dead_s = 0.0;
  const SpiceExport e = export_spice(d, o);
  for (const char* text : {"S2 sw out gr 0 SWPOWER", "RON=0.005", "RL nl nil 0.02"})
    EXPECT_NE(e.netlist.find(text), std::string::npos) << text;
}

// The diode plant in DCM (issue 10 §5): configs/asbuilt_light_12to24.json (Ro = 100 Ω) without its
// ESR (the netlist's comparator reads v(out), which is vC only without ESR), designed as built for
// the continuous comparator without noise. At the three points the loop conducts discontinuously
// (checked on the built-in run: iL_peak > 2 iL_mean); ngspice against the built-in simulator on the
// same plant, from x*.
TEST(Spice, DiodePlantInDcmAgreesWithTheBuiltInSimulator) {
  BOOSTDESIGN_REQUIRE(Prerequisite::Ngspice);
  Config cfg = shipped("asbuilt_light_12to24.json");
  cfg.simulation.event_located = true;
  cfg.simulation.noise.power = 0.0;
  cfg.circuit.parasitics.r_C_ohm = 0.0;
  const Design d = synthesized(cfg);
  const std::string dir = fresh_dir("spice_diode_dcm");
  const struct {
    double vin, iload;
  } points[] = {{12.0, 0.0}, {11.0, 0.0}, {14.0, 0.0}};
  for (const auto& p : points) {
    SCOPED_TRACE("vin = " + std::to_string(p.vin) + " V, iLoad = " + std::to_string(p.iload) + " A");
    SpiceExportOptions o;
    o.vin_V = p.vin;
    o.iload_A = p.iload;
    o.start_at_equilibrium = true;
    const SpiceExport e = export_spice(d, o);
    const SpiceRun s = run_ngspice(d, e, dir);
    ASSERT_EQ(s.exit_code, 0) << s.log;
    ASSERT_TRUE(s.results.count("vo_mean") && s.results.count("fs") && s.results.count("vo_pp")) << s.log;
    const SimResult b = builtin_run(d, e, true);
    ASSERT_FALSE(b.segments.empty());
    EXPECT_GT(b.segments[0].iL_peak, 2.0 * b.segments[0].iL_mean);  // discontinuous
    char label[96];
    std::snprintf(label, sizeof label, "diode in DCM, vin %g V, iLoad %g A", p.vin, p.iload);
    expect_agreement(s, b, label);
  }
}

TEST(Spice, CliWritesNetlistAndReadmeAtomicallyAndRefusesBadPoints) {
  const std::string dir = fresh_dir("spice_cli");
  const std::string cfg = "'" + source_dir() + "/configs/paper.json'";
  const CliRun r = run_cli("export spice " + cfg + " -o out --vin 320 --iload 5", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(dir + "/out/paper.cir"));
  EXPECT_TRUE(fs::exists(dir + "/out/README.md"));
  EXPECT_NE(slurp(dir + "/out/paper.cir").find("Vin in 0 DC 320"), std::string::npos);
  EXPECT_NE(slurp(dir + "/out/README.md").find("ngspice -b paper.cir"), std::string::npos);
  for (const auto& f : fs::directory_iterator(dir + "/out"))
    EXPECT_EQ(f.path().filename().string().find(".tmp"), std::string::npos) << f.path();
  // Outside the box, not a number, no config, no sub-command: exit 2, nothing written.
  EXPECT_EQ(run_cli("export spice " + cfg + " -o bad --vin 500", dir).exit_code, 2);
  EXPECT_EQ(run_cli("export spice " + cfg + " -o bad --iload abc", dir).exit_code, 2);
  EXPECT_EQ(run_cli("export spice -o bad", dir).exit_code, 2);
  EXPECT_EQ(run_cli("export", dir).exit_code, 2);
  EXPECT_FALSE(fs::exists(dir + "/bad"));
  const CliRun h = run_cli("export spice --help", dir);
  EXPECT_EQ(h.exit_code, 0);
  EXPECT_NE(h.out.find("--vin"), std::string::npos);
}
