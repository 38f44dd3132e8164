// boostdesign CLI: parses arguments, calls the library, prints, maps outcomes to exit codes.
// Exit codes (README "Exit codes"): 0 done, 1 validation failed, 2 invalid config or usage,
// 3 design infeasible, 4 solver failure, 5 output could not be written.
#include <CLI/CLI.hpp>
#include <iostream>
#include <string>

#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"
#include "boostdesign/io.hpp"
#include "boostdesign/report.hpp"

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

struct SynthArgs {
  std::string config_path;
  std::string out_dir;
  bool quiet = false;
  bool json = false;
  bool timings = false;
};

int exit_code_for(bd::DesignStatus s) {
  switch (s) {
    case bd::DesignStatus::Done: return kDone;
    case bd::DesignStatus::Infeasible: return kInfeasible;
    case bd::DesignStatus::SolverFailure: return kSolverFailure;
  }
  return kSolverFailure;
}

int run_synth(const SynthArgs& a) {
  bd::Config cfg;
  try {
    cfg = bd::load_config(a.config_path);
  } catch (const bd::ConfigError& e) {
    std::cerr << "boostdesign: invalid config " << a.config_path << ": " << e.what() << '\n';
    return kInvalidInput;
  }
  bd::DesignResult result;
  try {
    result = bd::synthesize(cfg);
  } catch (const bd::ConfigError& e) {
    std::cerr << "boostdesign: invalid config " << a.config_path << ": " << e.what() << '\n';
    return kInvalidInput;
  }
  const nlohmann::json report = bd::design_report(result, {a.timings});
  if (result.status != bd::DesignStatus::Done) {
    // No outputs for a design that does not exist: the message says why.
    std::cerr << "boostdesign: " << cfg.name << ": " << result.message << '\n';
    if (a.json) std::cout << report.dump(2) << '\n';
    return exit_code_for(result.status);
  }
  const std::string dir = a.out_dir.empty() ? "outputs/" + cfg.name : a.out_dir;
  try {
    bd::make_directories(dir);
    bd::AtomicFileSet files;
    files.stage(dir + "/report.json", report.dump(2) + "\n");
    files.stage(dir + "/design.json", bd::resolved_config(cfg).dump(2) + "\n");
    files.commit();
  } catch (const std::exception& e) {
    std::cerr << "boostdesign: " << e.what() << '\n';
    return kOutputError;
  }
  if (a.json)
    std::cout << report.dump(2) << '\n';
  else if (!a.quiet)
    std::cout << bd::design_summary(result) << "  outputs       " << dir << "/\n";
  return kDone;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "boostdesign: from the electrical bounds of a DC-DC boost converter to a certified switching\n"
      "controller (polytopic LMI on Ipopt, parameter estimator, hysteresis) and a C header for firmware."};
  app.set_version_flag("--version", std::string("boostdesign ") + BOOSTDESIGN_VERSION);
  app.require_subcommand(1);
  app.footer(
      "Exit codes: 0 done, 1 validation failed, 2 invalid config or usage, 3 design infeasible,\n"
      "4 solver failure, 5 output could not be written.");

  SynthArgs synth;
  CLI::App* synth_cmd = app.add_subcommand("synth", "Synthesize a controller from a config file");
  synth_cmd->add_option("config", synth.config_path, "Config JSON (see README, configs/paper.json)")
      ->required();
  synth_cmd->add_option("-o,--out", synth.out_dir, "Output directory (default outputs/<name>/)");
  synth_cmd->add_flag("-q,--quiet", synth.quiet, "Print nothing on success");
  synth_cmd->add_flag("--json", synth.json, "Print report.json on stdout instead of the summary");
  synth_cmd->add_flag("--timings", synth.timings,
                      "Write solver wall-clock times into report.json (outputs then differ run to run)");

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
  }
  if (synth_cmd->parsed()) return run_synth(synth);
  return kInvalidInput;
}
