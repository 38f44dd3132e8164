// The built-in simulator (issue 3): runs a scenario on a synthesized Design with the exact
// switched-affine plant, the controller and estimator of controller.hpp, measurement noise,
// and per-segment metrics. Method and numerics: docs/simulator.md.
#pragma once

#include <cstdint>
#include <functional>
#include <iosfwd>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "boostdesign/design.hpp"
#include "boostdesign/scenario.hpp"

namespace boostdesign {

// One decimated output row (the CSV columns, docs/simulator.md). Values at t = k Ts: the
// plant state at the start of the step, the mode applied over the step, the controller's
// p̂, s and h of its last sample, the parameters the plant sees over the step.
struct Sample {
  double t_s = 0;
  double iL_A = 0, vo_V = 0;       // plant state
  double vin_V = 0, iload_A = 0;   // true p
  int sigma = 0;
  double p1_hat_V = 0, p2_hat_A = 0;
  double s = 0, h = 0;             // surface value and hysteresis width (units of s)
  // S3 only (NaN otherwise):
  double irradiance_W_m2 = 0, v_pv_V = 0, i_pv_A = 0, i_bat_A = 0, v_bat_V = 0, soc = 0;
};

enum class SimStatus {
  Completed,       // ran to t_end
  ChatteringGuard, // switching ran away (> guard bound in a window, or too many crossings in one step)
  NonFinite,       // the state became NaN or infinite
  Unsupported,     // the controller type lacks what the settings need (split noise, event location)
  Interrupted,     // SIGINT/SIGTERM received (interrupt.hpp): the run stopped early
};
const char* to_string(SimStatus s);

// Metrics of one segment between scenario events (JSON names in metrics_json). Steady-state
// quantities are taken over the segment's last steady_fraction (default 20 %).
struct SegmentMetrics {
  double t_start = 0, t_end = 0;    // s
  double vo_mean = 0;               // V, steady-state window
  double vo_error = 0;              // vo_mean - vo*, V
  double vo_ripple_pp = 0;          // max - min of vo in the window, V
  double iL_mean = 0;               // A, window
  double fs_avg = 0;                // switch events in the window / 2 / window length, Hz
  double settling_time = 0;         // s after t_start (2 % of the peak deviation, cycle-averaged vo)
  bool settled = false;             // settling_time ≤ t_window_start - t_start
  double p1_hat_error = 0;          // mean of p̂1 - vin over the window, V
  double p2_hat_error = 0;          // mean of p̂2 - iLoad over the window, A
  double vin_mean = 0, iload_mean = 0;  // true p over the window
  long switch_count = 0;            // switch events in the whole segment
  double t_window_start = 0;        // s
  // Component stress over the whole segment (not only the window), on the step grid: the plant
  // state at each step start (event-located switching peaks inside a step are not seen).
  double vo_peak = 0;               // max vo, V
  double vo_min = 0;                // min vo, V
  double iL_peak = 0;               // max |iL|, A (a saturation rating is symmetric in iL)
};

// S3 extras.
struct PvBatteryMetrics {
  double vin_min = 0, vin_max = 0;  // V over the whole run
  bool vin_in_range = false;        // inside [circuit.vin.min, circuit.vin.max]
  double soc_start = 0, soc_end = 0;
  double v_bat_end = 0, i_bat_end = 0;  // V, A (charging current positive)
  double v_bat_max = 0, i_bat_max = 0;
  double irradiance_min = 0, irradiance_max = 0;
};

struct SimResult {
  std::string scenario;
  SimStatus status = SimStatus::Completed;
  std::string message;           // why, when not Completed
  double t_end_s = 0;            // requested horizon
  double t_stop_s = 0;           // reached
  long steps = 0;                // plant steps taken
  long switch_count = 0;         // total switch events
  bool event_located = false;    // the comparator was continuous (engine event-located or exact)
  SimEngine engine = SimEngine::FixedStep;
  std::vector<SegmentMetrics> segments;
  std::optional<PvBatteryMetrics> pv_battery;
};

struct SimOptions {
  double t_end_s = 0;               // > 0 overrides the scenario's horizon
  std::optional<unsigned> seed;     // overrides simulation.noise.seed
  std::optional<bool> noise;        // false: no measurement noise whatever the config says
  std::optional<bool> event_located;  // overrides simulation.event_located (true: engine event-located)
  std::optional<SimEngine> engine;    // overrides simulation.engine and event_located
  int decimation = 0;               // > 0 overrides simulation.decimation
  // > 0: a CSV row every output_period_s seconds, from t = 0 (--output-period). The exact engine's
  // continuous loop writes rows at any instants; the step engines, and the exact engine's sampled
  // controller, at their steps, so there it must be a whole number of them (Ts, the control period).
  // Not with decimation.
  double output_period_s = 0;
  // > 0: the plant's load resistance, Ω (validation's Ro corners); the controller keeps its
  // design value, circuit.Ro.nominal. 0: the nominal Ro.
  double plant_Ro_ohm = 0;
  // Set: the plant's parasitics (validation's parasitic extremes, docs/plant.md); the controller
  // keeps the design's, circuit.parasitics. Empty: circuit.parasitics.
  std::optional<Parasitics> plant_parasitics;
  double steady_fraction = 0.2;     // steady-state window = last fraction of each segment
  // Settling band floor relative to vo*: deviations of the cycle-averaged vo below it never count
  // in settling_time (validation sets its steady-state vo tolerance: settled into that band).
  double settling_floor_rel = 1e-4;
  // Chattering guard: stop when the switch events in a window of guard_window_periods
  // target periods exceed guard_factor × 2 × (events per period at the target fs).
  double guard_window_periods = 100;
  double guard_factor = 10;
};

// Work and output bounds (issue 11), checked before a run starts; a run beyond one is refused
// (ConfigError naming the setting, the figure and the bound), never started.
namespace sim_limits {
inline constexpr double kMaxStepsPerRun = 1e9;      // plant steps of one run: ~20 s at 50 M steps/s
inline constexpr double kMaxValidationSteps = 2e9;  // all runs of one validate_design: ~40 s
inline constexpr double kMaxCsvRows = 5e6;          // rows of one simulate CSV: ~600 MB
}  // namespace sim_limits

// Throws ConfigError when the run would take more than kMaxStepsPerRun steps or (csv) write
// more than kMaxCsvRows rows, or the exact engine is asked for a run it does not cover. make_run_setup calls it for every run; the CLI calls it before
// creating the output folder.
void check_simulation_bounds(const Design& design, const Scenario& scenario, const SimOptions& options,
                             bool csv);

using SampleSink = std::function<void(const Sample&)>;

// Runs the scenario with the double-precision SwitchingController of the design. The sink
// (may be empty) receives every decimated row. Throws ConfigError for settings the simulator
// cannot run (controller period not a multiple of Ts, ...).
SimResult simulate(const Design& design, const Scenario& scenario, const SimOptions& options = {},
                   const SampleSink& sink = {});

// Decimation actually used: simulation.decimation, or automatic (about 20000 rows per run).
long effective_decimation(const Design& design, const Scenario& scenario, const SimOptions& options);
// The grid a run's CSV rows lie on, s: simulation.Ts for the step engines, the exact sampled
// controller's step (the control period, or a divisor of it where the measurement chain or the
// scenario's changes need instants inside the period), 0 for the exact engine's continuous loop
// (rows anywhere).
double output_grid_s(const Design& design, const Scenario& scenario, const SimOptions& options);

// CSV output: a header row, then one row per sample, numbers in shortest round-trip form.
// Columns: t,iL,vo,vin,iload,sigma,p1_hat,p2_hat,s,h and, for S3 (pv_battery),
// irradiance,v_pv,i_pv,i_bat,v_bat,soc.
class CsvWriter {
 public:
  CsvWriter(std::ostream& out, bool pv_battery);
  void operator()(const Sample& s);

