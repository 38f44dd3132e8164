#include "boostdesign/validation.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <optional>
#include <utility>

#include "boostdesign/scenario.hpp"
#include "interrupt.hpp"
#include "sim_exact.hpp"
#include "sliding.hpp"
#include "units.hpp"

namespace boostdesign {

namespace {

std::string fmt(double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, 6);
  return std::string(buf, res.ptr);
}

double slowest_settling(const Design& d) {
  double t = 0.0;
  for (const SlidingPoint& s : d.sliding) t = std::max(t, s.settling_time_s);
  if (!(t > 0.0)) t = settling_time_2pct(slowest_sliding_pole(d.config.circuit, d.P, report_points(d.config.circuit)));
  // The estimator must settle too: 2 % of a λ-pole chain of multiplicity ≤ 2 within ~6/λ.
  return std::max(t, 6.0 / d.config.estimator.lambda_per_s);
}

// Scale for the p̂ tolerance: the largest magnitude of the parameter's range (iLoad may be 0).
double p_scale(const Range& r, double p) {
  return std::max({std::fabs(p), std::fabs(r.min), std::fabs(r.max), 1e-12});
}

// The plant of one validation run: its load and parasitics (the controller keeps the design's).
struct PlantVariant {
  double Ro_ohm = 0.0;                    // 0: Ro.nominal
  std::optional<Parasitics> parasitics;   // empty: circuit.parasitics
  std::string name;                       // run-name suffix
};

// Component ratings (circuit.ratings): every segment's peaks, whole segment, against each rating given.
void judge_ratings(const Ratings& rt, const std::string& run, int seg, const SegmentMetrics& s,
                   ValidationResult& out) {
  auto add = [&](const char* q, double peak, double rating, const char* unit) {
    if (!(rating > 0.0)) return;  // not rated
    ValidationCheck ch{run, seg, q, peak, rating, unit, std::isfinite(peak) && peak <= rating};
    ch.t_start_s = s.t_start;
    ch.t_end_s = s.t_end;
    out.checks.push_back(ch);
  };
  add("vo_peak", s.vo_peak, rt.vo_max_V, "V");
  add("iL_peak", s.iL_peak, rt.iL_max_A, "A");
}

// Keeps the worst overshoot and undershoot of vo over the runs so far.
void track_excursions(double vo_ref, const std::string& run, const SimResult& r, bool power_up,
                      ValidationResult& out) {
  for (size_t i = 0; i < r.segments.size(); ++i) {
    const SegmentMetrics& s = r.segments[i];
    auto keep = [&](VoExcursion& worst, double deviation) {
      if (!std::isfinite(deviation) || (worst.segment >= 0 && !(deviation > worst.deviation_V))) return;
      worst = {deviation, run, static_cast<int>(i), s.t_start, s.t_end, power_up && i == 0};
    };
    keep(out.worst_overshoot, s.vo_peak - vo_ref);
    keep(out.worst_undershoot, vo_ref - s.vo_min);
  }
}

// Every check of one run; noisy runs are judged by the noisy criteria (config.validation).
void judge(const Design& d, const std::string& run, const SimResult& r, bool noisy, const PlantVariant& plant,
           ValidationResult& out) {
  const Config& cfg = d.config;
  const ValidationSettings& vs = cfg.validation;
  const double vo_tol = noisy ? vs.vo_tol_noisy_rel : vs.vo_tol_rel;
  const double fs_tol = noisy ? vs.fs_tol_noisy_rel : vs.fs_tol_rel;
  auto add = [&](int seg, const std::string& q, double value, double limit, const std::string& unit) {
    out.checks.push_back({run, seg, q, value, limit, unit, std::isfinite(value) && std::fabs(value) <= limit});
    out.checks.back().t_start_s = r.segments[static_cast<size_t>(seg)].t_start;
    out.checks.back().t_end_s = r.segments[static_cast<size_t>(seg)].t_end;
  };
  if (r.status != SimStatus::Completed) {
    out.checks.push_back({run, 0, "status", 0.0, 0.0, "", false});
    out.checks.back().unit = std::string(to_string(r.status)) + ": " + r.message;
    return;
  }
  for (size_t i = 0; i < r.segments.size(); ++i) {
    const SegmentMetrics& s = r.segments[i];
    const int seg = static_cast<int>(i);
    // Settled before its steady-state window (value: settling time beyond the window start).
    out.checks.push_back({run, seg, "settled", s.settling_time, s.t_window_start - s.t_start, "s", s.settled});
    add(seg, "vo_error", s.vo_error, vo_tol * cfg.circuit.vo_ref_V, "V");
    add(seg, "fs_error", s.fs_avg - d.fs_target_Hz, fs_tol * d.fs_target_Hz, "Hz");
    const Vector2 delta =
        equivalent_parameter_offset(cfg.circuit, plant.Ro_ohm, plant.parasitics, s.vin_mean, s.iload_mean, s.vo_mean);
    add(seg, "p1_hat_error", s.p1_hat_error - delta(0),
        vs.p_tol_rel * p_scale(cfg.circuit.vin_V, s.vin_mean + delta(0)), "V");
    add(seg, "p2_hat_error", s.p2_hat_error - delta(1),
        vs.p_tol_rel * p_scale(cfg.circuit.iload_A, s.iload_mean + delta(1)), "A");
    judge_ratings(cfg.circuit.ratings, run, seg, s, out);
  }
}

std::string check_text(const ValidationCheck& c) {
  std::string t = c.run + " segment " + std::to_string(c.segment);
  if (c.quantity == "status") return t + " status " + c.unit;
  if (c.quantity == "vo_peak" || c.quantity == "iL_peak")
    return t + " (" + fmt(c.t_start_s) + " .. " + fmt(c.t_end_s) + " s) " + c.quantity + " = " + fmt(c.value) +
           " " + c.unit + " above the rating circuit.ratings." + (c.quantity == "vo_peak" ? "vo_max" : "iL_max") +
           " = " + fmt(c.limit) + " " + c.unit;
  return t + " " + c.quantity + " = " + fmt(c.value) + " " + c.unit + " (limit ±" + fmt(c.limit) + " " + c.unit + ")";
}

nlohmann::json excursion_json(const VoExcursion& e, double vo_ref) {
  if (e.segment < 0) return nullptr;
  return {{"deviation", e.deviation_V}, {"deviation_rel", e.deviation_V / vo_ref}, {"run", e.run},
          {"segment", e.segment},       {"t_start", e.t_start_s},                  {"t_end", e.t_end_s},
          {"from_power_up", e.from_power_up}};
}

}  // namespace

