#include "boostdesign/controller.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace boostdesign {

namespace {

using Eigen::MatrixXd;

// Relative deviation of a node list from the uniform grid it spans.
bool is_uniform(const std::vector<double>& nodes) {
  if (nodes.size() <= 2) return true;
  const double step = (nodes.back() - nodes.front()) / static_cast<double>(nodes.size() - 1);
  for (size_t i = 0; i < nodes.size(); ++i) {
    const double expected = nodes.front() + step * static_cast<double>(i);
    if (std::fabs(nodes[i] - expected) > 1e-12 * (std::fabs(nodes.back()) + std::fabs(step))) return false;
  }
  return true;
}

}  // namespace

void affine_expm1(const MatrixXd& A, const MatrixXd& B, double t, MatrixXd& PhiMinusI, MatrixXd& Gam) {
  const Eigen::Index n = A.rows(), m = B.cols();
  MatrixXd X = MatrixXd::Zero(n + m, n + m);
  X.topLeftCorner(n, n) = A * t;
  X.topRightCorner(n, m) = B * t;
  // Only the top block row is non-zero in every power of X, so work on it alone: X = [F, H].
  const double norm = X.cwiseAbs().rowwise().sum().maxCoeff();
  int squarings = 0;
  if (norm > 0.125) squarings = static_cast<int>(std::ceil(std::log2(norm / 0.125)));
  X /= std::ldexp(1.0, squarings);
  // D = e^X - I = Σ_{k≥1} X^k / k!.
  MatrixXd term = X, D = X;
  for (int k = 2; k <= 18; ++k) {
    term = (term * X) / static_cast<double>(k);
    D += term;
  }
  for (int s = 0; s < squarings; ++s) D = D * D + 2.0 * D;
  PhiMinusI = D.topLeftCorner(n, n);
  Gam = D.topRightCorner(n, m);
}

EstimatorForm SwitchingController::configured_form(const Design& design) {
  return design.config.estimator.r >= 1 ? EstimatorForm::Filtered : EstimatorForm::Basic;
}

