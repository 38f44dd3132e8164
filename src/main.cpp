// boostdesign CLI: parses arguments, calls the library, prints, maps outcomes to exit codes.
// Exit codes (README "Exit codes"), mapped from the library's statuses here and nowhere else:
// 0 done, 1 validation failed (or, for sweep, some point failed), 2 invalid config, sweep file or
// usage, 3 design infeasible or refused, 4 solver failure, 5 output could not be written,
// 6 internal error, 128 + signal when interrupted (130 SIGINT, 143 SIGTERM).
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <optional>
#include <string>

#include "boostdesign/codegen.hpp"
#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"
#include "boostdesign/pipeline.hpp"
#include "boostdesign/report.hpp"
#include "boostdesign/scenario.hpp"
#include "boostdesign/simulate.hpp"
#include "boostdesign/spice.hpp"
#include "boostdesign/sweep.hpp"
#include "boostdesign/validation.hpp"
#include "cli_input.hpp"
#include "interrupt.hpp"
#include "io.hpp"

namespace bd = boostdesign;

namespace {

enum ExitCode : int {
  kDone = 0,
  kValidationFailed = 1,
  kInvalidInput = 2,
  kInfeasible = 3,
  kSolverFailure = 4,
  kOutputError = 5,
  kInternalError = 6,
  kSignalBase = 128,  // 128 + the signal: 130 SIGINT, 143 SIGTERM (the shell convention)
};

// The only place where outcomes become exit codes (README "Exit codes").
int exit_code_for(const bd::PipelineResult& r) {
  switch (r.status) {
    case bd::RunStatus::Done: return kDone;
    case bd::RunStatus::ValidationFailed: return kValidationFailed;
    case bd::RunStatus::InvalidConfig: return kInvalidInput;
    case bd::RunStatus::Infeasible: return kInfeasible;
    case bd::RunStatus::DesignRefused: return kInfeasible;  // no emittable design: nothing written, like 3
    case bd::RunStatus::SolverFailure: return kSolverFailure;
    case bd::RunStatus::OutputError: return kOutputError;
    case bd::RunStatus::Interrupted: return kSignalBase + r.signal;
    case bd::RunStatus::InternalError: return kInternalError;
  }
  return kInternalError;
}

int exit_code_for_signal(int sig) { return kSignalBase + sig; }

std::string default_out_dir(const bd::Config& cfg) { return "outputs/" + cfg.name; }

// The one line for an outcome that is not Done.
void print_outcome(const bd::PipelineResult& r) {
  if (r.status == bd::RunStatus::Done) return;
  const bool named = r.designed && r.status != bd::RunStatus::OutputError && r.status != bd::RunStatus::InvalidConfig;
  std::cerr << "boostdesign: " << (named ? r.design.design.config.name + ": " : std::string()) << r.message << '\n';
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
  bd::PipelineOptions o;
  if (a.precision == "float") o.precision = bd::Precision::Float;
  if (a.precision == "double") o.precision = bd::Precision::Double;
  o.validate = !a.no_validate;
  o.report.include_timings = a.timings;
  o.out_dir = a.out_dir;  // empty: outputs/<name>
  if (!a.quiet && !a.json)
    o.on_validation_start = [](const bd::Design& d) {
      std::cerr << "validating " << d.config.name << " in the simulator...\n";
    };
  const bd::PipelineResult r = bd::run_pipeline_file(a.config_path, o);
  print_outcome(r);
  const bool written = r.status == bd::RunStatus::Done || r.status == bd::RunStatus::ValidationFailed;
  if (a.json && r.designed && r.status != bd::RunStatus::InvalidConfig) {
    std::cout << r.report.dump(2) << '\n';
  } else if (written && !a.quiet) {
    std::cout << bd::design_summary(r.design);
    if (r.validation)
      std::cout << "  validation    " << (r.validation->pass ? "passed" : "FAILED") << ": " << r.validation->reason
                << '\n'
                << bd::excursion_summary(*r.validation);
    std::cout << "  outputs       " << r.out_dir << "/\n";
  }
  return exit_code_for(r);
}

// ---------------------------------------------------------------- simulate

struct SimulateArgs {
  std::string config_path;
  std::string scenario = "S2";
  std::string out_dir;
  double t_end = 0;
  std::optional<unsigned> seed;
  int decimation = 0;
  double output_period = 0;
  bool event_located = false;
  std::optional<bd::SimEngine> engine;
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
  std::printf("  %-17s %10s %10s %10s %9s %10s %10s %11s %11s %8s %9s %9s %9s\n", "segment [s]", "vo_mean V",
              "vo_err V", "ripple V", "iL_mean A", "fs kHz", "settle ms", "p1_hat_err", "p2_hat_err", "switches",
              "vo_peak V", "vo_min V", "iL_peak A");
  for (const bd::SegmentMetrics& m : r.segments)
    std::printf("  %7.4f - %7.4f %10.3f %10.4f %10.4f %9.3f %10.2f %10.3f %11.4g %11.4g %8ld %9.2f %9.2f %9.3f\n",
                m.t_start, m.t_end, m.vo_mean, m.vo_error, m.vo_ripple_pp, m.iL_mean, 1e-3 * m.fs_avg,
                1e3 * m.settling_time, m.p1_hat_error, m.p2_hat_error, static_cast<long>(m.switch_count), m.vo_peak,
                m.vo_min, m.iL_peak);
  if (r.pv_battery) {
    const bd::PvBatteryMetrics& b = *r.pv_battery;
    std::printf("  vin range [%.2f, %.2f] V (%s the design box); battery SoC %.4f -> %.4f, %.2f V, %.3f A at the end\n",
                b.vin_min, b.vin_max, b.vin_in_range ? "inside" : "OUTSIDE", b.soc_start, b.soc_end, b.v_bat_end,
                b.i_bat_end);
  }
}

// Runs scripts/plot.py on the CSV with an argument vector: no shell, so no quoting of the path
// can go wrong ("--" keeps a path that starts with '-' from reading as an option).
bool run_plotter(const std::string& csv_path, std::string& why) {
  const std::string python = "/usr/bin/python3", script = BOOSTDESIGN_SCRIPTS_DIR "/plot.py";
  std::vector<std::string> args{python, script, "--", csv_path};
  std::vector<char*> argv;
  for (std::string& arg : args) argv.push_back(arg.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int err = ::posix_spawn(&pid, python.c_str(), nullptr, nullptr, argv.data(), environ);
  if (err != 0) {
    why = "cannot start " + python + ": " + std::strerror(err);
    return false;
  }
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) {
      why = std::string("waiting for the plotter: ") + std::strerror(errno);
      return false;
    }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return true;
  why = python + " " + script + " exited with status " +
        std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status));
  return false;
}

