#include "boostdesign/validation.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>

#include "boostdesign/scenario.hpp"
#include "interrupt.hpp"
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

// Every check of one run; noisy runs are judged by the noisy criteria (config.validation).
void judge(const Design& d, const std::string& run, const SimResult& r, bool noisy, ValidationResult& out) {
  const Config& cfg = d.config;
  const ValidationSettings& vs = cfg.validation;
  const double vo_tol = noisy ? vs.vo_tol_noisy_rel : vs.vo_tol_rel;
  const double fs_tol = noisy ? vs.fs_tol_noisy_rel : vs.fs_tol_rel;
  auto add = [&](int seg, const std::string& q, double value, double limit, const std::string& unit) {
    out.checks.push_back({run, seg, q, value, limit, unit, std::isfinite(value) && std::fabs(value) <= limit});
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
    add(seg, "p1_hat_error", s.p1_hat_error, vs.p_tol_rel * p_scale(cfg.circuit.vin_V, s.vin_mean), "V");
    add(seg, "p2_hat_error", s.p2_hat_error, vs.p_tol_rel * p_scale(cfg.circuit.iload_A, s.iload_mean), "A");
  }
}

}  // namespace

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
  // Bounded work (issue 11): refuse before the first step, naming what sets the horizons.
  {
    const double simulated = (s2.t_end_s + static_cast<double>(points.size() - 1) * out.corner_t_end_s);
    const double steps = simulated / d.config.simulation.Ts_s;
    if (!(steps <= sim_limits::kMaxValidationSteps))
      throw ConfigError("validation", format_number(steps) + " steps",
                        "the validation runs (" + fmt(simulated) + " s at simulation.Ts = " +
                            fmt(d.config.simulation.Ts_s) + " s, horizons set by the slowest settling time " +
                            fmt(settle) + " s of the sliding poles and estimator.lambda) exceed the bound of " +
                            format_number(sim_limits::kMaxValidationSteps) + " steps per validation");
  }
  auto run = [&](const std::string& name, const Scenario& sc) {
    const SimResult r = simulate(d, sc, so);
    throw_if_interrupted();
    out.simulated_s += r.t_stop_s;
    out.steps += r.steps;
    out.runs.push_back({name, r.t_end_s, r.status, r.message, r.segments});
    judge(d, name, r, noisy, out);
  };
  run("S2", s2);

  // Step/hold at each corner: from the nominal equilibrium with the estimator at the nominal
  // p, the parameters jump to the corner at t = 0 and are held.
  const Vector2 p_nom = nominal_parameters(c);
  const Vector2 x_nom = equilibrium(c, p_nom);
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
    run("corner vin=" + fmt(points[i](0)) + " V iload=" + fmt(points[i](1)) + " A", sc);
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
                 first->run + " segment " + std::to_string(first->segment) + " " + first->quantity +
                 (first->quantity == "status" ? " " + first->unit
                                              : " = " + fmt(first->value) + " " + first->unit + " (limit ±" +
                                                    fmt(first->limit) + " " + first->unit + ")");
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
          {"runs", runs}};
}

}  // namespace boostdesign
