// Helpers shared by the code-generation tests: designs from the bundled configs, a private
// temporary directory, writing the generated files, and running a compiler as a child process.
#pragma once

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "boostdesign/codegen.hpp"
#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"
#include "cli_runner.hpp"

namespace boostdesign::testing {

inline std::string source_path(const std::string& rel) { return std::string(BOOSTDESIGN_SOURCE_DIR) + "/" + rel; }

inline void write_text(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

// A synthesized design, cached per config text (synthesis is deterministic).
inline const Design& design_from_json(const std::string& json_text) {
  static std::map<std::string, Design> cache;
  auto it = cache.find(json_text);
  if (it == cache.end()) {
    const DesignResult r = synthesize(parse_config(nlohmann::json::parse(json_text)));
    if (r.status != DesignStatus::Done) throw std::runtime_error("synthesis failed: " + r.message);
    it = cache.emplace(json_text, r.design).first;
  }
  return it->second;
}
inline const Design& design_from_config(const std::string& config_file) {
  return design_from_json(slurp(source_path("configs/" + config_file)));
}

// A fresh private directory (mkdtemp), removed when the object goes out of scope unless
// BOOSTDESIGN_KEEP_TEMP is set (to inspect generated files after a failure).
class TempDir {
 public:
  explicit TempDir(const std::string& tag) {
    std::string templ = (std::filesystem::temp_directory_path() / ("bd_codegen_" + tag + "_XXXXXX")).string();
    std::vector<char> buf(templ.begin(), templ.end());
    buf.push_back('\0');
    if (!mkdtemp(buf.data())) throw std::runtime_error("mkdtemp failed for " + templ);
    path_ = buf.data();
  }
  ~TempDir() {
    if (!std::getenv("BOOSTDESIGN_KEEP_TEMP")) {
      std::error_code ec;
      std::filesystem::remove_all(path_, ec);
    }
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

// Writes <name>_params.h, <name>_controller.h and example_main.c into dir.
inline void write_generated(const Design& d, Precision precision, const std::string& dir) {
  write_text(dir + "/" + params_header_name(d), params_header(d, precision));
  write_text(dir + "/" + controller_header_name(d), controller_header(d, precision));
  write_text(dir + "/" + kExampleMainName, example_main(d));
}

// dut.h: includes the design's controller and maps the DUT_* names used by the consumer sources
// in tests/codegen/ to its prefixed symbols.
inline std::string dut_header(const Design& d) {
  const std::string id = c_identifier(d.config.name), p = "bd_" + id;
  std::string P = "BD_";
  for (const char ch : id) P += static_cast<char>(std::toupper(static_cast<unsigned char>(ch)));
  return "/* Written by the test: the design under test. */\n#include \"" + controller_header_name(d) +
         "\"\n#define DUT_STATE " + p + "_state\n#define DUT_INIT " + p + "_init\n#define DUT_STEP " + p +
         "_step\n#define DUT_STEP_FAST " + p + "_step_fast\n#define DUT_STEP_SLOW " + p +
         "_step_slow\n#define DUT_ESTIMATE " + p + "_estimate\n#define DUT_LIT " + P + "_LIT\n#define DUT_VIN_NOMINAL " +
         p + "_vin_nominal_V\n#define DUT_ILOAD_NOMINAL " + p + "_iload_nominal_A\n#define DUT_VO_REF " + p +
         "_vo_ref_V\n#define DUT_IL_NOMINAL " + P + "_LIT(" + c_real_literal(d.x_star(0)) + ")\n";
}

// The generated files, dut.h and the consumer sources of tests/codegen/ in dir.
inline void write_consumer(const Design& d, Precision precision, const std::string& dir) {
  write_generated(d, precision, dir);
  write_text(dir + "/dut.h", dut_header(d));
  for (const char* src : {"consumer_main.c", "consumer_second.c", "step_only.c", "split_only.c", "trajectory_main.c"})
    write_text(dir + "/" + src, slurp(source_path(std::string("tests/codegen/") + src)));
}

struct CommandResult {
  int exit_code = -1;
  std::string output;  // stdout and stderr together
};

// Runs a shell command, capturing its output in a file of `dir`.
inline CommandResult run_command(const std::string& cmd, const std::string& dir) {
  const std::string log = dir + "/.command_output";
  const int status = std::system((cmd + " >'" + log + "' 2>&1").c_str());
  CommandResult r;
  r.exit_code = (status != -1 && WIFEXITED(status)) ? WEXITSTATUS(status) : -1;
  r.output = slurp(log);
  std::filesystem::remove(log);
  return r;
}

// True when `tool` is found on PATH.
inline bool on_path(const std::string& tool) {
  return std::system(("command -v '" + tool + "' >/dev/null 2>&1").c_str()) == 0;
}

// The strict warning set of issue 4 for a consumer of the generated code, plus a few more that
// catch real portability problems. -Werror: any warning fails the build.
inline std::string strict_flags(bool c_language) {
  std::string f =
      "-Wall -Wextra -Wpedantic -Werror -Wconversion -Wdouble-promotion -Wmissing-field-initializers "
      "-Wshadow -Wfloat-equal -Wundef -Wcast-qual -Wsign-conversion";
  if (c_language) f += " -Wstrict-prototypes -Wold-style-definition -Wmissing-prototypes";
  return f;
}

// -DBD_REAL=... overrides for a precision different from the header's default.
inline std::string precision_override(Precision p) {
  return p == Precision::Float ? "-DBD_REAL=float -DBD_REAL_IS_FLOAT=1" : "-DBD_REAL=double -DBD_REAL_IS_FLOAT=0";
}

inline const char* precision_name(Precision p) { return p == Precision::Float ? "float" : "double"; }

// Configs exercising every generator branch: the paper (constant model, 9×5 grid), a
// polynomial exo-model (m = 4), r = 3 filters, and a second-order polynomial (m = 6), a
// fixed iLoad (one grid node on that axis), a fixed h and f_ctrl = 4 MHz.
inline std::string paper_json_variant(const std::string& name, const std::string& estimator,
                                      const std::string& iload, const std::string& extra) {
  return std::string("{\"name\": \"") + name +
         "\", \"circuit\": {\"L\": 1e-3, \"C\": 50e-6, \"Ro\": 10, "
         "\"vin\": {\"nominal\": 350, \"min\": 300, \"max\": 400}, \"iload\": " +
         iload + ", \"vo_ref\": 450}, \"controller\": {\"alpha\": 40, \"fs\": 200e3}, \"estimator\": " +
         estimator + extra + "}";
}
inline std::vector<std::string> variant_configs() {
  return {
      slurp(source_path("configs/paper.json")),
      slurp(source_path("configs/polynomial.json")),
      paper_json_variant("r3_filters", R"({"model": "constant", "lambda": 4000, "gamma": 2.5, "r": 3})",
                         R"({"nominal": 0, "min": 0, "max": 20})", ""),
      paper_json_variant("fixed_load2", R"({"model": "polynomial", "order": 2, "lambda": 4000, "gamma": 2.5, "r": 1})",
                         R"({"nominal": 5, "min": 5, "max": 5})",
                         R"(, "simulation": {"h_scheduled": false}, "firmware": {"f_ctrl": "8 MHz"})"),
  };
}

}  // namespace boostdesign::testing