int run_simulate(const SimulateArgs& a) {
  bd::PipelineOptions o;
  o.validate = false;
  o.write_artifacts = false;
  const bd::PipelineResult p = bd::run_pipeline_file(a.config_path, o);
  if (p.status != bd::RunStatus::Done) {
    print_outcome(p);
    return exit_code_for(p);
  }
  const bd::Design& d = p.design.design;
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
  options.output_period_s = a.output_period;
  if (a.event_located) options.event_located = true;
  options.engine = a.engine;
  if (a.no_noise) options.noise = false;

  const std::string dir = a.out_dir.empty() ? default_out_dir(d.config) : a.out_dir;
  const std::string csv_path = dir + "/" + scenario.name + ".csv";
  const std::string metrics_path = dir + "/" + scenario.name + "_metrics.json";
  bd::SimResult result;
  try {
    bd::check_simulation_bounds(d, scenario, options, true);  // before the folder exists
    bd::make_directories(dir);
    bd::AtomicFileSet files;
    {
      // Streamed: memory stays flat in the horizon whatever the decimation.
      std::ofstream csv(files.stage_path(csv_path), std::ios::binary);
      if (!csv) throw bd::OutputError("cannot write " + csv_path);
      if (!a.quiet) std::cerr << "simulating " << scenario.name << "...\n";
      result = bd::simulate_to_csv(d, scenario, csv, options);
      csv.close();
      if (!csv) throw bd::OutputError("cannot write " + csv_path);
    }
    // Interrupted: the set's destructor removes the partial CSV; nothing new is in place.
    if (result.status == bd::SimStatus::Interrupted) {
      std::cerr << "boostdesign: " << scenario.name << ": " << result.message << '\n';
      return exit_code_for_signal(bd::interrupt_signal());
    }
    files.stage(metrics_path, bd::metrics_json(result).dump(2) + "\n");
    files.commit();
  } catch (const bd::ConfigError& e) {
    // An option's bound (--decimation) names the option; anything else comes from the config.
    if (e.path().rfind("--", 0) == 0)
      std::cerr << "boostdesign: " << e.what() << '\n';
    else
      std::cerr << "boostdesign: invalid config " << a.config_path << ": " << e.what() << '\n';
    return kInvalidInput;
  } catch (const std::exception& e) {
    std::cerr << "boostdesign: " << e.what() << '\n';
    return kOutputError;
  }
  if (!a.quiet) print_metrics(result);
  if (a.plot) {
    std::string why;
    if (!run_plotter(csv_path, why)) {
      std::cerr << "boostdesign: plotting failed: " << why << '\n';
      return kOutputError;
    }
  }
  if (result.status != bd::SimStatus::Completed)
    std::cerr << "boostdesign: " << scenario.name << ": " << bd::to_string(result.status) << ": " << result.message
              << '\n';
  return result.status == bd::SimStatus::Completed ? kDone : kValidationFailed;
}