Vector2 equivalent_parameter_offset(const Circuit& c, double plant_Ro_ohm, const std::optional<Parasitics>& plant_parasitics,
                                    double vin_V, double iload_A, double vo_V) {
  const double Ro = plant_Ro_ohm > 0.0 ? plant_Ro_ohm : c.Ro_ohm.nominal;
  Vector2 delta(0.0, Ro == c.Ro_ohm.nominal ? 0.0 : vo_V * (1.0 / Ro - 1.0 / c.Ro_ohm.nominal));
  if (!plant_parasitics) return delta;
  const Parasitics& m = c.parasitics;
  const Parasitics& q = *plant_parasitics;
  const Circuit plant = with_parasitics(c, q);
  const Vector2 p(vin_V, iload_A);
  const double iL = equilibrium(plant, p, Ro)(0);
  const double iD = iload_A + vo_V / Ro;
  const double d_off = 1.0 - sigma_star(plant, p, Ro);
  const bool diode = m.rectifier == Rectifier::Diode;
  const double dr_rect = diode ? q.r_d_ohm - m.r_d_ohm : q.r_on_ohm - m.r_on_ohm;
  const double dv_rect = diode ? q.v_f_V - m.v_f_V : 0.0;
  delta(0) = -((q.r_L_ohm - m.r_L_ohm) * iL + (q.r_on_ohm - m.r_on_ohm) * (iL - iD) + dr_rect * iD + dv_rect * d_off);
  return delta;
}

