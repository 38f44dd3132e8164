// Test tolerances in one place (STYLE.md item 11), chosen by precision and method.
#pragma once

namespace boostdesign::tol {
// Closed-form algebra in double precision (equilibria, residuals, pole placement by formula).
inline constexpr double kAlgebraRel = 1e-12;
// Eigenvalues of repeated-root pole placement: a root of multiplicity m is only
// determined to ~eps^(1/m) relative, so m ≤ 3 gives ~5e-6.
inline constexpr double kRepeatedPoleRel = 1e-4;
// Two independent solvers (Ipopt, NLopt) converging to the same analytic center.
inline constexpr double kSolverAgreementRel = 1e-4;
// ᾱ bisection accuracy required by the issue.
inline constexpr double kAlphaMaxRel = 1e-3;
}  // namespace boostdesign::tol
