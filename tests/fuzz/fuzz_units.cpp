// The unit-string parser: any text, any unit, gives a finite SI value or a rule; a value
// printed by format_number reads back to the same double.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "units.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  namespace bd = boostdesign;
  if (size == 0) return 0;
  const auto unit = static_cast<bd::Unit>(data[0] % 9);  // the 9 Unit values
  const std::string_view text(reinterpret_cast<const char*>(data + 1), size - 1);
  const bd::ParsedQuantity q = bd::parse_quantity(text, unit);
  if (q.ok()) {
    if (!std::isfinite(q.value_si)) __builtin_trap();
    const std::string printed = bd::format_number(q.value_si);
    const bd::ParsedQuantity back = bd::parse_quantity(printed + " " + bd::unit_symbol(unit), unit);
    if (unit != bd::Unit::None && (!back.ok() || back.value_si != q.value_si)) __builtin_trap();
  } else if (q.error.empty()) {
    __builtin_trap();
  }
  return 0;
}
