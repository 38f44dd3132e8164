// The simulation inner loop, templated over the controller so that the same loop runs the
// C++ reference controller (controller.hpp) and a wrapper around the generated C controller
// (software in the loop). Method: docs/simulator.md.
//
// Controller contract (any type with these members):
//   void init(double vin0_V, double iload0_A);   // reset, estimator guess p̂ = (vin0, iload0)
//   int step(double iL_meas_A, double vo_meas_V); // one controller period -> σ ∈ {0, 1}
//   Vector2 estimate() const;  double surface() const;  double width() const;
// Optional (detected at compile time; a run that needs them returns SimStatus::Unsupported):
//   int step(double iLc, double voc, double iLe, double voe);  // noise seen by one side only
//   double switch_condition(double iL, double vo, int sigma) const;  // ≥ 0: comparator leaves σ
//   void set_mode(int);
//   void set_applied_duty(double);                             // event-located switching
//
// Everything here is allocation-free per step, has no virtual calls, and uses fixed-size
// Eigen types; the hot functions are inline.
#pragma once

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <optional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "boostdesign/scenario.hpp"
#include "boostdesign/simulate.hpp"
#include "battery.hpp"
#include "controller.hpp"
#include "interrupt.hpp"
#include "noise.hpp"

namespace boostdesign {

// ---------------------------------------------------------------------------------------
// Exact propagation of the linear modes x' = A_σ x + B u with u held over a step.

// [Φ, Γ] = top block row of exp([[A, B], [0, 0]] t) (Van Loan): x(t) = Φ x0 + Γ u.
void affine_exponential(const Eigen::MatrixXd& A, const Eigen::MatrixXd& B, double t,
                        Eigen::MatrixXd& Phi, Eigen::MatrixXd& Gam);
// Terms J of the power series x(τ) = Σ_{j≤J} d_j τ^j for τ ≤ Ts, ρ = ‖A‖∞ Ts: the smallest J
// with ρ^{J+1}/(J+1)! · 1/(1 - ρ/(J+2)) ≤ 1e-17. Returns -1 when ρ > 4 (too large a step).
int series_terms(double rho);

// The plant's affine modes x' = A_m x + B_m u + f_m (m: kModeOff, kModeOn and, with a diode
// rectifier, kModeDcm; with a dead time also the body diodes' kModeBodyHigh and kModeBodyLow;
// docs/plant.md), each propagated exactly.
template <int N>
class ExactModes {
 public:
  using VecN = Eigen::Matrix<double, N, 1>;
  using MatN = Eigen::Matrix<double, N, N>;
  using MatNU = Eigen::Matrix<double, N, 2>;
  static constexpr int kMaxTerms = 30;
  static constexpr int kMaxModes = 5;
  struct Mode {
    MatN A = MatN::Zero();
    MatNU B = MatNU::Zero();
    VecN f = VecN::Zero();
  };

  ExactModes() = default;
  // The ideal converter's two modes with one input matrix.
  ExactModes(const MatN& A0, const MatN& A1, const MatNU& B, double Ts)
      : ExactModes(std::array<Mode, kMaxModes>{Mode{A0, B, VecN::Zero()}, Mode{A1, B, VecN::Zero()}}, 2, Ts) {}
  ExactModes(const std::array<Mode, kMaxModes>& modes, int count, double Ts) : Ts_(Ts), count_(count) {
    double rho = 0.0;
    for (int s = 0; s < count; ++s) {
      A_[s] = modes[static_cast<size_t>(s)].A;
      B_[s] = modes[static_cast<size_t>(s)].B;
      f_[s] = modes[static_cast<size_t>(s)].f;
      Eigen::MatrixXd Phi, Gam;
      affine_exponential(A_[s], B_[s], Ts, Phi, Gam);
      Phi_[s] = Phi;
      Gam_[s] = Gam;
      // The constant drive separately (a zero f leaves Φ, Γ exactly those of the ideal modes).
      has_f_[s] = !f_[s].isZero(0.0);
      if (has_f_[s]) {
        affine_exponential(A_[s], Eigen::MatrixXd(f_[s]), Ts, Phi, Gam);
        gam_f_[s] = Gam;
      } else {
        gam_f_[s].setZero();
      }
      rho = std::max(rho, A_[s].cwiseAbs().rowwise().sum().maxCoeff() * Ts);
    }
    terms_ = series_terms(rho);
  }

  // One full step: x(Ts) = Φ_m x + Γ_m u (+ Γ_f,m) (exact to rounding).
  VecN step(int m, const VecN& x, const Eigen::Vector2d& u) const {
    VecN y = Phi_[m] * x + Gam_[m] * u;
    if (has_f_[m]) y += gam_f_[m];
    return y;
  }

  // Power series of the exact solution from x in mode m: d_0 = x, d_1 = A x + B u + f,
  // d_j = A d_{j-1} / j; truncated where the remainder is below double rounding for τ ≤ Ts.
  struct Series {
    std::array<VecN, kMaxTerms + 1> d;
    int terms = 0;
  };
  void series(int m, const VecN& x, const Eigen::Vector2d& u, Series& out) const {
    out.terms = terms_;
    out.d[0] = x;
    out.d[1] = A_[m] * x + B_[m] * u;
    if (has_f_[m]) out.d[1] += f_[m];
    for (int j = 2; j <= terms_; ++j) out.d[j] = (A_[m] * out.d[j - 1]) * inv_[j];
  }
  static VecN eval(const Series& s, double tau) {
    VecN v = s.d[s.terms];
    for (int j = s.terms - 1; j >= 0; --j) v = s.d[j] + tau * v;
    return v;
  }
  static VecN derivative(const Series& s, double tau) {
    VecN v = s.terms * s.d[s.terms];
    for (int j = s.terms - 1; j >= 1; --j) v = j * s.d[j] + tau * v;
    return v;
  }

  bool supports_series() const { return terms_ > 0; }
  double Ts() const { return Ts_; }
  int count() const { return count_; }
  const MatN& A(int m) const { return A_[m]; }
  const MatNU& B(int m = 0) const { return B_[m]; }
  const VecN& f(int m) const { return f_[m]; }
  const MatN& Phi(int m) const { return Phi_[m]; }
  const MatNU& Gam(int m) const { return Gam_[m]; }