 private:
  // A column's last value and its text: a value that repeats (vin, iload, h, and p̂ without an
  // estimator, row after row) is not formatted again.
  struct Column {
    std::uint64_t bits = 0;
    bool valid = false;
    unsigned char length = 0;
    char text[32] = {};
  };
  void put(int column, double value, char*& at);
  std::ostream* out_;
  bool pv_battery_;
  Column columns_[15];
};
// simulate() with every row written to out.
SimResult simulate_to_csv(const Design& design, const Scenario& scenario, std::ostream& out,
                          const SimOptions& options = {});

// The engine a run uses: options.engine, else options.event_located (true: event-located), else
// the config's: fixed-step unless simulation.event_located, then "exact" when simulation.engine
// says so, else event-located.
SimEngine effective_engine(const Design& design, const SimOptions& options);

// {"scenario", "status", "message", "t_end", "t_stop", "steps", "switch_count", "event_located", "engine",
//  "segments": [{t_start, t_end, vo_mean, vo_error, vo_ripple_pp, iL_mean, fs_avg, settling_time,
//  p1_hat_error, p2_hat_error, switch_count, settled, t_window_start, vin_mean, iload_mean,
//  vo_peak, vo_min, iL_peak}],
//  "pv_battery": {...} (S3 only)}
nlohmann::json metrics_json(const SimResult& result);

}  // namespace boostdesign
