// Test tolerances in one place (STYLE.md item 11), chosen by precision and method.
#pragma once

namespace boostdesign::tol {
// Closed-form algebra in double precision (equilibria, residuals, pole placement by formula).
inline constexpr double kAlgebraRel = 1e-12;
// Eigenvalues of repeated-root pole placement: a root of multiplicity m is only
// determined to ~eps^(1/m) relative, so m ≤ 3 gives ~5e-6.
inline constexpr double kRepeatedPoleRel = 1e-4;
// A root of multiplicity m moves by ~δ^(1/m) under a relative perturbation δ of the matrix;
// repeated-pole checks use λ·kPolePerturbation^(1/m) (the characteristic polynomial check is tight).
inline constexpr double kPolePerturbation = 1e-10;
// Two independent solvers (Ipopt, NLopt) converging to the same analytic center.
inline constexpr double kSolverAgreementRel = 1e-4;
// ᾱ bisection accuracy required by the issue.
inline constexpr double kAlphaMaxRel = 1e-3;
// Monte Carlo statistics (sweeps): an estimate must lie within this many standard errors of its
// exact value; 5 σ gives a false alarm probability of about 6e-7 per check.
inline constexpr double kStatisticalSigmas = 5.0;
}  // namespace boostdesign::tol