 private:
  static constexpr std::array<double, kMaxTerms + 1> make_inv() {
    std::array<double, kMaxTerms + 1> a{};
    for (int j = 1; j <= kMaxTerms; ++j) a[static_cast<size_t>(j)] = 1.0 / j;
    return a;
  }
  static constexpr std::array<double, kMaxTerms + 1> inv_ = make_inv();
  double Ts_ = 0;
  int terms_ = 0;
  int count_ = 0;
  MatN A_[kMaxModes];
  MatNU B_[kMaxModes];
  VecN f_[kMaxModes];
  bool has_f_[kMaxModes] = {};
  MatN Phi_[kMaxModes];
  MatNU Gam_[kMaxModes];
  VecN gam_f_[kMaxModes];
};

// The converter's modes (DESIGN.md §1, docs/plant.md): state [iL, vC], u = p = [vin, iLoad],
// three modes with a diode rectifier. The 2-argument form is the plant at circuit.Ro.nominal;
// validation's Ro corners pass Ro_ohm.
ExactModes<2> converter_modes(const Circuit& c, double Ts);
ExactModes<2> converter_modes(const Circuit& c, double Ts, double Ro_ohm);
// S3: state [iL, vo, vin] with Cin vin' = i_pv - iL, u = [i_pv, iLoad] (i_pv held over a step).
ExactModes<3> pv_converter_modes(const Circuit& c, double Cin_F, double Ts);
ExactModes<3> pv_converter_modes(const Circuit& c, double Cin_F, double Ts, double Ro_ohm);

// ---------------------------------------------------------------------------------------
// Drives: what the plant sees over each step (u) and the true p = [vin, iLoad].

// Profile pieces on the step grid: [k0, k1) with value v0 at the centre of step k0 and a
// per-step increment (ramps are held at their value at the step midpoint: exact for the
// constant parts, second order in Ts for the ramps).
struct ProfilePiece {
  long k0 = 0, k1 = 0;
  double v_mid0 = 0;   // value at t = (k0 + 1/2) Ts
  double slope_per_step = 0;
};
std::vector<ProfilePiece> profile_pieces(const Profile& p, double Ts, long n_steps);

class ProfileDrive {
 public:
  static constexpr int N = 2;
  using VecN = Eigen::Matrix<double, N, 1>;
  // Ro_ohm: the plant's load resistance (RunSetup::plant_Ro_ohm).
  ProfileDrive(const Scenario& sc, const Circuit& c, double Ts, long n_steps, double Ro_ohm);
  const ExactModes<N>& modes() const { return modes_; }
  void update(long k, const VecN&) {
    if (k >= next_k_) {  // a new piece starts in either channel
      while (iv_ + 1 < vin_.size() && k >= vin_[iv_].k1) ++iv_;
      while (ii_ + 1 < iload_.size() && k >= iload_[ii_].k1) ++ii_;
      next_k_ = std::min(iv_ + 1 < vin_.size() ? vin_[iv_].k1 : LONG_MAX,
                         ii_ + 1 < iload_.size() ? iload_[ii_].k1 : LONG_MAX);
      ramp_ = vin_[iv_].slope_per_step != 0.0 || iload_[ii_].slope_per_step != 0.0;
      p_ << vin_[iv_].v_mid0, iload_[ii_].v_mid0;
    }
    if (ramp_) {
      const ProfilePiece& a = vin_[iv_];
      const ProfilePiece& b = iload_[ii_];
      p_ << a.v_mid0 + a.slope_per_step * static_cast<double>(k - a.k0),
          b.v_mid0 + b.slope_per_step * static_cast<double>(k - b.k0);
    }
  }
  const Eigen::Vector2d& u() const { return p_; }
  const Eigen::Vector2d& p() const { return p_; }
  void fill(Sample& s) const {
    s.irradiance_W_m2 = s.v_pv_V = s.i_pv_A = s.i_bat_A = s.v_bat_V = s.soc = NAN;
  }

 private:
  ExactModes<N> modes_;
  std::vector<ProfilePiece> vin_, iload_;
  size_t iv_ = 0, ii_ = 0;
  long next_k_ = 0;
  bool ramp_ = false;
  Eigen::Vector2d p_ = Eigen::Vector2d::Zero();
};

// S3: PV array with Cin (vin a state), battery charged through an ideal converter.
class PvBatteryDrive {
 public:
  static constexpr int N = 3;
  using VecN = Eigen::Matrix<double, N, 1>;
  PvBatteryDrive(const Scenario& sc, const Circuit& c, double Ts, double Ro_ohm);
  const ExactModes<N>& modes() const { return modes_; }
  // PV current at the step start, battery current from the CC-CV profile at the step
  // midpoint, iLoad = P_bat / (η vo); then the battery advances over the step.
  void update(long k, const VecN& x);
  const Eigen::Vector2d& u() const { return u_; }
  const Eigen::Vector2d& p() const { return p_; }
  void fill(Sample& s) const {
    s.irradiance_W_m2 = G_;
    s.v_pv_V = p_(0);
    s.i_pv_A = u_(0);
    s.i_bat_A = i_charge_;
    s.v_bat_V = v_bat_;
    s.soc = battery_.soc();
  }
  // Extremes over the run so far (vin, irradiance, battery) and the final battery state.
  PvBatteryMetrics metrics(const Circuit& c, double soc0) const;
  double irradiance() const { return G_; }
  double battery_voltage() const { return v_bat_; }
  double charging_current() const { return i_charge_; }
  double soc() const { return battery_.soc(); }

 private:
  ExactModes<N> modes_;
  const Scenario* sc_;
  double Ts_;
  Battery battery_;
  size_t irr_i_ = 0;
  double G_ = 0, i_pv_ = 0, v_bat_ = 0, i_charge_ = 0, v_cv_ = 0;
  bool cv_ = false;
  double vin_min_ = HUGE_VAL, vin_max_ = -HUGE_VAL, g_min_ = HUGE_VAL, g_max_ = -HUGE_VAL;
  double v_bat_max_ = -HUGE_VAL, i_bat_max_ = -HUGE_VAL;
  Eigen::Vector2d u_ = Eigen::Vector2d::Zero(), p_ = Eigen::Vector2d::Zero();
};

// ---------------------------------------------------------------------------------------
// Per-segment metrics, streamed (memory independent of the horizon).

// Sums over the open block of steps, held by the loop (in registers rather than in the
// accumulator's memory) and handed to the accumulator when the block closes.
struct BlockSums {
  long n = 0;
  double vo = 0, iL = 0, p1_hat = 0, p2_hat = 0, p1 = 0, p2 = 0;
  double vo_min = HUGE_VAL, vo_max = -HUGE_VAL;
  double iL_abs_max = 0;  // max |iL|, A (component stress)
  // One step's step-start samples: they stand for the step's means and extremes alike.
  void add(double vo_V, double iL_A, double p1_hat_V, double p2_hat_A, double p1_V, double p2_A) {
    add_exact(vo_V, iL_A, p1_hat_V, p2_hat_A, p1_V, p2_A, vo_V, vo_V, std::fabs(iL_A));
  }
  // One step of the exact sampled loop: the means of vo and iL over the step (exact integrals)
  // and their extremes inside it.
  void add_exact(double vo_mean_V, double iL_mean_A, double p1_hat_V, double p2_hat_A, double p1_V, double p2_A,
                 double vo_lo_V, double vo_hi_V, double iL_abs_hi_A) {
    ++n;
    vo += vo_mean_V;
    iL += iL_mean_A;
    p1_hat += p1_hat_V;
    p2_hat += p2_hat_A;
    p1 += p1_V;
    p2 += p2_A;
    vo_min = std::min(vo_min, vo_lo_V);
    vo_max = std::max(vo_max, vo_hi_V);
    iL_abs_max = std::max(iL_abs_max, iL_abs_hi_A);
  }
};

// A segment's cycle-averaged vo, in blocks of whole switching cycles, for the settling time; in
// the engine's unit of time T: steps (long, the step engines) or seconds (double, the exact engine).
template <class T>
class SettlingBlocks {
 public:
  explicit SettlingBlocks(size_t max_blocks) : max_(max_blocks) {
    mean_.reserve(max_);
    end_.reserve(max_);
    len_.reserve(max_);
  }
  void clear() {
    mean_.clear();
    end_.clear();
    len_.clear();
  }
  // Appends the block [end - len, end) of mean vo. At max_blocks, neighbours merge: still whole
  // cycles, half the resolution, memory bounded. Returns true then: the caller's blocks double.
  bool push(double vo_mean, T end, T len) {
    mean_.push_back(vo_mean);
    end_.push_back(end);
    len_.push_back(len);
    if (mean_.size() < max_) return false;
    size_t j = 0;
    for (size_t i = 0; i + 1 < mean_.size(); i += 2, ++j) {
      const T n = len_[i] + len_[i + 1];
      mean_[j] = (mean_[i] * static_cast<double>(len_[i]) + mean_[i + 1] * static_cast<double>(len_[i + 1])) /
                 static_cast<double>(n);
      end_[j] = end_[i + 1];
      len_[j] = n;
    }
    mean_.resize(j);
    end_.resize(j);
    len_.resize(j);
    return true;
  }
  // 2 % settling on the cycle-averaged vo: the end of the last block outside ±2 % of the peak
  // deviation from the final (steady-state) value vo_final; deviations below floor_V, or within 3
  // standard deviations of the window's own cycle averages (noise, dither), do not count; seg_start
  // when none is outside. The blocks that start at or after window_from are the window's. The
  // segment's last block is cut by the segment end: shorter than short_below it is part of a
  // cycle, and its mean carries ripple, not the cycle average (judged only if it is alone).
  T last_outside_band(double vo_final, T seg_start, T window_from, T short_below, double floor_V) const {
    size_t n_blocks = mean_.size();
    if (n_blocks > 1 && len_[n_blocks - 1] < short_below) --n_blocks;
    double max_dev = 0.0, window_sq = 0.0;
    long window_blocks = 0;
    for (size_t i = 0; i < n_blocks; ++i) {
      const double dev = std::fabs(mean_[i] - vo_final);
      max_dev = std::max(max_dev, dev);
      if (end_[i] - len_[i] >= window_from) {
        window_sq += dev * dev;
        ++window_blocks;
      }
    }
    const double window_std = window_blocks > 1 ? std::sqrt(window_sq / static_cast<double>(window_blocks)) : 0.0;
    const double band = std::max({0.02 * max_dev, floor_V, std::min(3.0 * window_std, 0.1 * max_dev)});
    T last_out = seg_start;
    for (size_t i = 0; i < n_blocks; ++i)
      if (std::fabs(mean_[i] - vo_final) > band) last_out = end_[i];
    return last_out;
  }

