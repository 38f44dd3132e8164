// simulate(): run setup, the C++ reference controller in the loop, CSV output.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <ostream>
#include <set>

#include "sim_exact.hpp"
#include "sim_loop.hpp"
#include "units.hpp"

namespace boostdesign {

namespace {

long steps_for(double t_s, double Ts) { return std::lround(t_s / Ts); }

// The exact sampled loop's step, s, for a stride of simulation.Ts steps (exact_sampled_stride): the
// control period itself when the stride is the whole period.
double exact_sampled_step_s(const SimulationSettings& ss, int stride) {
  const long every = std::lround(ss.controller_period_s / ss.Ts_s);
  return stride == every ? ss.controller_period_s : stride * ss.Ts_s;
}

// The measurement chain's noise settings (docs/plant.md "Measurement chain"): the density form
// as unit deviates (white, no high-pass) scaled per channel by measurement_chain.
void set_measurement_chain(const Config& cfg, RunSetup& st) {
  LoopSettings& ls = st.loop;
  // On the config's grid; the exact sampled loop's steps are stride steps of it, on which the
  // sample and the decision delay lie (exact_sampled_stride).
  const int every = static_cast<int>(std::lround(cfg.simulation.controller_period_s / cfg.simulation.Ts_s));
  ls.meas = measurement_chain(cfg, every, cfg.simulation.Ts_s);
  ls.meas.sample_offset /= st.exact_stride;
  ls.meas.delay_steps /= st.exact_stride;
  const NoiseSettings& nz = cfg.simulation.noise;
  if (ls.meas.noise_per_channel) {
    st.noise_power = st.noise_Ts_s;  // unit deviates: σ² = power / Ts = 1 at the noise sequence's step
    st.noise_highpass_Hz = 0.0;
    st.noise_on = st.noise_on_requested && nz.seen_by != NoiseSeenBy::None;
    ls.noise_to_controller = st.noise_on && (nz.seen_by == NoiseSeenBy::Both || nz.seen_by == NoiseSeenBy::Controller);
    ls.noise_to_estimator = st.noise_on && (nz.seen_by == NoiseSeenBy::Both || nz.seen_by == NoiseSeenBy::Estimator);
  }
}

}  // namespace

// The sample instant and the decision delay rounded to the nearest step, the ADCs as quantizers,
// the density noise as σ = density · sqrt(bandwidth) per unit deviate.
MeasurementChain measurement_chain(const Config& cfg, int ctrl_every, double Ts_s) {
  MeasurementChain mc;
  if (!cfg.measurement.given) return mc;
  const MeasurementSettings& m = cfg.measurement;
  auto quantizer = [](const AdcChannel& a, bool bipolar) {
    MeasurementChain::Quantizer q;
    if (a.bits == 0) return q;
    q.on = true;
    const double codes = std::ldexp(1.0, a.bits);
    q.lsb = (bipolar ? 2.0 : 1.0) * a.full_scale / codes;
    q.inv_lsb = 1.0 / q.lsb;
    q.lo = bipolar ? -a.full_scale : 0.0;
    q.hi = a.full_scale - q.lsb;  // the top code: 2^bits codes from lo
    return q;
  };
  mc.iL = quantizer(m.iL, true);
  mc.vo = quantizer(m.vo, false);
  mc.sample_offset = std::min(ctrl_every - 1, static_cast<int>(std::lround(m.sample_phase * ctrl_every)));
  mc.delay_steps = static_cast<int>(std::lround(m.delay_s / Ts_s));
  mc.comparator_delay_s = m.comparator_delay_s;
  if (m.noise_density()) {
    mc.noise_per_channel = true;
    mc.noise_iL = m.noise_density_iL * std::sqrt(m.bandwidth_Hz);
    mc.noise_vo = m.noise_density_vo * std::sqrt(m.bandwidth_Hz);
  }
  return mc;
}

double output_grid_s(const Design& design, const Scenario& scenario, const SimOptions& options) {
  const SimulationSettings& ss = design.config.simulation;
  if (effective_engine(design, options) != SimEngine::Exact) return ss.Ts_s;
  if (!ss.sampled_controller) return 0.0;
  return exact_sampled_step_s(ss, exact_sampled_stride(design, scenario, options));
}

long effective_decimation(const Design& design, const Scenario& scenario, const SimOptions& options) {
  if (options.decimation > 0) return options.decimation;
  // --output-period on a grid: that many steps of Ts (whole, check_output_period); the exact
  // continuous loop takes the period itself and ignores the decimation.
  if (options.output_period_s > 0.0)
    return std::max(1L, std::lround(options.output_period_s / design.config.simulation.Ts_s));
  if (design.config.simulation.decimation > 0) return design.config.simulation.decimation;
  const double t_end = options.t_end_s > 0 ? options.t_end_s : scenario.t_end_s;
  return std::max(1L, steps_for(t_end, design.config.simulation.Ts_s) / 20000);
}

namespace {

// --output-period: alone, at most the horizon, and on the engine's grid (output_grid_s) when it
// has one.
void check_output_period(const Design& design, const Scenario& sc, const SimOptions& options) {
  const double period = options.output_period_s;
  const std::string value = format_number(period);
  if (!(period > 0.0) || !std::isfinite(period))
    throw ConfigError("--output-period", value, "must be a finite number of seconds > 0");
  if (options.decimation > 0)
    throw ConfigError("--output-period", value, "give --output-period or --decimation, not both");
  const double t_end = options.t_end_s > 0 ? options.t_end_s : sc.t_end_s;
  if (period > t_end)
    throw ConfigError("--output-period", value, "must be at most the horizon, " + format_number(t_end) + " s");
  const double grid = output_grid_s(design, sc, options);
  if (grid > 0.0) {
    const double n = period / grid;
    const bool exact = effective_engine(design, options) == SimEngine::Exact;
    if (!(n >= 1.0 - 1e-9) || std::fabs(n - std::round(n)) > 1e-9 * n)
      throw ConfigError("--output-period", value,
                        exact ? "the exact engine's sampled controller writes rows at its steps of " + format_number(grid) +
                                    " s (the control period, or the part of it that the measurement chain and the "
                                    "scenario's changes need): give a whole multiple of it"
                              : "the " + std::string(to_string(effective_engine(design, options))) +
                                    " engine writes rows at its steps of simulation.Ts = " + format_number(grid) +
                                    " s: give a whole multiple of it, or --engine exact (rows at any period; the "
                                    "continuous comparator)");
  }
}

}  // namespace

void check_simulation_bounds(const Design& design, const Scenario& sc, const SimOptions& options, bool csv) {
  if (effective_engine(design, options) == SimEngine::Exact) check_exact_engine(design, sc, options);
  const double Ts = design.config.simulation.Ts_s;
  const double t_end = options.t_end_s > 0 ? options.t_end_s : sc.t_end_s;
  const double steps = t_end / Ts;  // in double: the step count itself may not fit a long
  if (!(steps <= sim_limits::kMaxStepsPerRun))
    throw ConfigError("simulation.Ts", format_number(Ts),
                      "a run of " + format_number(t_end) + " s (" + sc.name + ") would take " + format_number(steps) +
                          " steps: the bound is " + format_number(sim_limits::kMaxStepsPerRun) +
                          " steps per run (raise Ts or shorten the run)");
  if (!csv) return;
  if (options.output_period_s != 0.0) check_output_period(design, sc, options);
  const bool by_period = options.output_period_s > 0.0;
  const double rows = by_period ? t_end / options.output_period_s
                                : steps / static_cast<double>(effective_decimation(design, sc, options));
  if (!(rows <= sim_limits::kMaxCsvRows)) {
    throw ConfigError(by_period ? "--output-period" : "--decimation",
                      by_period ? format_number(options.output_period_s)
                                : std::to_string(effective_decimation(design, sc, options)),
                      "the CSV would have " + format_number(std::ceil(rows)) + " rows: the bound is " +
                          format_number(sim_limits::kMaxCsvRows) + (by_period ? " rows (raise the period)" : " rows (raise the decimation)"));
  }
}

RunSetup make_run_setup(const Design& design, const Scenario& sc, const SimOptions& options) {
  check_simulation_bounds(design, sc, options, false);
  const Config& cfg = design.config;
  const SimulationSettings& ss = cfg.simulation;
  RunSetup st;
  LoopSettings& ls = st.loop;
  ls.Ts_s = ss.Ts_s;
  st.t_end_s = options.t_end_s > 0 ? options.t_end_s : sc.t_end_s;
  ls.n_steps = std::max(1L, steps_for(st.t_end_s, ls.Ts_s));
  const double ratio = ss.controller_period_s / ss.Ts_s;
  const long every = std::lround(ratio);
  if (every < 1 || std::fabs(ratio - static_cast<double>(every)) > 1e-9 * ratio)
    throw ConfigError("simulation.controller_period", format_number(ss.controller_period_s),
                      "must be an integer multiple of simulation.Ts = " + format_number(ss.Ts_s) + " s");
  ls.ctrl_every = static_cast<int>(every);
  ls.decimation = effective_decimation(design, sc, options);
  // The plant's load; the controller keeps its design value, Ro.nominal (validation's Ro corners).
  if (!(options.plant_Ro_ohm >= 0.0) || !std::isfinite(options.plant_Ro_ohm))
    throw ConfigError("plant_Ro", format_number(options.plant_Ro_ohm), "must be a finite number > 0 (0: Ro.nominal)");
  st.plant_Ro_ohm = options.plant_Ro_ohm > 0.0 ? options.plant_Ro_ohm : cfg.circuit.Ro_ohm.nominal;
  ls.event_located = effective_engine(design, options) != SimEngine::FixedStep;
  // The exact engine's sampled controller (docs/simulator.md "Sampled controller"): one exact step a
  // control period, or a step of exact_stride steps of Ts where the chain or the scenario needs
  // instants inside the period; the sampled comparator, the noise sequence of the config's Ts at
  // the samples, the CSV decimation in whole steps.
  if (effective_engine(design, options) == SimEngine::Exact && ss.sampled_controller) {
    st.exact_stride = exact_sampled_stride(design, sc, options);
    ls.event_located = false;
    ls.exact_integrals = true;
    ls.noise_draws_per_step = st.exact_stride;
    ls.Ts_s = exact_sampled_step_s(ss, st.exact_stride);
    ls.ctrl_every /= st.exact_stride;
    ls.n_steps = std::max(1L, steps_for(st.t_end_s, ls.Ts_s));
    ls.decimation = std::max(1L, std::lround(static_cast<double>(ls.decimation) * ss.Ts_s / ls.Ts_s));
  }
  st.plant = options.plant_parasitics ? with_parasitics(cfg.circuit, *options.plant_parasitics) : cfg.circuit;
  const Parasitics& q = st.plant.parasitics;
  if (sc.pv_battery && !q.ideal())
    throw ConfigError("circuit.parasitics", "given",
                      "scenario " + sc.name + " (PV array and battery) models the ideal converter only: "
                      "parasitics are not modelled there yet (docs/plant.md)");
  ls.plant = plant_output(st.plant, st.plant_Ro_ohm);
  // The diodes' conduction changes and the dead time's end are located inside steps in every mode
  // of the simulator.
  if (ls.exact_integrals) {
    const ExactModes<2> m = converter_modes(st.plant, ls.Ts_s, st.plant_Ro_ohm);
    if (!m.supports_series())
      throw ConfigError("simulation.controller_period", format_number(ls.Ts_s),
                        "too long for the exact engine's sampled controller, which locates events and extremes "
                        "inside a control period (needs period·‖A_σ‖∞ ≤ 4; use engine \"fixed-step\")");
  } else if (ls.event_located || ls.plant.events) {
    const ExactModes<2> m = converter_modes(st.plant, ls.Ts_s, st.plant_Ro_ohm);
    if (!m.supports_series())
      throw ConfigError("simulation.Ts", format_number(ss.Ts_s),
                        std::string("too long for ") + (ls.event_located ? "event-located switching" : "locating the diode's events and the dead time") +
                            " (needs Ts·‖A_σ‖∞ ≤ 4)");
  }
  const NoiseSettings& nz = ss.noise;
  st.noise_on_requested = options.noise.value_or(true);
  st.noise_on = st.noise_on_requested && nz.power > 0.0 && nz.seen_by != NoiseSeenBy::None;
  if (st.noise_on) {
    ls.noise_to_controller = nz.seen_by == NoiseSeenBy::Both || nz.seen_by == NoiseSeenBy::Controller;
    ls.noise_to_estimator = nz.seen_by == NoiseSeenBy::Both || nz.seen_by == NoiseSeenBy::Estimator;
  }
  st.seed = options.seed.value_or(nz.seed);
  st.noise_power = nz.power;
  st.noise_Ts_s = ss.Ts_s;
  st.noise_highpass_Hz = nz.highpass_Hz;
  if (cfg.measurement.given) set_measurement_chain(cfg, st);
  // Chattering guard (issue 3): events in a window of guard_window_periods target periods.
  const double period_steps = 1.0 / (design.fs_target_Hz * ls.Ts_s);
  ls.guard_window_steps = std::max(1L, std::lround(options.guard_window_periods * period_steps));
  ls.guard_max_switches = std::max(2L, std::lround(options.guard_factor * 2.0 * options.guard_window_periods));

  // Initial state and estimator guess.
  const double vin0 = sc.pv_battery ? sc.pv.vin0_V : sc.vin.value(0.0);
  const double iload0 = sc.pv_battery ? 0.0 : sc.iload.value(0.0);
  if (sc.has_initial_state) st.x0 << sc.iL0_A, sc.vo0_V, vin0;
  else if (ss.has_initial_state) st.x0 << ss.iL0_A, ss.vo0_V, vin0;
  else st.x0 << 0.0, vin0, vin0;  // power-up: iL = 0, vo = vin (DESIGN.md §6)
  ls.p1_guess = sc.has_estimator_guess ? sc.p1_guess_V : vin0;
  ls.p2_guess = sc.has_estimator_guess ? sc.p2_guess_A : iload0;

  std::set<long> b = {0};
  for (double e : sc.events_s) {
    const long k = steps_for(e, ls.Ts_s);
    if (k > 0 && k < ls.n_steps) b.insert(k);
  }
  st.boundaries.assign(b.begin(), b.end());
  return st;
}

void finish_result(const Design&, const Scenario& sc, const RunSetup& st, const LoopOutcome& out,
                   const MetricsAccumulator& metrics, SimResult& r) {
  r.scenario = sc.name;
  r.status = out.status;
  r.message = out.message;
  r.t_end_s = st.t_end_s;
  r.steps = out.steps;
  r.t_stop_s = static_cast<double>(out.steps) * st.loop.Ts_s;
  r.switch_count = out.switches;
  r.event_located = st.loop.event_located;
  r.engine = st.loop.exact_integrals ? SimEngine::Exact
             : st.loop.event_located  ? SimEngine::EventLocated
                                      : SimEngine::FixedStep;
  r.segments = metrics.segments();
}

SimEngine effective_engine(const Design& design, const SimOptions& options) {
  if (options.engine) return *options.engine;
  if (options.event_located) return *options.event_located ? SimEngine::EventLocated : SimEngine::FixedStep;
  // event_located says whether the comparator is continuous (code may set it alone); engine
  // "exact" refines a continuous one.
  const SimulationSettings& ss = design.config.simulation;
  if (!ss.event_located) return SimEngine::FixedStep;
  return ss.engine == SimEngine::Exact ? SimEngine::Exact : SimEngine::EventLocated;
}

SimResult simulate(const Design& design, const Scenario& scenario, const SimOptions& options,
                   const SampleSink& sink) {
  const SimEngine engine = effective_engine(design, options);
  // A sampled controller on the exact engine runs the step loop, one exact step a control period.
  if (engine == SimEngine::Exact && !design.config.simulation.sampled_controller)
    return simulate_exact(design, scenario, options, sink);
  SwitchingController ctrl(design, scenario.estimator ? SwitchingController::configured_form(design)
                                                      : EstimatorForm::None);
  if (engine == SimEngine::EventLocated) {
    if (ctrl.multirate()) {  // the config refuses the pair; a CLI override must too
      SimResult r;
      r.status = SimStatus::Unsupported;
      r.message = "event-located switching needs the single-rate controller (firmware.slow_divider = 1): the "
                  "multi-rate controller samples its comparator";
      return r;
    }
    ctrl.use_continuous_comparator();
  }
  return simulate_with(ctrl, design, scenario, options, sink);
}

CsvWriter::CsvWriter(std::ostream& out, bool pv_battery) : out_(&out), pv_battery_(pv_battery) {
  *out_ << "t,iL,vo,vin,iload,sigma,p1_hat,p2_hat,s,h";
  if (pv_battery_) *out_ << ",irradiance,v_pv,i_pv,i_bat,v_bat,soc";
  *out_ << '\n';
}

void CsvWriter::put(int column, double value, char*& at) {
  Column& c = columns_[column];
  static_assert(sizeof c.text >= kNumberChars, "a column holds write_number's longest text");
  std::uint64_t bits = 0;
  std::memcpy(&bits, &value, sizeof bits);
  if (!c.valid || bits != c.bits) {  // format_number's text
    c.length = static_cast<unsigned char>(write_number(c.text, value) - c.text);
    c.bits = bits;
    c.valid = true;
  }
  std::memcpy(at, c.text, c.length);
  at += c.length;
}

void CsvWriter::operator()(const Sample& s) {
  char line[16 * 34];  // 15 numbers of at most 32 characters, their separators, σ and the newline
  char* at = line;
  int column = 0;
  for (double v : {s.t_s, s.iL_A, s.vo_V, s.vin_V, s.iload_A}) {
    put(column++, v, at);
    *at++ = ',';
  }
  *at++ = s.sigma ? '1' : '0';
  for (double v : {s.p1_hat_V, s.p2_hat_A, s.s, s.h}) {
    *at++ = ',';
    put(column++, v, at);
  }
  if (pv_battery_)
    for (double v : {s.irradiance_W_m2, s.v_pv_V, s.i_pv_A, s.i_bat_A, s.v_bat_V, s.soc}) {
      *at++ = ',';
      put(column++, v, at);
    }
  *at++ = '\n';
  out_->write(line, at - line);
}

SimResult simulate_to_csv(const Design& design, const Scenario& scenario, std::ostream& out,
                          const SimOptions& options) {
  check_simulation_bounds(design, scenario, options, true);
  CsvWriter writer(out, scenario.pv_battery);
  return simulate(design, scenario, options, [&](const Sample& s) { writer(s); });
}

}  // namespace boostdesign
