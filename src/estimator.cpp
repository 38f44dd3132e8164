#include "estimator.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/SVD>
#include <cmath>
#include <complex>
#include <cstdio>
#include <stdexcept>
#include <vector>

namespace boostdesign {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

// Observability matrix [c; cA; …; cA^(m-1)] stacked for a (possibly multi-row) output matrix.
MatrixXd observability_matrix(const MatrixXd& A, const MatrixXd& H) {
  const Eigen::Index m = A.rows();
  MatrixXd O(H.rows() * m, m);
  MatrixXd row_block = H;
  for (Eigen::Index k = 0; k < m; ++k) {
    O.middleRows(k * H.rows(), H.rows()) = row_block;
    row_block = row_block * A;
  }
  return O;
}

bool full_rank(const MatrixXd& M, Eigen::Index rank_required) {
  Eigen::JacobiSVD<MatrixXd> svd(M);
  const VectorXd s = svd.singularValues();
  if (s.size() < rank_required || s(0) == 0.0) return false;
  return s(rank_required - 1) > 1e-9 * s(0);
}

// Single-output Ackermann for the observer: ℓ with eig(A - ℓ c) all at -1,
// ℓ = φ(A) O^-1 e_m, φ(s) = (s + 1)^m. Works on the time-scaled A/λ (entries O(1)).
VectorXd ackermann_unit(const MatrixXd& A, const MatrixXd& c) {
  const Eigen::Index m = A.rows();
  const MatrixXd O = observability_matrix(A, c);
  const MatrixXd I = MatrixXd::Identity(m, m);
  MatrixXd phi = I;
  for (Eigen::Index k = 0; k < m; ++k) phi = phi * (A + I);
  VectorXd e_m = VectorXd::Zero(m);
  e_m(m - 1) = 1.0;
  return phi * O.fullPivLu().solve(e_m);
}

// Partition of the exo-states into the two channels: a state belongs to channel i when it is
// connected (through A_p, either direction) to a state that output i reads. Empty optional-like
// result (both sets empty) when the model does not decouple.
struct ChannelSplit {
  std::vector<std::vector<Eigen::Index>> states;  // per channel
  bool decoupled = false;
};

ChannelSplit split_channels(const MatrixXd& A, const MatrixXd& H) {
  const Eigen::Index m = A.rows();
  std::vector<int> owner(static_cast<size_t>(m), -1);
  ChannelSplit split;
  split.states.resize(2);
  for (int ch = 0; ch < 2; ++ch) {
    std::vector<Eigen::Index> stack;
    for (Eigen::Index j = 0; j < m; ++j)
      if (H(ch, j) != 0.0) stack.push_back(j);
    while (!stack.empty()) {
      const Eigen::Index j = stack.back();
      stack.pop_back();
      if (owner[static_cast<size_t>(j)] == ch) continue;
      if (owner[static_cast<size_t>(j)] != -1) return split;  // shared by both channels
      owner[static_cast<size_t>(j)] = ch;
      split.states[static_cast<size_t>(ch)].push_back(j);
      for (Eigen::Index k = 0; k < m; ++k)
        if ((A(j, k) != 0.0 || A(k, j) != 0.0) && owner[static_cast<size_t>(k)] != ch) stack.push_back(k);
    }
  }
  for (int o : owner)
    if (o == -1) return split;  // a state no output sees
  split.decoupled = true;
  return split;
}

MatrixXd select(const MatrixXd& M, const std::vector<Eigen::Index>& rows,
                const std::vector<Eigen::Index>& cols) {
  MatrixXd out(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(cols.size()));
  for (size_t i = 0; i < rows.size(); ++i)
    for (size_t j = 0; j < cols.size(); ++j) out(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = M(rows[i], cols[j]);
  return out;
}

// Osborne's diagonal balancing D^-1 M D: same eigenvalues, row and column norms equalised,
// which matters here because κ G C_p mixes λ^k with 1/L and 1/C.
MatrixXd balanced(MatrixXd M) {
  const Eigen::Index n = M.rows();
  for (int sweep = 0; sweep < 50; ++sweep) {
    bool changed = false;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double c = M.col(i).norm() - std::fabs(M(i, i));
      const double r = M.row(i).norm() - std::fabs(M(i, i));
      if (c == 0.0 || r == 0.0) continue;
      const double f = std::sqrt(r / c);
      if (std::fabs(f - 1.0) < 1e-3) continue;
      M.col(i) *= f;
      M.row(i) /= f;
      changed = true;
    }
    if (!changed) break;
  }
  return M;
}

// Checked after every placement (issue 11): a placement that silently failed (κ = 0 from a
// singular observability solve, poles left at those of A_p) must not become a design.
// Two tests on A_cl = A_p - κ G C_p, both relative to λ:
//  - the mean of its eigenvalues, trace(A_cl)/m, is -λ: exact algebra, so rounding-level
//    (measured ≤ 6e-15 on the shipped models);
//  - every eigenvalue is within kPoleTolRel·λ of -λ: an m-fold root moves by about ε^(1/m) under
//    rounding (measured 1.3e-3 for the 10-fold polynomial order 4, 1e-8 for the constant model),
//    so this bound catches a missed pole (relative error ≈ 1) without refusing a clustered one.
constexpr double kTraceTolRel = 1e-9;
constexpr double kPoleTolRel = 0.1;

EstimatorGain checked(EstimatorGain g, const ExoModel& exo, const Eigen::Matrix2d& G, double lambda) {
  if (g.status != GainStatus::Ok) return g;
  const Eigen::Index m = exo.A_p.rows();
  const MatrixXd closed = exo.A_p - g.kappa * G * exo.C_p;
  const double mean_dev = std::fabs(closed.trace() / (static_cast<double>(m) * lambda) + 1.0);
  double worst = 0.0;
  std::complex<double> worst_pole = 0.0;
  if (g.kappa.allFinite())
    for (const std::complex<double>& z : estimator_poles(exo, G, g.kappa))
      if (!(std::abs(z / lambda + 1.0) < worst)) {
        worst = std::abs(z / lambda + 1.0);
        worst_pole = z;
      }
  if (g.kappa.allFinite() && mean_dev <= kTraceTolRel && worst <= kPoleTolRel) return g;
  char buf[320];
  std::snprintf(buf, sizeof buf,
                "pole placement failed: A_p - kappa G C_p has a pole at %.6g%+.6gi 1/s and mean pole %.6g 1/s "
                "instead of all at -lambda = %.6g 1/s; the model is too ill-conditioned at this lambda",
                worst_pole.real(), worst_pole.imag(), closed.trace() / static_cast<double>(m), -lambda);
  g.status = GainStatus::PlacementFailed;
  g.message = buf;
  return g;
}

EstimatorGain place(const ExoModel& exo, const Eigen::Matrix2d& G, double lambda_per_s);

// G of a DCM period in the estimator's coordinates (docs/plant.md §3): the ideal G with its iL row
// zero, p1 does not act on the plant while iL = 0.
Eigen::Matrix2d dcm_input_matrix(const Circuit& c) {
  Eigen::Matrix2d G = input_matrix(c);
  G(0, 0) = 0.0;
  return G;
}

}  // namespace