// ---------------------------------------------------------------- sweep, merge

struct SweepArgs {
  std::string sweep_path;
  std::string out_dir = "outputs/sweep";
  unsigned shard_index = 1, shard_count = 1;  // from --shard, checked while parsing
  bool sharded = false;                       // --shard given (also 1/1)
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
              "design refused %llu, validation failed %llu, error %llu); results in %s/\n",
              static_cast<unsigned long long>(c.points), static_cast<unsigned long long>(c.passed),
              static_cast<unsigned long long>(c.failed), static_cast<unsigned long long>(c.invalid_config),
              static_cast<unsigned long long>(c.infeasible), static_cast<unsigned long long>(c.solver_failure),
              static_cast<unsigned long long>(c.design_refused),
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
  options.sharded = a.sharded;
  options.threads = a.threads;
  options.validate = !a.no_validate;
  options.out_dir = a.out_dir;
  bd::SweepOutcome outcome;
  try {
    outcome = bd::run_sweep(spec, options, progress_printer(a.quiet));
  } catch (const bd::ConfigError& e) {
    std::cerr << "boostdesign: invalid sweep file " << a.sweep_path << ": " << e.what() << '\n';
    return kInvalidInput;
  } catch (const bd::Interrupted& e) {
    std::cerr << "boostdesign: sweep " << e.what() << ": no result written\n";
    return exit_code_for_signal(e.signal);
  } catch (const bd::OutputError& e) {
    std::cerr << "boostdesign: " << e.what() << '\n';
    return kOutputError;
  } catch (const std::exception& e) {
    std::cerr << "boostdesign: internal error: " << e.what() << '\n';
    return kInternalError;
  }
  if (!a.quiet) print_counts(outcome.counts, a.out_dir);
  return outcome.counts.failed == 0 ? kDone : kValidationFailed;
}

int run_merge(const std::vector<std::string>& dirs, const std::string& out_dir, bool quiet) {
  bd::SweepOutcome outcome;
  try {
    outcome = bd::merge_shards(dirs, out_dir);
  } catch (const bd::Interrupted& e) {
    std::cerr << "boostdesign: merge " << e.what() << ": no result written\n";
    return exit_code_for_signal(e.signal);
  } catch (const bd::OutputError& e) {
    std::cerr << "boostdesign: merge: " << e.what() << '\n';
    return kOutputError;
  } catch (const std::exception& e) {  // shards missing, mismatched or unreadable
    std::cerr << "boostdesign: merge: " << e.what() << '\n';
    return kInvalidInput;
  }
  if (!quiet) print_counts(outcome.counts, out_dir);
  return outcome.counts.failed == 0 ? kDone : kValidationFailed;
}

// ---------------------------------------------------------------- export spice

struct ExportSpiceArgs {
  std::string config_path;
  std::string out_dir;  // default outputs/<name>/spice
  bd::SpiceExportOptions options;
  bool quiet = false;
};

