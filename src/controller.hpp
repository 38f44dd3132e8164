// The switching controller of a Design, as firmware runs it: min-projection law with
// hysteresis (DESIGN.md §4) on x*(p̂), and the parameter estimator of DESIGN.md §5
// discretised exactly for the controller period. This double-precision class is the
// reference that the generated C controller (issue 4) must reproduce.
#pragma once

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"
#include "boostdesign/model.hpp"
#include "realization.hpp"

namespace boostdesign {

// The sampled decision delay in whole control periods (config measurement.delay, docs/plant.md
// "Measurement chain"): the plant holds at a sample the command decided this many samples before
// the latest one. 0 without a measurement section; the part of a period beyond whole periods is
// not modelled (the mode changes inside that period).
inline int decision_delay_periods(const Config& cfg) {
  if (!cfg.measurement.given) return 0;
  const double periods = std::floor(cfg.measurement.delay_s / cfg.simulation.controller_period_s + 1e-9);
  return static_cast<int>(std::min(std::max(periods, 0.0), static_cast<double>(limits::kMaxDelayPeriods)));
}

// Estimator structure (DESIGN.md §5).
enum class EstimatorForm {
  None,      // p̂ fixed at the nominal p (scenario S1)
  Basic,     // unfiltered: ẑ' = H ẑ + (Hκ - κA_σ) x, ζ̂ = ẑ + κx, H = A_p - κ G C_p
  Filtered,  // r first-order filters, θ = γλ I2 (Astolfi–Zaccarian–Jungers), η uses ζ̂ (erratum 2)
};

// One controller period T (s), at sample k with measurement x_k (every table from the design's
// ControllerRealization, realization.hpp):
//   1. estimator: ξ_k = ξ_{k-1} + (Fd - I) ξ_{k-1} + E_prev(σ̄) x_{k-1} + E_curr(σ̄) x_k, the
//      continuous estimator ξ' = F ξ + B_σ x integrated exactly along the plant's own motion
//      between the two samples (SampledEstimator, estimator.hpp); σ̄ is the fraction of the
//      period spent in σ = 1 (0 or 1 with a sampled comparator; event-located switching blends
//      the two modes' tables by it);
//   2. p̂_k = Cξ ξ_k + Dξ x_k (Dξ = C_p κ for the basic form, 0 for the filtered one);
//   3. x*(p̂) = [v_r (v_r/Ro + p̂2) / max(u, p1_floor), v_r], v_r = vo* + vo_offset(p̂), u = p̂1
//      (the lossy converter: u = v_r (1 - σ*(p̂)), docs/plant.md §2)
//      (DESIGN.md §2 with the calibrated reference correction);
//   4. h = schedule(p̂) (bilinear, clamped) or h_nominal, dithered by h a (u_k - 1/2) for a
//      sampled comparator (realization.hpp); the band is dropped (h = 0) while the command has
//      not changed for stall_samples samples (start-up/stall rule, realization.hpp);
//   5. s = (x_k - x*)' P D x_k; σ = 1 if s ≤ c - h, σ = 0 if s ≥ c + h, else held. Steps 3 and 5
//      are evaluated multiplied by max(p̂1, p1_floor) > 0, which leaves out the division.
//   6. Timing-error shaping (sampled comparator, docs/calibration.md §5): a decision taken at
//      the first sample past a threshold overshoots the undithered threshold c ± h by o, which
//      moves the cycle's mean s by ±o/2. The band centre c is set to minus the last up- and
//      down-switch's ±o/2, so the error of each cycle cancels the previous one's: the timing
//      error reaches vo first-differenced (first-order noise shaping, as in a ΣΔ modulator),
//      not as a random walk through the sliding dynamics. c = 0 with a continuous comparator.
class SwitchingController {
 public:
  static constexpr int kMaxStates = limits::kMaxExoStates + 2 * limits::kMaxFilterOrder;  // m + 2r
  static constexpr int kMaxGrid = limits::kMaxGridPoints;  // schedule nodes per axis: the loader's limit

  // form None ignores the design's estimator; Filtered reads the design's realization (r ≥ 1);
  // Basic realizes the unfiltered estimator. A controller period other than the realization's
  // (config.simulation.controller_period changed after synthesis) is realized anew by the same
  // function, realize_controller.
  SwitchingController(const Design& design, EstimatorForm form);
  // The estimator form the design's config asks for (Filtered: r ≥ 1 filters).
  static EstimatorForm configured_form(const Design& design);

