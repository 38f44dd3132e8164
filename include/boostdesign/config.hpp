// The design configuration: one struct, its defaults as named constants, one loader
// that validates every field and reports errors with their JSON path (STYLE.md item 2).
#pragma once

#include <Eigen/Dense>
#include <cstddef>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "boostdesign/model.hpp"

namespace boostdesign {

// Defaults, in one place. Units in the names.
namespace defaults {
inline constexpr double kLmiMarginRel = 1e-6;        // strictness margin of "fast-sliding"
inline constexpr int kScheduleGridVin = 9;           // h schedule points over vin
inline constexpr int kScheduleGridIload = 5;         // h schedule points over iLoad
inline constexpr double kEstimatorGamma = 2.5;       // θ = γ λ
inline constexpr int kEstimatorFilterOrder = 1;      // r
inline constexpr int kPolynomialOrder = 1;           // k for "polynomial" when not given
inline constexpr double kNoisePower = 1e-10;         // band-limited white noise power
inline constexpr double kNoiseHighpass_Hz = 100e3;   // first-order high-pass cut-off
inline constexpr unsigned kNoiseSeed = 1;
inline constexpr int kStepsPerSwitchingPeriod = 100; // Ts = 1/(100 fs), DESIGN.md §6
// Validation criteria (docs/simulator.md "Validation"). Noise-free runs: the calibrated loop
// holds vo* and fs exactly up to the simulator's resolution, so the bounds are tight. Noisy runs:
// noise moves the window mean of vo by its own average over the window and fs by the
// comparator's statistics (calibrated for, with the statistical error of a finite window).
inline constexpr double kValidationVoTolRel = 0.0005;       // |vo - vo*| / vo*, noise-free
inline constexpr double kValidationFsTolRel = 0.02;         // |fs - fs_target| / fs_target, noise-free
inline constexpr double kValidationVoTolRelNoisy = 0.001;   // with noise
inline constexpr double kValidationFsTolRelNoisy = 0.05;    // with noise
inline constexpr double kValidationPTolRel = 0.02;          // |p̂ - p| relative
// Firmware timing (docs/firmware.md "Cycle budget"): the share of the core clock the controller
// may take; the rest is the firmware's (ADC handling, communication, protection).
inline constexpr double kFirmwareLoadLimit = 0.7;
inline constexpr int kSlowDivider = 1;  // one rate: the slow path runs at every sample
inline constexpr double kSamplePhase = 0.0;   // measurement.sample_phase: sample at the period start
inline constexpr double kDelayPeriods = 1.0;  // measurement.delay: one control period when not given
}  // namespace defaults

// Bounds the validator enforces beyond signs (docs/config-reference.md).
namespace limits {
inline constexpr int kMaxPolynomialOrder = 4;  // estimator.order
inline constexpr int kMaxExoStates = 12;       // m of a general A_p
inline constexpr int kMaxFilterOrder = 8;      // estimator.r
inline constexpr int kMaxGridPoints = 101;     // hysteresis.grid.vin / .iload
inline constexpr int kNameMaxLength = 32;      // name: a C identifier of at most 32 characters
inline constexpr int kMaxSlowDivider = 100000; // firmware.slow_divider
// Control rate (docs/config-reference.md "firmware"): at least this many control samples in the
// shortest on- or off-time of the box, min(σ*min, 1 - σ*max)/fs. A sampled comparator decides up
// to one sample late; the calibration corrects the mean lateness (half a sample), which is a
// first-order correction only while one sample is a small part of the phase: with 4 samples the
// shortest phase dithers by at most a quarter of itself from cycle to cycle.
inline constexpr int kMinSamplesShortestPhase = 4;
// Physical ranges of the storage elements: outside them the model's 1/L, 1/C scales leave the
// range where the estimator's rank test and the per-unit LMI are meaningful, and no boost
// converter (GaN at MHz to line-frequency) has such parts.
inline constexpr double kMinInductance_H = 1e-9;   // circuit.L
inline constexpr double kMaxInductance_H = 1.0;
inline constexpr double kMinCapacitance_F = 1e-9;  // circuit.C
inline constexpr double kMaxCapacitance_F = 10.0;
// Measurement chain (docs/plant.md "Measurement chain").
inline constexpr int kMinAdcBits = 4;           // measurement.<channel>.bits
inline constexpr int kMaxAdcBits = 24;
inline constexpr double kAdcHeadroom = 0.05;    // full scale ≥ (1 + this) × the box's steady-state maximum
inline constexpr int kMaxDelayPeriods = 8;      // measurement.delay ≤ this many control periods (ring size)
}  // namespace limits

enum class LmiObjective {
  AnalyticCenter,  // log-barrier analytic center of the feasible set (DESIGN.md §3)
  FastSliding,     // P maximizing the slowest sliding pole inside the feasible set (§4b)
};

enum class ExoModelKind {
  Constant,    // A_p = 0, C_p = I2
  Polynomial,  // k-th order time polynomial per channel (Remark 4)
  General,     // user-given A_p, C_p
};

enum class NoiseSeenBy { Both, Estimator, Controller, None };

struct ControllerSettings {
  double alpha_per_s = 0.0;  // LMI decay rate α, 1/s
  double fs_Hz = 0.0;        // target switching frequency
};

struct EstimatorSettings {
  ExoModelKind model = ExoModelKind::Constant;
  int order = 0;                 // polynomial order k (Polynomial only; 0 for Constant)
  Eigen::MatrixXd A_p;           // m×m exo-system (always filled after loading)
  Eigen::MatrixXd C_p;           // 2×m
  double lambda_per_s = 0.0;     // estimator poles at -λ, 1/s
  double gamma = defaults::kEstimatorGamma;  // θ = γλ, γ > 1
  int r = defaults::kEstimatorFilterOrder;   // number of first-order filters, ≥ 1
};

struct LmiSettings {
  LmiObjective objective = LmiObjective::AnalyticCenter;
  double margin_rel = defaults::kLmiMarginRel;  // strict-feasibility margin kept by fast-sliding
};

// How h (and the reference correction) are set at the schedule nodes (docs/calibration.md).
enum class HysteresisCalibration {
  Implementation,  // exact steady state of the loop as implemented: fs = target, mean vo = vo*
  Formula,         // DESIGN.md §4 formula, no correction (reproduces the paper's numbers)
};

struct HysteresisSettings {
  int grid_vin = defaults::kScheduleGridVin;
  int grid_iload = defaults::kScheduleGridIload;
  HysteresisCalibration calibration = HysteresisCalibration::Implementation;
};

struct NoiseSettings {
  double power = defaults::kNoisePower;           // variance per sample = power / Ts
  double highpass_Hz = defaults::kNoiseHighpass_Hz;
  NoiseSeenBy seen_by = NoiseSeenBy::Both;
  unsigned seed = defaults::kNoiseSeed;
};

// The simulator's engine (docs/simulator.md): fixed steps of Ts with a sampled comparator; the
// same steps with the comparator's crossings located inside them (continuous comparator); the
// exact event-driven engine (continuous comparator and estimator, no time grid).
enum class SimEngine { FixedStep, EventLocated, Exact };
const char* to_string(SimEngine e);

struct SimulationSettings {
  double Ts_s = 0.0;            // simulation step (default: the largest divisor of the control period ≤ 1/(100 fs))
  double controller_period_s = 0.0;  // controller sample period = 1 / firmware.f_ctrl (default Ts)
  bool sampled_controller = false;   // a control rate was given (firmware.f_ctrl or simulation.controller_period)
  SimEngine engine = SimEngine::FixedStep;  // simulation.engine
  bool event_located = false;   // the comparator is continuous: engine event-located or exact
  bool h_scheduled = true;      // controller updates h from p̂ via the schedule
  bool has_initial_state = false;  // false: "power-up" (iL = 0, vo = vin at the start)
  double iL0_A = 0.0;           // initial state (default power-up: iL = 0, vo = vin.nominal)
  double vo0_V = 0.0;
  int decimation = 0;           // output every N steps (0: automatic)
  NoiseSettings noise;
};

struct ValidationSettings {
  double vo_tol_rel = defaults::kValidationVoTolRel;  // noise-free runs
  double fs_tol_rel = defaults::kValidationFsTolRel;
  double vo_tol_noisy_rel = defaults::kValidationVoTolRelNoisy;  // runs with measurement noise
  double fs_tol_noisy_rel = defaults::kValidationFsTolRelNoisy;
  double p_tol_rel = defaults::kValidationPTolRel;
};

enum class Precision { Float, Double };

// The core whose cycle table prices the generated code (docs/firmware.md "Cycle budget").
enum class Core {
  CortexM4F,  // ARM Cortex-M4 with FPv4-SP (single issue)
  CortexM7,   // ARM Cortex-M7 with FPv5 (dual issue)
  C28x,       // TI C28x with FPU32
};

struct FirmwareSettings {
  double f_ctrl_Hz = 0.0;  // control rate, Hz: one rate for firmware and simulation (default 1/Ts)
  Precision precision = Precision::Float;
  // Fast samples per slow-path update (firmware.slow_divider, or f_ctrl / firmware.f_slow): 1 is
  // the single-rate controller; N > 1 splits it into a fast path at f_ctrl and a slow one at f_ctrl/N.
  int slow_divider = defaults::kSlowDivider;
  Core core = Core::CortexM4F;
  double core_clock_Hz = 0.0;  // 0: not given (no fit check)
  double load_limit = defaults::kFirmwareLoadLimit;  // largest load / core clock that fits
};

// One ADC channel: bits = 0 is an ideal (unquantized) channel.
struct AdcChannel {
  int bits = 0;             // resolution, 4…24
  double full_scale = 0.0;  // A or V: iL bipolar [-fs, fs), vo unipolar [0, fs)
};

// The measurement and actuation chain (config section "measurement", docs/plant.md "Measurement
// chain"). Absent section (given = false): ideal sampling at the period start, no delay, the
// paper's noise (simulation.noise) — the simulator's behaviour before the section existed.
struct MeasurementSettings {
  bool given = false;
  AdcChannel iL, vo;
  double sample_phase = defaults::kSamplePhase;  // sample instant, fraction of the control period [0, 1)
  double delay_s = 0.0;             // sample to applied σ, s (default one control period when given)
  double comparator_delay_s = 0.0;  // located crossing to mode change (event-located), s
  double noise_density_iL = 0.0;    // A/√Hz (0: none)
  double noise_density_vo = 0.0;    // V/√Hz
  double bandwidth_Hz = 0.0;        // noise bandwidth of both channels, Hz (needed with a density)
  bool noise_density() const { return noise_density_iL > 0.0 || noise_density_vo > 0.0; }
};

struct Config {
  std::string name;
  Circuit circuit;
  ControllerSettings controller;
  EstimatorSettings estimator;
  LmiSettings lmi;
  HysteresisSettings hysteresis;
  SimulationSettings simulation;
  ValidationSettings validation;
  FirmwareSettings firmware;
  MeasurementSettings measurement;
  // Sections stored raw and validated by the module that owns them: "scenarios" (custom
  // simulation scenarios, validated by `simulate`). Always a JSON object after parsing.
  nlohmann::json extra = nlohmann::json::object();
};

// A bad config: names the JSON path, the offending value and the violated rule.
// what() is one line "path = value: rule" ("path: rule" when there is no value, e.g. a
// missing field; the root object reads as "config").
class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string path, std::string value, std::string rule);
  const std::string& path() const { return path_; }
  const std::string& value() const { return value_; }
  const std::string& rule() const { return rule_; }

 private:
  std::string path_, value_, rule_;
};