ValidationResult validate_design(const Design& d, const ValidationOptions& opt) {
  ValidationResult out;
  out.criteria = d.config.validation;
  out.control_period_s = d.config.simulation.controller_period_s;
  const Circuit& c = d.config.circuit;
  const double settle = slowest_settling(d);
  const double non_steady = 0.8;  // SimOptions::steady_fraction = 0.2
  SimOptions so;
  so.noise = opt.noise;
  const NoiseSettings& nz = d.config.simulation.noise;
  const bool noisy = so.noise.value_or(true) && nz.power > 0.0 && nz.seen_by != NoiseSeenBy::None;
  out.noisy = noisy;
  // Settled = inside max(2 % of the peak deviation, the steady-state vo tolerance) before the
  // window: the wander of a noisy or sampled loop below that tolerance is not a transient.
  so.settling_floor_rel = noisy ? d.config.validation.vo_tol_noisy_rel : d.config.validation.vo_tol_rel;

  // S2 step test, time-scaled so that its shortest segment (0.05 s) can settle.
  out.s2_time_scale = std::max(0.1, 2.5 * settle / non_steady / 0.05) * opt.time_scale;
  const Scenario s2 = time_scaled(scenario_s2(c), out.s2_time_scale);
  out.corner_t_end_s = std::max(5e-3, 3.0 * settle) / non_steady * opt.time_scale;
  const std::vector<Vector2> points = report_points(c);
  // An uncertain load (Ro range) is certified at Ro.min and Ro.max: the corners run there too.
  std::vector<PlantVariant> plants = {{0.0, std::nullopt, ""}};
  if (c.Ro_ohm.min < c.Ro_ohm.max) {
    plants.push_back({c.Ro_ohm.min, std::nullopt, " Ro=" + fmt(c.Ro_ohm.min) + " \u03a9 (min)"});
    plants.push_back({c.Ro_ohm.max, std::nullopt, " Ro=" + fmt(c.Ro_ohm.max) + " \u03a9 (max)"});
  }
  // Parasitic ranges: the corners run on the least and the most lossy plant too, every ranged
  // parasitic at its min, then at its max, at Ro.nominal (docs/plant.md).
  if (parasitics_spread(c))
    for (const bool high : {false, true}) {
      const Parasitics q = parasitic_extreme(c, high);
      std::string name = std::string(" parasitics ") + (high ? "(max)" : "(min)");
      for (const ParasiticValue& v : ranged_parasitic_values(c, q))
        name += std::string(" ") + v.key + "=" + fmt(v.value) + (std::string(v.unit) == "ohm" ? " \u03a9" : " V");
      plants.push_back({0.0, q, name});
    }
  // Bounded work (issue 11): refuse before the first step, naming what sets the horizons.
  {
    const double corner_runs = static_cast<double>((points.size() - 1) * plants.size());
    const double simulated = (s2.t_end_s + corner_runs * out.corner_t_end_s);
    const double steps = simulated / d.config.simulation.Ts_s;
    if (!(steps <= sim_limits::kMaxValidationSteps))
      throw ConfigError("validation", format_number(steps) + " steps",
                        "the validation runs (" + fmt(simulated) + " s at simulation.Ts = " +
                            fmt(d.config.simulation.Ts_s) + " s, horizons set by the slowest settling time " +
                            fmt(settle) + " s of the sliding poles and estimator.lambda) exceed the bound of " +
                            format_number(sim_limits::kMaxValidationSteps) + " steps per validation");
  }
  out.vo_ref_V = c.vo_ref_V;
  auto run = [&](const std::string& name, const Scenario& sc, const PlantVariant& plant) {
    SimOptions run_options = so;
    run_options.plant_Ro_ohm = plant.Ro_ohm;
    run_options.plant_parasitics = plant.parasitics;
    // On the exact engine (issue 12): a continuous comparator's noise-free runs (no time grid, the
    // loop the event-located engine approximates), and a sampled controller's fixed-step runs with
    // or without noise (one exact step a control period, the same samples and noise sequence).
    const SimulationSettings& ss = d.config.simulation;
    const bool exact_fits = ss.sampled_controller ? !ss.event_located : (!noisy && ss.event_located);
    if (exact_fits && !run_options.engine && exact_engine_covers(d, sc, run_options))
      run_options.engine = SimEngine::Exact;
    const SimResult r = simulate(d, sc, run_options);
    throw_if_interrupted();
    out.simulated_s += r.t_stop_s;
    out.steps += r.steps;
    out.runs.push_back({name, r.t_end_s, r.status, r.message, r.segments});
    judge(d, name, r, noisy, plant, out);
    const bool power_up = !sc.has_initial_state && !d.config.simulation.has_initial_state;
    track_excursions(c.vo_ref_V, name, r, power_up, out);
  };
  run("S2", s2, plants.front());

  // Step/hold at each corner: from the nominal equilibrium with the estimator at the nominal
  // p, the parameters jump to the corner at t = 0 and are held.
  const Vector2 p_nom = nominal_parameters(c);
  const Vector2 x_nom = equilibrium(c, p_nom);
  // At an Ro corner the load steps from Ro.nominal to it at t = 0 with p.
  for (const PlantVariant& plant : plants) {
    for (size_t i = 1; i < points.size(); ++i) {
      Scenario sc;
      sc.name = "corner";
      sc.t_end_s = out.corner_t_end_s;
      sc.estimator = true;
      sc.vin.points = {{0.0, points[i](0), false}};
      sc.iload.points = {{0.0, points[i](1), false}};
      sc.has_initial_state = true;
      sc.iL0_A = x_nom(0);
      sc.vo0_V = x_nom(1);
      sc.has_estimator_guess = true;
      sc.p1_guess_V = p_nom(0);
      sc.p2_guess_A = p_nom(1);
      run("corner vin=" + fmt(points[i](0)) + " V iload=" + fmt(points[i](1)) + " A" + plant.name, sc, plant);
    }
  }

  size_t failed = 0;
  const ValidationCheck* first = nullptr;
  for (const ValidationCheck& ch : out.checks)
    if (!ch.pass) {
      ++failed;
      if (!first) first = &ch;
    }
  out.pass = failed == 0 && !out.checks.empty();
  if (out.pass) {
    out.reason = "all " + std::to_string(out.checks.size()) + " checks passed";
  } else if (first) {
    out.reason = std::to_string(failed) + " of " + std::to_string(out.checks.size()) + " checks failed; first: " +
                 check_text(*first);
  } else {
    out.reason = "no checks ran";
  }
  return out;
}