  // Resets: p̂ = (vin0, iload0) (the estimator's initial guess; for form None the known p is
  // used whatever is passed), mode σ = 0, the stall count full (the first decision has no band).
  // The estimator's internal states are set at the first step from the first measurement.
  void init(double vin0_V, double iload0_A);

  // Form None only: the p the controller assumes (default: the nominal p).
  void set_known_parameters(double vin_V, double iload_A) { p_known_ << vin_V, iload_A; }
  // Fixed h (1/s) and reference correction (V) instead of the schedule (hysteresis calibration).
  void set_fixed_width(double h, double vo_offset_V) {
    h_scheduled_ = false;
    h_nominal_ = h;
    vo_offset_nominal_ = vo_offset_V;
  }

  // The comparator acts between samples (event-located simulation): no threshold dither and no
  // timing-error shaping, which only a sampled comparator needs.
  void use_continuous_comparator() {
    dither_rel_ = 0.0;
    shaping_ = false;
    center_ = 0.0;
    delay_periods_ = 0;  // measurement.delay is a sampled loop's; the comparator acts at once
  }

  // One controller period with the same measurement for comparator and estimator. Returns σ.
  int step(double iL_meas_A, double vo_meas_V) { return step(iL_meas_A, vo_meas_V, iL_meas_A, vo_meas_V); }
  // Split measurements: the comparator sees (iLc, voc), the estimator (iLe, voe)
  // (noise.seen_by = controller or estimator).
  int step(double iLc_A, double voc_V, double iLe_A, double voe_V) {
    if (measurement_map_) {  // the capacitor voltage behind vo; the estimator's shifted coordinates
      voc_V = capacitor_voltage(iLc_A, voc_V, applied_);
      voe_V = estimator_voltage(iLe_A, voe_V, applied_);
    }
    if (split_) return step_multirate(iLc_A, voc_V, iLe_A, voe_V);
    if (form_ != EstimatorForm::None) estimate_from(iLe_A, voe_V);
    update_equilibrium();
    since_switch_ += since_switch_ <= stall_samples_ ? 1 : 0;
    dither_ ^= dither_ << 13;  // xorshift32 (Marsaglia 2003): the same words in C and C++
    dither_ ^= dither_ >> 17;
    dither_ ^= dither_ << 5;
    h_band_scaled_ = h_ * (1.0 + dither_rel_ * (static_cast<double>(dither_) * 0x1p-32 - 0.5)) * p1c_;
    h_scaled_ = since_switch_ > stall_samples_ ? 0.0 : h_band_scaled_;
    s_scaled_ = surface_scaled_at(iLc_A, voc_V);
    const int before = sigma_;
    sigma_before_ = before;
    shaping_before_ = {center_, mean_error_up_, mean_error_down_};
    if (s_scaled_ <= center_ - h_scaled_) sigma_ = 1;
    else if (s_scaled_ >= center_ + h_scaled_) sigma_ = 0;
    if (sigma_ != before) {
      since_switch_ = 0;
      if (shaping_) shape_timing_error(h_ * p1c_);
    }
    record_decision();
    duty_ = applied_;  // the mode the plant holds over the coming period
    sigma_held_ = applied_;
    return sigma_;
  }

  Vector2 estimate() const { return {p_hat_[0], p_hat_[1]}; }  // p̂ = [vin (V), iLoad (A)]
  double surface() const { return s_scaled_ / p1c_; }           // s at the last sample
  double width() const { return h_; }                          // h in use
  double decision_center() const { return shaping_before_[0] / p1c_; }  // c of the last decision
  int mode() const { return sigma_; }
  Vector2 equilibrium_estimate() const { return {iL_num_ / p1c_, vo_r_}; }  // x*(p̂)

