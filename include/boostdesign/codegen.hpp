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

namespace codegen_defaults {
// Firmware control-rate rule (min_control_rate_Hz): at least this many controller samples per
// switching period, i.e. 5 per half period. A sampled hysteresis crosses its threshold late by
// up to one sample; with N samples per period s moves ≈ 4h/N per sample, so every half period
// is lengthened by at most 4/N of itself (the realised fs is ≥ fs/(1 + 4/N), ≈ fs/(1 + 2/N) on
// average). Below N = 10 the band is crossed in fewer than five samples and the switching
// frequency is set by the sampling grid rather than by h: h-scheduling stops meaning anything.
inline constexpr int kMinSamplesPerSwitchingPeriod = 10;
}  // namespace codegen_defaults

// "paper" → "paper": the design name as a C identifier fragment (letters, digits, '_';
// anything else becomes '_', upper case is lowered). Symbols are bd_<id>_*, macros BD_<ID>_*.
// A name with capitals gets its case pattern as a decimal prefix ("Paper" → "1_paper"), so names
// that differ only in case never share symbols, macros or include guards.
std::string c_identifier(const std::string& design_name);

// FNV-1a 64-bit hash of resolved_config(design.config).dump() as "fnv1a64:<16 hex digits>".
std::string config_hash(const Design& design);
// FNV-1a 64 of any byte string (exposed for tests).
unsigned long long fnv1a64(const std::string& bytes);

// The firmware control rate: config firmware.f_ctrl_Hz, or the simulation rate 1/Ts when
// unset (0), or 100·fs when that is unset too (DESIGN.md §6).
double control_rate_Hz(const Design& design);
// Lower bound on p̂1 where the controller evaluates x*(p̂) = [(c0 + c1 p̂2) / p̂1, vo*]:
// 0.01 · vin.min (V). Keeps iL* finite while p̂ converges and makes the division-free
// comparison v·s ≶ ±v·h (v = max(p̂1, floor) > 0) equivalent to s ≶ ±h. The same rule as
// SwitchingController (controller.hpp); a test checks that they agree.
double p1_floor_V(const Design& design);
// The lowest firmware control rate that still resolves the hysteresis:
// kMinSamplesPerSwitchingPeriod · fs_target (see the rule above).
double min_control_rate_Hz(const Design& design);

// The filtered estimator of DESIGN.md §5 as one linear system in the state
//   ξ = [ζ̂ (m); η (2); z_2 (2); …; z_r (2)]   (n = m + 2r),
//   ξ' = F ξ + B_σ x,   p̂ = H ξ + J x,
// with A_σ at the nominal Ro, and its exact zero-order-hold discretisation for a period T
// (x and σ held over the period):
//   ξ_{k+1} = ξ_k + (Φ - I) ξ_k + Γ_σ x_k,   Φ = e^{FT},  Γ_σ = ∫_0^T e^{Fτ} dτ B_σ.
// Φ - I is kept instead of Φ because Φ ≈ I at firmware rates: in float the increment form keeps
// the full relative precision of the small entries. init_p, init_x give the state the firmware
// starts from at its first sample: ξ_0 = init_p p̂_0 + init_x x_0 (ζ̂ = C_p⁺ p̂_0, z_1 = 0).
// The filtered estimator of this design (filtered_estimator_realization, estimator.hpp).
EstimatorRealization estimator_realization(const Design& design);

struct DiscreteEstimator {
  double period_s = 0.0;
  Eigen::MatrixXd Phi_minus_I;  // n×n, e^{FT} - I
  Eigen::MatrixXd Gamma0;       // n×2
  Eigen::MatrixXd Gamma1;       // n×2
};
// Computed as e^{MT} - I of the augmented M = [[F, B0, B1], [0, 0, 0]] (Van Loan: its first
// block row is [Φ - I, Γ0, Γ1]) by a Taylor series on MT/2^s (‖·‖∞ ≤ 1/8) and s squarings
// E ← E² + 2E: every entry of Φ - I keeps its relative accuracy (forming e^{MT} and subtracting
// I, or Padé followed by F Ψ, loses digits on the stiff high-gain polynomial estimators).
DiscreteEstimator discretize_estimator(const EstimatorRealization& est, double period_s);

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