nlohmann::json validation_json(const ValidationResult& r) {
  nlohmann::json checks = nlohmann::json::array();
  for (const ValidationCheck& c : r.checks)
    checks.push_back({{"run", c.run},
                      {"segment", c.segment},
                      {"quantity", c.quantity},
                      {"value", std::isfinite(c.value) ? nlohmann::json(c.value) : nlohmann::json(nullptr)},
                      {"limit", c.limit},
                      {"unit", c.unit},
                      {"pass", c.pass}});
  nlohmann::json runs = nlohmann::json::array();
  for (const ValidationRunSummary& s : r.runs) {
    SimResult tmp;
    tmp.segments = s.segments;
    runs.push_back({{"name", s.name},
                    {"t_end", s.t_end_s},
                    {"status", to_string(s.status)},
                    {"message", s.message},
                    {"segments", metrics_json(tmp)["segments"]}});
  }
  return {{"pass", r.pass},
          {"reason", r.reason},
          {"noise", r.noisy},
          {"control_period", r.control_period_s},
          {"criteria",
           {{"vo_tol_rel", r.noisy ? r.criteria.vo_tol_noisy_rel : r.criteria.vo_tol_rel},
            {"fs_tol_rel", r.noisy ? r.criteria.fs_tol_noisy_rel : r.criteria.fs_tol_rel},
            {"p_tol_rel", r.criteria.p_tol_rel}}},
          {"simulated_s", r.simulated_s},
          {"steps", r.steps},
          {"s2_time_scale", r.s2_time_scale},
          {"corner_t_end", r.corner_t_end_s},
          {"checks", checks},
          {"runs", runs},
          {"worst_overshoot", excursion_json(r.worst_overshoot, r.vo_ref_V)},
          {"worst_undershoot", excursion_json(r.worst_undershoot, r.vo_ref_V)}};
}

std::string excursion_summary(const ValidationResult& r) {
  std::string text;
  // sign: +1 prints vo_peak - vo*, -1 prints vo_min - vo* (both as vo - vo*).
  auto line = [&](const char* label, double sign, const VoExcursion& e) {
    char buf[400];
    if (e.segment < 0) {
      std::snprintf(buf, sizeof buf, "  %-13s no completed segment\n", label);
    } else {
      const double dv = sign * e.deviation_V;
      std::snprintf(buf, sizeof buf, "  %-13s vo - vo* = %+.4g V (%+.3g %% of %.6g V) in %s segment %d (%.6g .. %.6g s)%s\n",
                    label, dv, 100.0 * dv / r.vo_ref_V, r.vo_ref_V, e.run.c_str(), e.segment, e.t_start_s,
                    e.t_end_s, e.from_power_up ? ": the start-up from the power-up state (vo = vin)" : "");
    }
    text += buf;
  };
  line("overshoot", 1.0, r.worst_overshoot);
  line("undershoot", -1.0, r.worst_undershoot);
  return text;
}

}  // namespace boostdesign