  // s(x) with the current x*(p̂) (no state change).
  double surface_at(double iL_A, double vo_V) const { return surface_scaled_at(iL_A, vo_V) / p1c_; }
  // The comparator between samples (event-located switching): ≥ 0 where the comparator leaves
  // mode σ at state (iL, vo), i.e. s ≥ h in σ = 1 and s ≤ -h in σ = 0, evaluated as p̂1·(±s - h).
  double switch_condition(double iL_A, double vo_V, int sigma) const {
    const double s = surface_scaled_at(iL_A, capacitor_voltage(iL_A, vo_V, sigma));
    return sigma ? s - h_scaled_ : -s - h_scaled_;
  }
  // Event-located switching: the comparator fired between samples (the band is back at once).
  // With a sampled comparator: the command imposed for this sample instead of the decision just
  // taken (a test following another controller); the shaping then records what that decision
  // would have.
  void set_mode(int sigma) {
    if (sigma == sigma_) return;
    sigma_ = sigma;
    decisions_ = (decisions_ & ~1U) | static_cast<std::uint32_t>(sigma);
    applied_ = static_cast<int>((decisions_ >> delay_periods_) & 1U);
    since_switch_ = 0;
    h_scaled_ = h_band_scaled_;
    if (shaping_) {
      center_ = shaping_before_[0];
      mean_error_up_ = shaping_before_[1];
      mean_error_down_ = shaping_before_[2];
      if (sigma_ != sigma_before_) shape_timing_error(h_ * p1c_);
    }
  }
  // Continue from a state held in mode σ as if it had just switched there (warm starts).
  void resume_in_mode(int sigma) {
    sigma_ = sigma;
    sigma_held_ = sigma;
    decisions_ = sigma ? ~0U : 0U;  // held long enough that the plant has it too
    applied_ = sigma;
    since_switch_ = 0;
    idle_blocks_ = 0;
    live_.h = live_.h_band;
  }
  // Fraction of the last period spent in σ = 1 (used by the next estimator update).
  void set_applied_duty(double duty) { duty_ = duty; }

  // Schedule lookup as the controller evaluates it (uniform grid, bilinear, clamped to the box
  // edges): h, and the reference correction into vo_offset. The same values as
  // HysteresisSchedule::lookup/offset up to rounding. p̂ moves slowly, so the cell of the last
  // lookup is kept and only searched again when p̂ leaves it.
  double lookup_h(double vin_V, double iload_A, double& vo_offset_V) const {
    const double v = std::min(std::max(vin_V, vin_lo_), vin_hi_);
    const double i = std::min(std::max(iload_A, iload_lo_), iload_hi_);
    if (v < cell_.vin0 || v > cell_.vin1 || i < cell_.iload0 || i > cell_.iload1) select_cell(v, i);
    // Bilinear form per cell in the fractions (fa, fb) ∈ [0, 1]: h = c0 + c1 fa + c2 fb + c3 fa fb.
    const double fa = (v - cell_.vin0) * inv_dvin_, fb = (i - cell_.iload0) * inv_diload_;
    vo_offset_V = cell_.o[0] + fa * (cell_.o[1] + fb * cell_.o[3]) + fb * cell_.o[2];
    return cell_.c[0] + fa * (cell_.c[1] + fb * cell_.c[3]) + fb * cell_.c[2];
  }
  double lookup_h(double vin_V, double iload_A) const {
    double unused = 0.0;
    return lookup_h(vin_V, iload_A, unused);
  }

  // Steps 3-4 at any p̂ (no state change): h (1/s), v_r (V), p1c = max(u, p1_floor) (V) and iL_num.
  struct Equilibrium {
    double h = 0, vo_r = 0, p1c = 1, iL_num = 0;
  };
  // Inlined: the exact engine evaluates it at every probe of its comparator.
  [[gnu::always_inline]] Equilibrium equilibrium_at(double p1_V, double p2_A) const {
    Equilibrium q;
    double offset = vo_offset_nominal_;
    q.h = h_scheduled_ ? lookup_h(p1_V, p2_A, offset) : h_nominal_;
    q.vo_r = vo_ref_ + offset;
    const double Io = q.vo_r * inv_Ro_ + p2_A;
    const double u = equivalent_input_voltage(loss_, p1_V, p2_A, q.vo_r, Io);
    q.p1c = u > p1_floor_ ? u : p1_floor_;
    q.iL_num = q.vo_r * Io;
    return q;
  }

