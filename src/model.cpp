#include "boostdesign/model.hpp"

#include <cmath>

namespace boostdesign {

Matrix2 mode_matrix(const Circuit& c, int sigma, double Ro_ohm) {
  const double off = (sigma == 0) ? 1.0 : 0.0;  // (1 - σ)
  Matrix2 A;
  A << 0.0, -off / c.L_H, off / c.C_F, -1.0 / (Ro_ohm * c.C_F);
  return A;
}

Matrix2 input_matrix(const Circuit& c) {
  Matrix2 G;
  G << 1.0 / c.L_H, 0.0, 0.0, -1.0 / c.C_F;
  return G;
}

Matrix2 switch_difference(const Circuit& c) {
  Matrix2 D;
  D << 0.0, 1.0 / c.L_H, -1.0 / c.C_F, 0.0;
  return D;
}

Matrix2 averaged_matrix(const Circuit& c, double sigma_bar, double Ro_ohm) {
  return sigma_bar * mode_matrix(c, 1, Ro_ohm) + (1.0 - sigma_bar) * mode_matrix(c, 0, Ro_ohm);
}

double sigma_star(const Circuit& c, double vin_V) { return 1.0 - vin_V / c.vo_ref_V; }

DutyBounds duty_bounds(const Circuit& c) {
  return {sigma_star(c, c.vin_V.max), sigma_star(c, c.vin_V.min), sigma_star(c, c.vin_V.nominal)};
}

Vector2 equilibrium(const Circuit& c, const Vector2& p, double Ro_ohm) {
  const Matrix2 A = averaged_matrix(c, sigma_star(c, p(0)), Ro_ohm);
  return -A.partialPivLu().solve(input_matrix(c) * p);
}

Vector2 equilibrium(const Circuit& c, const Vector2& p) {
  return equilibrium(c, p, c.Ro_ohm.nominal);
}

Vector2 equilibrium_residual(const Circuit& c, const Vector2& p, const Vector2& x_star,
                             double Ro_ohm) {
  return averaged_matrix(c, sigma_star(c, p(0)), Ro_ohm) * x_star + input_matrix(c) * p;
}

Vector2 nominal_parameters(const Circuit& c) { return {c.vin_V.nominal, c.iload_A.nominal}; }

Vector2 mode_drift(const Circuit& c, int sigma, const Vector2& x_star, const Vector2& p) {
  return mode_matrix(c, sigma, c.Ro_ohm.nominal) * x_star + input_matrix(c) * p;
}

using Eigen::MatrixXd;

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

}  // namespace boostdesign