ExoModel constant_exo_model() {
  return {MatrixXd::Zero(2, 2), MatrixXd::Identity(2, 2)};
}

ExoModel polynomial_exo_model(int order_k) {
  const Eigen::Index block = order_k + 1;
  ExoModel exo{MatrixXd::Zero(2 * block, 2 * block), MatrixXd::Zero(2, 2 * block)};
  for (Eigen::Index ch = 0; ch < 2; ++ch) {
    for (Eigen::Index k = 0; k + 1 < block; ++k) exo.A_p(ch * block + k, ch * block + k + 1) = 1.0;
    exo.C_p(ch, ch * block) = 1.0;
  }
  return exo;
}

bool is_observable(const ExoModel& exo, const Eigen::Matrix2d& G) {
  const MatrixXd H = G * exo.C_p;
  // Row-normalise H so that the 1/L vs 1/C scale does not masquerade as rank loss.
  MatrixXd Hn = H;
  for (Eigen::Index i = 0; i < Hn.rows(); ++i)
    if (Hn.row(i).norm() > 0) Hn.row(i) /= Hn.row(i).norm();
  const double a = std::max(1.0, exo.A_p.cwiseAbs().maxCoeff());
  return full_rank(observability_matrix(exo.A_p / a, Hn), exo.A_p.rows());
}

EstimatorGain estimator_gain(const ExoModel& exo, const Eigen::Matrix2d& G, double lambda_per_s) {
  return checked(place(exo, G, lambda_per_s), exo, G, lambda_per_s);
}