  // The continuous controller of the exact engine (sim_exact.cpp, docs/simulator.md "Exact
  // engine"): the estimator as the linear system ξ' = F ξ + B_σ y, p̂ = output(ξ, y), with y the
  // estimator's input from a measurement, and the comparator at any p̂.
  const EstimatorRealization& continuous_estimator() const { return continuous_; }
  // y = (iL, z) from a measurement (iL, vo) with the plant in the controller's mode σ (the
  // measurement map, docs/plant.md §3; y = (iL, vo) for the ideal converter).
  Vector2 estimator_input(double iL_A, double vo_V, int sigma) const {
    return {iL_A, measurement_map_ ? estimator_voltage(iL_A, vo_V, sigma) : vo_V};
  }
  // ξ at the first measurement y (the estimator's start from init(p̂0)).
  void initial_estimator_state(const Vector2& y, double* xi) const {
    for (int i = 0; i < n_; ++i) xi[i] = xi0_[static_cast<size_t>(i)] + Init_[static_cast<size_t>(2 * i)] * y(0) + Init_[static_cast<size_t>(2 * i + 1)] * y(1);
  }
  // p̂ from the estimator state ξ and its input y (step 2 with the shift and the dead-time map).
  Vector2 output_estimate(const double* xi, const Vector2& y) const { return estimate_output(xi, y(0), y(1)); }
  // The comparator at p̂ and a measurement (iL, vo): ≥ 0 where it leaves σ, with the band
  // (band = false: stalled, h = 0); as switch_condition, but with x*(p̂) and h(p̂) of this p̂.
  double switch_condition_at(double p1_V, double p2_A, double iL_A, double vo_V, int sigma, bool band) const {
    return switch_condition_with(equilibrium_at(p1_V, p2_A), p2_A, iL_A, vo_V, sigma, band);
  }
  // The same with x*, h of q (computed once when p̂ does not move).
  double switch_condition_with(const Equilibrium& q, double p2_A, double iL_A, double vo_V, int sigma, bool band) const {
    const double s = surface_scaled_with(q.p1c, q.iL_num, q.vo_r, iL_A, capacitor_voltage_with(p2_A, iL_A, vo_V, sigma));
    const double h = band ? q.h * q.p1c : 0.0;
    return sigma ? s - h : -s - h;
  }
  // s at p̂ and (iL, vo) in σ (the exact engine's output rows).
  double surface_at_estimate(double p1_V, double p2_A, double iL_A, double vo_V, int sigma) const {
    const Equilibrium q = equilibrium_at(p1_V, p2_A);
    return surface_scaled_with(q.p1c, q.iL_num, q.vo_r, iL_A, capacitor_voltage_with(p2_A, iL_A, vo_V, sigma)) / q.p1c;
  }
  double width_at(double p1_V, double p2_A) const { return equilibrium_at(p1_V, p2_A).h; }
  Vector2 known_parameters() const { return p_known_; }

  // The multi-rate split (docs/firmware.md "Multi-rate controller"), as the generated
  // step_fast/step_slow run it when the slow path meets its deadline of one slow period: the fast
  // path every sample, the slow path on each completed block of N samples, its result taken into
  // use by the fast path at the next block end (one slow period of latency, whatever the slow
  // task's timing). On when the realization says so; use_multirate asks for it at any N ≥ 1.
  void use_multirate(const SlowPath& slow);
  bool multirate() const { return split_; }
  int slow_divider() const { return split_ ? divider_ : 1; }

  EstimatorForm form() const { return form_; }
  int estimator_states() const { return n_; }
  double period_s() const { return T_; }
  double p1_floor_V() const { return p1_floor_; }
  long stall_samples() const { return stall_samples_; }