 private:
  size_t max_;
  std::vector<double> mean_;
  std::vector<T> end_, len_;
};

// Per step the loop adds the plant state at the step start, the estimate and the true p to a
// BlockSums; a block closes on a 0→1 switch event after block_min steps or at block_max steps
// (whole switching cycles: cycle-averaged vo for the settling time), and at segment ends. The
// steady-state window's sums are the blocks' sums, split where the window starts.
class MetricsAccumulator {
 public:
  // boundaries: segment start steps, ascending, first 0; n_steps: end of the last segment.
  MetricsAccumulator(std::vector<long> boundaries, long n_steps, double Ts, double vo_ref,
                     double fs_target_Hz, double steady_fraction, double settling_floor_rel = 1e-4);
  // The next step at which on_event must be called, before that step is added.
  long next_event() const { return next_event_; }
  // Segment start or window start at step k; switches: switch events in steps < k.
  void on_event(long k, BlockSums& open, long switches);
  // Whether the open block ends with the step just added (rose: a 0→1 event in that step).
  bool block_full(const BlockSums& b, bool rose) const {
    return (rose && b.n >= block_min_) || b.n >= block_max_;
  }
  // Closes the open block at step k_end (exclusive) and empties it.
  void close_block(long k_end, BlockSums& b);
  // Closes the open segment at step k_stop (the run may have stopped early).
  void finish(long k_stop, BlockSums& open, long switches);
  const std::vector<SegmentMetrics>& segments() const { return done_; }

 private:
  void start_segment(long k, BlockSums& open, long switches);
  void close_segment(long k_stop, BlockSums& open, long switches);
  void update_next_event();
  // Folds a block's extremes into the segment's (vo_peak, vo_min, iL_peak).
  void fold_extremes(const BlockSums& b);

  std::vector<long> bounds_;
  long n_steps_;
  double Ts_, vo_ref_, steady_fraction_, settling_floor_rel_;
  long period_steps_;
  size_t seg_ = 0;
  long next_boundary_ = 0, seg_k0_ = 0, seg_k1_ = 0, window_start_ = 0, next_event_ = 0;
  bool open_ = false, in_window_ = false;
  long seg_switches0_ = 0, w_switches0_ = 0;  // switch totals at segment and window start
  SegmentMetrics cur_;
  // Cycle-averaged vo: blocks that end on a 0→1 switch event (whole switching cycles).
  SettlingBlocks<long> blocks_{8192};
  long block_min_ = 1, block_max_ = 1;
  BlockSums pre_window_;  // the part of the open block before the window start
  BlockSums window_;      // window sums (n unused: the window length follows from k)
  double seg_vo_max_ = -HUGE_VAL, seg_vo_min_ = HUGE_VAL, seg_iL_abs_max_ = 0;  // whole segment
  std::vector<SegmentMetrics> done_;
};

// ---------------------------------------------------------------------------------------
// The loop.

// What the loop needs of the plant beyond its modes (docs/plant.md §1): the measured vo (the
// output equation, ESR), the diode's conduction events and the dead time's modes. The S3 plant is
// ideal (refused otherwise), so vin = u(0) and iLoad = u(1) here.
struct PlantOutput {
  double r_C_ohm = 0.0, rho = 1.0;  // ESR and Ro/(Ro + r_C) at the plant's load
  bool diode = false;
  double v_f_V = 0.0;     // the diode's, or the body diodes' with a dead time
  double t_dead_s = 0.0;  // dead time after every change of σ (synchronous rectifier), s
  bool events = false;    // conduction events to locate: a diode rectifier or a dead time
  // vo = ρ (vC + r_C (iD - iLoad)), iD = iL in "off" and through the rectifier's body diode
  // (x(1) itself without ESR).
  template <class VecN>
  double vo(const VecN& x, int mode, const Eigen::Vector2d& u) const {
    if (r_C_ohm == 0.0) return x(1);
    return rho * (x(1) + r_C_ohm * ((mode == kModeOff || mode == kModeBodyHigh ? x(0) : 0.0) - u(1)));
  }
  // The plant's mode right after σ changes at iL: with a dead time the body diode that carries iL
  // (both block at iL = 0: "dcm"); without, σ, or "dcm" when a diode blocks in σ = 0.
  int mode_at_switch(int sigma, double iL_A) const {
    if (t_dead_s > 0.0) return iL_A > 0.0 ? kModeBodyHigh : (iL_A < 0.0 ? kModeBodyLow : kModeDcm);
    return diode && sigma == kModeOff && iL_A <= 0.0 ? kModeDcm : sigma;
  }
  // > 0 when a diode changes state at x: in "off" (diode rectifier) or the rectifier's body diode
  // iL has fallen below 0 (e = -iL), in the switch's body diode iL has risen above 0 (e = iL); in
  // "dcm" the (body) diode is forward-biased, vin - v_f - vo > 0 at iD = 0. Otherwise -1.
  template <class VecN>
  double diode_event(const VecN& x, int mode, const Eigen::Vector2d& u) const {
    if ((mode == kModeOff && diode) || mode == kModeBodyHigh) return -x(0);
    if (mode == kModeBodyLow) return x(0);
    if (mode == kModeDcm) return u(0) - v_f_V - vo(x, mode, u);
    return -1.0;
  }
  // The mode after that event: the blocking "dcm" (iL clamped at 0), or out of it into the diode
  // rectifier's "off" or the rectifier's body diode.
  int mode_after_diode_event(int mode) const {
    if (mode == kModeDcm) return diode ? kModeOff : kModeBodyHigh;
    return kModeDcm;
  }
};
PlantOutput plant_output(const Circuit& c, double Ro_ohm);

// The measurement and actuation chain on the step grid (config "measurement", docs/plant.md
// "Measurement chain"). The defaults are the ideal chain: the loop then runs exactly as before the
// chain existed (every quantizer off, sample at the period start, decisions applied at once).
struct MeasurementChain {
  // Mid-tread ADC: round to the nearest LSB (half up), clamp to [lo, hi]; off: the value itself.
  struct Quantizer {
    bool on = false;
    double lsb = 0, inv_lsb = 0, lo = 0, hi = 0;
    double operator()(double v) const {
      if (!on) return v;
      return std::clamp(std::floor(v * inv_lsb + 0.5) * lsb, lo, hi);
    }
  };
  Quantizer iL, vo;
  int sample_offset = 0;           // steps from the control period start to the sample
  int delay_steps = 0;             // sample to applied σ (sampled comparator), steps
  double comparator_delay_s = 0;   // located crossing to mode change (event-located), s
  bool noise_per_channel = false;  // density form: independent unit deviates scaled per channel
  double noise_iL = 1.0, noise_vo = 1.0;  // scales of ν on iL and vo (A, V per unit deviate)
  // One step's noise on each channel: one deviate for both (the paper's form), or with per-channel
  // densities a second deviate for vo, each scaled to its channel's σ. Without a generator: 0.
  void draw_noise(NoiseGenerator* noise, double& nu_iL, double& nu_vo) const {
    const double nu = noise ? noise->next() : 0.0;
    nu_vo = noise_per_channel ? (noise ? noise->next() * noise_vo : 0.0) : nu;
    nu_iL = noise_per_channel ? nu * noise_iL : nu;
  }
};
// The chain of a config on the step grid of Ts with ctrl_every steps a control period; the ideal
// chain without a "measurement" section. The density noise's scales are set here; which side sees
// the noise stays with simulation.noise.seen_by.
MeasurementChain measurement_chain(const Config& cfg, int ctrl_every, double Ts_s);

// Decisions on their way to the plant: a fixed ring (no allocation), in time order. A decision
// taken at step k applies at step `k_apply`, at `tau_s` into that step (0 for sampled decisions).
class PendingDecisions {
 public:
  // Sampled: one entry per changed decision, at most one a period over the longest delay; event-
  // located: a few comparator events a period. A full ring is reported as chattering.
  static constexpr int kSize = 4 * limits::kMaxDelayPeriods + 8;
  struct Entry {
    long k_apply = 0;
    double tau_s = 0;
    int sigma = 0;
  };
  bool push(long k_apply, double tau_s, int sigma) {
    if (count_ == kSize) return false;
    ring_[static_cast<size_t>((head_ + count_) % kSize)] = {k_apply, tau_s, sigma};
    ++count_;
    return true;
  }
  bool due(long k) const { return count_ > 0 && ring_[static_cast<size_t>(head_)].k_apply <= k; }
  const Entry& front() const { return ring_[static_cast<size_t>(head_)]; }
  void pop() {
    head_ = (head_ + 1) % kSize;
    --count_;
  }

