// Irradiance CSVs: any bytes give a profile (times increasing, G within [0, 1500] W/m²) or a
// ConfigError. The bytes go through a file, as `simulate --irradiance` reads them.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

#include "boostdesign/scenario.hpp"
#include "fuzz_scratch.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace bd = boostdesign;
  static const std::string path = bd::fuzz::scratch_dir() + "/irradiance.csv";
  bd::fuzz::write(path, data, size);
  try {
    const bd::IrradianceProfile p = bd::load_irradiance_csv(path, 1e-3);
    for (std::size_t i = 0; i < p.t_s.size(); ++i) {
      if (i > 0 && !(p.t_s[i] > p.t_s[i - 1])) __builtin_trap();
      if (!(p.G_W_m2[i] >= 0.0 && p.G_W_m2[i] <= 1500.0)) __builtin_trap();
    }
    const double G = p.value(0.5 * (p.t_s.front() + p.t_s.back()));
    if (!(G >= 0.0 && G <= 1500.0)) __builtin_trap();
  } catch (const bd::ConfigError&) {
  }
  return 0;
}