 private:
  void estimate_from(double iL_A, double vo_V);
  Vector2 estimate_output(const double* xi, double iL_A, double vo_V) const;
  // Out of the step's inline path (kept short for the common n = 4): the first sample, and the
  // estimator update for the other dimensions (fixed-size kernels for n = 2, 6, generic otherwise).
  [[gnu::noinline]] void start(double iL_A, double vo_V) {
    for (int i = 0; i < n_; ++i) xi_[i] = xi0_[i] + Init_[2 * i] * iL_A + Init_[2 * i + 1] * vo_V;
    started_ = true;
  }
  [[gnu::noinline]] void propagate_other(int n, double iL_A, double vo_V) {
    switch (n) {
      case 2: propagate<2>(n, iL_A, vo_V); break;
      case 6: propagate<6>(n, iL_A, vo_V); break;
      default: propagate<0>(n, iL_A, vo_V); break;
    }
  }
  void select_cell(double vin_V, double iload_A) const;  // the schedule cell holding (vin, iLoad)
  // Step 6 after a switch at this sample: half the overshoot past the undithered threshold
  // c ± h (the dither's share included), signed as it moves the mean s; c = -(last up + last down).
  // h_v: the undithered threshold v h of the coefficients the decision used.
  void shape_timing_error(double h_v) {
    const double threshold = sigma_ == 0 ? center_ + h_v : center_ - h_v;
    (sigma_ == 0 ? mean_error_up_ : mean_error_down_) = 0.5 * (s_scaled_ - threshold);
    center_ = -(mean_error_up_ + mean_error_down_);
  }
  // The latest decision into the delay line; applied_ = the one the plant holds over the coming
  // period (the latest without a delay).
  void record_decision() {
    decisions_ = (decisions_ << 1) | static_cast<std::uint32_t>(sigma_);
    applied_ = static_cast<int>((decisions_ >> delay_periods_) & 1U);
  }
  // The dead time's map (docs/plant.md §3): the estimator's model holds σ over each period, so it
  // reads the body diode's 2δ a period (δ = t_dead fs) as a lower p: to first order in δ,
  // p = p̃ + [δ vo + 2δ v_f + 2δ (r_d - r_on) iL, δ iL] at the sample (vo in the estimator's
  // coordinate).
  void correct_dead_time(double iL_A, double vo_V) {
    p_hat_[0] = p_hat_[0] + ((dead_fraction_ * vo_V + v_dead_) + r_dead_ * iL_A);
    p_hat_[1] = p_hat_[1] + dead_fraction_ * iL_A;
  }
  // The capacitor voltage behind a measured vo (docs/plant.md §1): vC = vo/ρ - r_C (iD - p̂2), iD =
  // iL in σ = 0 (the mode the plant held up to the sample: applied_); vo itself without ESR.
  double capacitor_voltage(double iL_A, double vo_V, int sigma) const {
    return capacitor_voltage_with(p_hat_[1], iL_A, vo_V, sigma);
  }
  double capacitor_voltage_with(double p2_A, double iL_A, double vo_V, int sigma) const {
    if (r_C_ == 0.0) return vo_V;
    return vo_V * inv_rho_ - r_C_ * ((sigma == 0 ? iL_A : 0.0) - p2_A);
  }
  // The estimator's coordinate z = (vo + v_f)/ρ - r_C iD (docs/plant.md §3), in which the plant
  // is x' = A_σ x + G p̃ exactly; vo itself for the ideal converter.
  double estimator_voltage(double iL_A, double vo_V, int sigma) const {
    return (vo_V + v_shift_) * inv_rho_ - r_C_ * (sigma == 0 ? iL_A : 0.0);
  }
  // x*(p̂) = [iL_num / p1c, v_r] with p1c = max(p̂1, p1_floor) and iL_num = v_r (v_r/Ro + p̂2)
  // (DESIGN.md §2). The division is left out of the per-step path: the comparator works on
  // s·p1c (p1c > 0), as the firmware does.
  void update_equilibrium() {
    const Equilibrium q = equilibrium_at(p_hat_[0], p_hat_[1]);
    h_ = q.h;
    vo_r_ = q.vo_r;
    p1c_ = q.p1c;
    iL_num_ = q.iL_num;
  }
  // s·p1c = (iL·p1c - iL_num)·(PD x)_0 + (vo - v_r)·p1c·(PD x)_1.
  double surface_scaled_at(double iL_A, double vo_V) const {
    return surface_scaled_with(p1c_, iL_num_, vo_r_, iL_A, vo_V);
  }
  double surface_scaled_with(double p1c, double iL_num, double vo_r, double iL_A, double vo_V) const {
    return (iL_A * p1c - iL_num) * (M_[0] * iL_A + M_[1] * vo_V) + (vo_V - vo_r) * p1c * (M_[2] * iL_A + M_[3] * vo_V);
  }
  // ξ ← ξ + (Fd - I) ξ + E_prev(σ̄) x_prev + E_curr(σ̄) x; NF > 0 fixes the dimension at compile
  // time, 0 uses n.
  template <int NF>
  void propagate(int n, double iL_A, double vo_V) {
    const int nn = NF > 0 ? NF : n;
    const double u0 = x_prev_[0], u1 = x_prev_[1], d = duty_;
    // E(σ̄): a whole period in one mode (always, without event location) needs no blend.
    const double* ep = Ep0_.data();
    const double* ec = Ec0_.data();
    double epm[2 * kMaxStates], ecm[2 * kMaxStates];
    if (d == 1.0) {
      ep = Ep1_.data();
      ec = Ec1_.data();
    } else if (d != 0.0) {
      for (int i = 0; i < 2 * nn; ++i) {
        epm[i] = Ep0_[static_cast<size_t>(i)] + d * dEp_[static_cast<size_t>(i)];
        ecm[i] = Ec0_[static_cast<size_t>(i)] + d * dEc_[static_cast<size_t>(i)];
      }
      ep = epm;
      ec = ecm;
    }
    if constexpr (NF > 0) {
      // Fixed size, column form next = ξ + Σ_j col_j(Fd - I) ξ_j + E x: whole-vector operations
      // the compiler vectorises, and no scalar stores read back as vectors (store forwarding).
      double next[NF];
      for (int i = 0; i < NF; ++i)
        next[i] = xi_[i] + ep[2 * i] * u0 + ep[2 * i + 1] * u1 + ec[2 * i] * iL_A + ec[2 * i + 1] * vo_V;
      for (int j = 0; j < NF; ++j) {
        const double xj = xi_[j];
        const double* col = &Fd_cm_[static_cast<size_t>(j * NF)];
        for (int i = 0; i < NF; ++i) next[i] += col[i] * xj;
      }
      for (int i = 0; i < NF; ++i) xi_[i] = next[i];
    } else {
      double next[kMaxStates];
      for (int i = 0; i < nn; ++i) {
        const double* row = &Fd_[static_cast<size_t>(i * nn)];
        double acc = ep[2 * i] * u0 + ep[2 * i + 1] * u1 + ec[2 * i] * iL_A + ec[2 * i + 1] * vo_V;
        for (int j = 0; j < nn; ++j) acc += row[j] * xi_[j];
        next[i] = xi_[i] + acc;
      }
      for (int i = 0; i < nn; ++i) xi_[i] = next[i];
    }
  }
  // The share of the period just ended that counts as DCM (docs/plant.md §3 "Estimator in DCM"),
  // from what was known at its start: none unless it started in "off"; all of its off part when
  // iL may reach 0 within it, i.e. iL_{k-1} below the off-mode fall of iL over that part (on the
  // ramp from x_{k-1} with p̂_{k-1}) plus the threshold. Counting the end of the off ramp as DCM
  // loses that ramp's information on p1 but biases nothing (its charge to the output is below one
  // period's fall); the generated C evaluates the same rule at the period start.
  double dcm_share() const {
    if (sigma_held_ != 0) return 0.0;
    const double off = 1.0 - duty_;
    const double fall = -(ramp_iL_ * x_prev_[0] + ramp_z_ * x_prev_[1] + ramp_p1_ * p_hat_[0]);  // A per period
    return x_prev_[0] < std::max(fall, 0.0) * off + dcm_threshold_ ? off : 0.0;
  }
  // The update over a period with a share w in DCM: Fd - I, E_prev and E_curr blended by the time
  // in each mode (off: 1 - duty - w, on: duty, dcm: w).
  [[gnu::noinline]] void propagate_dcm(int n, double w, double iL_A, double vo_V) {
    const double u0 = x_prev_[0], u1 = x_prev_[1], d = duty_, w_off = 1.0 - d - w;
    double next[kMaxStates];
    for (int i = 0; i < n; ++i) {
      double acc = 0.0;
      const int a = 2 * i, b = 2 * i + 1;
      acc += (w_off * Ep0_[a] + d * Ep1_[a] + w * Ep_dcm_[a]) * u0;
      acc += (w_off * Ep0_[b] + d * Ep1_[b] + w * Ep_dcm_[b]) * u1;
      acc += (w_off * Ec0_[a] + d * Ec1_[a] + w * Ec_dcm_[a]) * iL_A;
      acc += (w_off * Ec0_[b] + d * Ec1_[b] + w * Ec_dcm_[b]) * vo_V;
      for (int j = 0; j < n; ++j) {
        const size_t ij = static_cast<size_t>(i * n + j);
        acc += ((1.0 - w) * Fd_[ij] + w * Fd_dcm_[ij]) * xi_[j];
      }
      next[i] = xi_[i] + acc;
    }
    for (int i = 0; i < n; ++i) xi_[i] = next[i];
  }
  // Fast-path coefficients (split): s·p1c = x'Ax - b'x with A = p1c·sym(P D) and
  // b = (P D)'(iL_num, v_r p1c) (the single-rate surface expanded), thresholds ±h.
  struct FastCoefficients {
    double a_iL2 = 0, a_iLvo = 0, a_vo2 = 0, b_iL = 0, b_vo = 0;
    double h = 0;       // threshold in use, V/s (0 while stalled)
    double h_band = 0;  // p1c h (1 + dither), V/s
    double p1c = 1, iL_num = 0, vo_r = 0, h_unscaled = 0;  // for the diagnostics (surface, width, x*)
  };
  // What the fast path accumulates over one block (the sums of SlowPath, realization.hpp).
  struct Block {
    double sum[2][2] = {{0, 0}, {0, 0}};  // S_σ: Σ x_j over samples ending a period in mode σ
    double rise[2] = {0, 0};              // Σ ±x at switch events (+ at 1→0, - at 0→1)
    double x_end[2] = {0, 0};             // the block's last sample
    int sigma_end = 0;                    // the plant's mode after it (the command decided at it without a delay)
    bool switched = false;                // a switch inside the block
  };
  int step_multirate(double iLc_A, double voc_V, double iLe_A, double voe_V) {
    const int before = sigma_;
    const int held = applied_;  // the plant's mode over the period just ended
    const FastCoefficients& q = live_;
    s_scaled_ = iLc_A * (q.a_iL2 * iLc_A + q.a_iLvo * voc_V - q.b_iL) + voc_V * (q.a_vo2 * voc_V - q.b_vo);
    acc_.sum[held][0] += iLe_A;
    acc_.sum[held][1] += voe_V;
    if (s_scaled_ <= center_ - q.h) sigma_ = 1;
    else if (s_scaled_ >= center_ + q.h) sigma_ = 0;
    if (sigma_ != before) {  // out of line in the firmware (two a switching period)
      acc_.switched = true;
      live_.h = live_.h_band;
      if (shaping_) shape_timing_error(live_.h_unscaled * live_.p1c);  // step 6, coefficients in use
    }
    record_decision();
    if (applied_ != held) {  // the plant's switch: the on-time rise of the block
      const double sign = applied_ ? -1.0 : 1.0;
      acc_.rise[0] += sign * iLe_A;
      acc_.rise[1] += sign * voe_V;
    }
    if (--count_ == 0) {
      block_end(iLe_A, voe_V);
      slow_update();
    }
    duty_ = applied_;
    return sigma_;
  }
  void block_end(double iL_A, double vo_V);
  void slow_update();
  void publish();  // x*(p̂), h(p̂), the dither and the stall rule into next_

