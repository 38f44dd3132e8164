#include "realization.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"
#include "design_detail.hpp"

namespace boostdesign {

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
  r.h_scheduled = cfg.simulation.h_scheduled;
  r.schedule = d.schedule;
  if (r.schedule.vo_offset.empty()) r.schedule.vo_offset.assign(r.schedule.h.size(), 0.0);
  r.h_nominal = d.h_nominal;
  r.vo_offset_nominal_V = d.vo_offset_nominal_V;
  r.estimator = basic ? basic_estimator_realization(c, d.exo, d.kappa)
                      : filtered_estimator_realization(c, d.exo, d.kappa, d.theta, cfg.estimator.r);
  r.sampled = sample_estimator(c, r.estimator, period_s);
  r.stall_samples = std::max(1L, std::lround(controller_defaults::kStallPeriods / (cfg.controller.fs_Hz * period_s)));
  // The dither belongs to the calibrated sampled comparator; "formula" reproduces the paper's law.
  if (!r.continuous_comparator && cfg.hysteresis.calibration == HysteresisCalibration::Implementation) {
    const DutyBounds db = duty_bounds(c);
    const double shortest = std::min(db.sigma_star_min, 1.0 - db.sigma_star_max);
    r.dither_rel = std::min(controller_defaults::kDitherMax,
                            controller_defaults::kDitherSamples * 2.0 * cfg.controller.fs_Hz * period_s / shortest);
  }
  return r;
}

}  // namespace boostdesign