SwitchingController::SwitchingController(const Design& design, EstimatorForm form) : form_(form) {
  const Config& cfg = design.config;
  const Circuit& c = cfg.circuit;
  T_ = cfg.simulation.controller_period_s;
  if (!(T_ > 0.0)) throw std::invalid_argument("SwitchingController: controller period must be > 0");

  const Matrix2 PD = design.P * switch_difference(c);
  M_[0] = PD(0, 0);
  M_[1] = PD(0, 1);
  M_[2] = PD(1, 0);
  M_[3] = PD(1, 1);
  const EquilibriumCoefficients ec = equilibrium_coefficients(c);
  c0_ = ec.c0;
  c1_ = ec.c1;
  vo_ref_ = c.vo_ref_V;
  p1_floor_ = ec.p1_floor_V;
  p_nominal_ = nominal_parameters(c);
  h_scheduled_ = cfg.simulation.h_scheduled;
  h_nominal_ = design.h_nominal;

  const HysteresisSchedule& sch = design.schedule;
  if (h_scheduled_) {
    const int nv = static_cast<int>(sch.vin_V.size()), ni = static_cast<int>(sch.iload_A.size());
    if (nv < 1 || ni < 1 || nv > kMaxGrid || ni > kMaxGrid || sch.h.size() != static_cast<size_t>(nv * ni))
      throw std::invalid_argument("SwitchingController: hysteresis schedule of unsupported size");
    if (!is_uniform(sch.vin_V) || !is_uniform(sch.iload_A))
      throw std::invalid_argument("SwitchingController: hysteresis schedule grid is not uniform");
    vin_lo_ = sch.vin_V.front();
    vin_hi_ = sch.vin_V.back();
    iload_lo_ = sch.iload_A.front();
    iload_hi_ = sch.iload_A.back();
    std::copy(sch.vin_V.begin(), sch.vin_V.end(), vin_nodes_.begin());
    std::copy(sch.iload_A.begin(), sch.iload_A.end(), iload_nodes_.begin());
    n_cell_vin_ = std::max(nv - 1, 1);
    n_cell_iload_ = std::max(ni - 1, 1);
    // A single node: inverse spacing 0, fraction always 0.
    inv_dvin_ = nv > 1 ? (nv - 1) / (sch.vin_V.back() - sch.vin_V.front()) : 0.0;
    inv_diload_ = ni > 1 ? (ni - 1) / (sch.iload_A.back() - sch.iload_A.front()) : 0.0;
    auto node = [&](int i, int j) {
      return sch.h[static_cast<size_t>(std::min(i, nv - 1) * ni + std::min(j, ni - 1))];
    };
    for (int i = 0; i < n_cell_vin_; ++i)
      for (int j = 0; j < n_cell_iload_; ++j) {
        const double h00 = node(i, j), h10 = node(i + 1, j), h01 = node(i, j + 1), h11 = node(i + 1, j + 1);
        double* cc = &cells_[static_cast<size_t>(4 * (i * n_cell_iload_ + j))];
        cc[0] = h00;
        cc[1] = h10 - h00;
        cc[2] = h01 - h00;
        cc[3] = h11 - h10 - h01 + h00;
      }
  }

  if (form_ == EstimatorForm::None) {
    init(p_nominal_(0), p_nominal_(1));
    return;
  }

  // Continuous estimator ξ' = F ξ + B_σ x, p̂ = Cξ ξ + Dξ x (DESIGN.md §5).
  const MatrixXd& Ap = design.exo.A_p;
  const MatrixXd& Cp = design.exo.C_p;
  const MatrixXd& K = design.kappa;
  const Eigen::Index m = Ap.rows();
  if (Ap.cols() != m || Cp.rows() != 2 || Cp.cols() != m || K.rows() != m || K.cols() != 2)
    throw std::invalid_argument("SwitchingController: exo-model and κ have inconsistent shapes");
  const MatrixXd G = input_matrix(c);
  const MatrixXd A[2] = {mode_matrix(c, 0, c.Ro_ohm.nominal), mode_matrix(c, 1, c.Ro_ohm.nominal)};
  const MatrixXd H = Ap - K * G * Cp;
  const int r = cfg.estimator.r;
  const Eigen::Index n = (form_ == EstimatorForm::Basic) ? m : m + 2 * r;
  if (n > kMaxStates) throw std::invalid_argument("SwitchingController: estimator too large");
  n_ = static_cast<int>(n);

  MatrixXd F = MatrixXd::Zero(n, n), B[2] = {MatrixXd::Zero(n, 2), MatrixXd::Zero(n, 2)};
  MatrixXd Cxi = MatrixXd::Zero(2, n), Dxi = MatrixXd::Zero(2, 2), Init = MatrixXd::Zero(n, 2);
  // ζ̂0 = C_p⁺ p̂0: the minimum-norm exo-state with C_p ζ̂0 = p̂0 (all derivatives 0 for polynomials).
  const MatrixXd Cp_pinv = Cp.completeOrthogonalDecomposition().pseudoInverse();
  for (Eigen::Index i = 0; i < Cp_pinv.size(); ++i) zeta_from_p_[static_cast<size_t>(i)] = Cp_pinv.data()[i];
  if (form_ == EstimatorForm::Basic) {
    F = H;
    for (int s = 0; s < 2; ++s) B[s] = H * K - K * A[s];
    Cxi = Cp;
    Dxi = Cp * K;
    Init = -K;  // ẑ = ζ̂ - κ x
  } else {
    const EstimatorRealization e = filtered_estimator_realization(c, design.exo, K, design.theta, r);
    F = e.F;
    B[0] = e.B0;
    B[1] = e.B1;
    Cxi = e.H;
    Init = e.init_x;  // z_1 = η + θ x = 0 at the first sample
  }

  MatrixXd Fd, Bd[2];  // Fd holds Fd - I
  affine_expm1(F, B[0], T_, Fd, Bd[0]);
  {
    MatrixXd Fd1;
    affine_expm1(F, B[1], T_, Fd1, Bd[1]);
  }
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < n; ++j) {
      Fd_[static_cast<size_t>(i * n + j)] = Fd(i, j);
      Fd_cm_[static_cast<size_t>(j * n + i)] = Fd(i, j);
    }
    for (Eigen::Index j = 0; j < 2; ++j) {
      Bd0_[static_cast<size_t>(2 * i + j)] = Bd[0](i, j);
      Bd1_[static_cast<size_t>(2 * i + j)] = Bd[1](i, j);
      dBd_[static_cast<size_t>(2 * i + j)] = Bd[1](i, j) - Bd[0](i, j);
      Init_[static_cast<size_t>(2 * i + j)] = Init(i, j);
    }
    Cxi_[static_cast<size_t>(i)] = Cxi(0, i);
    Cxi_[static_cast<size_t>(kMaxStates + i)] = Cxi(1, i);
  }
  Dxi_ = {Dxi(0, 0), Dxi(0, 1), Dxi(1, 0), Dxi(1, 1)};
  feedthrough_ = Dxi.cwiseAbs().maxCoeff() > 0.0;
  for (int r2 = 0; r2 < 2; ++r2) {  // a unit row of Cξ selects one state exactly
    int idx = -1, nonzero = 0;
    for (Eigen::Index j = 0; j < n; ++j)
      if (Cxi(r2, j) != 0.0) {
        ++nonzero;
        idx = Cxi(r2, j) == 1.0 ? static_cast<int>(j) : -2;
      }
    select_[r2] = (nonzero == 1 && idx >= 0) ? idx : -1;
  }
  if (select_[0] < 0 || select_[1] < 0) select_[0] = select_[1] = -1;
  m_ = static_cast<int>(m);
  init(p_nominal_(0), p_nominal_(1));
}