  EstimatorForm form_ = EstimatorForm::None;
  EstimatorRealization continuous_;  // the continuous estimator (exact engine)
  int n_ = 0;     // estimator states
  double T_ = 0;  // controller period, s
  std::array<double, kMaxStates * kMaxStates> Fd_{};     // Fd - I, row-major n×n
  std::array<double, kMaxStates * kMaxStates> Fd_cm_{};  // Fd - I, column-major n×n
  // E_prev, E_curr of σ = 0 and σ = 1 and their differences, row-major n×2.
  std::array<double, kMaxStates * 2> Ep0_{}, Ep1_{}, dEp_{}, Ec0_{}, Ec1_{}, dEc_{};
  std::array<double, 2 * kMaxStates> Cxi_{};
  std::array<double, 4> Dxi_{};
  std::array<double, kMaxStates> xi_{}, xi0_{};  // state, initial ξ (padded)
  std::array<double, kMaxStates * 2> Init_{};  // ξ at first sample = xi0 + Init · x
  std::array<double, kMaxStates * 2> init_p_{};  // xi0 = init_p · p̂0, row-major n×2
  // Discontinuous conduction (diode rectifier, docs/plant.md §3): the DCM tables, the off-mode
  // ramp that predicts iL = 0 within a period, and the iL that counts as 0.
  bool dcm_ = false;
  std::array<double, kMaxStates * kMaxStates> Fd_dcm_{};  // Fd_dcm - I, row-major n×n
  std::array<double, kMaxStates * 2> Ep_dcm_{}, Ec_dcm_{};
  double ramp_iL_ = 0, ramp_z_ = 0, ramp_p1_ = 0, dcm_threshold_ = 0;
  int sigma_held_ = 0;  // the command at the start of the period in progress
  int m_ = 0;  // exo-states
  int select_[2] = {-1, -1};  // p̂_i = ξ[select_i] when row i of Cξ is a unit vector
  bool feedthrough_ = false;  // Dξ ≠ 0
  bool started_ = false;
  double x_prev_[2] = {0.0, 0.0};

