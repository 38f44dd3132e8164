// Hysteresis width and steady-state switching frequency (DESIGN.md §4, eq. switchingFrequency).
#pragma once

#include <vector>

#include "boostdesign/model.hpp"

namespace boostdesign {

// The factor f_s · 2h = |w'b0 · w'b1| / (|w'b0| + |w'b1|), w = P D x*, b_σ = A_σ x* + G p (V·A-ish units
// of s per second). Depends only on the circuit, P and p.
double switching_rate_factor(const Circuit& c, const Matrix2& P, const Vector2& p);

// fs(p) for a given width h (Hz).
double switching_frequency(const Circuit& c, const Matrix2& P, const Vector2& p, double h);

// h(p) giving the target fs (same units as s(x)).
double hysteresis_width(const Circuit& c, const Matrix2& P, const Vector2& p, double fs_Hz);

// h on a grid over [vin.min, vin.max] × [iload.min, iload.max], row-major: h[i_vin * n_iload + j].
// Firmware interpolates bilinearly between grid nodes and clamps to the box edges.
struct HysteresisSchedule {
  std::vector<double> vin_V;     // n_vin nodes, ascending
  std::vector<double> iload_A;   // n_iload nodes, ascending (one node when min == max)
  std::vector<double> h;         // n_vin × n_iload
  // Reference correction v_r - vo* (V) on the same grid (hysteresis calibration; empty = 0).
  std::vector<double> vo_offset;
  double lookup(double vin, double iload) const;  // h, bilinear, clamped
  double offset(double vin, double iload) const;  // vo_offset, bilinear, clamped (0 if empty)
};
HysteresisSchedule hysteresis_schedule(const Circuit& c, const Matrix2& P, double fs_Hz, int n_vin,
                                       int n_iload);

// fs range over the operating box (on the schedule grid) when h is fixed.
struct FrequencyRange {
  double min_Hz = 0.0;
  double max_Hz = 0.0;
};
FrequencyRange fixed_h_frequency_range(const Circuit& c, const Matrix2& P, double h,
                                       const HysteresisSchedule& grid);

}  // namespace boostdesign
