// Validation of a synthesized design by simulation (issue 3): the S2 step test and a
// step/hold test at each corner of the operating box, with the config's measurement noise,
// judged by config.validation. Run by `synth` unless --no-validate.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "boostdesign/design.hpp"
#include "boostdesign/errors.hpp"
#include "boostdesign/simulate.hpp"

namespace boostdesign {

struct ValidationOptions {
  // Multiplies every horizon (< 1 for quick sweeps; the criteria are unchanged, so too short
  // a horizon fails with "not settled").
  double time_scale = 1.0;
  // Default: the config's noise. Runs with noise are judged by the noisy criteria, fs on the
  // noisy runs themselves (the calibration made h for the loop with its noise).
  std::optional<bool> noise;
};

// One pass/fail figure: |value| ≤ limit.
struct ValidationCheck {
  // "S2", "corner vin=300 V iload=20 A" or, with an Ro range, "... Ro=8 Ω (min)", with parasitic
  // ranges "... parasitics (max) r_L=0.06 Ω r_C=0.03 Ω"
  std::string run;
  int segment = 0;      // index in the run's segments
  // "vo_error", "fs_error", "p1_hat_error", "p2_hat_error", "settled", "status"; with
  // circuit.ratings: "vo_peak" (limit ratings.vo_max), "iL_peak" (limit ratings.iL_max)
  std::string quantity;
  double value = 0;     // signed figure in the unit below
  double limit = 0;     // allowed |value|
  std::string unit;     // "V", "Hz", "A", "s"
  bool pass = false;
  double t_start_s = 0, t_end_s = 0;  // the segment's bounds (for messages; not in the JSON)
};

// The largest excursion of vo from vo* over every validation run and segment (component stress,
// reported whether or not circuit.ratings is given).
struct VoExcursion {
  double deviation_V = 0;   // overshoot: max vo_peak - vo*; undershoot: vo* - min vo_min (V)
  std::string run;          // the run it came from ("" when no run completed a segment)
  int segment = -1;
  double t_start_s = 0, t_end_s = 0;
  bool from_power_up = false;  // segment 0 of a run that starts from the power-up state (vo = vin)
};

struct ValidationRunSummary {
  std::string name;
  double t_end_s = 0;
  SimStatus status = SimStatus::Completed;
  std::string message;
  std::vector<SegmentMetrics> segments;
};

struct ValidationResult {
  bool pass = false;
  std::string reason;  // the first failed check, or a summary when all pass
  std::vector<ValidationCheck> checks;
  std::vector<ValidationRunSummary> runs;
  double simulated_s = 0;  // total simulated time
  long steps = 0;
  double s2_time_scale = 0;   // S2's event times × this factor
  double corner_t_end_s = 0;  // horizon of each corner run
  bool noisy = false;         // the runs had measurement noise (noisy criteria applied)
  double control_period_s = 0;  // the controller's sample period in the runs
  ValidationSettings criteria;
  VoExcursion worst_overshoot, worst_undershoot;
  double vo_ref_V = 0;        // vo* the excursions are measured from
};

// Horizons from the design's sliding poles: S2 is time-scaled so that its shortest segment
// (0.05 s in the paper) lasts 2.5 × the slowest reported 2 % settling time divided by the
// non-steady fraction (0.8), at least 0.1 of the paper's; each corner run lasts
// max(5 ms, 3 × slowest settling time) / 0.8. Both × options.time_scale. Throws ConfigError
// before the first step when the runs together would exceed sim_limits::kMaxValidationSteps
// (a tiny estimator.lambda, a huge fs or a tiny Ts), and Interrupted (errors.hpp) after a run
// that a signal stopped. With an Ro range (Ro.min < Ro.max) the corner runs are repeated with the
// plant at Ro.min and at Ro.max (the controller keeps Ro.nominal); with parasitics given as ranges
// (some min < max) they are repeated with the plant's ranged parasitics all at their min and all at
// their max, at Ro.nominal (the controller keeps the nominal parasitics), p̂ judged against the
// equivalent parameters of that plant (docs/plant.md). With circuit.ratings every
// segment of every run is checked against them (vo_peak, iL_peak).
ValidationResult validate_design(const Design& design, const ValidationOptions& options = {});

// What p̂ settles to on a plant that differs from the controller's model, as p̂ = p + Δ
// (docs/plant.md "Parasitics given as ranges"): the p at which the controller's averaged model has
// the plant's mean behaviour. The estimator has no Ro and no parasitics of its own to adapt, so it
// reads the difference as an equivalent vin and iLoad.
// - Δ2 = vo (1/Ro_plant - 1/Ro.nominal): the load current beyond iLoad that a plant at Ro_plant
//   draws compared with the model (mean iD = iLoad + vo/Ro_plant, exact at DC). Independent of the
//   parasitics: in the estimator's coordinates r_C and v_f cancel out of the vC row.
// - Δ1 = -[Δr_L īL + Δr_on (īL - īD) + Δr_rect īD + Δv_rect d'], Δ = plant - model: the off-row in
//   the estimator's coordinates is the loop vin - (r_L + r_rect) iL - v_rect - vo (r_C cancels),
//   the on-row vin - (r_L + r_on) iL; their means differ by the loss terms at the plant's mean
//   currents īL (the plant's equilibrium iL*), īD = iLoad + vo/Ro_plant (the mean rectifier
//   current) and its off-time fraction d' = 1 - σ*.
// Both 0 on the nominal plant (plant_Ro_ohm 0 or Ro.nominal, no plant_parasitics). vo_V: the mean
// output voltage of the run.
Vector2 equivalent_parameter_offset(const Circuit& c, double plant_Ro_ohm, const std::optional<Parasitics>& plant_parasitics,
                                    double vin_V, double iload_A, double vo_V);

// Two lines for the synth summary: the worst overshoot and undershoot of vo, in V and % of vo*,
// naming the run and segment they came from.
std::string excursion_summary(const ValidationResult& result);

// report.json["validation"]: {"pass", "reason", "criteria": {vo_tol_rel, fs_tol_rel, p_tol_rel},
// "simulated_s", "steps", "s2_time_scale", "corner_t_end", "checks": [...], "runs": [...],
// "worst_overshoot", "worst_undershoot": {deviation, deviation_rel, run, segment, t_start, t_end,
// from_power_up}}.
nlohmann::json validation_json(const ValidationResult& result);

}  // namespace boostdesign