  double M_[4] = {0, 0, 0, 0};  // P D, row-major
  double vo_ref_ = 0, inv_Ro_ = 0, p1_floor_ = 0;
  LossCoefficients loss_;  // the lossy x* (docs/plant.md §2); lossless: u = p̂1
  // The measurement map (docs/plant.md §3): the comparator works on vC (ESR), the estimator on z
  // and estimates p̃2 = iLoad - v_f/Ro exactly (the diode's drop becomes part of the load); p̂2 is
  // shifted back.
  bool measurement_map_ = false;
  double r_C_ = 0, inv_rho_ = 1, v_shift_ = 0, iload_shift_ = 0;
  double dead_fraction_ = 0, v_dead_ = 0, r_dead_ = 0;  // the dead time's map (0: none)
  Vector2 p_known_ = Vector2::Zero();
  bool h_scheduled_ = false;
  double h_nominal_ = 0, vo_offset_nominal_ = 0;
  long stall_samples_ = 1, since_switch_ = 0;
  double dither_rel_ = 0;
  bool shaping_ = false;  // step 6: with the threshold dither, for a sampled comparator
  // Step 6, units of s·p1c: band centre c, the last up- and down-switch's mean-s error (±o/2).
  double center_ = 0, mean_error_up_ = 0, mean_error_down_ = 0;
  std::array<double, 3> shaping_before_{};  // the three before this sample's decision (set_mode)
  int sigma_before_ = 0;
  std::uint32_t dither_ = 0;  // u_k = dither_ 2^-32
  // Uniform schedule grid as bilinear cells (an axis with one node counts as one cell).
  int n_cell_vin_ = 1, n_cell_iload_ = 1;
  double vin_lo_ = 0, vin_hi_ = 0, iload_lo_ = 0, iload_hi_ = 0;  // the box
  double inv_dvin_ = 0, inv_diload_ = 0;
  std::array<double, kMaxGrid> vin_nodes_{}, iload_nodes_{};
  // Bilinear coefficients per cell, h and vo_offset (heap, sized once in the constructor: a
  // 101 × 101 grid would be 650 kB on the stack; only select_cell reads them).
  std::vector<double> cells_, offset_cells_;
  struct Cell {  // the cell of the last lookup (empty at first)
    double vin0 = HUGE_VAL, vin1 = -HUGE_VAL, iload0 = HUGE_VAL, iload1 = -HUGE_VAL;
    double c[4] = {0, 0, 0, 0};  // h
    double o[4] = {0, 0, 0, 0};  // vo_offset
  };
  mutable Cell cell_;

