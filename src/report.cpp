#include "boostdesign/report.hpp"

#include <cstdio>
#include <sstream>
#include <utility>

#include "cycle_model.hpp"

namespace boostdesign {
namespace {

using nlohmann::json;

json ops_json(const OpCount& o) {
  return {{"load", o.load}, {"store", o.store}, {"fmul", o.fmul}, {"fadd", o.fadd}, {"fcmp", o.fcmp},
          {"cvt", o.cvt},   {"alu", o.alu},     {"branch", o.branch}, {"call", o.call},
          {"instructions", o.instructions()}};
}

// report.json "firmware" (docs/firmware.md "Cycle budget"): rates, operation counts per path,
// cycles per core, and the load on the configured core when its clock is given.
json firmware_json(const Design& d) {
  const FirmwareSettings& fw = d.config.firmware;
  const CycleBudget b = cycle_budget(d);
  json per_core = json::object();
  for (const Core c : {Core::CortexM4F, Core::CortexM7, Core::C28x}) {
    const CoreTiming& t = core_timing(c);
    per_core[t.name] = {{"fast", b.fast_cycles(t, d.fs_target_Hz)},
                        {"slow", b.slow_cycles(t)},
                        {"cycles_per_s", b.cycles_per_second(t, d.fs_target_Hz)},
                        {"source", t.source}};
  }
  const CoreTiming& t = core_timing(fw.core);
  json out = {{"f_ctrl", b.f_fast_Hz},
              {"f_slow", b.f_slow_Hz},
              {"slow_divider", b.slow_divider},
              {"core", t.name},
              {"cycles", {{"fast", b.fast_cycles(t, d.fs_target_Hz)}, {"slow", b.slow_cycles(t)}}},
              {"ops", {{"fast", ops_json(b.fast)}, {"fast_switch", ops_json(b.fast_switch)},
                       {"fast_block_end", ops_json(b.fast_block)}, {"slow", ops_json(b.slow)}}},
              {"cores", per_core},
              {"load_limit", fw.load_limit}};
  const FitCheck fc = check_fit(d, b);
  if (fc.checked) {
    out["core_clock"] = fw.core_clock_Hz;
    out["load"] = fc.load;
    out["fits"] = fc.fits;
  } else {
    out["core_clock"] = nullptr;
    out["load"] = nullptr;
    out["fits"] = nullptr;
  }
  return out;
}

json matrix_json(const Eigen::MatrixXd& M) {
  json rows = json::array();
  for (Eigen::Index i = 0; i < M.rows(); ++i) {
    json row = json::array();
    for (Eigen::Index j = 0; j < M.cols(); ++j) row.push_back(M(i, j));
    rows.push_back(row);
  }
  return rows;
}

json solver_json(const SolverInfo& s, const ReportOptions& o) {
  return {{"name", s.name},
          {"status", s.status},
          {"iterations", s.iterations},
          {"time", o.include_timings ? json(s.time_s) : json(nullptr)}};
}

json certificate_json(const Certificate& c) {
  return {{"min_eig_P", c.min_eig_P}, {"max_eig_lmi", c.max_eig_lmi}, {"valid", c.valid}};
}

json sliding_json(const std::vector<SlidingPoint>& points) {
  json out = json::array();
  for (const SlidingPoint& p : points)
    out.push_back({{"vin", p.vin_V}, {"iload", p.iload_A}, {"pole", p.pole_per_s},
                   {"settling_time", p.settling_time_s}});
  return out;
}

double slowest(const std::vector<SlidingPoint>& points) {
  double s = -HUGE_VAL;
  for (const SlidingPoint& p : points) s = std::max(s, p.pole_per_s);
  return s;
}

json steady_json(const SteadyState& s) {
  return {{"fs", s.fs_Hz},
          {"vo_mean", s.vo_mean_V},
          {"iL_mean", s.iL_mean_A},
          {"iL_ripple_pp", s.iL_ripple_pp_A},
          {"vo_ripple_pp", s.vo_ripple_pp_V}};
}

json calibration_json(const Design& d) {
  const bool formula = d.config.hysteresis.calibration == HysteresisCalibration::Formula;
  json nodes = json::array();
  for (const CalibrationNode& n : d.calibration.nodes)
    nodes.push_back({{"vin", n.vin_V},
                     {"iload", n.iload_A},
                     {"h_formula", n.h_formula},
                     {"h", n.h},
                     {"vo_offset", n.vo_offset_V},
                     {"fs", n.calibrated.fs_Hz},
                     {"vo_mean", n.calibrated.vo_mean_V},
                     {"iL_ripple_pp", n.calibrated.iL_ripple_pp_A},
                     {"vo_ripple_pp", n.calibrated.vo_ripple_pp_V},
                     {"formula", steady_json(n.formula)},
                     {"evaluations", n.evaluations}});
  const CalibrationResult& c = d.calibration;
  return {{"mode", formula ? "formula" : "implementation"},
          {"method", formula ? json(nullptr) : json(to_string(c.method))},
          {"control_period", d.realization.period_s},
          {"comparator", d.realization.continuous_comparator ? "continuous" : "sampled"},
          {"nodes", nodes},
          {"worst_fs_deviation", {{"formula", c.worst_fs_dev_formula}, {"calibrated", c.worst_fs_dev}}},
          {"worst_vo_deviation", {{"formula", c.worst_vo_dev_formula}, {"calibrated", c.worst_vo_dev}}},
          {"evaluations", c.evaluations}};
}

}  // namespace

const char* to_string(DesignStatus s) {
  switch (s) {
    case DesignStatus::Done: return "done";
    case DesignStatus::Infeasible: return "infeasible";
    case DesignStatus::SolverFailure: return "solver_failure";  // pipeline.hpp vocabulary
  }
  return "unknown";
}

json design_report(const DesignResult& result, const ReportOptions& o) {
  const Design& d = result.design;
  json r;
  r["tool"] = {{"name", "boostdesign"}, {"version", BOOSTDESIGN_VERSION}};
  r["name"] = d.config.name;
  r["status"] = to_string(result.status);
  if (!result.message.empty()) r["message"] = result.message;
  r["sigma_star"] = {{"min", d.duty.sigma_star_min}, {"max", d.duty.sigma_star_max},
                     {"nominal", d.duty.sigma_star_nominal}};
  r["equilibrium"] = {{"iL", d.x_star(0)}, {"vo", d.x_star(1)},
                      {"residual", {d.x_star_residual(0), d.x_star_residual(1)}}};

  json vertices = json::array();
  for (const LmiVertex& v : d.vertices) {
    json vertex = {{"sigma", v.sigma}, {"Ro", v.Ro_ohm}};
    // Only with parasitic ranges: a report without them keeps its bytes.
    for (const ParasiticValue& q : ranged_parasitic_values(d.config.circuit, v.parasitics)) vertex[q.key] = q.value;
    vertices.push_back(std::move(vertex));
  }
  json lmi = {{"alpha", d.config.controller.alpha_per_s},
              {"alpha_max", d.alpha_bound.alpha_max_per_s},
              {"alpha_max_upper", d.alpha_bound.alpha_upper_per_s},
              {"vertices", vertices},
              {"objective", d.config.lmi.objective == LmiObjective::FastSliding ? "fast-sliding"
                                                                               : "analytic-center"}};
  if (result.status == DesignStatus::Done) {
    lmi["P"] = matrix_json(d.lmi.P);
    lmi["normalization"] = d.lmi.normalization;
    lmi["certificate"] = certificate_json(d.lmi.certificate);
    lmi["solver"] = solver_json(d.lmi.solver, o);
    lmi["analytic_center"] = {{"P", matrix_json(d.analytic_center.P)},
                              {"certificate", certificate_json(d.analytic_center.certificate)},
                              {"solver", solver_json(d.analytic_center.solver, o)}};
    json cross = {{"solver", d.crosscheck.solver.name}, {"status", to_string(d.crosscheck.status)}};
    cross["rel_diff"] = d.crosscheck_rel_diff >= 0 ? json(d.crosscheck_rel_diff) : json(nullptr);
    lmi["crosscheck"] = cross;
    if (d.config.lmi.objective == LmiObjective::FastSliding)
      lmi["fast_sliding"] = {{"applied", d.fast_sliding_applied}, {"message", d.fast_sliding_message}};
  }
  r["lmi"] = lmi;

  if (result.status == DesignStatus::Done) {
    r["sliding"] = {{"points", sliding_json(d.sliding)},
                    {"slowest_pole", slowest(d.sliding)},
                    {"analytic_center", {{"points", sliding_json(d.sliding_analytic_center)},
                                         {"slowest_pole", slowest(d.sliding_analytic_center)}}}};
    json poles = json::array();
    for (const auto& z : d.estimator_poles) poles.push_back({{"re", z.real()}, {"im", z.imag()}});
    r["estimator"] = {{"kappa", matrix_json(d.kappa)},
                      {"theta", matrix_json(d.theta)},
                      {"r", d.config.estimator.r},
                      {"A_p", matrix_json(d.exo.A_p)},
                      {"C_p", matrix_json(d.exo.C_p)},
                      {"poles", poles},
                      {"filtered_max_real_part", d.estimator_max_real_part}};
    const size_t n_i = d.schedule.iload_A.size();
    auto rows = [&](const std::vector<double>& table) {
      json out = json::array();
      for (size_t i = 0; i < d.schedule.vin_V.size(); ++i)
        out.push_back(std::vector<double>(table.begin() + static_cast<long>(i * n_i),
                                          table.begin() + static_cast<long>((i + 1) * n_i)));
      return out;
    };
    r["hysteresis"] = {{"fs_target", d.fs_target_Hz},
                       {"h_nominal", d.h_nominal},
                       {"h_formula_nominal", d.h_formula_nominal},
                       {"vo_offset_nominal", d.vo_offset_nominal_V},
                       {"schedule", {{"vin", d.schedule.vin_V}, {"iload", d.schedule.iload_A}, {"h", rows(d.schedule.h)},
                                     {"vo_offset", rows(d.schedule.vo_offset)},
                                     {"interpolation", "bilinear in (vin, iload), clamped to the box"}}},
                       {"fs_range_fixed_h", {{"min", d.fs_range_fixed_h.min_Hz},
                                             {"max", d.fs_range_fixed_h.max_Hz}}},
                       {"calibration", calibration_json(d)}};
    json rest = json::array();
    for (const Design::RestPoint& q : d.rest_points_in_band)
      rest.push_back({{"vin", q.vin_V}, {"iload", q.iload_A}, {"s", q.s}, {"h", q.h}});
    r["startup"] = {{"rule", "the band is dropped (sigma = [s <= 0]) after stall_samples control periods "
                             "without a command change; the count starts full"},
                    {"stall_samples", d.realization.stall_samples},
                    {"control_period", d.realization.period_s},
                    {"rest_points_in_band", rest}};
    r["firmware"] = firmware_json(d);
  }
  return r;
}

std::string design_summary(const DesignResult& result) {
  const Design& d = result.design;
  char buf[512];
  std::ostringstream out;
  auto line = [&](const char* fmt, auto... args) {
    std::snprintf(buf, sizeof buf, fmt, args...);
    out << buf << '\n';
  };
  line("design %s: %s", d.config.name.c_str(), to_string(result.status));
  if (!result.message.empty()) line("  %s", result.message.c_str());
  line("  sigma*        [%.4f, %.4f], nominal %.4f", d.duty.sigma_star_min, d.duty.sigma_star_max,
       d.duty.sigma_star_nominal);
  line("  x* nominal    iL = %.4f A, vo = %.4f V (residual %.1e)", d.x_star(0), d.x_star(1),
       d.x_star_residual.norm());
  line("  alpha         %.6g 1/s, alpha_max = %.6g 1/s", d.config.controller.alpha_per_s,
       d.alpha_bound.alpha_max_per_s);
  if (result.status != DesignStatus::Done) return out.str();
  line("  P             [[%.6e, %.6e], [%.6e, %.6e]]  (%s)", d.P(0, 0), d.P(0, 1), d.P(1, 0), d.P(1, 1),
       d.lmi.normalization.c_str());
  double worst = -HUGE_VAL;
  for (double e : d.lmi.certificate.max_eig_lmi) worst = std::max(worst, e);
  line("  certificate   %s: min eig P = %.4e, worst max eig LMI = %.4e (%zu vertices)",
       d.lmi.certificate.valid ? "valid" : "INVALID", d.lmi.certificate.min_eig_P, worst,
       d.lmi.certificate.max_eig_lmi.size());
  line("  solver        %s (%s, %d iterations); cross-check %s rel. diff %.2e", d.lmi.solver.name.c_str(),
       d.lmi.solver.status.c_str(), d.lmi.solver.iterations, d.crosscheck.solver.name.c_str(),
       d.crosscheck_rel_diff);
  for (const SlidingPoint& p : d.sliding)
    line("  sliding pole  vin = %6.1f V, iload = %6.2f A: %9.2f 1/s, settling %.4g ms", p.vin_V, p.iload_A,
         p.pole_per_s, 1e3 * p.settling_time_s);
  std::ostringstream kappa;
  kappa << d.kappa.transpose().format(Eigen::IOFormat(6, 0, ", ", "; ", "", "", "[", "]"));
  line("  kappa'        %s", kappa.str().c_str());
  line("  theta         %.6g 1/s, r = %d", d.theta(0, 0), d.config.estimator.r);
  line("  h nominal     %.6e for fs = %.6g Hz (formula %.6e)", d.h_nominal, d.fs_target_Hz, d.h_formula_nominal);
  if (d.config.hysteresis.calibration == HysteresisCalibration::Implementation) {
    const CalibrationResult& c = d.calibration;
    line("  calibration   %s, T = %.4g s, %s comparator, %zu nodes: worst |fs/fs* - 1| %.3g %% -> %.3g %%, "
         "|vo/vo* - 1| %.3g %% -> %.3g %%",
         to_string(c.method), d.realization.period_s, d.realization.continuous_comparator ? "continuous" : "sampled",
         c.nodes.size(), 100 * c.worst_fs_dev_formula, 100 * c.worst_fs_dev, 100 * c.worst_vo_dev_formula,
         100 * c.worst_vo_dev);
  } else {
    line("  calibration   formula (DESIGN.md section 4), no reference correction");
  }
  if (!d.rest_points_in_band.empty())
    line("  start-up      %zu schedule nodes have the mode-0 rest point inside the band: the start-up rule "
         "drops the band after %ld control samples (%g target periods) without a switch",
         d.rest_points_in_band.size(), d.realization.stall_samples,
         static_cast<double>(d.realization.stall_samples) * d.realization.period_s * d.fs_target_Hz);
  line("  fixed h gives fs in [%.6g, %.6g] Hz over the operating box", d.fs_range_fixed_h.min_Hz,
       d.fs_range_fixed_h.max_Hz);
  const CycleBudget b = cycle_budget(d);
  const CoreTiming& t = core_timing(d.config.firmware.core);
  line("  firmware      f_ctrl %.6g Hz, slow path every %d samples (%.6g Hz); %s: fast %.1f, slow %.1f cycles",
       b.f_fast_Hz, b.slow_divider, b.f_slow_Hz, t.name, b.fast_cycles(t, d.fs_target_Hz), b.slow_cycles(t));
  const FitCheck fc = check_fit(d, b);
  if (fc.checked)
    line("  fits          yes: %.1f %% of the %.6g Hz core clock (limit %.0f %%)", 100.0 * fc.load,
         d.config.firmware.core_clock_Hz, 100.0 * d.config.firmware.load_limit);
  else
    line("  fits          not checked: %.4g cycles/s needed (give firmware.core_clock)",
         b.cycles_per_second(t, d.fs_target_Hz));
  return out.str();
}

}  // namespace boostdesign