int run_export_spice(const ExportSpiceArgs& a) {
  bd::PipelineOptions o;
  o.validate = false;
  o.write_artifacts = false;
  const bd::PipelineResult p = bd::run_pipeline_file(a.config_path, o);
  if (p.status != bd::RunStatus::Done) {
    print_outcome(p);
    return exit_code_for(p);
  }
  const bd::Design& d = p.design.design;
  const std::string dir = a.out_dir.empty() ? default_out_dir(d.config) + "/spice" : a.out_dir;
  bd::SpiceExport e;
  try {
    e = bd::export_spice(d, a.options);
  } catch (const bd::ConfigError& err) {  // the operating point outside the design box
    std::cerr << "boostdesign: invalid option " << err.what() << '\n';
    return kInvalidInput;
  }
  try {
    bd::make_directories(dir);
    bd::AtomicFileSet files;  // netlist and README together or not at all
    files.stage(dir + "/" + bd::spice_netlist_name(d), e.netlist);
    files.stage(dir + "/README.md", e.readme);
    files.commit();
  } catch (const std::exception& err) {
    std::cerr << "boostdesign: " << err.what() << '\n';
    return kOutputError;
  }
  if (!a.quiet)
    std::printf("%s/%s: vin = %g V, iLoad = %g A, h = %g, x* = [%g A, %g V], %g s; run: cd %s && ngspice -b %s\n",
                dir.c_str(), bd::spice_netlist_name(d).c_str(), e.vin_V, e.iload_A, e.h, e.x_star(0), e.x_star(1),
                e.t_end_s, dir.c_str(), bd::spice_netlist_name(d).c_str());
  return kDone;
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
      "or usage, 3 design infeasible or refused, 4 solver failure, 5 output could not be written,\n"
      "6 internal error, 130/143 interrupted by SIGINT/SIGTERM (nothing written).\n"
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
      "Write every N-th step to the CSV (default: automatic; exact engine with a control rate: rows at the "
      "sample instants, every round(N·Ts/period) periods)");
  sim_cmd->add_option_function<std::string>(
      "--output-period", [&](const std::string& v) { sim.output_period = bd::cli_input::output_period_s(v); },
      "A CSV row every this many seconds from t = 0, instead of --decimation (exact engine, continuous "
      "comparator: any period; otherwise a whole number of steps)");
  sim_cmd->add_flag("--event-located", sim.event_located, "Locate switching instants inside the step (--engine event-located)");
  sim_cmd->add_option_function<std::string>(
      "--engine", [&](const std::string& v) { sim.engine = bd::cli_input::engine(v); },
      "fixed-step, event-located or exact (default: simulation.engine; docs/simulator.md)");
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
      [&](const std::string& v) {
        bd::parse_shard(v, sweep.shard_index, sweep.shard_count);
        sweep.sharded = true;
      },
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

  ExportSpiceArgs spice;
  CLI::App* export_cmd = app.add_subcommand("export", "Export the design for other tools");
  export_cmd->require_subcommand(1);
  CLI::App* spice_cmd = export_cmd->add_subcommand(
      "spice",
      "Write an ngspice netlist of the closed loop at one operating point (power stage with its parasitics\n"
      "and rectifier, the switching law with its hysteresis; p known, no estimator) and a README;\n"
      "run it with 'ngspice -b <name>.cir' in the output folder (docs/spice.md)");
  spice_cmd->add_option("config", spice.config_path, "Config JSON")->required();
  spice_cmd->add_option("-o,--out", spice.out_dir, "Output directory (default outputs/<name>/spice/)");
  spice_cmd->add_option_function<std::string>(
      "--vin", [&](const std::string& v) { spice.options.vin_V = bd::cli_input::operating_value("--vin", v); },
      "Input voltage of the operating point in V (default circuit.vin.nominal; inside the design box)");
  spice_cmd->add_option_function<std::string>(
      "--iload", [&](const std::string& v) { spice.options.iload_A = bd::cli_input::operating_value("--iload", v); },
      "Load current of the operating point in A (default circuit.iload.nominal; inside the design box)");
  spice_cmd->add_flag("--from-equilibrium", spice.options.start_at_equilibrium,
                      "Start at x*(p) instead of the power-up state (a shorter run)");
  spice_cmd->add_flag("-q,--quiet", spice.quiet, "Print nothing but errors");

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
  bd::install_interrupt_handlers();
  if (synth_cmd->parsed()) return run_synth(synth);
  if (sim_cmd->parsed()) return run_simulate(sim);
  if (sweep_cmd->parsed()) return run_sweep_cmd(sweep);
  if (merge_cmd->parsed()) return run_merge(merge_dirs, merge_out, merge_quiet);
  if (spice_cmd->parsed()) return run_export_spice(spice);
  return kInvalidInput;
}