namespace {

EstimatorGain place(const ExoModel& exo, const Eigen::Matrix2d& G, double lambda_per_s) {
  EstimatorGain out;
  const Eigen::Index m = exo.A_p.rows();
  out.kappa = MatrixXd::Zero(m, 2);
  if (!is_observable(exo, G)) {
    out.status = GainStatus::Unobservable;
    out.message = "(A_p, G C_p) is not observable: no estimator gain can place its poles";
    return out;
  }
  const MatrixXd H = G * exo.C_p;
  const MatrixXd A_unit = exo.A_p / lambda_per_s;  // eig(A - λ ℓ̃ c) = λ eig(A/λ - ℓ̃ c)
  const ChannelSplit split = split_channels(exo.A_p, H);
  if (split.decoupled) {
    // Channel by channel: each is single-output observable (else the whole would not be).
    for (Eigen::Index ch = 0; ch < 2; ++ch) {
      const auto& idx = split.states[static_cast<size_t>(ch)];
      if (idx.empty()) continue;  // an output that reads no exo-state: nothing to place (κ column 0)
      const MatrixXd A_ch = select(A_unit, idx, idx);
      const MatrixXd c_ch = select(H, {ch}, idx);
      const VectorXd l = lambda_per_s * ackermann_unit(A_ch, c_ch);
      for (size_t i = 0; i < idx.size(); ++i) out.kappa(idx[i], ch) = l(static_cast<Eigen::Index>(i));
    }
    return out;
  }
  // Coupled model: reduce to one output w'H that is observable alone, κ = ℓ w'.
  const Eigen::Vector2d candidates[] = {{1, 0}, {0, 1}, {1, 1}, {1, -1}, {1, 2}, {2, -1}};
  for (const Eigen::Vector2d& w : candidates) {
    const MatrixXd c = w.transpose() * H;
    if (!full_rank(observability_matrix(A_unit, c / c.norm()), m)) continue;
    out.kappa = lambda_per_s * ackermann_unit(A_unit, c) * w.transpose();
    return out;
  }
  out.status = GainStatus::Unsupported;
  out.message =
      "the exo-model couples both channels and no single output combination is observable "
      "(A_p not cyclic): repeated poles at -lambda cannot be placed by this construction";
  return out;
}

}  // namespace

std::vector<std::complex<double>> estimator_poles(const ExoModel& exo, const Eigen::Matrix2d& G,
                                                  const Eigen::MatrixXd& kappa) {
  const MatrixXd closed = balanced(exo.A_p - kappa * G * exo.C_p);
  Eigen::EigenSolver<MatrixXd> es(closed);
  std::vector<std::complex<double>> poles;
  for (Eigen::Index i = 0; i < es.eigenvalues().size(); ++i) poles.push_back(es.eigenvalues()(i));
  return poles;
}

