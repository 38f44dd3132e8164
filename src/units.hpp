// Engineering quantities written as text ("1 mH", "50 µF", "200 kHz"), as accepted by the
// config loader for every field with a unit, and shortest round-trip number printing.
#pragma once

#include <string>
#include <string_view>

namespace boostdesign {

// The unit a config field is expressed in. Values are always stored in the SI base unit.
enum class Unit {
  None,       // dimensionless: only plain numbers
  Henry,      // H
  Farad,      // F
  Ohm,        // Ω (also written "ohm")
  Volt,       // V
  Ampere,     // A
  Second,     // s
  Hertz,      // Hz
  PerSecond,  // 1/s (rates such as α and λ; no SI prefix, "ms^-1" would be ambiguous)
};

// Canonical symbol ("H", "Ω", "1/s"; "" for Unit::None).
const char* unit_symbol(Unit unit);

// Result of parsing a quantity: value in SI, or a rule describing why the text was rejected.
struct ParsedQuantity {
  double value_si = 0.0;
  std::string error;  // empty on success; otherwise the violated rule, e.g. "unit mF is not H ..."
  bool ok() const { return error.empty(); }
};

// Parses "<number>[ ]<prefix><unit>": a decimal number (optional sign, fraction, exponent),
// optional whitespace, an optional SI prefix p n u µ μ m k M G and the unit's symbol.
// The prefix is folded into the decimal exponent before conversion, so "50 µF" gives
// exactly the double nearest to 50e-6. Rejects a missing or wrong unit, "nan"/"inf" and
// values that overflow to infinity.
ParsedQuantity parse_quantity(std::string_view text, Unit unit);

// Shortest text that reads back to the same double ("0.001", "5e-08", "450").
std::string format_number(double value);
// The same text written at first (at most kNumberChars characters); returns its end.
inline constexpr int kNumberChars = 32;
char* write_number(char* first, double value);

}  // namespace boostdesign
