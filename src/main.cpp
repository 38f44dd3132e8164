// boostdesign CLI: parses arguments, calls the library, prints, maps outcomes to exit codes.
// Exit codes (README "Exit codes"): 0 done, 1 validation failed (or, for sweep, some point
// failed), 2 invalid config, sweep file or usage, 3 design infeasible, 4 solver failure,
// 5 output could not be written.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>

#include "boostdesign/codegen.hpp"
#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"
#include "boostdesign/io.hpp"
#include "boostdesign/report.hpp"
#include "boostdesign/scenario.hpp"
#include "boostdesign/simulate.hpp"
#include "boostdesign/sweep.hpp"
#include "boostdesign/validation.hpp"
#include "cli_input.hpp"

namespace bd = boostdesign;

namespace {

enum ExitCode : int {
  kDone = 0,
  kValidationFailed = 1,
  kInvalidInput = 2,
  kInfeasible = 3,
  kSolverFailure = 4,
  kOutputError = 5,
};

int exit_code_for(bd::DesignStatus s) {
  switch (s) {
    case bd::DesignStatus::Done: return kDone;
    case bd::DesignStatus::Infeasible: return kInfeasible;
    case bd::DesignStatus::SolverFailure: return kSolverFailure;
  }
  return kSolverFailure;
}

std::string default_out_dir(const bd::Config& cfg) { return "outputs/" + cfg.name; }

// One line: file-level errors already start with the path, field errors get it prepended.
void print_config_error(const std::string& path, const bd::ConfigError& e) {
  const std::string what = e.what();
  if (what.rfind(path, 0) == 0)
    std::cerr << "boostdesign: invalid config " << what << '\n';
  else
    std::cerr << "boostdesign: invalid config " << path << ": " << what << '\n';
}

// Load + synthesize, or the exit code and one message on stderr.
struct Synthesized {
  bd::Config config;
  bd::DesignResult result;
  int exit_code = kDone;
};

Synthesized load_and_synthesize(const std::string& path, const std::string& precision) {
  Synthesized s;
  try {
    s.config = bd::load_config(path);
    if (precision == "float") s.config.firmware.precision = bd::Precision::Float;
    if (precision == "double") s.config.firmware.precision = bd::Precision::Double;
    s.result = bd::synthesize(s.config);
  } catch (const bd::ConfigError& e) {
    print_config_error(path, e);
    s.exit_code = kInvalidInput;
    return s;
  }
  if (s.result.status != bd::DesignStatus::Done) {
    std::cerr << "boostdesign: " << s.config.name << ": " << s.result.message << '\n';
    s.exit_code = exit_code_for(s.result.status);
    return s;
  }
  // Hysteresis control needs the band sampled often enough (issue 4): refuse, naming the minimum.
  const bd::Design& d = s.result.design;
  const double f_min = bd::min_control_rate_Hz(d);
  if (d.config.firmware.f_ctrl_Hz < f_min) {
    char msg[256];
    std::snprintf(msg, sizeof msg,
                  "firmware.f_ctrl = %.6g Hz: must be at least %.6g Hz (%d samples per switching period "
                  "at fs = %.6g Hz) for hysteresis control",
                  d.config.firmware.f_ctrl_Hz, f_min, bd::codegen_defaults::kMinSamplesPerSwitchingPeriod,
                  d.fs_target_Hz);
    std::cerr << "boostdesign: invalid config " << path << ": " << msg << '\n';
    s.exit_code = kInvalidInput;
  }
  return s;
}

// ---------------------------------------------------------------- synth

struct SynthArgs {
  std::string config_path;
  std::string out_dir;
  std::string precision;
  bool quiet = false;
  bool json = false;
  bool timings = false;
  bool no_validate = false;
};

int run_synth(const SynthArgs& a) {
  Synthesized s = load_and_synthesize(a.config_path, a.precision);
  if (s.exit_code != kDone) {
    if (a.json && s.exit_code != kInvalidInput) std::cout << bd::design_report(s.result, {a.timings}).dump(2) << '\n';
    return s.exit_code;
  }
  const bd::Design& d = s.result.design;
  nlohmann::json report = bd::design_report(s.result, {a.timings});
  bool validated_ok = true;
  if (!a.no_validate) {
    if (!a.quiet && !a.json) std::cerr << "validating " << d.config.name << " in the simulator...\n";
    bd::ValidationResult v;
    try {
      v = bd::validate_design(d);
    } catch (const bd::ConfigError& e) {
      print_config_error(a.config_path, e);
      return kInvalidInput;
    }
    report["validation"] = bd::validation_json(v);
    validated_ok = v.pass;
    if (!v.pass) std::cerr << "boostdesign: " << d.config.name << ": validation failed: " << v.reason << '\n';
  }
  const std::string dir = a.out_dir.empty() ? default_out_dir(d.config) : a.out_dir;
  try {
    bd::make_directories(dir);
    bd::AtomicFileSet files;
    const bd::Precision precision = d.config.firmware.precision;
    files.stage(dir + "/" + bd::params_header_name(d), bd::params_header(d, precision));
    files.stage(dir + "/" + bd::controller_header_name(d), bd::controller_header(d, precision));
    files.stage(dir + "/" + bd::kExampleMainName, bd::example_main(d));
    files.stage(dir + "/report.json", report.dump(2) + "\n");
    files.stage(dir + "/design.json", bd::resolved_config(d.config).dump(2) + "\n");
    files.commit();
  } catch (const std::exception& e) {
    std::cerr << "boostdesign: " << e.what() << '\n';
    return kOutputError;
  }
  if (a.json) {
    std::cout << report.dump(2) << '\n';
  } else if (!a.quiet) {
    std::cout << bd::design_summary(s.result);
    if (report.contains("validation"))
      std::cout << "  validation    " << (validated_ok ? "passed" : "FAILED") << ": "
                << report["validation"]["reason"].get<std::string>() << '\n';
    std::cout << "  outputs       " << dir << "/\n";
  }
  return validated_ok ? kDone : kValidationFailed;
}

// ---------------------------------------------------------------- simulate

struct SimulateArgs {
  std::string config_path;
  std::string scenario = "S2";
  std::string out_dir;
  double t_end = 0;
  std::optional<unsigned> seed;
  int decimation = 0;
  bool event_located = false;
  bool no_noise = false;
  bool plot = false;
  bool quiet = false;
  std::string irradiance_csv;
  double irradiance_time_scale = 1.0;
};

void print_metrics(const bd::SimResult& r) {
  std::printf("%s: %s, %.4g s simulated, %ld steps, %ld switch events%s%s\n", r.scenario.c_str(),
              bd::to_string(r.status), r.t_stop_s, r.steps, r.switch_count, r.message.empty() ? "" : ": ",
              r.message.c_str());
  std::printf("  %-17s %10s %10s %10s %9s %10s %10s %11s %11s %8s\n", "segment [s]", "vo_mean V", "vo_err V",
              "ripple V", "iL_mean A", "fs kHz", "settle ms", "p1_hat_err", "p2_hat_err", "switches");
  for (const bd::SegmentMetrics& m : r.segments)
    std::printf("  %7.4f - %7.4f %10.3f %10.4f %10.4f %9.3f %10.2f %10.3f %11.4g %11.4g %8ld\n", m.t_start,
                m.t_end, m.vo_mean, m.vo_error, m.vo_ripple_pp, m.iL_mean, 1e-3 * m.fs_avg, 1e3 * m.settling_time,
                m.p1_hat_error, m.p2_hat_error, static_cast<long>(m.switch_count));
  if (r.pv_battery) {
    const bd::PvBatteryMetrics& b = *r.pv_battery;
    std::printf("  vin range [%.2f, %.2f] V (%s the design box); battery SoC %.4f -> %.4f, %.2f V, %.3f A at the end\n",
                b.vin_min, b.vin_max, b.vin_in_range ? "inside" : "OUTSIDE", b.soc_start, b.soc_end, b.v_bat_end,
                b.i_bat_end);
  }
}

int run_simulate(const SimulateArgs& a) {
  Synthesized s = load_and_synthesize(a.config_path, "");
  if (s.exit_code != kDone) return s.exit_code;
  const bd::Design& d = s.result.design;
  bd::Scenario scenario;
  try {
    if (!a.irradiance_csv.empty() && a.scenario != "S3")
      throw bd::ConfigError("--irradiance", a.irradiance_csv, "applies to scenario S3 only (--scenario S3)");
    scenario = a.irradiance_csv.empty()
                   ? bd::scenario_by_name(d.config, a.scenario)
                   : bd::scenario_s3(d.config.circuit, bd::load_irradiance_csv(a.irradiance_csv, a.irradiance_time_scale));
  } catch (const bd::ConfigError& e) {
    std::cerr << "boostdesign: " << e.what() << '\n';
    return kInvalidInput;
  }
  bd::SimOptions options;
  options.t_end_s = a.t_end;
  options.seed = a.seed;
  options.decimation = a.decimation;
  if (a.event_located) options.event_located = true;
  if (a.no_noise) options.noise = false;

  const std::string dir = a.out_dir.empty() ? default_out_dir(d.config) : a.out_dir;
  const std::string csv_path = dir + "/" + scenario.name + ".csv";
  const std::string metrics_path = dir + "/" + scenario.name + "_metrics.json";
  bd::SimResult result;
  try {
    bd::make_directories(dir);
    bd::AtomicFileSet files;
    {
      // Streamed: memory stays flat in the horizon whatever the decimation.
      std::ofstream csv(files.stage_path(csv_path), std::ios::binary);
      if (!csv) throw std::runtime_error("cannot write " + csv_path);
      if (!a.quiet) std::cerr << "simulating " << scenario.name << "...\n";
      result = bd::simulate_to_csv(d, scenario, csv, options);
      csv.close();
      if (!csv) throw std::runtime_error("cannot write " + csv_path);
    }
    files.stage(metrics_path, bd::metrics_json(result).dump(2) + "\n");
    files.commit();
  } catch (const bd::ConfigError& e) {
    print_config_error(a.config_path, e);
    return kInvalidInput;
  } catch (const std::exception& e) {
    std::cerr << "boostdesign: " << e.what() << '\n';
    return kOutputError;
  }
  if (!a.quiet) print_metrics(result);
  if (a.plot) {
    const std::string cmd = "/usr/bin/python3 '" BOOSTDESIGN_SCRIPTS_DIR "/plot.py' '" + csv_path + "'";
    if (std::system(cmd.c_str()) != 0) {
      std::cerr << "boostdesign: plotting failed (" << cmd << ")\n";
      return kOutputError;
    }
  }
  return result.status == bd::SimStatus::Completed ? kDone : kValidationFailed;
}

// ---------------------------------------------------------------- sweep, merge

struct SweepArgs {
  std::string sweep_path;
  std::string out_dir = "outputs/sweep";
  unsigned shard_index = 1, shard_count = 1;  // from --shard, checked while parsing
  unsigned threads = 0;
  bool no_validate = false;
  bool quiet = false;
};

// A bar on a terminal, a plain line every ~5 s otherwise (CI logs).
bd::ProgressSink progress_printer(bool quiet) {
  if (quiet) return {};
  const bool tty = ::isatty(STDERR_FILENO) != 0;
  auto last_line = std::make_shared<double>(-1.0);
  auto elapsed = std::make_shared<double>(0.0);
  return [tty, last_line, elapsed](const bd::SweepProgress& p) {
    if (p.rate_per_s > 0) *elapsed = static_cast<double>(p.done) / p.rate_per_s;
    const bool finished = p.done == p.total;
    if (tty) {
      const int width = 30;
      const int filled = p.total ? static_cast<int>(width * p.done / p.total) : width;
      std::fprintf(stderr, "\r[%s%s] %llu/%llu  %.1f points/s  ETA %s%s", std::string(filled, '#').c_str(),
                   std::string(width - filled, '.').c_str(), static_cast<unsigned long long>(p.done),
                   static_cast<unsigned long long>(p.total), p.rate_per_s,
                   p.eta_s < 0 ? "?" : (std::to_string(static_cast<long>(p.eta_s + 0.5)) + " s").c_str(),
                   finished ? "\n" : "");
    } else if (finished || *elapsed - *last_line >= 5.0) {
      *last_line = *elapsed;
      std::fprintf(stderr, "sweep: %llu/%llu points, %.1f points/s, ETA %s\n",
                   static_cast<unsigned long long>(p.done), static_cast<unsigned long long>(p.total),
                   p.rate_per_s, p.eta_s < 0 ? "?" : (std::to_string(static_cast<long>(p.eta_s + 0.5)) + " s").c_str());
    }
  };
}

void print_counts(const bd::SweepCounts& c, const std::string& dir) {
  std::printf("%llu points: %llu passed, %llu failed (invalid config %llu, infeasible %llu, solver failure %llu, "
              "validation failed %llu, error %llu); results in %s/\n",
              static_cast<unsigned long long>(c.points), static_cast<unsigned long long>(c.passed),
              static_cast<unsigned long long>(c.failed), static_cast<unsigned long long>(c.invalid_config),
              static_cast<unsigned long long>(c.infeasible), static_cast<unsigned long long>(c.solver_failure),
              static_cast<unsigned long long>(c.validation_failed), static_cast<unsigned long long>(c.error),
              dir.c_str());
}

int run_sweep_cmd(const SweepArgs& a) {
  bd::SweepSpec spec;
  bd::SweepOptions options;
  try {
    spec = bd::load_sweep(a.sweep_path);
  } catch (const bd::ConfigError& e) {
    std::cerr << "boostdesign: invalid sweep file " << a.sweep_path << ": " << e.what() << '\n';
    return kInvalidInput;
  }
  options.shard_index = a.shard_index;
  options.shard_count = a.shard_count;
  options.threads = a.threads;
  options.validate = !a.no_validate;
  options.out_dir = a.out_dir;
  bd::SweepOutcome outcome;
  try {
    outcome = bd::run_sweep(spec, options, progress_printer(a.quiet));
  } catch (const bd::ConfigError& e) {
    std::cerr << "boostdesign: invalid sweep file " << a.sweep_path << ": " << e.what() << '\n';
    return kInvalidInput;
  } catch (const std::exception& e) {
    std::cerr << "boostdesign: " << e.what() << '\n';
    return kOutputError;
  }
  if (!a.quiet) print_counts(outcome.counts, a.out_dir);
  return outcome.exit_code();
}

int run_merge(const std::vector<std::string>& dirs, const std::string& out_dir, bool quiet) {
  bd::SweepOutcome outcome;
  try {
    outcome = bd::merge_shards(dirs, out_dir);
  } catch (const std::exception& e) {
    std::cerr << "boostdesign: merge: " << e.what() << '\n';
    return kInvalidInput;
  }
  if (!quiet) print_counts(outcome.counts, out_dir);
  return outcome.exit_code();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "boostdesign: from the electrical bounds of a DC-DC boost converter to a certified switching\n"
      "controller (polytopic LMI on Ipopt, parameter estimator, hysteresis), validated in a built-in\n"
      "simulator, and emitted as dependency-free C for firmware."};
  app.set_version_flag("--version", std::string("boostdesign ") + BOOSTDESIGN_VERSION);
  app.require_subcommand(1);
  app.footer(
      "Exit codes: 0 done, 1 validation failed (sweep: some point failed), 2 invalid config, sweep file\n"
      "or usage, 3 design infeasible, 4 solver failure, 5 output could not be written.\n"
      "Run 'boostdesign <command> --help' for a command's options.");

