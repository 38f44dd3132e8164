// The CLI as users run it: exit codes, messages, outputs, atomicity, determinism.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <sstream>
#include <string>
#include <vector>
#include <utility>
#include <cmath>
#include <nlohmann/json.hpp>

#include "cli_runner.hpp"
#include "environment.hpp"

using namespace boostdesign::testing;
namespace fs = std::filesystem;

namespace {

// Validation runs the simulator; the CLI tests of synth itself skip it unless they test it.
std::string paper() { return "'" + source_dir() + "/configs/paper.json' --no-validate"; }

// Writes the paper config with one dotted key replaced by a raw JSON value.
std::string paper_with(const std::string& dir, const std::string& dotted, const nlohmann::json& value) {
  nlohmann::json j = nlohmann::json::parse(slurp(source_dir() + "/configs/paper.json"));
  nlohmann::json* node = &j;
  std::string rest = dotted;
  for (size_t dot; (dot = rest.find('.')) != std::string::npos; rest = rest.substr(dot + 1))
    node = &(*node)[rest.substr(0, dot)];
  (*node)[rest] = value;
  const std::string path = dir + "/config.json";
  std::ofstream(path) << j.dump(2);
  return path;
}

std::vector<std::string> listing(const std::string& dir) {
  std::vector<std::string> names;
  if (!fs::exists(dir)) return names;
  for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  return names;
}

}  // namespace

TEST(Cli, VersionAndHelp) {
  const std::string dir = fresh_dir("cli_help");
  const CliRun v = run_cli("--version", dir);
  EXPECT_EQ(v.exit_code, 0);
  EXPECT_NE(v.out.find("boostdesign " BOOSTDESIGN_VERSION), std::string::npos) << v.out;
  const CliRun h = run_cli("--help", dir);
  EXPECT_EQ(h.exit_code, 0);
  EXPECT_NE(h.out.find("synth"), std::string::npos);
  EXPECT_NE(h.out.find("Exit codes"), std::string::npos);
  const CliRun sh = run_cli("synth --help", dir);
  EXPECT_EQ(sh.exit_code, 0);
  EXPECT_NE(sh.out.find("--json"), std::string::npos);
  EXPECT_NE(sh.out.find("--out"), std::string::npos);
}

// The solver module (src/solver_module.hpp) is loaded on the first solve only: the commands that
// solve nothing never map it nor the solver stack. glibc's LD_DEBUG=files names every object the
// loader maps (on stderr, the shell's too); the control run shows the trace does see the module.
TEST(Cli, SolverModuleIsLoadedOnlyToSolve) {
#ifdef BOOSTDESIGN_SOLVERS_LINKED
  GTEST_SKIP() << "this build links the solvers in (BOOSTDESIGN_SOLVER_MODULE off)";
#endif
  const std::string dir = fresh_dir("cli_module");
  ASSERT_EQ(::setenv("LD_DEBUG", "files", 1), 0);
  const CliRun synth = run_cli("synth '" + source_dir() + "/configs/paper.json' --no-validate -o out", dir);
  std::vector<std::pair<std::string, CliRun>> idle;
  for (const char* args : {"--version", "--help", "simulate --help", "sweep --help"})
    idle.emplace_back(args, run_cli(args, dir));
  ::unsetenv("LD_DEBUG");

  EXPECT_EQ(synth.exit_code, 0) << synth.err;
  EXPECT_NE(synth.err.find("libboostdesign_solvers.so [0];  dynamically loaded by"), std::string::npos) << synth.err;
  EXPECT_NE(synth.err.find("file=libipopt"), std::string::npos);
  for (const auto& [args, run] : idle) {
    EXPECT_EQ(run.exit_code, 0) << args;
    EXPECT_NE(run.err.find("file=libc.so.6 [0];  needed by " BOOSTDESIGN_CLI), std::string::npos) << args << run.err;
    EXPECT_EQ(run.err.find("libboostdesign_solvers"), std::string::npos) << args;
    EXPECT_EQ(run.err.find("libipopt"), std::string::npos) << args;
    EXPECT_EQ(run.err.find("libnlopt"), std::string::npos) << args;
  }
}