void SwitchingController::select_cell(double vin_V, double iload_A) const {
  // (vin, iLoad) is inside the box; the truncated grid position picks the cell.
  const int ia = std::min(static_cast<int>((vin_V - vin_lo_) * inv_dvin_), n_cell_vin_ - 1);
  const int ib = std::min(static_cast<int>((iload_A - iload_lo_) * inv_diload_), n_cell_iload_ - 1);
  const int nv = inv_dvin_ > 0.0 ? n_cell_vin_ + 1 : 1, ni = inv_diload_ > 0.0 ? n_cell_iload_ + 1 : 1;
  cell_.vin0 = vin_nodes_[static_cast<size_t>(ia)];
  cell_.vin1 = vin_nodes_[static_cast<size_t>(std::min(ia + 1, nv - 1))];
  cell_.iload0 = iload_nodes_[static_cast<size_t>(ib)];
  cell_.iload1 = iload_nodes_[static_cast<size_t>(std::min(ib + 1, ni - 1))];
  const double* cc = &cells_[static_cast<size_t>(4 * (ia * n_cell_iload_ + ib))];
  std::copy(cc, cc + 4, cell_.c);
}

void SwitchingController::init(double vin0_V, double iload0_A) {
  if (form_ == EstimatorForm::None) {
    vin0_V = p_nominal_(0);
    iload0_A = p_nominal_(1);
  }
  p_hat_[0] = vin0_V;
  p_hat_[1] = iload0_A;
  xi0_.fill(0.0);
  for (int i = 0; i < m_; ++i)
    xi0_[static_cast<size_t>(i)] = zeta_from_p_[static_cast<size_t>(i)] * vin0_V +
                                   zeta_from_p_[static_cast<size_t>(m_ + i)] * iload0_A;
  xi_ = xi0_;
  started_ = false;
  x_prev_[0] = x_prev_[1] = 0.0;
  sigma_ = 0;
  duty_ = 0.0;
  s_scaled_ = 0.0;
  update_equilibrium();
  h_ = h_scheduled_ ? lookup_h(p_hat_[0], p_hat_[1]) : h_nominal_;
  h_scaled_ = h_ * p1c_;
}

}  // namespace boostdesign
