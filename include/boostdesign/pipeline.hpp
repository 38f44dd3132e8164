// The one pass every command runs (issue 11): config → design → validation → artifacts.
// `synth` runs all of it, every sweep point runs it without artifacts, `simulate` runs its
// design step. The outcome is a RunStatus; exit codes are a CLI concern (src/main.cpp).
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"
#include "boostdesign/report.hpp"
#include "boostdesign/validation.hpp"

namespace boostdesign {

// One vocabulary for every outcome: report.json "status" (its design-step subset: done,
// infeasible, solver_failure), the sweep tables' "status" column and the CLI messages.
enum class RunStatus {
  Done,              // certified design (validated, when validation ran); artifacts written when asked
  ValidationFailed,  // certified design that failed a validation check; artifacts written, report lists the checks
  InvalidConfig,     // the config breaks a rule, or asks for work or output beyond a stated bound; nothing written
  Infeasible,        // no P for the requested α (α above ᾱ, or no common P at all); nothing written
  SolverFailure,     // both LMI solvers failed, or the emitted P failed its certificate; nothing written
  DesignRefused,     // a certified design a later step refuses to emit (non-finite table entry, a number the
                     // generated C cannot hold); nothing written
  OutputError,       // an output could not be written; the earlier output set is left as it was
  Interrupted,       // SIGINT/SIGTERM (interrupt.hpp) stopped the run; temporaries removed, nothing written
  InternalError,     // an unexpected exception (a bug): the message is its what(); nothing written
};
// "done", "validation_failed", "invalid_config", "infeasible", "solver_failure", "design_refused",
// "output_error", "interrupted", "error".
const char* to_string(RunStatus s);

struct PipelineOptions {
  std::optional<Precision> precision;  // overrides firmware.precision of the generated C
  bool validate = true;                // run validate_design after a certified design
  ValidationOptions validation;
  bool write_artifacts = true;         // false: stop after validation (sweep points, simulate)
  std::string out_dir;                 // artifacts go here (created); empty: outputs/<name>
  ReportOptions report;
  // Called once, just before validation starts (the CLI prints a progress line; the library never
  // prints).
  std::function<void(const Design&)> on_validation_start;
};

// Artifacts above this size are refused (InvalidConfig) before anything is written.
inline constexpr std::size_t kMaxArtifactBytes = 64u << 20;  // 64 MiB

struct PipelineResult {
  RunStatus status = RunStatus::InternalError;
  // One line when status != Done: config errors "path = value: rule"; design outcomes without the
  // design name (the CLI prefixes it; sweep rows keep it as their reason).
  std::string message;
  bool designed = false;   // the design step returned (design below is filled)
  DesignResult design;
  std::optional<ValidationResult> validation;
  nlohmann::json report;   // report.json, once designed (built only with write_artifacts)
  std::string out_dir;     // where the artifacts went
  std::vector<std::string> files;  // written artifacts, in commit order
  int signal = 0;          // Interrupted: the signal number
};

// Runs the pass on a parsed config. Never throws (every failure is a status).
PipelineResult run_pipeline(const Config& config, const PipelineOptions& options = {});

// load_config(path), then run_pipeline. A file that cannot be read or parsed is InvalidConfig
// with the message "invalid config PATH: ...", as are config errors found later.
PipelineResult run_pipeline_file(const std::string& config_path, const PipelineOptions& options = {});

// The artifact names written by run_pipeline into out_dir, in commit order.
std::vector<std::string> artifact_names(const Design& design);

}  // namespace boostdesign