  bool split_ = false;
  int divider_ = 1;
  long stall_blocks_ = 1, idle_blocks_ = 0, count_ = 1;
  std::array<double, kMaxStates * kMaxStates> FdN_{};  // e^{F N T} - I, row-major n×n
  std::array<double, kMaxStates * 2> W_all_{}, W_ends_{}, W_prev1_{}, W_curr1_{};  // row-major n×2
  FastCoefficients live_, next_;
  bool published_ = false;
  Block acc_, done_;
  double x_first_[2] = {0.0, 0.0};  // the last sample of the previous block
  int sigma_first_ = 0;             // the plant's mode after it (Block::sigma_end)

  // The decision delay (decision_delay_periods): bit i of decisions_ is the command decided i samples
  // ago; applied_ the plant's σ over the coming period (at the next sample, the mode held up to it).
  int delay_periods_ = 0;
  std::uint32_t decisions_ = 0;
  int applied_ = 0;

  double p_hat_[2] = {0.0, 0.0};
  double p1c_ = 1, iL_num_ = 0, vo_r_ = 0, h_ = 0, h_scaled_ = 0, h_band_scaled_ = 0, s_scaled_ = 0, duty_ = 0;
  int sigma_ = 0;
};

inline Vector2 SwitchingController::estimate_output(const double* xi, double iL_A, double vo_V) const {
  double p0 = 0.0, p1 = 0.0;
  if (select_[0] >= 0) {  // Cξ picks two states (constant and polynomial models)
    p0 = xi[select_[0]];
    p1 = xi[select_[1]];
  } else {
    for (int j = 0; j < m_; ++j) {  // Cξ = [C_p 0]: only the exo-states enter p̂
      p0 += Cxi_[static_cast<size_t>(j)] * xi[j];
      p1 += Cxi_[static_cast<size_t>(kMaxStates + j)] * xi[j];
    }
  }
  if (feedthrough_) {  // basic form: p̂ += C_p κ x
    p0 += Dxi_[0] * iL_A + Dxi_[1] * vo_V;
    p1 += Dxi_[2] * iL_A + Dxi_[3] * vo_V;
  }
  if (iload_shift_ != 0.0) p1 = p1 + iload_shift_;
  if (dead_fraction_ != 0.0) {  // the dead time's map (correct_dead_time)
    p0 = p0 + ((dead_fraction_ * vo_V + v_dead_) + r_dead_ * iL_A);
    p1 = p1 + dead_fraction_ * iL_A;
  }
  return {p0, p1};
}

inline void SwitchingController::estimate_from(double iL_A, double vo_V) {
  const int n = n_;
  if (!started_) {
    start(iL_A, vo_V);
  } else if (const double w = dcm_ ? dcm_share() : 0.0; w > 0.0) {
    propagate_dcm(n, w, iL_A, vo_V);
  } else if (n == 4) {  // the constant model with r = 1 (m = 2 exo-states + 2 filter states)
    propagate<4>(n, iL_A, vo_V);
  } else {
    propagate_other(n, iL_A, vo_V);
  }
  const Vector2 p = estimate_output(xi_.data(), iL_A, vo_V);
  p_hat_[0] = p(0);
  p_hat_[1] = p(1);
  x_prev_[0] = iL_A;
  x_prev_[1] = vo_V;
}

}  // namespace boostdesign
