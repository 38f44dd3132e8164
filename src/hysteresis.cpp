#include "hysteresis.hpp"

#include <algorithm>
#include <cmath>

#include "sliding.hpp"

namespace boostdesign {

double switching_rate_factor(const Circuit& c, const Matrix2& P, const Vector2& p) {
  const Vector2 x_star = equilibrium(c, p);
  const Vector2 w = surface_normal(P, switch_difference(c), x_star);
  // ṡ at x* in mode σ is w'b_σ: the band 2h is crossed in 2h/|w'b0| and 2h/|w'b1| (eq. switchingFrequency).
  const double r0 = std::fabs(w.dot(mode_drift(c, 0, x_star, p)));
  const double r1 = std::fabs(w.dot(mode_drift(c, 1, x_star, p)));
  return r0 * r1 / (r0 + r1);
}

double switching_frequency(const Circuit& c, const Matrix2& P, const Vector2& p, double h) {
  return switching_rate_factor(c, P, p) / (2.0 * h);
}

double hysteresis_width(const Circuit& c, const Matrix2& P, const Vector2& p, double fs_Hz) {
  return switching_rate_factor(c, P, p) / (2.0 * fs_Hz);
}

namespace {

std::vector<double> grid_nodes(const Range& r, int n) {
  if (n <= 1 || r.min == r.max) return {r.min};
  std::vector<double> nodes(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) nodes[static_cast<size_t>(i)] = r.min + (r.max - r.min) * i / (n - 1);
  nodes.back() = r.max;  // exact end point
  return nodes;
}

// Cell index and fraction on a uniform grid, clamped to the end nodes.
std::pair<size_t, double> locate(const std::vector<double>& nodes, double v) {
  if (nodes.size() == 1 || v <= nodes.front()) return {0, 0.0};
  if (v >= nodes.back()) return {nodes.size() - 2, 1.0};
  const double step = (nodes.back() - nodes.front()) / static_cast<double>(nodes.size() - 1);
  size_t i = std::min(static_cast<size_t>((v - nodes.front()) / step), nodes.size() - 2);
  return {i, (v - nodes[i]) / (nodes[i + 1] - nodes[i])};
}

// A table on the schedule grid, bilinear, clamped to the box.
double bilinear(const HysteresisSchedule& s, const std::vector<double>& table, double vin, double iload) {
  const std::vector<double>& vin_V = s.vin_V;
  const size_t n_i = s.iload_A.size();
  const auto [a, fa] = locate(vin_V, vin);
  const auto [b, fb] = locate(s.iload_A, iload);
  auto at = [&](size_t i, size_t j) { return table[i * n_i + j]; };
  const size_t a1 = vin_V.size() > 1 ? a + 1 : a;
  const size_t b1 = n_i > 1 ? b + 1 : b;
  return (1 - fa) * ((1 - fb) * at(a, b) + fb * at(a, b1)) + fa * ((1 - fb) * at(a1, b) + fb * at(a1, b1));
}

}  // namespace

double HysteresisSchedule::lookup(double vin, double iload) const { return bilinear(*this, h, vin, iload); }

double HysteresisSchedule::offset(double vin, double iload) const {
  return vo_offset.empty() ? 0.0 : bilinear(*this, vo_offset, vin, iload);
}

Range scheduled_load_range(const Circuit& c) {
  const Range& R = c.Ro_ohm;
  if (R.min == R.max) return c.iload_A;
  // The controller keeps Ro.nominal, so its estimator reads a load resistance Ro as the extra
  // load vo*(1/Ro - 1/Ro.nominal) (validation's Ro corners, docs/simulator.md): the schedule
  // covers that equivalent load, or h would be clamped at the table's edge there.
  const double v = c.vo_ref_V, g = 1.0 / R.nominal;
  return {c.iload_A.nominal, c.iload_A.min + v * (1.0 / R.max - g), c.iload_A.max + v * (1.0 / R.min - g)};
}

HysteresisSchedule hysteresis_schedule(const Circuit& c, const Matrix2& P, double fs_Hz, int n_vin,
                                       int n_iload) {
  HysteresisSchedule s;
  s.vin_V = grid_nodes(c.vin_V, n_vin);
  s.iload_A = grid_nodes(scheduled_load_range(c), n_iload);
  for (double vin : s.vin_V)
    for (double iload : s.iload_A) s.h.push_back(hysteresis_width(c, P, {vin, iload}, fs_Hz));
  return s;
}

FrequencyRange fixed_h_frequency_range(const Circuit& c, const Matrix2& P, double h,
                                       const HysteresisSchedule& grid) {
  FrequencyRange r{HUGE_VAL, 0.0};
  for (double vin : grid.vin_V)
    for (double iload : grid.iload_A) {
      const double fs = switching_frequency(c, P, {vin, iload}, h);
      r.min_Hz = std::min(r.min_Hz, fs);
      r.max_Hz = std::max(r.max_Hz, fs);
    }
  return r;
}

}  // namespace boostdesign
