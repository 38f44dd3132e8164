#include "boostdesign/pipeline.hpp"

#include <cstdio>
#include <exception>
#include <stdexcept>

#include "boostdesign/codegen.hpp"
#include "cycle_model.hpp"
#include "interrupt.hpp"
#include "io.hpp"

namespace boostdesign {

const char* to_string(RunStatus s) {
  switch (s) {
    case RunStatus::Done: return "done";
    case RunStatus::ValidationFailed: return "validation_failed";
    case RunStatus::InvalidConfig: return "invalid_config";
    case RunStatus::Infeasible: return "infeasible";
    case RunStatus::SolverFailure: return "solver_failure";
    case RunStatus::DesignRefused: return "design_refused";
    case RunStatus::OutputError: return "output_error";
    case RunStatus::Interrupted: return "interrupted";
    case RunStatus::InternalError: return "error";
  }
  return "error";
}

std::vector<std::string> artifact_names(const Design& d) {
  return {params_header_name(d), controller_header_name(d), kExampleMainName, "report.json", "design.json"};
}

namespace {

std::string size_text(std::size_t bytes) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3g MiB", static_cast<double>(bytes) / (1u << 20));
  return buf;
}

// The steps after a certified design. Throws ConfigError (a bound or rule), Interrupted,
// OutputError; std::invalid_argument is a codegen refusal.
void finish(PipelineResult& r, const PipelineOptions& o) {
  const Design& d = r.design.design;
  if (!d.lmi.certificate.valid) {
    r.status = RunStatus::SolverFailure;
    r.message = "the emitted P fails its certificate (DESIGN.md \u00a73)";
    return;
  }
  // The fit check (docs/firmware.md "Does it fit"): before validation, which would be wasted.
  const FitCheck fit = check_fit(d, cycle_budget(d));
  if (fit.checked && !fit.fits) {
    char clock[48];
    std::snprintf(clock, sizeof clock, "%.6g Hz", d.config.firmware.core_clock_Hz);
    throw ConfigError("firmware.core_clock", clock, fit.message);
  }
  bool validated_ok = true;
  if (o.validate) {
    if (o.on_validation_start) o.on_validation_start(d);
    r.validation = validate_design(d, o.validation);
    throw_if_interrupted();
    if (o.write_artifacts) r.report["validation"] = validation_json(*r.validation);
    validated_ok = r.validation->pass;
  }
  if (o.write_artifacts) {
    // Everything is rendered before anything touches the disk: a refusal (codegen) or a size
    // bound leaves no folder and no file behind.
    const std::vector<std::string> names = artifact_names(d);
    auto too_big = [&](std::size_t i, std::size_t bytes) {
      if (bytes <= kMaxArtifactBytes) return false;
      r.status = RunStatus::InvalidConfig;
      r.message = names[i] + " would be " + std::to_string(bytes) + " bytes: every output is limited to " +
                  std::to_string(kMaxArtifactBytes) + " bytes (" + size_text(kMaxArtifactBytes) + ")";
      return true;
    };
    // design.json first: the config is the only input that can make an output huge, so its bound
    // is checked before the generators (which hash the same config) run on it.
    std::string design_json = resolved_config(d.config).dump(2) + "\n";
    if (too_big(names.size() - 1, design_json.size())) return;
    std::vector<std::string> texts;
    try {
      texts.push_back(params_header(d, d.config.firmware.precision));
      texts.push_back(controller_header(d, d.config.firmware.precision));
      texts.push_back(example_main(d));
    } catch (const std::invalid_argument& e) {
      r.status = RunStatus::DesignRefused;
      r.message = e.what();
      return;
    }
    texts.push_back(r.report.dump(2) + "\n");
    texts.push_back(std::move(design_json));
    for (std::size_t i = 0; i < texts.size(); ++i)
      if (too_big(i, texts[i].size())) return;
    r.out_dir = o.out_dir.empty() ? "outputs/" + d.config.name : o.out_dir;
    make_directories(r.out_dir);
    AtomicFileSet files;
    for (std::size_t i = 0; i < texts.size(); ++i) files.stage(r.out_dir + "/" + names[i], texts[i]);
    files.commit();
    for (const std::string& n : names) r.files.push_back(r.out_dir + "/" + n);
  }
  if (validated_ok) {
    r.status = RunStatus::Done;
  } else {
    r.status = RunStatus::ValidationFailed;
    r.message = "validation failed: " + r.validation->reason;
  }
}

}  // namespace

PipelineResult run_pipeline(const Config& config, const PipelineOptions& o) {
  PipelineResult r;
  try {
    Config cfg = config;
    if (o.precision) cfg.firmware.precision = *o.precision;
    r.design = synthesize(cfg);
    r.designed = true;
    if (o.write_artifacts) r.report = design_report(r.design, o.report);  // sweep points skip the JSON
    switch (r.design.status) {
      case DesignStatus::Done: finish(r, o); break;
      case DesignStatus::Infeasible: r.status = RunStatus::Infeasible; break;
      case DesignStatus::SolverFailure: r.status = RunStatus::SolverFailure; break;
    }
    if (r.design.status != DesignStatus::Done) r.message = r.design.message;
  } catch (const ConfigError& e) {
    r.status = RunStatus::InvalidConfig;
    r.message = e.what();
  } catch (const Interrupted& e) {
    r.status = RunStatus::Interrupted;
    r.signal = e.signal;
    r.message = e.what();
  } catch (const OutputError& e) {
    r.status = RunStatus::OutputError;
    r.message = e.what();
  } catch (const std::exception& e) {
    r.status = RunStatus::InternalError;
    r.message = std::string("internal error: ") + e.what();
  }
  return r;
}

PipelineResult run_pipeline_file(const std::string& path, const PipelineOptions& o) {
  PipelineResult r;
  try {
    const Config cfg = load_config(path);
    r = run_pipeline(cfg, o);
  } catch (const ConfigError& e) {
    r.status = RunStatus::InvalidConfig;
    r.message = e.what();
  } catch (const std::exception& e) {
    r.status = RunStatus::InternalError;
    r.message = std::string("internal error: ") + e.what();
  }
  // One line: file-level errors already start with the path, field errors get it prepended.
  if (r.status == RunStatus::InvalidConfig)
    r.message = "invalid config " + (r.message.rfind(path, 0) == 0 ? r.message : path + ": " + r.message);
  return r;
}

}  // namespace boostdesign
