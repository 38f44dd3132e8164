// Parameter estimator gains (DESIGN.md §5).
#pragma once

#include <Eigen/Dense>
#include <complex>
#include <vector>

#include "boostdesign/config.hpp"

namespace boostdesign {

// Exo-system ζ' = A_p ζ, p = C_p ζ.
struct ExoModel {
  Eigen::MatrixXd A_p;  // m×m
  Eigen::MatrixXd C_p;  // 2×m
};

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
struct EstimatorRealization {
  int m = 0;  // exo-state dimension
  int r = 0;  // number of first-order filters
  Eigen::MatrixXd F;       // n×n, 1/s
  Eigen::MatrixXd B0, B1;  // n×2, mode σ = 0 and σ = 1
  Eigen::MatrixXd H;       // 2×n
  Eigen::MatrixXd J;       // 2×2
  Eigen::MatrixXd init_p;  // n×2
  Eigen::MatrixXd init_x;  // n×2
};
EstimatorRealization filtered_estimator_realization(const Circuit& c, const ExoModel& exo,
                                                    const Eigen::MatrixXd& kappa, const Eigen::Matrix2d& theta,
                                                    int r);

// θ = γ λ I2 for the filtered estimator.
Eigen::Matrix2d filter_gain(double lambda_per_s, double gamma);

}  // namespace boostdesign