// A module that cannot be found is a solver failure (exit 4) that says where it was looked for,
// and nothing is written.
TEST(Cli, MissingSolverModuleExitsFourAndSaysWhere) {
#ifdef BOOSTDESIGN_SOLVERS_LINKED
  GTEST_SKIP() << "this build links the solvers in (BOOSTDESIGN_SOLVER_MODULE off)";
#endif
  const std::string dir = fresh_dir("cli_no_module");
  ASSERT_EQ(::setenv("BOOSTDESIGN_SOLVER_MODULE", (dir + "/absent.so").c_str(), 1), 0);
  const CliRun r = run_cli("synth '" + source_dir() + "/configs/paper.json' --no-validate -o out", dir);
  ::unsetenv("BOOSTDESIGN_SOLVER_MODULE");
  EXPECT_EQ(r.exit_code, 4) << r.err;
  EXPECT_NE(r.err.find("solver module not loaded"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(dir + "/absent.so: no such file"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir + "/out"));
}

TEST(Cli, UsageErrorsExitTwo) {
  const std::string dir = fresh_dir("cli_usage");
  EXPECT_EQ(run_cli("", dir).exit_code, 2);
  EXPECT_EQ(run_cli("synth", dir).exit_code, 2);
  EXPECT_EQ(run_cli("frobnicate", dir).exit_code, 2);
  EXPECT_EQ(run_cli("synth " + paper() + " --no-such-flag", dir).exit_code, 2);
}

TEST(Cli, SynthWritesReportAndResolvedConfig) {
  const std::string dir = fresh_dir("cli_synth");
  const CliRun r = run_cli("synth " + paper() + " -o out", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("certificate   valid"), std::string::npos) << r.out;
  const auto report = nlohmann::json::parse(slurp(dir + "/out/report.json"));
  // Stable keys the README documents.
  for (const char* k : {"sigma_star", "equilibrium", "lmi", "sliding", "estimator", "hysteresis"})
    EXPECT_TRUE(report.contains(k)) << k;
  for (const char* k : {"P", "normalization", "alpha", "alpha_max", "vertices", "certificate", "solver", "crosscheck"})
    EXPECT_TRUE(report["lmi"].contains(k)) << k;
  EXPECT_EQ(report["lmi"]["P"].size(), 2u);
  EXPECT_TRUE(report["lmi"]["certificate"]["valid"].get<bool>());
  EXPECT_NEAR(report["equilibrium"]["iL"].get<double>(), 57.857, 1e-3);
  EXPECT_TRUE(report["lmi"]["solver"]["time"].is_null());  // no wall-clock in outputs by default
  EXPECT_FALSE(report.contains("validation"));
  for (const char* f : {"paper_params.h", "paper_controller.h", "example_main.c"})
    EXPECT_TRUE(fs::exists(dir + "/out/" + f)) << f;
  const auto design = nlohmann::json::parse(slurp(dir + "/out/design.json"));
  EXPECT_EQ(design["name"], "paper");
  EXPECT_DOUBLE_EQ(design["estimator"]["gamma"].get<double>(), 2.5);
  // No temporaries left behind.
  for (const auto& name : listing(dir + "/out")) EXPECT_EQ(name.find(".tmp"), std::string::npos) << name;
}

TEST(Cli, SameInputSameBytes) {
  const std::string dir = fresh_dir("cli_determinism");
  ASSERT_EQ(run_cli("synth " + paper() + " -q -o a", dir).exit_code, 0);
  ASSERT_EQ(run_cli("synth " + paper() + " -q -o b", dir).exit_code, 0);
  const auto files = listing(dir + "/a");
  ASSERT_FALSE(files.empty());
  EXPECT_EQ(files, listing(dir + "/b"));
  for (const auto& f : files) EXPECT_EQ(slurp(dir + "/a/" + f), slurp(dir + "/b/" + f)) << f;
}

TEST(Cli, JsonOnStdoutIsTheReport) {
  const std::string dir = fresh_dir("cli_json");
  const CliRun r = run_cli("synth " + paper() + " --json -o out", dir);
  ASSERT_EQ(r.exit_code, 0);
  EXPECT_EQ(nlohmann::json::parse(r.out), nlohmann::json::parse(slurp(dir + "/out/report.json")));
}

TEST(Cli, ResolvedConfigReproducesTheDesign) {
  const std::string dir = fresh_dir("cli_resolved");
  ASSERT_EQ(run_cli("synth " + paper() + " -q -o a", dir).exit_code, 0);
  ASSERT_EQ(run_cli("synth a/design.json --no-validate -q -o b", dir).exit_code, 0);
  EXPECT_EQ(slurp(dir + "/a/report.json"), slurp(dir + "/b/report.json"));
  EXPECT_EQ(slurp(dir + "/a/design.json"), slurp(dir + "/b/design.json"));
}

TEST(Cli, InvalidConfigNamesFieldValueRuleAndTouchesNothing) {
  const std::string dir = fresh_dir("cli_invalid");
  ASSERT_EQ(run_cli("synth " + paper() + " -q -o out", dir).exit_code, 0);
  const auto before = listing(dir + "/out");
  const std::string report_before = slurp(dir + "/out/report.json");
  const CliRun r = run_cli("synth '" + paper_with(dir, "circuit.L", -1e-3) + "' --no-validate -o out", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("circuit.L"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("-0.001"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("> 0"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one message: " << r.err;
  EXPECT_EQ(listing(dir + "/out"), before);
  EXPECT_EQ(slurp(dir + "/out/report.json"), report_before);
}

TEST(Cli, SimulateReadsAnIrradianceCsvAndRejectsABadOne) {
  const std::string dir = fresh_dir("cli_irradiance");
  const std::string config = "'" + source_dir() + "/configs/paper.json'";
  {
    std::ofstream(dir + "/sun.csv") << "time_s,G_W_m2\n0,820\n150,400\n260,900\n400,950\n";
    std::ofstream(dir + "/bad.csv") << "time_s,G_W_m2\n0,820\n150,4000\n";
  }
  const CliRun ok = run_cli("simulate " + config + " -s S3 --irradiance sun.csv --irradiance-time-scale 1e-3 "
                            "--t-end 0.05 --no-noise -q -o out", dir);
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_TRUE(std::filesystem::exists(dir + "/out/S3.csv"));
  const CliRun bad = run_cli("simulate " + config + " -s S3 --irradiance bad.csv -q -o bad_out", dir);
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("bad.csv line 3"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("[0, 1500] W/m²"), std::string::npos) << bad.err;
  EXPECT_EQ(std::count(bad.err.begin(), bad.err.end(), '\n'), 1) << "one message: " << bad.err;
  EXPECT_FALSE(std::filesystem::exists(dir + "/bad_out"));
  const CliRun wrong = run_cli("simulate " + config + " -s S2 --irradiance sun.csv -q -o s2_out", dir);
  EXPECT_EQ(wrong.exit_code, 2);
  EXPECT_NE(wrong.err.find("S3 only"), std::string::npos) << wrong.err;
}

// simulate --engine (docs/simulator.md "Exact engine"): exact writes the CSV and metrics naming the
// engine; a name it does not know, and a run it does not cover (noise on), are exit 2 with one
// message and no output folder.
TEST(Cli, SimulateEngineOption) {
  const std::string dir = fresh_dir("cli_engine");
  const std::string config = paper_with(dir, "simulation", {{"event_located", true}, {"noise", {{"power", 0}}}});
  const CliRun ok = run_cli("simulate '" + config + "' -s S1 --t-end 0.01 --engine exact -q -o out", dir);
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  const nlohmann::json m = nlohmann::json::parse(slurp(dir + "/out/S1_metrics.json"));
  EXPECT_EQ(m["engine"], "exact");
  EXPECT_EQ(m["status"], "completed");
  EXPECT_GT(m["switch_count"].get<long>(), 3000);  // 10 ms at ~200 kHz
  EXPECT_TRUE(fs::exists(dir + "/out/S1.csv"));
  const CliRun bad = run_cli("simulate '" + config + "' -s S1 --engine rk4 -q -o bad_out", dir);
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("--engine"), std::string::npos) << bad.err;
  EXPECT_NE(bad.err.find("\"rk4\""), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(dir + "/bad_out"));
  const std::string noisy = source_dir() + "/configs/paper.json";
  const CliRun refused = run_cli("simulate '" + noisy + "' -s S1 --engine exact -q -o noisy_out", dir);
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_NE(refused.err.find("simulation.engine"), std::string::npos) << refused.err;
  EXPECT_NE(refused.err.find("noise"), std::string::npos) << refused.err;
  EXPECT_EQ(std::count(refused.err.begin(), refused.err.end(), '\n'), 1) << "one message: " << refused.err;
  EXPECT_FALSE(fs::exists(dir + "/noisy_out"));
  // --output-period: rows at any period on the exact engine; off the fixed-step grid, one message,
  // exit 2, nothing written.
  const CliRun rows = run_cli("simulate '" + config + "' -s S1 --t-end 0.001 --engine exact --output-period 1.234e-5 -q -o rows_out", dir);
  ASSERT_EQ(rows.exit_code, 0) << rows.err;
  const std::string csv = slurp(dir + "/rows_out/S1.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 82);  // header, t = k·1.234e-5 < 1 ms
  EXPECT_NE(csv.find("\n1.234e-05,"), std::string::npos);
  const CliRun off_grid = run_cli("simulate '" + config + "' -s S1 --t-end 0.001 --engine fixed-step --output-period 1.234e-5 -q -o grid_out", dir);
  EXPECT_EQ(off_grid.exit_code, 2);
  EXPECT_NE(off_grid.err.find("--output-period = 1.234e-05: the fixed-step engine writes rows at its steps"), std::string::npos) << off_grid.err;
  EXPECT_EQ(std::count(off_grid.err.begin(), off_grid.err.end(), '\n'), 1) << "one message: " << off_grid.err;
  EXPECT_FALSE(fs::exists(dir + "/grid_out"));
}

// A ramp in a custom scenario runs on the exact engine's continuous loop (the CSV's vin follows
// it inside the pieces); with a control rate it is exit 2, one message naming the ramp, nothing written.
TEST(Cli, SimulateExactEngineRunsRamps) {
  const std::string dir = fresh_dir("cli_exact_ramp");
  nlohmann::json j = nlohmann::json::parse(slurp(source_dir() + "/configs/paper_exact.json"));
  j["scenarios"] = {{"ramp_down",
                     {{"t_end", 0.01},
                      {"vin", {{{"t", 0}, {"value", 350}}, {{"t", 0.008}, {"value", 320}, {"ramp", true}}}}}}};
  const std::string config = dir + "/ramp.json";
  std::ofstream(config) << j.dump(2);
  const CliRun ok = run_cli("simulate '" + config + "' -s ramp_down --engine exact --output-period 1e-3 -q -o out", dir);
  ASSERT_EQ(ok.exit_code, 0) << ok.err;
  const nlohmann::json m = nlohmann::json::parse(slurp(dir + "/out/ramp_down_metrics.json"));
  EXPECT_EQ(m["engine"], "exact");
  EXPECT_EQ(m["status"], "completed");
  const std::string csv = slurp(dir + "/out/ramp_down.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 1 + 10);  // header, t = k ms < 10 ms
  const size_t row = csv.find("\n0.004,");
  ASSERT_NE(row, std::string::npos) << csv;
  const std::string line = csv.substr(row + 1, csv.find('\n', row + 1) - row - 1);
  std::vector<double> fields;
  std::istringstream in(line);
  for (std::string f; std::getline(in, f, ',');) fields.push_back(std::stod(f));
  ASSERT_GE(fields.size(), 4u) << line;
  EXPECT_NEAR(fields[3], 350.0 - 30.0 * 0.004 / 0.008, 1e-9) << line;  // vin on the ramp at 4 ms

  const double f_ctrl = 50.0 * 200e3;
  j["firmware"] = {{"f_ctrl", f_ctrl}};
  j["simulation"]["Ts"] = 1.0 / f_ctrl;
  std::ofstream(config) << j.dump(2);
  const CliRun refused = run_cli("simulate '" + config + "' -s ramp_down --engine exact -q -o sampled_out", dir);
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_NE(refused.err.find("simulation.engine"), std::string::npos) << refused.err;
  EXPECT_NE(refused.err.find("a ramp in the vin profile (to t = 0.008 s) with a control rate"), std::string::npos)
      << refused.err;
  EXPECT_EQ(std::count(refused.err.begin(), refused.err.end(), '\n'), 1) << "one message: " << refused.err;
  EXPECT_FALSE(fs::exists(dir + "/sampled_out"));
}

// simulate --plot draws the paper's figure set (scripts/plot.py, matplotlib): one PNG per run whose
// height tells the number of stacked panels (8 × 2.2·n inches at 120 dpi): S1 vo, iL; S2 also vin
// with p̂1 and iLoad with p̂2; S3 also irradiance, battery current and battery voltage.
TEST(Cli, SimulatePlotDrawsThePaperFigureSet) {
  BOOSTDESIGN_REQUIRE(Prerequisite::Matplotlib);
  const std::string dir = fresh_dir("cli_plot");
  const std::string config = "'" + source_dir() + "/configs/paper.json'";
  for (const auto& [scenario, panels] : {std::pair<const char*, int>{"S1", 2}, {"S2", 4}, {"S3", 7}}) {
    const CliRun r = run_cli("simulate " + config + " -s " + scenario + " --t-end 0.02 --plot -q -o out", dir);
    ASSERT_EQ(r.exit_code, 0) << scenario << ": " << r.err;
    const std::string png = slurp(dir + "/out/" + scenario + ".png");
    ASSERT_GT(png.size(), 24u) << scenario;
    EXPECT_EQ(png.substr(1, 3), "PNG") << scenario;
    auto be32 = [&](size_t at) {
      return (static_cast<unsigned>(static_cast<unsigned char>(png[at])) << 24) |
             (static_cast<unsigned>(static_cast<unsigned char>(png[at + 1])) << 16) |
             (static_cast<unsigned>(static_cast<unsigned char>(png[at + 2])) << 8) |
             static_cast<unsigned>(static_cast<unsigned char>(png[at + 3]));
    };
    EXPECT_EQ(be32(16), 960u) << scenario;  // IHDR width: 8 in × 120 dpi
    EXPECT_EQ(be32(20), static_cast<unsigned>(std::lround(2.2 * panels * 120))) << scenario;
  }
}

TEST(Cli, InputAboveOutputIsRejected) {
  const std::string dir = fresh_dir("cli_vin");
  const CliRun r = run_cli("synth '" + paper_with(dir, "circuit.vin.max", 460) + "' --no-validate -o out", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("circuit.vin.max"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("460"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir + "/out"));
}

// circuit.ratings at the config boundary: exit 2, one line naming the key, the value and the
// rule, and nothing written.
TEST(Cli, BadRatingsAreRefusedAndNothingIsWritten) {
  const std::string dir = fresh_dir("cli_ratings");
  const CliRun low = run_cli("synth '" + paper_with(dir, "circuit.ratings", {{"vo_max", 440}}) + "' -o out", dir);
  EXPECT_EQ(low.exit_code, 2);
  EXPECT_NE(low.err.find("circuit.ratings.vo_max = 440 V: must be above circuit.vo_ref = 450 V"), std::string::npos)
      << low.err;
  EXPECT_EQ(std::count(low.err.begin(), low.err.end(), '\n'), 1) << low.err;
  EXPECT_TRUE(low.out.empty()) << low.out;
  EXPECT_FALSE(fs::exists(dir + "/out"));
  const CliRun neg = run_cli("synth '" + paper_with(dir, "circuit.ratings", {{"iL_max", -5}}) + "' -o out", dir);
  EXPECT_EQ(neg.exit_code, 2);
  EXPECT_NE(neg.err.find("circuit.ratings.iL_max = -5 A: must be > 0"), std::string::npos) << neg.err;
  EXPECT_FALSE(fs::exists(dir + "/out"));
  const CliRun type = run_cli("synth '" + paper_with(dir, "circuit.ratings", "500 V") + "' -o out", dir);
  EXPECT_EQ(type.exit_code, 2);
  EXPECT_NE(type.err.find("circuit.ratings = \"500 V\": must be an object"), std::string::npos) << type.err;
  EXPECT_FALSE(fs::exists(dir + "/out"));
}

// circuit.parasitics at the config boundary (issue 10): exit 2, one line naming the key, the value
// and the rule, nothing written; a vo* beyond the lossy converter's maximum gain: exit 3 naming the
// corner and the largest reachable vo, nothing written.
TEST(Cli, BadParasiticsAreRefusedAndNothingIsWritten) {
  const std::string dir = fresh_dir("cli_parasitics");
  const CliRun neg = run_cli("synth '" + paper_with(dir, "circuit.parasitics", {{"r_L", -0.1}}) + "' -o out", dir);
  EXPECT_EQ(neg.exit_code, 2);
  EXPECT_NE(neg.err.find("circuit.parasitics.r_L = -0.1 \u03a9: must be \u2265 0"), std::string::npos) << neg.err;
  EXPECT_EQ(std::count(neg.err.begin(), neg.err.end(), '\n'), 1) << neg.err;
  EXPECT_FALSE(fs::exists(dir + "/out"));
  const CliRun dead = run_cli("synth '" + paper_with(dir, "circuit.parasitics", {{"t_dead", 1e-5}}) + "' -o out", dir);
  EXPECT_EQ(dead.exit_code, 2);
  EXPECT_NE(dead.err.find("circuit.parasitics.t_dead = 1e-05 s: must be below one switching period"), std::string::npos)
      << dead.err;
  EXPECT_FALSE(fs::exists(dir + "/out"));
  const CliRun negative_dead =
      run_cli("synth '" + paper_with(dir, "circuit.parasitics", {{"t_dead", -5e-8}}) + "' -o out", dir);
  EXPECT_EQ(negative_dead.exit_code, 2);
  EXPECT_NE(negative_dead.err.find("circuit.parasitics.t_dead = -5e-08 s: must be \u2265 0"), std::string::npos)
      << negative_dead.err;
  EXPECT_FALSE(fs::exists(dir + "/out"));
  const CliRun diode_dead = run_cli(
      "synth '" + paper_with(dir, "circuit.parasitics", {{"t_dead", 5e-8}, {"rectifier", "diode"}}) + "' -o out", dir);
  EXPECT_EQ(diode_dead.exit_code, 2);
  EXPECT_NE(diode_dead.err.find("circuit.parasitics.t_dead = 5e-08 s: applies to the synchronous rectifier only"),
            std::string::npos)
      << diode_dead.err;
  EXPECT_EQ(std::count(diode_dead.err.begin(), diode_dead.err.end(), '\n'), 1) << diode_dead.err;
  EXPECT_FALSE(fs::exists(dir + "/out"));
  // 1 Ω of DCR on the paper's 300 V, 20 A corner: Io = 65 A, the gain tops out far below 450 V.
  const CliRun gain = run_cli("synth '" + paper_with(dir, "circuit.parasitics", {{"r_L", 1.0}}) + "' -o out", dir);
  EXPECT_EQ(gain.exit_code, 3);
  EXPECT_NE(gain.err.find("beyond the lossy converter's maximum gain at vin = 300 V, iload = 20 A"), std::string::npos)
      << gain.err;
  EXPECT_NE(gain.err.find("the largest reachable vo there is"), std::string::npos) << gain.err;
  EXPECT_FALSE(fs::exists(dir + "/out"));
  // As ranges (docs/plant.md "Parasitics given as ranges"): Ro's rules, naming the end and the rule.
  const CliRun order = run_cli(
      "synth '" + paper_with(dir, "circuit.parasitics", {{"r_C", {{"nominal", 0.02}, {"min", 0.03}, {"max", 0.01}}}}) +
          "' -o out",
      dir);
  EXPECT_EQ(order.exit_code, 2);
  EXPECT_NE(order.err.find("circuit.parasitics.r_C.min = 0.03 \u03a9: must be \u2264 circuit.parasitics.r_C.max = 0.01 \u03a9"),
            std::string::npos)
      << order.err;
  EXPECT_EQ(std::count(order.err.begin(), order.err.end(), '\n'), 1) << order.err;
  EXPECT_FALSE(fs::exists(dir + "/out"));
  const CliRun low = run_cli(
      "synth '" + paper_with(dir, "circuit.parasitics", {{"r_on", {{"nominal", 0.0}, {"min", -0.01}, {"max", 0.01}}}}) +
          "' -o out",
      dir);
  EXPECT_EQ(low.exit_code, 2);
  EXPECT_NE(low.err.find("circuit.parasitics.r_on.min = -0.01 \u03a9: must be \u2265 0"), std::string::npos) << low.err;
  EXPECT_FALSE(fs::exists(dir + "/out"));
  const CliRun outside = run_cli(
      "synth '" + paper_with(dir, "circuit.parasitics", {{"r_L", {{"nominal", 0.2}, {"min", 0.0}, {"max", 0.1}}}}) +
          "' -o out",
      dir);
  EXPECT_EQ(outside.exit_code, 2);
  EXPECT_NE(outside.err.find("circuit.parasitics.r_L.nominal = 0.2 \u03a9: must lie within"), std::string::npos)
      << outside.err;
  EXPECT_FALSE(fs::exists(dir + "/out"));
  // Ideal at the nominal, 1 Ω of DCR at the range's max: exit 3 naming that corner.
  const CliRun worst = run_cli(
      "synth '" + paper_with(dir, "circuit.parasitics", {{"r_L", {{"nominal", 0.0}, {"min", 0.0}, {"max", 1.0}}}}) +
          "' -o out",
      dir);
  EXPECT_EQ(worst.exit_code, 3);
  EXPECT_NE(worst.err.find("at vin = 300 V, iload = 20 A, Ro = 10 ohm, r_L = 1 ohm: the largest reachable vo"),
            std::string::npos)
      << worst.err;
  EXPECT_FALSE(fs::exists(dir + "/out"));
}

// measurement (issue 10 §2) at the config boundary: exit 2, one line naming the key, the value and
// the rule, nothing written.
TEST(Cli, BadMeasurementIsRefusedAndNothingIsWritten) {
  const std::string dir = fresh_dir("cli_measurement");
  const nlohmann::json adc = {{"bits", 12}, {"full_scale", 128}};
  auto refused = [&](const std::string& config, const std::string& message) {
    const CliRun r = run_cli("synth '" + config + "' -o out", dir);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find(message), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;
    EXPECT_FALSE(fs::exists(dir + "/out")) << message;
  };
  refused(paper_with(dir, "measurement", {{"iL", {{"bits", 3}, {"full_scale", 128}}}}),
          "measurement.iL.bits = 3: must be from 4 to 24");
  refused(paper_with(dir, "measurement", {{"vo", {{"bits", 30}, {"full_scale", 512}}}}),
          "measurement.vo.bits = 30: must be from 4 to 24");
  refused(paper_with(dir, "measurement", {{"iL", {{"bits", 12}, {"full_scale", 90}}}}),
          "measurement.iL.full_scale = 90 A: must be \u2265 102.375 A: the largest steady-state iL* over the box");
  refused(paper_with(dir, "measurement", {{"vo", {{"bits", 12}, {"full_scale", "400 V"}}}}),
          "measurement.vo.full_scale = 400 V: must be \u2265 472.5 V: circuit.vo_ref = 450 V plus 5 % headroom");
  refused(paper_with(dir, "measurement", {{"iL", adc}, {"delay", -5e-8}}), "measurement.delay = -5e-08 s: must be \u2265 0");
  refused(paper_with(dir, "measurement", {{"sample_phase", 1.0}}), "measurement.sample_phase = 1.0: must be \u2265 0 and < 1");
  nlohmann::json both = nlohmann::json::parse(slurp(source_dir() + "/configs/paper.json"));
  both["simulation"] = {{"noise", {{"power", 1e-10}}}};
  both["measurement"] = {{"noise_density_iL", 1e-4}, {"bandwidth", 1e6}};
  std::ofstream(dir + "/both.json") << both.dump(2);
  refused(dir + "/both.json", "simulation.noise.power = 1e-10: measurement.noise_density_iL / noise_density_vo also give "
                              "the measurement noise: use one of the two forms");
}

TEST(Cli, MalformedJsonAndMissingFile) {
  const std::string dir = fresh_dir("cli_malformed");
  std::ofstream(dir + "/bad.json") << "{\n  \"name\": \"x\",\n  \"circuit\": {,\n}\n";
  const CliRun r = run_cli("synth bad.json -o out", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("line 3"), std::string::npos) << r.err;
  const CliRun m = run_cli("synth does-not-exist.json -o out", dir);
  EXPECT_EQ(m.exit_code, 2);
  EXPECT_NE(m.err.find("does-not-exist.json"), std::string::npos) << m.err;
  EXPECT_FALSE(fs::exists(dir + "/out"));
}

TEST(Cli, InfeasibleAlphaExitsThreeAndStatesTheBound) {
  const std::string dir = fresh_dir("cli_infeasible");
  const CliRun r = run_cli("synth '" + paper_with(dir, "controller.alpha", 5000) + "' --no-validate -o out", dir);
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.err.find("alpha_max"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir + "/out"));
}

TEST(Cli, SynthValidatesByDefault) {
  const std::string dir = fresh_dir("cli_validate");
  const CliRun r = run_cli("synth '" + source_dir() + "/configs/paper.json' -o out", dir);
  ASSERT_EQ(r.exit_code, 0) << r.err << r.out;
  EXPECT_NE(r.out.find("validation    passed"), std::string::npos) << r.out;
  // The worst overshoot and undershoot of vo over the runs, naming where (no ratings given).
  EXPECT_NE(r.out.find("  overshoot     vo - vo* = +"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("  undershoot    vo - vo* = -"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("in S2 segment 0 (0 .. "), std::string::npos) << r.out;
  const auto report = nlohmann::json::parse(slurp(dir + "/out/report.json"));
  ASSERT_TRUE(report.contains("validation"));
  EXPECT_TRUE(report["validation"]["pass"].get<bool>());
  EXPECT_GT(report["validation"]["checks"].size(), 4u);
}

TEST(Cli, FirmwareRateTooLowIsRefusedWithTheMinimum) {
  const std::string dir = fresh_dir("cli_fctrl");
  const CliRun r = run_cli("synth '" + paper_with(dir, "firmware.f_ctrl", 1e6) + "' --no-validate -o out", dir);
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("firmware.f_ctrl"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("at least"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(dir + "/out"));
}

// ---- issue 11: hostile input ends in exit 2, one line naming the field, value and rule, and
// nothing written into the output folder -------------------------------------------------------

namespace {

// Exit 2, exactly one line on stderr holding every `parts`, nothing on stdout, no output folder.
void expect_refused(const CliRun& r, const std::string& dir, std::initializer_list<std::string> parts) {
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err.substr(0, 500);
  for (const std::string& p : parts) EXPECT_NE(r.err.find(p), std::string::npos) << p << " not in " << r.err.substr(0, 500);
  EXPECT_TRUE(r.out.empty()) << r.out.substr(0, 200);
  EXPECT_TRUE(listing(dir + "/out").empty()) << "outputs were written";
}

std::string paper_text() { return slurp(source_dir() + "/configs/paper.json"); }

}  // namespace

TEST(CliInput, ConfigCrashClassesAreInvalidInput) {
  const std::string dir = fresh_dir("cli_input_config");
  std::string text = paper_text();
  std::ofstream(dir + "/deep.json") << "{\"name\": \"x\", \"scenarios\": {\"s\": " << std::string(100000, '[')
                                    << std::string(100000, ']') << "}}";
  expect_refused(run_cli("synth deep.json --no-validate -o out", dir), dir,
                 {"invalid config deep.json: scenarios.s[0]", "nested deeper than 64 levels"});
  std::string huge = text;
  huge.replace(huge.find("1e-3"), 4, "1e309");
  std::ofstream(dir + "/huge.json") << huge;
  expect_refused(run_cli("synth huge.json --no-validate -o out", dir), dir,
                 {"circuit.L = 1e309: must be a finite number"});
  expect_refused(run_cli("synth /dev/zero --no-validate -o out", dir), dir,
                 {"/dev/zero: is a character device, not a config file"});
  std::string dup = text;
  dup.replace(dup.find("\"Ro\": 10"), 8, "\"Ro\": 10, \"Ro\": 12");
  std::ofstream(dir + "/dup.json") << dup;
  expect_refused(run_cli("synth dup.json --no-validate -o out", dir), dir, {"circuit.Ro: duplicate key"});
  std::ofstream(dir + "/nul.json", std::ios::binary) << text << '\0' << "more";
  expect_refused(run_cli("synth nul.json --no-validate -o out", dir), dir,
                 {"nul.json: line 12, column 1: malformed JSON: a NUL byte"});
  expect_refused(run_cli("synth '" + paper_with(dir, "circuit.L", 1e-12) + "' --no-validate -o out", dir), dir,
                 {"circuit.L = 1e-12 H: must be from 1 nH to 1 H"});
  expect_refused(run_cli("synth '" + paper_with(dir, "scenarios", {{"s2", {{"t_end", 0.1}}}}) + "' --no-validate -o out",
                         dir),
                 dir, {"scenarios.s2 = \"s2\"", "not a built-in name"});
}

TEST(CliInput, SweepFilesAndIrradianceCsvsAreInvalidInput) {
  const std::string dir = fresh_dir("cli_input_files");
  std::ofstream(dir + "/big.json") << "{\"base\": " << paper_text() << ", \"grid\": {\"controller.alpha\": [40, -1e400]}}";
  expect_refused(run_cli("sweep big.json --no-validate -o out", dir), dir,
                 {"invalid sweep file big.json: grid.controller.alpha[1] = -1e400: must be a finite number"});
  std::ofstream(dir + "/dup.json") << "{\"base\": " << paper_text() << ", \"name\": \"a\", \"name\": \"b\"}";
  expect_refused(run_cli("sweep dup.json --no-validate -o out", dir), dir, {"name: duplicate key"});
  std::ofstream(dir + "/g.csv") << "0,9OO\n0.1,900\n";
  expect_refused(run_cli("simulate '" + source_dir() + "/configs/paper.json' -s S3 --irradiance g.csv -o out", dir), dir,
                 {"irradiance = g.csv line 1: '0,9OO': each line must be 'time in s,irradiance in W/m²'"});
  std::ofstream(dir + "/only_bad.csv") << "abc\n";
  expect_refused(run_cli("simulate '" + source_dir() + "/configs/paper.json' -s S3 --irradiance only_bad.csv -o out", dir),
                 dir, {"only_bad.csv line 1: 'abc'"});
}

TEST(CliInput, NumericOptionsAreCheckedBeforeAnyWork) {
  const std::string dir = fresh_dir("cli_input_numbers");
  const std::string sim = "simulate '" + source_dir() + "/configs/paper.json' -o out ";
  struct Case {
    std::string args, message;
  };
  for (const Case& c : std::vector<Case>{
           {"--t-end -1", "--t-end = \"-1\": must be a finite number of seconds > 0"},
           {"--t-end nan", "--t-end = \"nan\": must be a finite number of seconds > 0"},
           {"--t-end inf", "--t-end = \"inf\": must be a finite number of seconds > 0"},
           {"--decimation -5", "--decimation = \"-5\": must be an integer from 1 to 2147483647"},
           {"--output-period 0", "--output-period = \"0\": must be a finite number of seconds > 0"},
           {"--output-period 1e-6x", "--output-period = \"1e-6x\": must be a finite number of seconds > 0"},
           {"--seed 4294967296", "--seed = \"4294967296\": must be an integer from 0 to 4294967295"},
           {"--irradiance-time-scale 0", "--irradiance-time-scale = \"0\": must be a finite number > 0"}})
    expect_refused(run_cli(sim + c.args, dir), dir, {"boostdesign: invalid option " + c.message});
  const std::string sweep = "sweep '" + source_dir() + "/configs/sweeps/ci.json' --no-validate -o out ";
  const std::string shard_rule = "must be K/N with integers 1 \u2264 K \u2264 N \u2264 100000, e.g. 2/4";
  expect_refused(run_cli(sweep + "--shard ''", dir), dir, {"--shard = \"\": " + shard_rule});
  expect_refused(run_cli(sweep + "--shard 1/4294967296", dir), dir, {"--shard = \"1/4294967296\": " + shard_rule});
  expect_refused(run_cli(sweep + "-j 0", dir), dir, {"--jobs = \"0\": must be an integer from 1 to 1024"});
}

TEST(CliInput, MergeRefusesHostileShardFiles) {
  const std::string dir = fresh_dir("cli_input_merge");
  fs::create_directories(dir + "/s");
  const std::string manifest =
      R"({"format": 1, "sweep": "x", "fingerprint": "0", "sweep_points": 1, "shard": {"index": 1, "count": 1},)"
      R"( "validated": false, "columns": ["point", "status", "pass", "reason"]})";
  const auto merge_with = [&](const std::string& shard_json, const std::string& rows) {
    std::ofstream(dir + "/s/shard.json", std::ios::binary) << shard_json;
    std::ofstream(dir + "/s/results.jsonl", std::ios::binary) << rows;
    return run_cli("merge s -o out", dir);
  };
  // A well-formed one merges (so the refusals below are about their one defect).
  const CliRun ok = merge_with(manifest, R"({"point": 0, "status": "pass", "pass": true, "reason": ""})" "\n");
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  fs::remove_all(dir + "/out");
  expect_refused(merge_with(manifest, "{\"point\": 0, \"status\": " + std::string(100000, '[') + "}\n"), dir,
                 {"not a result row", "status[0]", "nested deeper than 64 levels"});
  expect_refused(merge_with(manifest, R"({"point": 0, "point": 0, "status": "pass", "pass": true, "reason": ""})" "\n"),
                 dir, {"point: duplicate key"});
  std::string huge_count = manifest;
  huge_count.replace(huge_count.find("\"count\": 1"), 10, "\"count\": 4294967296");
  expect_refused(merge_with(huge_count, ""), dir, {"shard = {\"count\":4294967296,\"index\":1}", "\u2264 100000"});
  std::string float_count = manifest;
  float_count.replace(float_count.find("\"count\": 1"), 10, "\"count\": 2.5");
  expect_refused(merge_with(float_count, ""), dir, {"shard.count = 2.5: must be an unsigned integer"});
  expect_refused(merge_with(R"({"format": 1e999})", ""), dir, {"format = 1e999: must be a finite number"});
  std::string no_columns = manifest;
  const std::string columns = R"(["point", "status", "pass", "reason"])";
  no_columns.replace(no_columns.find(columns), columns.size(), "[]");
  expect_refused(merge_with(no_columns, ""), dir, {"columns must start with \"point\""});
}