EstimatorRealization filtered_estimator_realization(const Circuit& c, const ExoModel& exo,
                                                    const Eigen::MatrixXd& kappa, const Eigen::Matrix2d& theta,
                                                    int r) {
  const Eigen::MatrixXd& A_p = exo.A_p;
  const Eigen::MatrixXd& C_p = exo.C_p;
  const int m = static_cast<int>(A_p.rows());
  if (m < 1 || A_p.cols() != m || C_p.rows() != 2 || C_p.cols() != m || kappa.rows() != m ||
      kappa.cols() != 2 || r < 1)
    throw std::invalid_argument("estimator: dimensions are inconsistent (A_p, C_p, kappa, r)");
  const int n = m + 2 * r;
  const int eta = m;                 // first index of η
  const int z_r = m + 2 * (r - 1);   // first index of z_r (η itself when r = 1, then z_1 = η + θx)
  const Eigen::Matrix2d G = input_matrix(c);
  const double Ro = c.Ro_ohm.nominal;

  EstimatorRealization e;
  e.m = m;
  e.r = r;
  e.F = Eigen::MatrixXd::Zero(n, n);
  e.B0 = Eigen::MatrixXd::Zero(n, 2);
  e.B1 = Eigen::MatrixXd::Zero(n, 2);
  // ζ̂' = A_p ζ̂ + κ z_r.
  e.F.block(0, 0, m, m) = A_p;
  e.F.block(0, z_r, m, 2) += kappa;
  // η' = θ[-(A_σ + θ) x - G C_p ζ̂ - η].
  e.F.block(eta, 0, 2, m) = -theta * G * C_p;
  e.F.block(eta, eta, 2, 2) = -theta;
  // z_2' = θ(z_1 - z_2) with z_1 = η + θ x;  z_i' = θ(z_{i-1} - z_i), i = 3..r.
  for (int i = 2; i <= r; ++i) {
    const int zi = m + 2 * (i - 1);
    const int zprev = m + 2 * (i - 2);  // η for i = 2
    e.F.block(zi, zprev, 2, 2) = theta;
    e.F.block(zi, zi, 2, 2) = -theta;
  }
  for (int sigma = 0; sigma <= 1; ++sigma) {
    Eigen::MatrixXd& B = sigma == 0 ? e.B0 : e.B1;
    const Eigen::Matrix2d A_sigma = mode_matrix(c, sigma, Ro);
    B.block(eta, 0, 2, 2) = -theta * (A_sigma + theta);
    if (r == 1)
      B.block(0, 0, m, 2) = kappa * theta;  // the θ x part of z_1 = η + θ x feeding ζ̂'
    else
      B.block(m + 2, 0, 2, 2) = theta * theta;  // the θ x part of z_1 feeding z_2'
  }
  if (c.parasitics.rectifier == Rectifier::Diode) {
    // DCM: the η rows with the iL row of A and G zero (design_types.hpp); the rest is σ-free.
    const Eigen::Matrix2d G_dcm = dcm_input_matrix(c);
    e.dcm = true;
    e.F_dcm = e.F;
    e.F_dcm.block(eta, 0, 2, m) = -theta * G_dcm * C_p;
    e.B_dcm = e.B0;
    e.B_dcm.block(eta, 0, 2, 2) = -theta * (mode_matrix(c, kModeDcm, Ro) + theta);
  }
  // p̂ = C_p ζ̂.
  e.H = Eigen::MatrixXd::Zero(2, n);
  e.H.block(0, 0, 2, m) = C_p;
  e.J = Eigen::MatrixXd::Zero(2, 2);
  // Start: ζ̂ = C_p⁺ p̂_0 (the minimum-norm exo-state with C_p ζ̂ = p̂_0: zero derivatives for the
  // polynomial model), z_1 = 0 (no estimation error assumed) so η = -θ x_0, z_i = 0.
  e.init_p = Eigen::MatrixXd::Zero(n, 2);
  e.init_p.block(0, 0, m, 2) = C_p.completeOrthogonalDecomposition().pseudoInverse();
  e.init_x = Eigen::MatrixXd::Zero(n, 2);
  e.init_x.block(eta, 0, 2, 2) = -theta;
  return e;
}

EstimatorRealization basic_estimator_realization(const Circuit& c, const ExoModel& exo,
                                                 const Eigen::MatrixXd& kappa) {
  const Eigen::Index m = exo.A_p.rows();
  if (m < 1 || exo.A_p.cols() != m || exo.C_p.rows() != 2 || exo.C_p.cols() != m || kappa.rows() != m ||
      kappa.cols() != 2)
    throw std::invalid_argument("estimator: dimensions are inconsistent (A_p, C_p, kappa)");
  const Eigen::MatrixXd H = exo.A_p - kappa * input_matrix(c) * exo.C_p;
  EstimatorRealization e;
  e.m = static_cast<int>(m);
  e.r = 0;
  e.F = H;
  e.B0 = H * kappa - kappa * mode_matrix(c, 0, c.Ro_ohm.nominal);
  e.B1 = H * kappa - kappa * mode_matrix(c, 1, c.Ro_ohm.nominal);
  e.H = exo.C_p;
  e.J = exo.C_p * kappa;
  e.init_p = exo.C_p.completeOrthogonalDecomposition().pseudoInverse();
  e.init_x = -kappa;
  if (c.parasitics.rectifier == Rectifier::Diode) {
    e.dcm = true;
    e.F_dcm = exo.A_p - kappa * dcm_input_matrix(c) * exo.C_p;
    e.B_dcm = e.F_dcm * kappa - kappa * mode_matrix(c, kModeDcm, c.Ro_ohm.nominal);
  }
  return e;
}

