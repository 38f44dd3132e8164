// Config loading: any bytes give a Config or a ConfigError, never a crash, a hang or a leak;
// an accepted config survives its resolved form (parse_config(resolved_config(c)) loads).
#include <cstddef>
#include <cstdint>
#include <string>

#include "boostdesign/config.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  boostdesign::Config cfg;
  try {
    cfg = boostdesign::parse_config_text(text, "fuzz.json");
  } catch (const boostdesign::ConfigError&) {
    return 0;
  }
  try {
    boostdesign::parse_config(boostdesign::resolved_config(cfg));
  } catch (const boostdesign::ConfigError&) {
    __builtin_trap();  // the resolved config of an accepted one must load
  }
  return 0;
}
