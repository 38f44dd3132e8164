// Sweep files: any bytes give a SweepSpec (whose first and last points build) or a
// ConfigError. A base given as a path is skipped: the fuzzer must not read the machine's files.
#include <cstddef>
#include <cstdint>
#include <string>

#include "boostdesign/sweep.hpp"
#include "json_reader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace bd = boostdesign;
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const nlohmann::ordered_json doc = bd::input::parse_ordered_json(text, "fuzz.json");
    if (doc.is_object() && doc.contains("base") && doc["base"].is_string()) return 0;
    const bd::SweepSpec spec = bd::parse_sweep(doc, "", "fuzz.json", "fuzz");
    const std::uint64_t n = bd::point_count(spec);
    for (const std::uint64_t id : {std::uint64_t{0}, n - 1}) {
      const nlohmann::json cfg = bd::point_config(spec, bd::sweep_point(spec, id));
      try {
        bd::parse_config(cfg);
      } catch (const bd::ConfigError&) {  // an invalid point is a result, not an error
      }
    }
    bd::result_columns(spec);
    bd::sweep_fingerprint(spec);
  } catch (const bd::ConfigError&) {
  }
  return 0;
}