  SynthArgs synth;
  CLI::App* synth_cmd = app.add_subcommand("synth", "Synthesize, validate and emit a controller from a config file");
  synth_cmd->add_option("config", synth.config_path, "Config JSON (see README; configs/paper.json)")->required();
  synth_cmd->add_option("-o,--out", synth.out_dir, "Output directory (default outputs/<name>/)");
  synth_cmd->add_option("--precision", synth.precision, "Scalar type of the generated C (default: firmware.precision)")
      ->check(CLI::IsMember({"float", "double"}));
  synth_cmd->add_flag("--no-validate", synth.no_validate, "Skip the validation runs in the simulator");
  synth_cmd->add_flag("-q,--quiet", synth.quiet, "Print nothing on success");
  synth_cmd->add_flag("--json", synth.json, "Print report.json on stdout instead of the summary");
  synth_cmd->add_flag("--timings", synth.timings,
                      "Write solver wall-clock times into report.json (outputs then differ run to run)");

  SimulateArgs sim;
  CLI::App* sim_cmd = app.add_subcommand("simulate", "Simulate a scenario on the design synthesized from a config");
  sim_cmd->add_option("config", sim.config_path, "Config JSON")->required();
  sim_cmd->add_option("-s,--scenario", sim.scenario, "S1, S2, S3 or a scenario named in the config")->capture_default_str();
  sim_cmd->add_option("-o,--out", sim.out_dir, "Output directory (default outputs/<name>/)");
  // Numeric options are read as text and checked by the input layer (cli_input.hpp).
  sim_cmd->add_option_function<std::string>(
      "--t-end", [&](const std::string& v) { sim.t_end = bd::cli_input::t_end_s(v); },
      "Simulated horizon in s (default: the scenario's)");
  sim_cmd->add_option_function<std::string>(
      "--seed", [&](const std::string& v) { sim.seed = bd::cli_input::seed(v); },
      "Noise seed (default: simulation.noise.seed)");
  sim_cmd->add_option_function<std::string>(
      "--decimation", [&](const std::string& v) { sim.decimation = bd::cli_input::decimation(v); },
      "Write every N-th step to the CSV (default: automatic)");
  sim_cmd->add_flag("--event-located", sim.event_located, "Locate switching instants inside the step");
  sim_cmd->add_flag("--no-noise", sim.no_noise, "Disable measurement noise");
  sim_cmd->add_flag("--plot", sim.plot, "Draw PNG figures next to the CSV (python3-matplotlib)");
  sim_cmd->add_flag("-q,--quiet", sim.quiet, "Print nothing but errors");
  sim_cmd->add_option("--irradiance", sim.irradiance_csv,
                      "S3: irradiance CSV 'time in s,irradiance in W/m²' instead of the synthetic profile");
  sim_cmd->add_option_function<std::string>(
      "--irradiance-time-scale",
      [&](const std::string& v) { sim.irradiance_time_scale = bd::cli_input::irradiance_time_scale(v); },
      "S3: multiply the CSV's times by this (default 1; e.g. 1e-3: 400 s of weather in 0.4 s)");

