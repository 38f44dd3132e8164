// Linearized sliding motion on s = 0 (DESIGN.md §4b) and the surface itself (§4).
#pragma once

#include <vector>

#include "boostdesign/model.hpp"

namespace boostdesign {

// s(x) = (x - x*)' P D x (DESIGN.md §4). σ = 1 where s < 0.
double switching_surface(const Matrix2& P, const Matrix2& D, const Vector2& x, const Vector2& x_star);

// Surface normal at x*: w = P D x*.
Vector2 surface_normal(const Matrix2& P, const Matrix2& D, const Vector2& x_star);

// The sliding pole (1/s): the non-zero eigenvalue of
//   (I - D x* w' / (w' D x*)) A(σ*),  w = P D x*  (DESIGN.md §4b), at p = [vin, iLoad].
double sliding_pole(const Circuit& c, const Matrix2& P, const Vector2& p);

// 2 % settling time implied by a pole: 4 / |pole| (s).
double settling_time_2pct(double pole_per_s);

// The operating points the design reports on: nominal first, then the 4 corners of
// vin × iLoad in the order (min,min), (min,max), (max,min), (max,max).
std::vector<Vector2> report_points(const Circuit& c);

// The slowest (largest, closest to 0) sliding pole over the given points.
double slowest_sliding_pole(const Circuit& c, const Matrix2& P, const std::vector<Vector2>& points);

}  // namespace boostdesign
