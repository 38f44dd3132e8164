// Parameter estimator gains (DESIGN.md §5).
#pragma once

#include <Eigen/Dense>
#include <complex>
#include <vector>

#include "boostdesign/config.hpp"
#include "boostdesign/design_types.hpp"

namespace boostdesign {

// A_p = 0, C_p = I2.
ExoModel constant_exo_model();
// k-th order time polynomial per channel: two integrator chains of length k+1,
// ζ = [p1, p1', …, p1^(k), p2, …, p2^(k)], C_p picks p1 and p2 (Remark 4).
ExoModel polynomial_exo_model(int order_k);

// Is (A_p, G C_p) observable? (rank of the observability matrix, relative tolerance.)
bool is_observable(const ExoModel& exo, const Eigen::Matrix2d& G);

enum class GainStatus {
  Ok,            // every eigenvalue of A_p - κ G C_p placed at -λ
  Unobservable,  // (A_p, G C_p) not observable: no κ exists
  Unsupported,   // observable but not placeable by the supported construction (see message)
  PlacementFailed,  // the construction ran but the poles of A_p - κ G C_p miss -λ (checked after every placement)
};

struct EstimatorGain {
  GainStatus status = GainStatus::Ok;
  Eigen::MatrixXd kappa;  // m×2
  std::string message;
};

// κ placing all eigenvalues of A_p - κ G C_p at -λ (high-gain tuning, one knob).
// Block-diagonal integrator chains (constant, polynomial) are placed channel by channel
// (Ackermann on each chain); a general model through a single-output reduction.
EstimatorGain estimator_gain(const ExoModel& exo, const Eigen::Matrix2d& G, double lambda_per_s);

// Eigenvalues of A_p - κ G C_p (the estimation-error dynamics, eq. estimation_error).
std::vector<std::complex<double>> estimator_poles(const ExoModel& exo, const Eigen::Matrix2d& G,
                                                  const Eigen::MatrixXd& kappa);

// The filtered estimator (DESIGN.md §5, erratum 2: ζ̂ in the η equation) as one linear system
//   ξ = [ζ̂ (m); η (2); z_2 (2); …; z_r (2)]  (n = m + 2r),   ξ' = F ξ + B_σ x,   p̂ = H ξ + J x,
// with A_σ at the nominal Ro; ξ_0 = init_p p̂_0 + init_x x_0 starts at ζ̂ = C_p⁺ p̂_0, z_1 = 0.
// F's eigenvalues are the estimator's whole error dynamics. The C++ controller and the
// generated C both discretise this one system.
EstimatorRealization filtered_estimator_realization(const Circuit& c, const ExoModel& exo,
                                                    const Eigen::MatrixXd& kappa, const Eigen::Matrix2d& theta,
                                                    int r);

// The basic (unfiltered) estimator of DESIGN.md §5 in the same form: ξ = ẑ (m),
//   ξ' = H ξ + (Hκ - κA_σ) x,  p̂ = C_p ξ + C_p κ x,  H = A_p - κ G C_p,
// ξ_0 = C_p⁺ p̂_0 - κ x_0 (ẑ = ζ̂ - κx).
EstimatorRealization basic_estimator_realization(const Circuit& c, const ExoModel& exo,
                                                 const Eigen::MatrixXd& kappa);

// The estimator sampled every T with the plant's own intersample motion (docs/estimator.md):
// over a period in which σ is held and p is constant the plant is x' = A_σ x + G p, so x(t) on
// the period is fixed by its two end samples: p = Γ_σ⁻¹ (x_k - Φ_σ x_{k-1}). The continuous
// estimator ξ' = F ξ + B_σ x(t) integrated along that x(t) is then exactly
//   ξ_k = ξ_{k-1} + (Fd - I) ξ_{k-1} + E_prev,σ x_{k-1} + E_curr,σ x_k,
// with [Φ_σ, 0, Γ_σ; Ψ_σ, Fd, Λ_σ] = e^{M_σ T}, M_σ = [[A_σ, 0, G], [B_σ, F, 0], [0, 0, 0]],
// E_curr,σ = Λ_σ Γ_σ⁻¹ and E_prev,σ = Ψ_σ - E_curr,σ Φ_σ. Unlike holding x over the period
// (zero-order hold, whose p̂ bias is G⁻¹(T/2) Σ d_σ A_σ b_σ, first order in T), the sampled
// estimator then equals the continuous one at every sample: no bias beyond rounding when σ is
// constant over each period, O(T²) when a period holds a switch (blended by its duty).
// A_σ and B_σ at the nominal Ro (as the estimator itself). Throws std::invalid_argument when
// Γ_σ is singular (T beyond any practical control period).
SampledEstimator sample_estimator(const Circuit& c, const EstimatorRealization& est, double period_s);

// θ = γ λ I2 for the filtered estimator.
Eigen::Matrix2d filter_gain(double lambda_per_s, double gamma);

}  // namespace boostdesign
