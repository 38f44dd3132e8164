// C code generation for firmware (issue 2 "Outputs", issue 4; STYLE.md items 4–9).
//
// Three files per design, all C99 and C++ (C++11 and later) compatible, header-only,
// heap-free, libm-free and division-free at run time:
//   <name>_params.h      flat `static const BD_REAL` tables (P, P·D, κ, θ, x* coefficients,
//                        the h schedule, the discretised estimator) and dimension macros;
//   <name>_controller.h  the controller: bd_<name>_state, _init, _step, _estimate;
//   example_main.c       the call sequence in a control interrupt.
// Literals are printed so that they read back exactly (shortest round-trip text of the
// double), wrapped in BD_<NAME>_LIT(x), which appends `f` when the header is built for float.
// Same Design ⇒ byte-identical text (no timestamps; the banner carries the tool version
// BOOSTDESIGN_VERSION and the hash of the fully resolved config).
#pragma once

#include <Eigen/Dense>
#include <string>

#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"

namespace boostdesign {

// "paper" → "paper": the design name as a C identifier fragment (letters, digits, '_';
// anything else becomes '_', upper case is lowered). Symbols are bd_<id>_*, macros BD_<ID>_*.
// A name with capitals gets its case pattern as a decimal prefix ("Paper" → "1_paper"), so names
// that differ only in case never share symbols, macros or include guards.
std::string c_identifier(const std::string& design_name);

// FNV-1a 64-bit hash of resolved_config(design.config).dump() as "fnv1a64:<16 hex digits>".
std::string config_hash(const Design& design);
// FNV-1a 64 of any byte string (exposed for tests).
unsigned long long fnv1a64(const std::string& bytes);

// The firmware control rate 1/T of the design's realization (config firmware.f_ctrl, one rate
// with the simulated controller).
double control_rate_Hz(const Design& design);
// Lower bound on p̂1 where the controller evaluates x*(p̂): 0.01 · vin.min (V), from the
// realization. Keeps iL* finite while p̂ converges and makes the division-free comparison
// v·s ≶ ±v·h (v = max(p̂1, floor) > 0) equivalent to s ≶ ±h.
double p1_floor_V(const Design& design);

// Shortest text that reads back as exactly `value` with strtod and, as a float literal, as
// exactly (float)value with strtof; always contains '.' or an exponent so that an `f`
// suffix makes a valid C literal. The sign is part of the text. Throws
// std::invalid_argument for NaN or infinity.
std::string c_real_literal(double value);

// File names the CLI writes (in the output directory).
std::string params_header_name(const Design& design);      // "<name>_params.h"
std::string controller_header_name(const Design& design);  // "<name>_controller.h"
inline constexpr const char* kExampleMainName = "example_main.c";

// The generated text. `precision` sets the scalar type the header defaults to (BD_REAL);
// a consumer may override it by defining BD_REAL and BD_REAL_IS_FLOAT before the include.
// Throws std::invalid_argument for a design the generator cannot represent (non-uniform
// h grid, non-finite numbers, vin.min ≤ 0).
std::string params_header(const Design& design, Precision precision);
std::string controller_header(const Design& design, Precision precision);
std::string example_main(const Design& design);

}  // namespace boostdesign
