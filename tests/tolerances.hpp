// Test tolerances in one place (STYLE.md item 11), chosen by precision and method.
#pragma once

namespace boostdesign::tol {
// Closed-form algebra in double precision (equilibria, residuals, pole placement by formula).
inline constexpr double kAlgebraRel = 1e-12;
// A closed form written out by hand in the test against the library's own evaluation of it (h of
// DESIGN.md §4): the same products in another order, entries 1e3…1e4 whose sums partly cancel
// (w'b0 against w'b1), so agreement to ~1e-13 measured; 1e-10 leaves room for other circuits.
inline constexpr double kHandFormulaRel = 1e-10;
// Eigenvalues of repeated-root pole placement: a root of multiplicity m is only
// determined to ~eps^(1/m) relative, so m ≤ 3 gives ~5e-6.
inline constexpr double kRepeatedPoleRel = 1e-4;
// A root of multiplicity m moves by ~δ^(1/m) under a relative perturbation δ of the matrix;
// repeated-pole checks use λ·kPolePerturbation^(1/m) (the characteristic polynomial check is tight).
inline constexpr double kPolePerturbation = 1e-10;
// Two independent solvers (Ipopt, NLopt) converging to the same analytic center, relative
// Frobenius distance of their P: both stop at a squared Newton decrement ≤ 1e-16, so
// ‖x - x*‖ ≲ 1e-8 in the barrier's Hessian norm. Measured 6.6e-10 (paper), 5.4e-11
// (ev_400to800), 1.3e-13 (ro_range): 1e-8 is 15× the worst.
inline constexpr double kSolverAgreementRel = 1e-8;
// ᾱ of the paper circuit (Table I), measured: the bisection's bracket is [850.8453, 850.8530]
// 1/s. The reported lower end is within the bisection's relative width 1e-5 (≈ 0.0085 1/s) of
// the true ᾱ, so 850.85 ± 0.01 holds whatever the bisection's path.
inline constexpr double kPaperAlphaMax = 850.85;
inline constexpr double kPaperAlphaMaxAbs = 0.01;
// ᾱ bisection accuracy required by the issue.
inline constexpr double kAlphaMaxRel = 1e-3;
// Monte Carlo statistics (sweeps): an estimate must lie within this many standard errors of its
// exact value; 5 σ gives a false alarm probability of about 6e-7 per check.
inline constexpr double kStatisticalSigmas = 5.0;
}  // namespace boostdesign::tol

// Code generation (tests/test_codegen*.cpp).
namespace boostdesign::tol {
// The generator's double-precision e^{FT} - I and Γ (Taylor with squaring) against a long-double
// series, entry by entry: a few squarings of ‖FT‖∞ ≤ ~10 cost a few digits of double rounding.
inline constexpr double kDiscretisationRel = 1e-13;
// The same against Eigen's Padé exponential in double, relative to each matrix's largest entry:
// Padé with scaling and squaring on the stiff high-gain estimators (second-order polynomial,
// ‖FT‖∞ ≈ 1e3 at 4 MHz) is only good to ~3e-11 there (1e-15 on the paper's).
inline constexpr double kPadeAgreement = 1e-10;
// Generated C controller built with BD_REAL = double vs the C++ reference on the same samples:
// p̂ (relative to its scale), s (relative to h) and h (relative): the same operations in another
// order, so agreement to rounding amplified by the estimator's cancellations.
inline constexpr double kCodegenDoubleRel = 1e-9;
// The same in float (ε = 6e-8). p̂: the filtered estimator's state cancels large terms
// (η ≈ -θx ≈ 5e6 against θx) and integrates increments of ~λT ≈ 2e-4 of the error per step, so
// its float error is ~100 ε (measured ≤ 5e-6 on the test trajectories); s: a difference of
// terms ~1e3 h, so ~1e3 ε relative to h (measured ≤ 5e-5); h: a float table interpolated at a
// float p̂ (measured ≤ 1.2e-6). A σ may differ only at a tie within the surface tolerance.
inline constexpr double kCodegenFloatParamRel = 2e-5;
inline constexpr double kCodegenFloatSurfaceRel = 2e-4;
inline constexpr double kCodegenFloatWidthRel = 1e-5;
// Software in the loop (test_codegen_sil.cpp): the float C controller against the double
// reference over whole closed-loop runs, max |p̂ difference| relative to the parameter's scale.
// Measured (2026-12-16, this estimator): p̂1 3.75e-6 / p̂2 4.75e-5 (paper S2), 2.36e-6 / 3.08e-5
// (paper corner 400 V, 20 A), 8.04e-6 / 1.07e-4 (polynomial S2). The bound stays at 1e-3 (10–250×
// those) on purpose while the estimator's sampled form is being replaced (issue 9): its float
// error will move; tighten to ~3× the new measured figures once that lands.
inline constexpr double kSilParamRel = 1e-3;
// Multi-rate controller (test_codegen_multirate.cpp), the criteria: the split's switch
// count within 0.5 % of the single-rate controller's on the same scenario and noise, the steady
// vo of every segment within 0.05 % of vo*.
inline constexpr double kMultirateSwitchRel = 5e-3;
inline constexpr double kMultirateVoRel = 5e-4;
}  // namespace boostdesign::tol

