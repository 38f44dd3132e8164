// The controller realization (ControllerRealization, design_types.hpp): the start-up and dither
// constants it is built with and realize_controller, which computes it.
#pragma once

#include "boostdesign/design_types.hpp"
#include "boostdesign/model.hpp"
#include "estimator.hpp"
#include "hysteresis.hpp"

namespace boostdesign {

struct Design;

namespace controller_defaults {
// Start-up and stall rule (docs/estimator.md "Start-up"): when the command has not changed for
// this many target switching periods, the next decisions drop the band (σ = [s < 0]) until the
// command changes. A running loop crosses the band twice a period, so only a stalled loop (a
// mode's rest point inside the band, as at power-up) ever reaches it. The count starts full, so
// the very first decision is σ = [s < 0] too.
inline constexpr double kStallPeriods = 10.0;
// Threshold dither of a sampled comparator (docs/calibration.md "Sampled comparator"): without
// noise a sampled hysteresis locks to whole samples per period, in steps of the denominator of
// σ* (3 to 9 samples, i.e. 3-9 % of fs at 100 samples a period), so no h gives the target fs.
// Each decision compares with h (1 + a (u_k - 1/2)), u_k = frac(k φ) (φ the golden ratio, a
// 32-bit counter: the same sequence in every precision), which spreads the detection over one
// sample and makes the mean fs continuous in h. a = kDitherSamples × the change of s per sample
// in the shortest phase relative to h, 2 fs T / min(σ*min, 1 - σ*max), at most kDitherMax.
inline constexpr double kDitherSamples = 1.0;
inline constexpr double kDitherMax = 0.5;
inline constexpr unsigned kDitherSeed = 2463534242u;  // xorshift32 state at init (Marsaglia's example seed)
}  // namespace controller_defaults

// The realization of a design's controller for the estimator form (filtered, or basic when
// `basic`) at the control period T, with the design's hysteresis tables (schedule, h_nominal,
// vo_offset_nominal_V).
ControllerRealization realize_controller(const Design& design, double period_s, bool basic);

// The slow-path tables of `rz` (its sampled estimator and stall rule) for N fast samples per
// slow period; split = true runs the split even at N = 1 (tests compare it with one rate).
SlowPath realize_slow_path(const ControllerRealization& rz, int divider, bool split);

}  // namespace boostdesign
