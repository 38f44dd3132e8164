// Hysteresis width and steady-state switching frequency (DESIGN.md §4, eq. switchingFrequency).
#pragma once

#include <vector>

#include "boostdesign/design_types.hpp"
#include "boostdesign/model.hpp"

namespace boostdesign {

// The factor f_s · 2h = |w'b0 · w'b1| / (|w'b0| + |w'b1|), w = P D x*, b_σ = A_σ x* + G p (V·A-ish units
// of s per second). Depends only on the circuit, P and p.
double switching_rate_factor(const Circuit& c, const Matrix2& P, const Vector2& p);

// fs(p) for a given width h (Hz).
double switching_frequency(const Circuit& c, const Matrix2& P, const Vector2& p, double h);

// h(p) giving the target fs (same units as s(x)).
double hysteresis_width(const Circuit& c, const Matrix2& P, const Vector2& p, double fs_Hz);

// The formula's h (hysteresis_width) at the nodes of an n_vin × n_iload grid over the box.
// The iLoad axis of the schedule: circuit.iload, widened by the load the estimator reads at the
// ends of an Ro range.
Range scheduled_load_range(const Circuit& c);
HysteresisSchedule hysteresis_schedule(const Circuit& c, const Matrix2& P, double fs_Hz, int n_vin,
                                       int n_iload);

// fs range over the operating box (on the schedule grid) when h is fixed.
FrequencyRange fixed_h_frequency_range(const Circuit& c, const Matrix2& P, double h,
                                       const HysteresisSchedule& grid);

}  // namespace boostdesign