// Simulator (tests/test_sim_*.cpp).
namespace boostdesign::tol {
// Exact mode propagation (augmented exponential) against the closed forms, over one step and
// over 1e5 steps (issue 3).
inline constexpr double kSimModeRel = 1e-9;
// Power series of a mode (event location) against the Φ/Γ step: both exact to rounding.
inline constexpr double kSimSeriesRel = 1e-13;
// The sampled estimator against the continuous one on the exact plant trajectory, integrated by
// RK4 with 100 substeps per period over 2000 periods (RK4 truncation ~ (θT/100)^5 is negligible;
// the rounding of the RK4 sums over 2e5 substeps dominates): measured 7e-15 (basic) to 1.6e-12
// (polynomial, 6 states) of 350 V.
inline constexpr double kSimEstimatorRel = 5e-12;
}  // namespace boostdesign::tol

// LMI module (tests/test_lmi.cpp, tests/test_fast_sliding.cpp).
namespace boostdesign::tol {
// Ipopt and NLopt analytic centers: both stop at a squared Newton decrement ≤ 1e-16, i.e.
// ‖x - x*‖ ≲ 1e-8 in the barrier's Hessian norm, far inside this.
inline constexpr double kAnalyticCenterAgreementRel = 1e-6;
// Central differences of the barrier (step 1e-6 on entries of size ≤ 1): truncation
// ~ h² φ''' and rounding ~ eps φ / h, both ≲ 1e-7 relative.
inline constexpr double kBarrierFiniteDifferenceRel = 1e-5;
// Projected barrier gradient at the analytic center, relative to the multiplier of
// trace P̃ = 1 (the gradient's normal part): Newton decrement² ≤ 1e-16 bounds it well below.
inline constexpr double kCenterStationarityRel = 1e-7;
// fast-sliding against a dense grid search of the normalised 2×2 P̃ (grid step 1/1000):
// the grid's best point lies within a few grid steps of the optimum.
inline constexpr double kFastSlidingGridRel = 5e-3;
}  // namespace boostdesign::tol

// Config module (tests/test_config.cpp, tests/test_units.cpp).
namespace boostdesign::tol {
// Unit strings ("1 mH" → 1e-3): the prefix is folded into the decimal exponent and converted
// once, so the result is the correctly rounded double; 1e-15 (≈ 4.5 ulp) is the bound.
inline constexpr double kUnitStringRel = 1e-15;
}  // namespace boostdesign::tol

// ngspice against the built-in simulator (tests/test_spice.cpp, issue 10 §5): the same ideal plant
// and continuous comparator, ngspice's trapezoidal steps of T/200 with the switch truncation
// against the exact event-located propagation; steady-state window of 200 target periods.
namespace boostdesign::tol {
inline constexpr double kSpiceVoMeanRel = 1e-3;   // mean vo
inline constexpr double kSpiceFsRel = 1e-2;       // switching frequency
inline constexpr double kSpiceRippleRel = 5e-2;   // vo ripple, peak to peak
}  // namespace boostdesign::tol