  SweepArgs sweep;
  CLI::App* sweep_cmd = app.add_subcommand("sweep", "Synthesize and validate a grid / Monte Carlo set of designs");
  sweep_cmd->add_option("sweep", sweep.sweep_path, "Sweep JSON (see docs/sweeps.md)")->required();
  sweep_cmd->add_option_function<std::string>(
      "-j,--jobs", [&](const std::string& v) { sweep.threads = bd::cli_input::jobs(v); },
      "Worker processes (default: all cores)");
  sweep_cmd->add_option_function<std::string>(
      "--shard",
      [&](const std::string& v) { bd::parse_shard(v, sweep.shard_index, sweep.shard_count); },
      "Run shard K of N (K/N, 1-based)");
  sweep_cmd->add_option("-o,--out", sweep.out_dir, "Output directory")->capture_default_str();
  sweep_cmd->add_flag("--no-validate", sweep.no_validate, "Synthesis only");
  sweep_cmd->add_flag("-q,--quiet", sweep.quiet, "No progress, no summary");

  std::vector<std::string> merge_dirs;
  std::string merge_out;
  bool merge_quiet = false;
  CLI::App* merge_cmd = app.add_subcommand("merge", "Join the outputs of sweep shards into one result set");
  merge_cmd->add_option("shard_dirs", merge_dirs, "Shard output directories")->required();
  merge_cmd->add_option("-o,--out", merge_out, "Output directory")->required();
  merge_cmd->add_flag("-q,--quiet", merge_quiet, "No summary");

  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kInvalidInput;
  } catch (const bd::ConfigError& e) {  // a numeric option's rule (cli_input.hpp)
    std::cerr << "boostdesign: invalid option " << e.what() << '\n';
    return kInvalidInput;
  }
  if (synth_cmd->parsed()) return run_synth(synth);
  if (sim_cmd->parsed()) return run_simulate(sim);
  if (sweep_cmd->parsed()) return run_sweep_cmd(sweep);
  if (merge_cmd->parsed()) return run_merge(merge_dirs, merge_out, merge_quiet);
  return kInvalidInput;
}
