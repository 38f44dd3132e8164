// The controller realization (ARCHITECTURE.md "A realization printed, never re-derived"): every
// table the switching controller uses, computed once by the design. The simulator's
// SwitchingController and the generated C both read these tables; neither recomputes them.
#pragma once

#include "boostdesign/estimator.hpp"
#include "boostdesign/hysteresis.hpp"
#include "boostdesign/model.hpp"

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

// The slow path of the multi-rate controller (docs/firmware.md "Multi-rate controller"): the
// estimator updated once every N fast samples from per-mode sums the fast path accumulates. Over
// block K (fast samples j = 1..N, x_0 the last sample of the previous block) the sampled estimator
// of one fast period, ξ_j = Φ ξ_{j-1} + u_j, u_j = E_prev,σ x_{j-1} + E_curr,σ x_j, is summed as
//   ξ_N = Φ^N ξ_0 + W Σ_j u_j,   W = (1/N) Σ_{i<N} Φ^i,
// which is exact when u_j is constant over the block, and at a fixed point (steady state) for any
// u_j with that mean; Φ^N keeps the estimator's own dynamics exact at every N. With the sums the
// fast path keeps, S_σ = Σ_{σ_{j-1}=σ} x_j and the on-time rise R = Σ_{σ_{j-1}=1} (x_j - x_{j-1}),
//   W Σ u = W_all (S_0 + S_1) + W_ends (x_0 - x_N) + W_prev1 (S_1 - R) + W_curr1 S_1,
// W_all = W (E_prev,0 + E_curr,0), W_ends = W E_prev,0, W_prev1 = W (E_prev,1 - E_prev,0),
// W_curr1 = W (E_curr,1 - E_curr,0).
struct SlowPath {
  bool split = false;              // fast/slow split (firmware.slow_divider > 1, or asked for)
  int divider = 1;                 // N: fast samples per slow period
  Eigen::MatrixXd PhiN_minus_I;    // n×n, e^{F N T} - I
  Eigen::MatrixXd W_all, W_ends, W_prev1, W_curr1;  // n×2 each
  long stall_blocks = 1;           // slow periods without a switch before the band is dropped
};

struct ControllerRealization {
  double period_s = 0.0;             // control period T = 1/f_ctrl, s
  bool continuous_comparator = false;  // comparator acts between samples (simulation.event_located)
  Matrix2 PD = Matrix2::Zero();      // P D: s(x) = (x - x*)' P D x (DESIGN.md §4)
  // x*(p̂) = [v_r (v_r/Ro + p̂2) / max(p̂1, p1_floor), v_r], v_r = vo* + vo_offset(p̂) (DESIGN.md §2
  // with the reference correction of the calibration).
  double vo_ref_V = 0.0;
  double inv_Ro_per_ohm = 0.0;       // 1 / Ro nominal
  double p1_floor_V = 0.0;
  bool h_scheduled = true;           // h and vo_offset from the tables (else the nominal values)
  HysteresisSchedule schedule;       // h (1/s) and vo_offset (V) on the uniform (vin, iLoad) grid
  double h_nominal = 0.0;            // at the nominal p, 1/s
  double vo_offset_nominal_V = 0.0;  // at the nominal p, V
  EstimatorRealization estimator;    // continuous ξ' = F ξ + B_σ x, p̂ = H ξ + J x
  SampledEstimator sampled;          // the same, exact at the samples (period_s)
  long stall_samples = 1;            // start-up/stall rule, samples (kStallPeriods / (fs T))
  double dither_rel = 0.0;           // threshold dither amplitude a (0: none)
  SlowPath slow;                     // the multi-rate split (slow.split false: one rate)
};

// The realization of a design's controller for the estimator form (filtered, or basic when
// `basic`) at the control period T, with the design's hysteresis tables (schedule, h_nominal,
// vo_offset_nominal_V).
ControllerRealization realize_controller(const Design& design, double period_s, bool basic);

// The slow-path tables of `rz` (its sampled estimator and stall rule) for N fast samples per
// slow period; split = true runs the split even at N = 1 (tests compare it with one rate).
SlowPath realize_slow_path(const ControllerRealization& rz, int divider, bool split);

}  // namespace boostdesign
