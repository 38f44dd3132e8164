#include <gtest/gtest.h>

#include <ostream>

#include <cmath>
#include <cstdlib>
#include <string>

#include "tolerances.hpp"
#include "units.hpp"

using namespace boostdesign;

namespace {

struct Accepted {
  const char* text;
  Unit unit;
  double expected_si;  // the decimal value written with its exponent, as a C++ literal
};

// Readable test names in CTest instead of the parameter's raw bytes.
void PrintTo(const Accepted& a, std::ostream* os) { *os << '"' << a.text << '"'; }

class UnitsAccepted : public ::testing::TestWithParam<Accepted> {};

TEST_P(UnitsAccepted, ParsesToSi) {
  const Accepted& a = GetParam();
  const ParsedQuantity q = parse_quantity(a.text, a.unit);
  ASSERT_TRUE(q.ok()) << a.text << ": " << q.error;
  EXPECT_NEAR(q.value_si, a.expected_si, tol::kUnitStringRel * std::fabs(a.expected_si)) << a.text;
  // The compiler rounds the literal correctly, so an exact match shows ours does too.
  EXPECT_EQ(q.value_si, a.expected_si) << a.text;
}

INSTANTIATE_TEST_SUITE_P(
    EngineeringStrings, UnitsAccepted,
    ::testing::Values(
        Accepted{"1 mH", Unit::Henry, 1e-3}, Accepted{"1mH", Unit::Henry, 1e-3},
        Accepted{"22 \u00b5H", Unit::Henry, 22e-6},  // micro sign U+00B5
        Accepted{"50uF", Unit::Farad, 50e-6}, Accepted{"50 \u00b5F", Unit::Farad, 50e-6},  // U+00B5
        Accepted{"50 \u03bcF", Unit::Farad, 50e-6},  // Greek mu U+03BC
        Accepted{"470 nF", Unit::Farad, 470e-9}, Accepted{"3.3 pF", Unit::Farad, 3.3e-12},
        Accepted{"200 kHz", Unit::Hertz, 200e3}, Accepted{"2 MHz", Unit::Hertz, 2e6},
        Accepted{"1.5 GHz", Unit::Hertz, 1.5e9},
        Accepted{"10 \u03a9", Unit::Ohm, 10.0},  // capital omega U+03A9
        Accepted{"10 \u2126", Unit::Ohm, 10.0},  // ohm sign U+2126
        Accepted{"10 ohm", Unit::Ohm, 10.0}, Accepted{"2.2 M\u03a9", Unit::Ohm, 2.2e6},
        Accepted{"4.7 kohm", Unit::Ohm, 4.7e3}, Accepted{"50 m\u03a9", Unit::Ohm, 50e-3},
        Accepted{"450 V", Unit::Volt, 450.0}, Accepted{"-12 V", Unit::Volt, -12.0},
        Accepted{"20 A", Unit::Ampere, 20.0}, Accepted{"150 mA", Unit::Ampere, 0.15},
        Accepted{"50 ns", Unit::Second, 50e-9}, Accepted{"5e-8 s", Unit::Second, 5e-8},
        Accepted{"0.5 ms", Unit::Second, 0.5e-3}, Accepted{".5 ms", Unit::Second, 0.5e-3},
        Accepted{"1.25E+2 kHz", Unit::Hertz, 1.25e5}, Accepted{"40 1/s", Unit::PerSecond, 40.0},
        Accepted{"4e3 1/s", Unit::PerSecond, 4e3}, Accepted{"4000 s^-1", Unit::PerSecond, 4000.0},
        Accepted{"  1 mH  ", Unit::Henry, 1e-3}, Accepted{"2.5", Unit::None, 2.5},
        Accepted{"0 A", Unit::Ampere, 0.0}));

struct Rejected {
  const char* text;
  Unit unit;
  const char* rule_fragment;  // substring of the rule
};

void PrintTo(const Rejected& r, std::ostream* os) { *os << '"' << r.text << '"'; }

class UnitsRejected : public ::testing::TestWithParam<Rejected> {};

TEST_P(UnitsRejected, NamesTheRule) {
  const Rejected& r = GetParam();
  const ParsedQuantity q = parse_quantity(r.text, r.unit);
  ASSERT_FALSE(q.ok()) << r.text << " parsed to " << q.value_si;
  EXPECT_NE(q.error.find(r.rule_fragment), std::string::npos) << r.text << ": " << q.error;
}

INSTANTIATE_TEST_SUITE_P(
    BadStrings, UnitsRejected,
    ::testing::Values(
        Rejected{"1 mF", Unit::Henry, "unit \"mF\" is not H"},
        Rejected{"1 mF", Unit::Henry, "expected H with an optional SI prefix"},
        Rejected{"10 V", Unit::Ohm, "is not \u03a9"},
        Rejected{"200 kHz", Unit::PerSecond, "is not 1/s"},
        Rejected{"4 k1/s", Unit::PerSecond, "is not 1/s"},  // rates take no prefix
        Rejected{"1 mh", Unit::Henry, "is not H"},          // symbols are case-sensitive
        Rejected{"1 xH", Unit::Henry, "is not H"},
        Rejected{"1", Unit::Henry, "missing unit: expected H"},
        Rejected{"450", Unit::Volt, "missing unit"},
        Rejected{"mH", Unit::Henry, "must be a number"},
        Rejected{"", Unit::Henry, "must be a number"},
        Rejected{"abc", Unit::Volt, "must be a number"}, Rejected{"nan", Unit::Henry, "finite"},
        Rejected{"NaN H", Unit::Henry, "finite"}, Rejected{"inf", Unit::Volt, "finite"},
        Rejected{"-Infinity V", Unit::Volt, "finite"}, Rejected{"1e999 V", Unit::Volt, "finite"},
        Rejected{"1e400 kV", Unit::Volt, "finite"},
        Rejected{"2.5 V", Unit::None, "without a unit"}));

TEST(Units, UnderflowReadsAsZeroNotAsAnError) {
  // 1e-400 is below the smallest subnormal: it rounds to 0 (and then fails "> 0" rules).
  const ParsedQuantity q = parse_quantity("1e-400 H", Unit::Henry);
  ASSERT_TRUE(q.ok()) << q.error;
  EXPECT_EQ(q.value_si, 0.0);
}

TEST(Units, FormatNumberReadsBackExactly) {
  for (double v : {1e-3, 50e-6, 5e-8, 450.0, 1.0 / 3.0, -2.2e6, 0.1 + 0.2, 4.9e-324}) {
    const std::string s = format_number(v);
    EXPECT_EQ(std::strtod(s.c_str(), nullptr), v) << s;
  }
  EXPECT_EQ(format_number(450.0), "450");
  EXPECT_EQ(format_number(1e-3), "0.001");
}

TEST(Units, SymbolsAreTheCanonicalSpellings) {
  EXPECT_STREQ(unit_symbol(Unit::Henry), "H");
  EXPECT_STREQ(unit_symbol(Unit::Ohm), "\u03a9");
  EXPECT_STREQ(unit_symbol(Unit::PerSecond), "1/s");
  EXPECT_STREQ(unit_symbol(Unit::None), "");
  // Each canonical symbol parses back as its own unit.
  for (Unit u : {Unit::Henry, Unit::Farad, Unit::Ohm, Unit::Volt, Unit::Ampere, Unit::Second,
                 Unit::Hertz, Unit::PerSecond}) {
    const ParsedQuantity q = parse_quantity(std::string("3 ") + unit_symbol(u), u);
    ASSERT_TRUE(q.ok()) << unit_symbol(u) << ": " << q.error;
    EXPECT_EQ(q.value_si, 3.0);
  }
}

}  // namespace