 private:
  std::array<Entry, kSize> ring_{};
  int head_ = 0, count_ = 0;
};

struct LoopSettings {
  long n_steps = 0;
  double Ts_s = 0;
  int ctrl_every = 1;            // controller period / Ts
  long decimation = 1;
  bool event_located = false;
  // The exact engine's sampled controller (docs/simulator.md "Sampled controller"): one step a
  // control period, the metrics integrated exactly over each step (ExactStepMetrics), and
  // noise_draws_per_step draws of the chain's noise (MeasurementChain::draw_noise: one deviate, two
  // with per-channel densities) a step, of which the controller sees the first (the fixed-step
  // engine's sequence at the config's Ts, taken at the sample instants).
  bool exact_integrals = false;
  int noise_draws_per_step = 1;
  bool noise_to_controller = false, noise_to_estimator = false;
  long guard_window_steps = 0;   // chattering guard window
  long guard_max_switches = 0;   // switch events allowed in a window
  int max_crossings_per_step = 16;
  double p1_guess = 0, p2_guess = 0;  // estimator initial guess
  PlantOutput plant;             // output equation and diode (the ideal converter by default)
  MeasurementChain meas;         // ADC, sample instant, delays, per-channel noise (ideal by default)
};

template <class C, class = void>
struct has_split_step : std::false_type {};
template <class C>
struct has_split_step<C, std::void_t<decltype(std::declval<C&>().step(0.0, 0.0, 0.0, 0.0))>>
    : std::true_type {};
template <class C, class = void>
struct has_event_interface : std::false_type {};
template <class C>
struct has_event_interface<C, std::void_t<decltype(std::declval<const C&>().switch_condition(0.0, 0.0, 0)),
                                          decltype(std::declval<C&>().set_mode(0)),
                                          decltype(std::declval<C&>().set_applied_duty(0.0))>>
    : std::true_type {};

// Illinois (modified regula falsi) for the first τ in (lo, hi] with f(τ) ≥ 0, given f(lo) < 0 ≤
// f(hi): it converges superlinearly on a nearly linear f and never leaves the bracket. Returns the
// right end of the final bracket (f ≥ 0 there), bracket width ≤ tol. With close > 0 (the exact
// engine: close = tol/2) an estimate within close of an end is moved close inside, so a secant
// converging from one side closes the bracket with one more evaluation instead of shrinking the
// stale end by halvings; close = 0 leaves every estimate where it is.
template <class F>
double illinois(F&& f, double lo, double hi, double flo, double fhi, double tol, double close = 0.0) {
  int side = 0;
  for (int it = 0; it < 100 && hi - lo > tol; ++it) {
    const double tau = (fhi - flo > 0.0) ? lo + (hi - lo) * (-flo) / (fhi - flo) : 0.5 * (lo + hi);
    double t = (tau > lo && tau < hi) ? tau : 0.5 * (lo + hi);
    if (t - lo < close) t = lo + close;
    else if (hi - t < close) t = hi - close;
    const double v = f(t);
    if (v >= 0.0) {
      hi = t;
      fhi = v;
      if (side == 1) flo *= 0.5;
      side = 1;
      if (v == 0.0) break;
    } else {
      lo = t;
      flo = v;
      if (side == -1) fhi *= 0.5;
      side = -1;
    }
  }
  return hi;
}

// First time τ in (0, rem] where the event function e(x(τ)) reaches 0, given e(0) = e0 < 0 ≤
// e(rem) = e1, on the exact series solution (illinois, bracket width ≤ 1e-10 rem).
template <class Modes, class EventFn>
double locate_crossing(const typename Modes::Series& series, double rem, double e0, double e1,
                       EventFn&& event) {
  if (e0 >= 0.0) return 0.0;
  return illinois([&](double t) { return event(Modes::eval(series, t)); }, 0.0, rem, e0, e1, 1e-10 * rem);
}

// The events inside one step of length Ts from x in plant mode `mode` (σ the controller's), given
// that one holds at the step's end or that a dead time runs (dead_left > 0: its time left from the
// step's start): comparator crossings (when `comparator`, event-located switching), the diodes'
// conduction changes, each located on the exact series solution, and the dead time's end (a timed
// event: the synchronous switch σ takes over); the earliest is taken, the mode changed there (a
// comparator event also through ctrl.set_mode, and it starts a new dead time) and the rest of the
// step continued in the new mode. On return x_end is the state at the step's end, dead_left the
// dead time left beyond it, on the time in σ = 1 during the step, rose set on a 0→1 event. Returns
// the number of comparator events, or -1 past max_crossings events of any kind (chattering).
// nu_iL, nu_vo: the comparator's noise on each channel over the step (the same value unless the
// measurement chain gives per-channel densities). piece(mode, x0, τ) is told every piece of the
// step in time order (the plant's mode, its start state, its length): the exact sampled loop
// integrates the metrics over them; the other loops pass NoPieces.
struct NoPieces {
  template <class VecN>
  void operator()(int, const VecN&, double) const {}
};
template <class Controller, class Modes, class PieceFn = NoPieces>
[[gnu::noinline]] int locate_events(Controller& ctrl, const Modes& modes, const PlantOutput& po, bool comparator,
                                    const typename Modes::VecN& x, const Eigen::Vector2d& u, double nu_iL,
                                    double nu_vo, double Ts, int max_crossings, int& sigma, int& mode,
                                    double& dead_left, typename Modes::VecN& x_end, double& on, bool& rose,
                                    typename Modes::Series& series, const PieceFn& piece = PieceFn{}) {
  using VecN = typename Modes::VecN;
  auto switch_value = [&](const VecN& xv, int sg, int md) {
    if constexpr (has_event_interface<Controller>::value)
      return ctrl.switch_condition(xv(0) + nu_iL, po.vo(xv, md, u) + nu_vo, sg);
    else
      return -1.0;
  };
  auto switch_due = [&](const VecN& xv) { return comparator && switch_value(xv, sigma, mode) >= 0.0; };
  auto diode_due = [&](const VecN& xv) { return po.events && po.diode_event(xv, mode, u) > 0.0; };
  double rem = Ts;  // time left in the step
  VecN xs = x;      // state at the start of the remainder
  int crossings = 0, switches = 0;
  on = 0.0;
  while (true) {
    // A dead time that ends inside the remainder bounds the segment searched for events.
    const bool dead_ends = dead_left > 0.0 && dead_left <= rem;
    const double seg = dead_ends ? dead_left : rem;
    VecN xh = x_end;
    if (dead_ends) {
      modes.series(mode, xs, u, series);
      xh = Modes::eval(series, seg);
    }
    const bool sw = switch_due(xh), di = diode_due(xh);
    if (!sw && !di) {
      if (!dead_ends) break;
      piece(mode, xs, seg);
      xs = xh;  // the dead time ends: the synchronous switch σ conducts
      if (sigma) on += seg;
      rem -= seg;
      dead_left = 0.0;
      mode = sigma;
      modes.series(mode, xs, u, series);
      x_end = Modes::eval(series, rem);
      continue;
    }
    if (++crossings > max_crossings) return -1;
    if (!dead_ends) modes.series(mode, xs, u, series);
    double tau = seg;
    bool take_switch = false;
    if (sw) {
      tau = locate_crossing<Modes>(series, seg, switch_value(xs, sigma, mode), switch_value(xh, sigma, mode),
                                   [&](const VecN& xv) { return switch_value(xv, sigma, mode); });
      take_switch = true;
    }
    if (di) {
      const double e0 = po.diode_event(xs, mode, u);
      const double td = locate_crossing<Modes>(series, seg, e0, po.diode_event(xh, mode, u),
                                               [&](const VecN& xv) { return po.diode_event(xv, mode, u); });
      if (!sw || td < tau) {
        tau = td;
        take_switch = false;
      }
    }
    piece(mode, xs, tau);
    xs = Modes::eval(series, tau);
    if (sigma) on += tau;
    rem -= tau;
    const bool in_dead = dead_left > 0.0;
    if (in_dead) dead_left -= tau;
    if (take_switch) {
      sigma = 1 - sigma;
      if constexpr (has_event_interface<Controller>::value) ctrl.set_mode(sigma);
      ++switches;
      if (sigma == 1) rose = true;
      mode = po.mode_at_switch(sigma, xs(0));
      dead_left = po.t_dead_s;
    } else if (in_dead && dead_left <= 0.0) {
      dead_left = 0.0;  // the diode's event at the dead time's very end
      mode = sigma;
    } else {
      mode = po.mode_after_diode_event(mode);
    }
    if (mode == kModeDcm) xs(0) = 0.0;  // the diodes block: iL is clamped at 0
    modes.series(mode, xs, u, series);
    x_end = Modes::eval(series, rem);
  }
  piece(mode, xs, rem);
  if (sigma) on += rem;
  if (dead_left > 0.0) dead_left -= rem;  // > 0 here: the dead time runs on into the next step
  return switches;
}
// One noise value on both channels (the simulator without a measurement chain, calibration).
template <class Controller, class Modes>
int locate_events(Controller& ctrl, const Modes& modes, const PlantOutput& po, bool comparator,
                  const typename Modes::VecN& x, const Eigen::Vector2d& u, double nu_c, double Ts, int max_crossings,
                  int& sigma, int& mode, double& dead_left, typename Modes::VecN& x_end, double& on, bool& rose,
                  typename Modes::Series& series) {
  return locate_events(ctrl, modes, po, comparator, x, u, nu_c, nu_c, Ts, max_crossings, sigma, mode, dead_left,
                       x_end, on, rose, series);
}

// Event-located switching with a comparator/driver propagation delay d (measurement.
// comparator_delay): the comparator's state `comparator` flips at the located crossing τ (and
// through ctrl.set_mode), the plant's σ and mode change at τ + d, which may lie in a later step
// (queued in `pending`: step index and time into that step). Within the step the plant runs in
// segments between queued changes; comparator and diode events are located in each segment as in
// locate_events, and a dead time (started when a queued change reaches the plant; dead_left its
// time left from the step's start, on return beyond the step's end) ends a segment too. Returns
// the plant's switch count in the step, or -1 past max_crossings events or a full queue
// (chattering).
template <class Controller, class Modes>
[[gnu::noinline]] int locate_events_delayed(Controller& ctrl, const Modes& modes, const PlantOutput& po, long k,
                                            double delay_s, const typename Modes::VecN& x,
                                            const Eigen::Vector2d& u, double nu_iL, double nu_vo, double Ts,
                                            int max_crossings, int& comparator, int& sigma, int& mode,
                                            double& dead_left, PendingDecisions& pending,
                                            typename Modes::VecN& x_end, double& on,
                                            bool& rose, typename Modes::Series& series) {
  using VecN = typename Modes::VecN;
  auto switch_value = [&](const VecN& xv, int md) {
    if constexpr (has_event_interface<Controller>::value)
      return ctrl.switch_condition(xv(0) + nu_iL, po.vo(xv, md, u) + nu_vo, comparator);
    else
      return -1.0;
  };
  double t = 0.0;  // time into the step
  VecN xs = x;
  int crossings = 0, switches = 0;
  on = 0.0;
  double dead_end = dead_left;  // time into the step at which a running dead time (dead_left > 0) ends
  while (true) {
    const bool queued = pending.due(k);
    double te = queued ? std::max(t, std::min(pending.front().tau_s, Ts)) : Ts;
    const bool dead_ends = dead_left > 0.0 && dead_end <= te;
    if (dead_ends) te = std::max(t, dead_end);
    modes.series(mode, xs, u, series);
    const VecN xe = Modes::eval(series, te - t);
    const bool sw = switch_value(xe, mode) >= 0.0;
    const bool di = po.events && po.diode_event(xe, mode, u) > 0.0;
    if (sw || di) {
      if (++crossings > max_crossings) return -1;
      const double rem = te - t;
      double tau = rem;
      bool take_switch = false;
      if (sw) {
        tau = locate_crossing<Modes>(series, rem, switch_value(xs, mode), switch_value(xe, mode),
                                     [&](const VecN& xv) { return switch_value(xv, mode); });
        take_switch = true;
      }
      if (di) {
        const double td = locate_crossing<Modes>(series, rem, po.diode_event(xs, mode, u), po.diode_event(xe, mode, u),
                                                 [&](const VecN& xv) { return po.diode_event(xv, mode, u); });
        if (!sw || td < tau) {
          tau = td;
          take_switch = false;
        }
      }
      xs = Modes::eval(series, tau);
      if (sigma) on += tau;
      t += tau;
      if (take_switch) {
        comparator = 1 - comparator;
        if constexpr (has_event_interface<Controller>::value) ctrl.set_mode(comparator);
        const double when = t + delay_s;  // from this step's start
        const double whole = std::floor(when / Ts);
        if (!pending.push(k + static_cast<long>(whole), when - whole * Ts, comparator)) return -1;
      } else {
        mode = po.mode_after_diode_event(mode);
        if (mode == kModeDcm) xs(0) = 0.0;  // the diodes block: iL is clamped at 0
      }
      continue;
    }
    if (sigma) on += te - t;
    xs = xe;
    t = te;
    if (dead_ends) {  // the synchronous switch σ takes over from the body diode
      dead_left = 0.0;
      mode = sigma;
      continue;
    }
    if (queued) {
      const int next = pending.front().sigma;
      pending.pop();
      if (next != sigma) {
        sigma = next;
        mode = po.mode_at_switch(sigma, xs(0));
        ++switches;
        if (sigma == 1) rose = true;
        if (mode == kModeDcm) xs(0) = 0.0;
        if (po.t_dead_s > 0.0) {
          dead_left = po.t_dead_s;
          dead_end = t + po.t_dead_s;
        }
      }
      continue;
    }
    break;
  }
  x_end = xs;
  if (dead_left > 0.0) dead_left = dead_end - Ts;  // > 0: the dead time runs on into the next step
  return switches;
}

// The exact sampled loop's metrics over one step (LoopSettings::exact_integrals): ∫vo dt and
// ∫iL dt over the step and the extremes of vo and |iL| inside it. A step without events takes its
// integrals from the augmented exponential exp([[A, 0, B, f], [I, 0, 0, 0], 0] Ts) (Van Loan,
// precomputed per mode); a step with events is integrated piece by piece on the exact series.
// Extremes: the values at the ends of each piece, and where the rate of vo or iL changes sign
// between them, the turning point located on the series (illinois on the derivative, to 1e-12 of
// the piece). A piece is at most one control period, short against the converter's natural
// period, so it holds at most one turning point of each (a second one would be missed).
template <int N>
class ExactStepMetrics {
 public:
  using Modes = ExactModes<N>;
  using VecN = typename Modes::VecN;
  ExactStepMetrics(const Modes& modes, const PlantOutput& po) : modes_(&modes), po_(&po) {
    for (int m = 0; m < modes.count(); ++m) {
      Eigen::MatrixXd A = Eigen::MatrixXd::Zero(2 * N, 2 * N), B = Eigen::MatrixXd::Zero(2 * N, 3), Phi, Gam;
      A.topLeftCorner(N, N) = modes.A(m);
      A.bottomLeftCorner(N, N) = Eigen::MatrixXd::Identity(N, N);
      B.topLeftCorner(N, 2) = modes.B(m);
      B.topRightCorner(N, 1) = modes.f(m);
      affine_exponential(A, B, modes.Ts(), Phi, Gam);
      Psi_[m] = Phi.bottomLeftCorner(N, N);
      Lam_[m] = Gam.bottomLeftCorner(N, 2);
      lam_f_[m] = Gam.bottomRightCorner(N, 1);
    }
  }
  void begin() {
    vo_int_ = iL_int_ = 0.0;
    vo_lo_ = HUGE_VAL;
    vo_hi_ = -HUGE_VAL;
    iL_abs_hi_ = 0.0;
  }
  // A whole step in mode m from x to x_end without events.
  void whole_step(int m, const VecN& x, const VecN& x_end, const Eigen::Vector2d& u) {
    const VecN X = Psi_[m] * x + Lam_[m] * u + lam_f_[m];
    const double Ts = modes_->Ts();
    vo_int_ += Ts * po_->vo(VecN(X / Ts), m, u);
    iL_int_ += X(0);
    const VecN r0 = rate(m, x, u), r1 = rate(m, x_end, u);
    const bool vo_turns = vo_rate(r0, m, u) * vo_rate(r1, m, u) < 0.0, iL_turns = r0(0) * r1(0) < 0.0;
    if (vo_turns || iL_turns) modes_->series(m, x, u, series_);
    fold(m, x, u, 0.0, Ts, vo_turns, iL_turns);
    fold_point(m, x_end, u);
  }
  // A piece of a step with events: mode m from x0 for len seconds.
  void piece(int m, const VecN& x0, double len, const Eigen::Vector2d& u) {
    if (!(len > 0.0)) return;
    modes_->series(m, x0, u, series_);
    VecN X = series_.d[series_.terms] / (series_.terms + 1);
    for (int j = series_.terms - 1; j >= 0; --j) X = series_.d[j] / (j + 1) + len * X;
    X *= len;
    vo_int_ += len * po_->vo(VecN(X / len), m, u);
    iL_int_ += X(0);
    const VecN r0 = Modes::derivative(series_, 0.0), r1 = Modes::derivative(series_, len);
    fold(m, x0, u, 0.0, len, vo_rate(r0, m, u) * vo_rate(r1, m, u) < 0.0, r0(0) * r1(0) < 0.0);
    fold_point(m, Modes::eval(series_, len), u);
  }
  double vo_integral() const { return vo_int_; }  // V·s over the step
  double iL_integral() const { return iL_int_; }  // A·s over the step
  double vo_lo() const { return vo_lo_; }
  double vo_hi() const { return vo_hi_; }
  double iL_abs_hi() const { return iL_abs_hi_; }

