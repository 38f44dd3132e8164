#include "sliding.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace boostdesign {

double switching_surface(const Matrix2& P, const Matrix2& D, const Vector2& x, const Vector2& x_star) {
  return (x - x_star).dot(P * (D * x));
}

Vector2 surface_normal(const Matrix2& P, const Matrix2& D, const Vector2& x_star) {
  return P * (D * x_star);
}

double sliding_pole(const Circuit& c, const Matrix2& P, const Vector2& p) {
  const Matrix2 D = switch_difference(c);
  const Vector2 x_star = equilibrium(c, p);
  const Vector2 w = surface_normal(P, D, x_star);
  const Vector2 Dx = D * x_star;
  // w' D x* = (D x*)' P (D x*) > 0 for P ≻ 0, so the projection is well defined.
  const Matrix2 projector = Matrix2::Identity() - Dx * w.transpose() / w.dot(Dx);
  const Matrix2 M = projector * averaged_matrix(c, sigma_star(c, p, c.Ro_ohm.nominal), c.Ro_ohm.nominal);
  // w' M = 0: one eigenvalue is exactly 0, so the other one is the trace.
  return M.trace();
}

double settling_time_2pct(double pole_per_s) { return 4.0 / std::fabs(pole_per_s); }

std::vector<Vector2> report_points(const Circuit& c) {
  return {nominal_parameters(c),
          {c.vin_V.min, c.iload_A.min},
          {c.vin_V.min, c.iload_A.max},
          {c.vin_V.max, c.iload_A.min},
          {c.vin_V.max, c.iload_A.max}};
}

double slowest_sliding_pole(const Circuit& c, const Matrix2& P, const std::vector<Vector2>& points) {
  double slowest = -std::numeric_limits<double>::infinity();
  for (const Vector2& p : points) slowest = std::max(slowest, sliding_pole(c, P, p));
  return slowest;
}

}  // namespace boostdesign