SampledEstimator sample_estimator(const Circuit& c, const EstimatorRealization& est, double period_s) {
  if (!(period_s > 0.0) || !std::isfinite(period_s))
    throw std::invalid_argument("estimator: the control period must be positive and finite");
  const Eigen::Index n = est.F.rows();
  const double Ro = c.Ro_ohm.nominal;
  SampledEstimator out;
  out.period_s = period_s;
  // Plant and estimator as one linear system with p as a held input (Van Loan): the first two
  // rows of D, Gam are the plant [Φ - I | Γ], the others the estimator [Ψ, Fd - I | Λ].
  auto joint = [&](const Eigen::Matrix2d& A, const Eigen::Matrix2d& G, const MatrixXd& B, const MatrixXd& F,
                   MatrixXd& D, MatrixXd& Gam) {
    MatrixXd M = MatrixXd::Zero(2 + n, 2 + n);
    M.topLeftCorner(2, 2) = A;
    M.block(2, 0, n, 2) = B;
    M.bottomRightCorner(n, n) = F;
    MatrixXd Bp = MatrixXd::Zero(2 + n, 2);
    Bp.topRows(2) = G;
    affine_expm1(M, Bp, period_s, D, Gam);
  };
  for (int sigma = 0; sigma <= 1; ++sigma) {
    MatrixXd D, Gam;
    joint(mode_matrix(c, sigma, Ro), input_matrix(c), sigma ? est.B1 : est.B0, est.F, D, Gam);
    const Eigen::Matrix2d Phi = Eigen::Matrix2d::Identity() + D.topLeftCorner(2, 2);
    const Eigen::Matrix2d Gamma = Gam.topRows(2);
    const double det = Gamma.determinant();
    if (!(std::fabs(det) > 1e-300) || !std::isfinite(det))
      throw std::invalid_argument("estimator: the plant's input map is singular over one period");
    const MatrixXd E_curr = Gam.bottomRows(n) * Gamma.inverse();
    out.E_curr[sigma] = E_curr;
    out.E_prev[sigma] = D.block(2, 0, n, 2) - E_curr * Phi;
    if (sigma == 0) out.Phi_minus_I = D.bottomRightCorner(n, n);  // F does not depend on σ
  }
  if (est.dcm) {
    // iL held: Γ = diag(0, γ), so only p2 = (x_k - Φ x_{k-1})_1 / γ is fixed by the samples, and
    // only p2 drives the estimator (Λ's p1 column is 0): E_curr = Λ_{:,1} e_1ᵀ / γ.
    MatrixXd D, Gam;
    joint(mode_matrix(c, kModeDcm, Ro), dcm_input_matrix(c), est.B_dcm, est.F_dcm, D, Gam);
    const Eigen::Matrix2d Phi = Eigen::Matrix2d::Identity() + D.topLeftCorner(2, 2);
    const double gamma = Gam(1, 1);
    if (!(std::fabs(gamma) > 1e-300) || !std::isfinite(gamma))
      throw std::invalid_argument("estimator: the plant's input map in DCM is singular over one period");
    out.dcm = true;
    out.E_curr_dcm = MatrixXd::Zero(n, 2);
    out.E_curr_dcm.col(1) = Gam.bottomRows(n).col(1) / gamma;
    // The sampled iL of a DCM period carries no information either: a change of it (the ramp's
    // end in the period that reaches 0, noise) must not reach the estimator as a residual. With
    // init_x's iL column (ξ's shift that keeps z_1 = η + θx, or ζ̂ = ẑ + κx, unchanged under a
    // change of iL) in E_curr, E_prev = Ψ - E_curr Φ takes it back with the previous sample (Φ's iL
    // row is e_0ᵀ): the update then sees iL constant over the period.
    out.E_curr_dcm.col(0) = est.init_x.col(0);
    out.E_prev_dcm = D.block(2, 0, n, 2) - out.E_curr_dcm * Phi;
    out.Phi_minus_I_dcm = D.bottomRightCorner(n, n);
    const Eigen::Matrix2d A_off = mode_matrix(c, kModeOff, Ro);
    out.ramp_iL = A_off(0, 0) * period_s;
    out.ramp_z = A_off(0, 1) * period_s;
    out.ramp_p1 = input_matrix(c)(0, 0) * period_s;
  }
  return out;
}

Eigen::Matrix2d filter_gain(double lambda_per_s, double gamma) {
  return gamma * lambda_per_s * Eigen::Matrix2d::Identity();
}

}  // namespace boostdesign