 private:
  VecN rate(int m, const VecN& x, const Eigen::Vector2d& u) const {
    return modes_->A(m) * x + modes_->B(m) * u + modes_->f(m);
  }
  // vo is affine in the state for a given mode: its rate is the linear part applied to x'.
  double vo_rate(const VecN& dx, int m, const Eigen::Vector2d& u) const {
    return po_->vo(dx, m, u) - po_->vo(VecN(VecN::Zero()), m, u);
  }
  void fold_point(int m, const VecN& x, const Eigen::Vector2d& u) {
    const double v = po_->vo(x, m, u);
    vo_lo_ = std::min(vo_lo_, v);
    vo_hi_ = std::max(vo_hi_, v);
    iL_abs_hi_ = std::max(iL_abs_hi_, std::fabs(x(0)));
  }
  // The start point, and the turning points of vo and iL inside [0, len] on series_ (valid when
  // either turns).
  void fold(int m, const VecN& x0, const Eigen::Vector2d& u, double lo, double len, bool vo_turns, bool iL_turns) {
    fold_point(m, x0, u);
    auto turning = [&](auto&& channel_rate) {
      const double f0 = channel_rate(Modes::derivative(series_, lo)), f1 = channel_rate(Modes::derivative(series_, len));
      const double sgn = f0 < 0.0 ? 1.0 : -1.0;  // illinois wants f(lo) < 0 ≤ f(hi)
      const double t = illinois([&](double tau) { return sgn * channel_rate(Modes::derivative(series_, tau)); }, lo,
                                len, sgn * f0, sgn * f1, 1e-12 * len);
      fold_point(m, Modes::eval(series_, t), u);
    };
    if (vo_turns) turning([&](const VecN& dx) { return vo_rate(dx, m, u); });
    if (iL_turns) turning([](const VecN& dx) { return dx(0); });
  }
  const Modes* modes_;
  const PlantOutput* po_;
  typename Modes::MatN Psi_[Modes::kMaxModes];
  typename Modes::MatNU Lam_[Modes::kMaxModes];
  VecN lam_f_[Modes::kMaxModes];
  typename Modes::Series series_;
  double vo_int_ = 0, iL_int_ = 0, vo_lo_ = HUGE_VAL, vo_hi_ = -HUGE_VAL, iL_abs_hi_ = 0;
};

// One decimated output sample at time t (out of line: once every `decimation` steps).
template <class Controller, class Drive, class Sink>
[[gnu::noinline]] void emit_sample(const Controller& ctrl, const Drive& drive, const typename Drive::VecN& x,
                                   double vo_V, int sigma, double t_s, Sink& sink) {
  Sample smp;
  smp.t_s = t_s;
  smp.iL_A = x(0);
  smp.vo_V = vo_V;
  smp.vin_V = drive.p()(0);
  smp.iload_A = drive.p()(1);
  smp.sigma = sigma;
  const Vector2 ph = ctrl.estimate();
  smp.p1_hat_V = ph(0);
  smp.p2_hat_A = ph(1);
  smp.s = ctrl.surface();
  smp.h = ctrl.width();
  drive.fill(smp);
  sink(smp);
}

// The state and the controller's signals (p̂, s, h) are all finite: a plant whose state is
// still finite can drive the controller's products to inf - inf (issue 11).
template <class Controller, class VecN>
bool run_is_finite(const Controller& ctrl, const VecN& x) {
  return std::isfinite(x.sum() + ctrl.estimate().sum() + ctrl.surface() + ctrl.width());
}

struct LoopOutcome {
  SimStatus status = SimStatus::Completed;
  long steps = 0;
  long switches = 0;
  std::string message;
};

// Runs n_steps steps from x0. Per step k (t_k = k Ts): drive.update → noise ν_k → controller
// (every ctrl_every steps, on x + [1,1]'ν) → metrics and decimated sample at t_k → plant step
// (fixed: x ← Φσ x + Γσ u; event-located: switch where s(x(τ) + ν) crosses ±h inside the
// step, root found on the exact series solution, and continue in the new mode).
template <class Controller, class Drive, class Sink>
LoopOutcome run_loop(Controller& ctrl, Drive& drive, typename Drive::VecN x, const LoopSettings& ls,
                     NoiseGenerator* noise, MetricsAccumulator& metrics, Sink&& sink) {
  using Modes = ExactModes<Drive::N>;
  using VecN = typename Drive::VecN;
  LoopOutcome out;
  const bool split = ls.noise_to_controller != ls.noise_to_estimator;
  if constexpr (!has_split_step<Controller>::value)
    if (split) {
      out.status = SimStatus::Unsupported;
      out.message = "noise seen by one side only needs step(iLc, voc, iLe, voe)";
      return out;
    }
  if constexpr (!has_event_interface<Controller>::value)
    if (ls.event_located) {
      out.status = SimStatus::Unsupported;
      out.message = "event-located switching needs switch_condition/set_mode/set_applied_duty";
      return out;
    }
  const Modes& modes = drive.modes();
  ctrl.init(ls.p1_guess, ls.p2_guess);
  int sigma = 0;  // the controller's decision
  // The plant's mode: σ, "dcm" while a diode blocks in σ = 0, or a body diode's during a dead time
  // (docs/plant.md).
  int mode = ls.plant.diode && x(0) <= 0.0 ? kModeDcm : kModeOff;
  double dead_left = 0.0;  // the dead time left from the step's start (s), after a change of σ
  int ctrl_count = 0;
  long dec_count = 0, guard_count = 0, guard_switches = 0;
  // Event-located: time in σ = 1 during the current controller period (s), and whether the mode
  // changed inside it (if not, the duty is exactly the mode held).
  [[maybe_unused]] double time_on = 0.0;
  [[maybe_unused]] bool crossed = false;
  [[maybe_unused]] const double inv_period = 1.0 / (ls.ctrl_every * ls.Ts_s);
  typename Modes::Series series;
  // Measurement chain (docs/plant.md): decisions on their way to the plant. `decided` is the
  // controller's (sampled) or comparator's (event-located) σ; `sigma` stays the plant's.
  const MeasurementChain& mc = ls.meas;
  const bool sample_delayed = !ls.event_located && mc.delay_steps > 0;
  const bool comparator_delayed = ls.event_located && mc.comparator_delay_s > 0.0;
  const double cdelay_whole = std::floor(mc.comparator_delay_s / ls.Ts_s);
  PendingDecisions pending;
  int decided = sigma;
  BlockSums blk;  // metrics of the open block
  long metrics_event = metrics.next_event();
  std::optional<ExactStepMetrics<Drive::N>> exact_metrics;
  if (ls.exact_integrals) exact_metrics.emplace(modes, ls.plant);
  auto exact_piece = [&](int m, const VecN& x0, double len) { exact_metrics->piece(m, x0, len, drive.u()); };

  for (long k = 0; k < ls.n_steps; ++k) {
    // A signal asked the process to stop (interrupt.hpp): one load every 2^16 steps (~1 ms).
    if ((k & 0xFFFF) == 0 && interrupt_signal() != 0) {
      out.status = SimStatus::Interrupted;
      out.message = "interrupted by signal " + std::to_string(interrupt_signal()) + " at t = " +
                    std::to_string(k * ls.Ts_s) + " s";
      out.steps = k;
      metrics.finish(k, blk, out.switches);
      return out;
    }
    drive.update(k, x);
    double nu_iL = 0.0, nu_vo_raw = 0.0;
    mc.draw_noise(noise, nu_iL, nu_vo_raw);
    if (noise)  // the exact sampled loop: the rest of the period's steps of the sequence, each as drawn above
      for (int j = 1; j < ls.noise_draws_per_step; ++j) {
        double skip_iL = 0.0, skip_vo = 0.0;
        mc.draw_noise(noise, skip_iL, skip_vo);
      }
    const double nu_c = ls.noise_to_controller ? nu_iL : 0.0;
    const double nu_c_vo = ls.noise_to_controller ? nu_vo_raw : 0.0;
    int switches = 0;
    bool rose = false;
    if (ctrl_count == mc.sample_offset) {
      int next = 0;
      if constexpr (has_event_interface<Controller>::value)
        if (ls.event_located && k > 0) ctrl.set_applied_duty(crossed ? time_on * inv_period : sigma);
      time_on = 0.0;
      crossed = false;
      const double vo_meas = ls.plant.vo(x, mode, drive.u());  // the mode up to the sample
      // The ADC sees the noisy signals (the quantizers are the identity without a chain).
      const double iLc = mc.iL(x(0) + nu_c), voc = mc.vo(vo_meas + nu_c_vo);
      if constexpr (has_split_step<Controller>::value) {
        if (split) {
          const double nu_e = ls.noise_to_estimator ? nu_iL : 0.0;
          const double nu_e_vo = ls.noise_to_estimator ? nu_vo_raw : 0.0;
          next = ctrl.step(iLc, voc, mc.iL(x(0) + nu_e), mc.vo(vo_meas + nu_e_vo));
        } else {
          next = ctrl.step(iLc, voc);
        }
      } else {
        next = ctrl.step(iLc, voc);
      }
      if (sample_delayed || comparator_delayed) {
        if (next != decided) {
          decided = next;
          const bool queued = sample_delayed
                                  ? pending.push(k + mc.delay_steps, 0.0, next)
                                  : pending.push(k + static_cast<long>(cdelay_whole),
                                                 mc.comparator_delay_s - cdelay_whole * ls.Ts_s, next);
          if (!queued) {
            out.status = SimStatus::ChatteringGuard;
            out.message = "more decisions in flight than the delay queue holds at t = " + std::to_string(k * ls.Ts_s) + " s";
            out.steps = k;
            metrics.finish(k, blk, out.switches);
            return out;
          }
        }
      } else if (next != sigma) {
        ++switches;
        rose = next == 1;
        sigma = next;
        mode = ls.plant.mode_at_switch(sigma, x(0));
        dead_left = ls.plant.t_dead_s;
      }
    }
    if (++ctrl_count == ls.ctrl_every) ctrl_count = 0;
    // A sampled decision reaches the plant delay_steps after its sample (at this step's start).
    if (sample_delayed && pending.due(k)) {
      const int next = pending.front().sigma;
      pending.pop();
      if (next != sigma) {
        ++switches;
        rose = next == 1;
        sigma = next;
        mode = ls.plant.mode_at_switch(sigma, x(0));
        dead_left = ls.plant.t_dead_s;
      }
    }

    if (dec_count == 0) {
      if (!run_is_finite(ctrl, x)) {
        out.status = SimStatus::NonFinite;
        out.message = "state or controller signal (p_hat, s, h) not finite at t = " + std::to_string(k * ls.Ts_s) + " s";
        out.steps = k;
        metrics.finish(k, blk, out.switches);
        return out;
      }
      emit_sample(ctrl, drive, x, ls.plant.vo(x, mode, drive.u()), sigma, static_cast<double>(k) * ls.Ts_s, sink);
    }
    if (++dec_count == ls.decimation) dec_count = 0;

    // Plant step.
    const Eigen::Vector2d& u = drive.u();
    const double vo_step = ls.plant.vo(x, mode, u);  // the terminal vo over the step's start
    VecN x_end = modes.step(mode, x, u);
    // e(τ) ≥ 0 is the comparator's switching condition in mode σ (DESIGN.md §4), located when
    // event_located; the diode's conduction changes always are. Both are rare (a few a switching
    // period) and handled out of line.
    // A running dead time (a timed event, docs/plant.md) goes out of line too: twice a period.
    bool due = dead_left > 0.0 || (ls.plant.events && ls.plant.diode_event(x_end, mode, u) > 0.0);
    if constexpr (has_event_interface<Controller>::value)
      due = due || (ls.event_located &&
                    ctrl.switch_condition(x_end(0) + nu_c, ls.plant.vo(x_end, mode, u) + nu_c_vo,
                                          comparator_delayed ? decided : sigma) >= 0.0);
    due = due || (comparator_delayed && pending.due(k));
    const int mode_start = mode;
    if (exact_metrics) exact_metrics->begin();
    if (due) {
      double on = 0.0;
      const int n = exact_metrics
                        ? locate_events(ctrl, modes, ls.plant, false, x, u, nu_c, nu_c_vo, ls.Ts_s,
                                        ls.max_crossings_per_step, sigma, mode, dead_left, x_end, on, rose, series,
                                        exact_piece)
                    : comparator_delayed
                        ? locate_events_delayed(ctrl, modes, ls.plant, k, mc.comparator_delay_s, x, u, nu_c, nu_c_vo,
                                                ls.Ts_s, ls.max_crossings_per_step, decided, sigma, mode, dead_left,
                                                pending, x_end, on, rose, series)
                        : locate_events(ctrl, modes, ls.plant, ls.event_located, x, u, nu_c, nu_c_vo, ls.Ts_s,
                                        ls.max_crossings_per_step, sigma, mode, dead_left, x_end, on, rose, series);
      if (n < 0) {
        out.status = SimStatus::ChatteringGuard;
        out.message = "more than " + std::to_string(ls.max_crossings_per_step) +
                      " switching events inside one step at t = " + std::to_string(k * ls.Ts_s) + " s";
        out.steps = k;
        metrics.finish(k, blk, out.switches);
        out.switches += switches;
        return out;
      }
      switches += n;
      time_on += on;
      crossed = crossed || n > 0;
    } else if (sigma) {
      time_on += ls.Ts_s;
    }
    if (k == metrics_event) {
      metrics.on_event(k, blk, out.switches);
      metrics_event = metrics.next_event();
    }
    if (exact_metrics) {
      if (!due) exact_metrics->whole_step(mode_start, x, x_end, u);
      const double inv_Ts = 1.0 / ls.Ts_s;
      blk.add_exact(exact_metrics->vo_integral() * inv_Ts, exact_metrics->iL_integral() * inv_Ts, ctrl.estimate()(0),
                    ctrl.estimate()(1), drive.p()(0), drive.p()(1), exact_metrics->vo_lo(), exact_metrics->vo_hi(),
                    exact_metrics->iL_abs_hi());
    } else {
      blk.add(vo_step, x(0), ctrl.estimate()(0), ctrl.estimate()(1), drive.p()(0), drive.p()(1));
    }
    if (metrics.block_full(blk, rose)) metrics.close_block(k + 1, blk);
    x = x_end;
    out.switches += switches;
    guard_switches += switches;
    if (guard_switches > ls.guard_max_switches) {
      out.status = SimStatus::ChatteringGuard;
      out.message = std::to_string(guard_switches) + " switch events within " +
                    std::to_string(ls.guard_window_steps) + " steps (bound " +
                    std::to_string(ls.guard_max_switches) + ") at t = " + std::to_string(k * ls.Ts_s) + " s";
      out.steps = k + 1;
      metrics.finish(k + 1, blk, out.switches);
      return out;
    }
    if (++guard_count == ls.guard_window_steps) {
      guard_count = 0;
      guard_switches = 0;
    }
  }
  out.steps = ls.n_steps;
  metrics.finish(ls.n_steps, blk, out.switches);
  if (!run_is_finite(ctrl, x)) {  // since the last decimated check
    out.status = SimStatus::NonFinite;
    out.message = "state or controller signal (p_hat, s, h) not finite at t_end";
  }
  return out;
}

// Sets up the drive, noise, metrics and loop settings of a run from the design and scenario
// (shared by simulate() and by software-in-the-loop runs of other controllers).
struct RunSetup {
  LoopSettings loop;
  double t_end_s = 0;
  bool noise_on = false;
  bool noise_on_requested = true;  // SimOptions::noise (default on)
  std::uint64_t seed = 0;
  double noise_power = 0, noise_highpass_Hz = 0;
  double noise_Ts_s = 0;  // the noise sequence's step: simulation.Ts (also for the exact sampled loop)
  int exact_stride = 1;   // the exact sampled loop's step in steps of simulation.Ts (exact_sampled_stride)
  std::vector<long> boundaries;  // segment start steps
  Eigen::Vector3d x0 = Eigen::Vector3d::Zero();  // [iL, vo, vin]
  double plant_Ro_ohm = 0;  // the plant's load resistance, Ω (SimOptions::plant_Ro_ohm or Ro.nominal)
  Circuit plant;            // the plant's circuit: the design's, with SimOptions::plant_parasitics if set
};
RunSetup make_run_setup(const Design& design, const Scenario& scenario, const SimOptions& options);
// Fills the S3 metrics from the drive's run (vin range, battery state).
void finish_result(const Design& design, const Scenario& scenario, const RunSetup& setup,
                   const LoopOutcome& outcome, const MetricsAccumulator& metrics, SimResult& result);

// Runs a scenario with any controller satisfying the contract above.
template <class Controller>
SimResult simulate_with(Controller& ctrl, const Design& design, const Scenario& scenario,
                        const SimOptions& options, const SampleSink& sink) {
  const RunSetup setup = make_run_setup(design, scenario, options);
  MetricsAccumulator metrics(setup.boundaries, setup.loop.n_steps, setup.loop.Ts_s,
                             design.config.circuit.vo_ref_V, design.fs_target_Hz, options.steady_fraction,
                             options.settling_floor_rel);
  NoiseGenerator noise(setup.noise_power, setup.noise_highpass_Hz, setup.noise_Ts_s, setup.seed);
  NoiseGenerator* np = setup.noise_on ? &noise : nullptr;
  SimResult result;
  auto emit = [&](const Sample& s) {
    if (sink) sink(s);
  };
  LoopOutcome outcome;
  if (scenario.pv_battery) {
    PvBatteryDrive drive(scenario, setup.plant, setup.loop.Ts_s, setup.plant_Ro_ohm);
    const double soc0 = drive.soc();
    outcome = run_loop(ctrl, drive, setup.x0, setup.loop, np, metrics, emit);
    result.pv_battery = drive.metrics(design.config.circuit, soc0);
  } else {
    ProfileDrive drive(scenario, setup.plant, setup.loop.Ts_s, setup.loop.n_steps, setup.plant_Ro_ohm);
    outcome = run_loop(ctrl, drive, Eigen::Vector2d(setup.x0.head<2>()), setup.loop, np, metrics, emit);
  }
  finish_result(design, scenario, setup, outcome, metrics, result);
  return result;
}

}  // namespace boostdesign