// A JSON value as written, for ConfigError values: compact, cut to 80 characters on a UTF-8
// boundary (nlohmann::json or ordered_json).
template <class Json>
std::string json_excerpt(const Json& j) {
  std::string s = j.dump(-1, ' ', false, Json::error_handler_t::replace);
  constexpr std::size_t kMax = 80;
  if (s.size() <= kMax) return s;
  std::size_t cut = kMax - 3;
  while (cut > 0 && (static_cast<unsigned char>(s[cut]) & 0xC0) == 0x80) --cut;
  return s.substr(0, cut) + "...";
}

// The lowest control rate the config's box allows (Hz): kMinSamplesShortestPhase samples in
// the shortest on- or off-time min(σ*min, 1 - σ*max)/fs.
double min_control_rate_Hz(const Circuit& c, double fs_Hz);

// Parse + validate (every key and rule: docs/config-reference.md). Fills every default.
// Throws ConfigError; what() is one line "path = value: rule".
Config parse_config(const nlohmann::json& j);
// Parse JSON text then parse_config. Malformed JSON throws ConfigError(source, "",
// "line L, column C: malformed JSON: ...").
Config parse_config_text(const std::string& text, const std::string& source);
// Read a file (unreadable: ConfigError naming the file; malformed JSON reported with
// line/column) then parse_config.
Config load_config(const std::string& path);
// The fully resolved config: every default filled in, units normalised to SI numbers,
// Ro as {nominal, min, max}, estimator A_p/C_p written out, "scenarios" passed through.
// parse_config(resolved_config(c)) gives back c; dump() gives sorted keys.
nlohmann::json resolved_config(const Config& cfg);

}  // namespace boostdesign
