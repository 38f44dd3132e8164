#include "units.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <string>
#include <system_error>
#include <vector>

namespace boostdesign {

namespace {

struct Prefix {
  std::string_view text;
  int exponent;  // power of ten
};

// SI prefixes accepted in config strings; both micro signs (U+00B5, U+03BC) and ASCII "u".
constexpr std::array<Prefix, 9> kPrefixes{{{"p", -12},
                                           {"n", -9},
                                           {"u", -6},
                                           {"\u00b5", -6},
                                           {"\u03bc", -6},
                                           {"m", -3},
                                           {"k", 3},
                                           {"M", 6},
                                           {"G", 9}}};

// Every spelling of a unit that the loader accepts (the first is the canonical symbol).
std::vector<std::string_view> spellings(Unit unit) {
  switch (unit) {
    case Unit::None:
      return {};
    case Unit::Henry:
      return {"H"};
    case Unit::Farad:
      return {"F"};
    case Unit::Ohm:
      return {"\u03a9", "\u2126", "ohm", "Ohm", "ohms"};
    case Unit::Volt:
      return {"V"};
    case Unit::Ampere:
      return {"A"};
    case Unit::Second:
      return {"s"};
    case Unit::Hertz:
      return {"Hz"};
    case Unit::PerSecond:
      return {"1/s", "s^-1"};
  }
  return {};
}

// A rate written "ms^-1" reads as both 1/(ms) and m·(1/s): rates take no prefix.
bool takes_prefix(Unit unit) { return unit != Unit::PerSecond && unit != Unit::None; }

const char* example(Unit unit) {
  switch (unit) {
    case Unit::None:
      return "2.5";
    case Unit::Henry:
      return "1 mH";
    case Unit::Farad:
      return "50 \u00b5F";
    case Unit::Ohm:
      return "10 \u03a9";
    case Unit::Volt:
      return "450 V";
    case Unit::Ampere:
      return "20 A";
    case Unit::Second:
      return "50 ns";
    case Unit::Hertz:
      return "200 kHz";
    case Unit::PerSecond:
      return "40 1/s";
  }
  return "";
}

std::string expected(Unit unit) {
  std::string s = std::string("expected ") + unit_symbol(unit);
  if (takes_prefix(unit)) s += " with an optional SI prefix p n u \u00b5 m k M G";
  return s + " (e.g. \"" + example(unit) + "\")";
}

bool is_space(char c) { return c == ' ' || c == '\t'; }
bool is_digit(char c) { return c >= '0' && c <= '9'; }

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_space(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_space(s.back())) s.remove_suffix(1);
  return s;
}

bool starts_with_ci(std::string_view s, std::string_view word) {
  if (s.size() < word.size()) return false;
  for (std::size_t i = 0; i < word.size(); ++i) {
    const char c = s[i] >= 'A' && s[i] <= 'Z' ? static_cast<char>(s[i] - 'A' + 'a') : s[i];
    if (c != word[i]) return false;
  }
  return true;
}

// Power of ten of the prefix that turns `text` into a spelling of `unit`, if any.
bool match_unit(std::string_view text, Unit unit, int& exponent) {
  const auto names = spellings(unit);
  for (auto name : names) {
    if (text == name) {
      exponent = 0;
      return true;
    }
  }
  if (!takes_prefix(unit)) return false;
  for (const Prefix& p : kPrefixes) {
    if (text.size() <= p.text.size() || text.substr(0, p.text.size()) != p.text) continue;
    for (auto name : names) {
      if (text.substr(p.text.size()) == name) {
        exponent = p.exponent;
        return true;
      }
    }
  }
  return false;
}

ParsedQuantity failure(std::string rule) {
  ParsedQuantity q;
  q.error = std::move(rule);
  return q;
}

}  // namespace

const char* unit_symbol(Unit unit) {
  switch (unit) {
    case Unit::None:
      return "";
    case Unit::Henry:
      return "H";
    case Unit::Farad:
      return "F";
    case Unit::Ohm:
      return "\u03a9";
    case Unit::Volt:
      return "V";
    case Unit::Ampere:
      return "A";
    case Unit::Second:
      return "s";
    case Unit::Hertz:
      return "Hz";
    case Unit::PerSecond:
      return "1/s";
  }
  return "";
}

ParsedQuantity parse_quantity(std::string_view text, Unit unit) {
  const std::string_view s = trim(text);
  std::size_t i = 0;
  const bool negative = i < s.size() && s[i] == '-';
  if (i < s.size() && (s[i] == '+' || s[i] == '-')) ++i;
  if (starts_with_ci(s.substr(i), "nan") || starts_with_ci(s.substr(i), "inf"))
    return failure("must be a finite number");

  // Decimal mantissa: digits with an optional fraction, at least one digit.
  const std::size_t mantissa_begin = i;
  std::size_t digits = 0;
  while (i < s.size() && is_digit(s[i])) {
    ++i;
    ++digits;
  }
  if (i < s.size() && s[i] == '.') {
    ++i;
    while (i < s.size() && is_digit(s[i])) {
      ++i;
      ++digits;
    }
  }
  if (digits == 0) return failure("must be a number, optionally with a unit: " + expected(unit));
  const std::string_view mantissa = s.substr(mantissa_begin, i - mantissa_begin);

  // Optional exponent; only taken when digits follow, so "1 e" is not half-read.
  long exponent = 0;
  if (i < s.size() && (s[i] == 'e' || s[i] == 'E')) {
    std::size_t j = i + 1;
    const bool exp_negative = j < s.size() && s[j] == '-';
    if (j < s.size() && (s[j] == '+' || s[j] == '-')) ++j;
    if (j < s.size() && is_digit(s[j])) {
      while (j < s.size() && is_digit(s[j])) {
        if (exponent < 100000) exponent = exponent * 10 + (s[j] - '0');
        ++j;
      }
      if (exp_negative) exponent = -exponent;
      i = j;
    }
  }

  const std::string_view unit_text = trim(s.substr(i));
  int prefix_exponent = 0;
  if (unit == Unit::None) {
    if (!unit_text.empty()) return failure("must be a plain number without a unit");
  } else if (unit_text.empty()) {
    return failure("missing unit: " + expected(unit));
  } else if (!match_unit(unit_text, unit, prefix_exponent)) {
    return failure("unit \"" + std::string(unit_text) + "\" is not " + unit_symbol(unit) + ": " +
                   expected(unit));
  }

  // Fold the prefix into the exponent so the conversion rounds once, correctly.
  const std::string decimal = std::string(negative ? "-" : "") + std::string(mantissa) + "e" +
                              std::to_string(exponent + prefix_exponent);
  double value = 0.0;
  const auto result = std::from_chars(decimal.data(), decimal.data() + decimal.size(), value);
  if (result.ec == std::errc::result_out_of_range) {
    // Underflow is reported the same way by from_chars; only overflow is an error.
    if (exponent + prefix_exponent > 0) return failure("must be a finite number");
    value = negative ? -0.0 : 0.0;
  } else if (result.ec != std::errc() || !std::isfinite(value)) {
    return failure("must be a finite number");
  }
  ParsedQuantity q;
  q.value_si = value;
  return q;
}

char* write_number(char* first, double value) {
  return std::to_chars(first, first + kNumberChars, value).ptr;  // shortest round trip: 24 at most
}

std::string format_number(double value) {
  std::array<char, kNumberChars> buf{};
  return std::string(buf.data(), write_number(buf.data(), value));
}

}  // namespace boostdesign
