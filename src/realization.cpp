#include "realization.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"
#include "design_detail.hpp"

namespace boostdesign {

namespace {

// The iL at or below which a sample counts as iL = 0 (SampledEstimator::dcm_iL_threshold_A): 3σ of
// the iL noise the estimator sees (the paper's per-step power, or the density over its
// bandwidth) and one step of the iL ADC; a millionth of the box's largest mean iL at least, the
// rounding of an exact noise-free run.
double dcm_iL_threshold(const Config& cfg) {
  const Circuit& c = cfg.circuit;
  const NoiseSettings& nz = cfg.simulation.noise;
  const MeasurementSettings& m = cfg.measurement;
  const bool seen = nz.seen_by == NoiseSeenBy::Both || nz.seen_by == NoiseSeenBy::Estimator;
  double sigma_iL = 0.0;
  if (seen && m.noise_density()) sigma_iL = m.noise_density_iL * std::sqrt(m.bandwidth_Hz);
  else if (seen && nz.power > 0.0 && cfg.simulation.Ts_s > 0.0) sigma_iL = std::sqrt(nz.power / cfg.simulation.Ts_s);
  const double lsb = m.iL.bits > 0 ? 2.0 * m.iL.full_scale / std::ldexp(1.0, m.iL.bits) : 0.0;
  const double iL_max = c.vo_ref_V * (c.vo_ref_V / c.Ro_ohm.min + c.iload_A.max) / c.vin_V.min;
  return std::max({3.0 * sigma_iL, lsb, 1e-6 * iL_max});
}

}  // namespace

ControllerRealization realize_controller(const Design& d, double period_s, bool basic) {
  const Config& cfg = d.config;
  const Circuit& c = cfg.circuit;
  if (!(period_s > 0.0) || !std::isfinite(period_s))
    throw std::invalid_argument("controller: the control period must be positive and finite");
  ControllerRealization r;
  r.period_s = period_s;
  r.continuous_comparator = cfg.simulation.event_located;
  r.PD = d.P * switch_difference(c);
  r.vo_ref_V = c.vo_ref_V;
  r.inv_Ro_per_ohm = 1.0 / c.Ro_ohm.nominal;
  r.p1_floor_V = equilibrium_coefficients(c).p1_floor_V;
  r.loss = loss_coefficients(c);
  r.h_scheduled = cfg.simulation.h_scheduled;
  r.schedule = d.schedule;
  if (r.schedule.vo_offset.empty()) r.schedule.vo_offset.assign(r.schedule.h.size(), 0.0);
  r.h_nominal = d.h_nominal;
  r.vo_offset_nominal_V = d.vo_offset_nominal_V;
  r.estimator = basic ? basic_estimator_realization(c, d.exo, d.kappa)
                      : filtered_estimator_realization(c, d.exo, d.kappa, d.theta, cfg.estimator.r);
  r.sampled = sample_estimator(c, r.estimator, period_s);
  if (r.sampled.dcm) r.sampled.dcm_iL_threshold_A = dcm_iL_threshold(cfg);
  r.stall_samples = std::max(1L, std::lround(controller_defaults::kStallPeriods / (cfg.controller.fs_Hz * period_s)));
  // The dither belongs to the calibrated sampled comparator; "formula" reproduces the paper's law.
  if (!r.continuous_comparator && cfg.hysteresis.calibration == HysteresisCalibration::Implementation) {
    const DutyBounds db = duty_bounds(c);
    const double shortest = std::min(db.sigma_star_min, 1.0 - db.sigma_star_max);
    r.dither_rel = std::min(controller_defaults::kDitherMax,
                            controller_defaults::kDitherSamples * 2.0 * cfg.controller.fs_Hz * period_s / shortest);
  }
  r.slow = realize_slow_path(r, cfg.firmware.slow_divider, cfg.firmware.slow_divider > 1);
  return r;
}

SlowPath realize_slow_path(const ControllerRealization& rz, int divider, bool split) {
  if (divider < 1) throw std::invalid_argument("controller: the slow divider must be at least 1");
  SlowPath s;
  s.split = split;
  s.divider = divider;
  s.stall_blocks = std::max(1L, (rz.stall_samples + divider - 1) / divider);
  const SampledEstimator& sd = rz.sampled;
  const Eigen::Index n = sd.Phi_minus_I.rows();
  // D_k = Φ^k - I and S_k = Σ_{i<k} D_i by binary powering over the bits of N, in increment form
  // (Φ ≈ I at firmware rates: the small entries stay relatively exact, as in the fast table):
  // D_{2k} = 2 D_k + D_k², S_{2k} = 2 S_k + k D_k + D_k S_k; D_{k+1} = D_k + D + D_k D, S_{k+1} = S_k + D_k.
  const Eigen::MatrixXd& D = sd.Phi_minus_I;
  Eigen::MatrixXd Dk = Eigen::MatrixXd::Zero(n, n), Sk = Eigen::MatrixXd::Zero(n, n);
  long k = 0;
  for (int bit = 30; bit >= 0; --bit) {
    if (k > 0) {
      Sk = (2.0 * Sk + static_cast<double>(k) * Dk + Dk * Sk).eval();
      Dk = (2.0 * Dk + Dk * Dk).eval();
      k *= 2;
    }
    if ((divider >> bit) & 1) {
      Sk += Dk;
      Dk = (Dk + D + Dk * D).eval();
      ++k;
    }
  }
  s.PhiN_minus_I = Dk;
  const Eigen::MatrixXd W = Eigen::MatrixXd::Identity(n, n) + Sk / static_cast<double>(divider);
  s.W_all = W * (sd.E_prev[0] + sd.E_curr[0]);
  s.W_ends = W * sd.E_prev[0];
  s.W_prev1 = W * (sd.E_prev[1] - sd.E_prev[0]);
  s.W_curr1 = W * (sd.E_curr[1] - sd.E_curr[0]);
  return s;
}

}  // namespace boostdesign
