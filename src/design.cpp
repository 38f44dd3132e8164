#include "boostdesign/design.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "boost_lmi.hpp"
#include "calibration.hpp"
#include "design_detail.hpp"
#include "estimator.hpp"
#include "fast_sliding.hpp"
#include "hysteresis.hpp"
#include "lmi.hpp"
#include "realization.hpp"
#include "sliding.hpp"

namespace boostdesign {
namespace {

std::vector<SlidingPoint> sliding_points(const Circuit& c, const Matrix2& P) {
  std::vector<SlidingPoint> out;
  for (const Vector2& p : report_points(c)) {
    const double pole = sliding_pole(c, P, p);
    out.push_back({p(0), p(1), pole, settling_time_2pct(pole)});
  }
  return out;
}

std::string six_digits(double v) {
  std::ostringstream ss;
  ss.precision(6);
  ss << v;
  return ss.str();
}

// ", r_L = 0.06 ohm, r_C = 0.03 ohm": the ranged parasitics of a corner ("" without ranges).
std::string parasitics_text(const Circuit& c, const Parasitics& q) {
  std::string t;
  for (const ParasiticValue& v : ranged_parasitic_values(c, q)) t += std::string(", ") + v.key + " = " + six_digits(v.value) + " " + v.unit;
  return t;
}

// Ipopt first; NLopt is the fallback and otherwise the independent cross-check (issue 2).
void solve_lmi(const LmiProblem& problem, Design& d) {
  LmiSolution ipopt = solve_analytic_center_ipopt(problem);
  LmiSolution nlopt = solve_analytic_center_nlopt(problem);
  if (ipopt.status == LmiStatus::Solved) {
    d.analytic_center = ipopt;
    d.crosscheck = nlopt;
  } else {
    d.analytic_center = nlopt;
    d.crosscheck = ipopt;
  }
  if (d.analytic_center.status == LmiStatus::Solved && d.crosscheck.status == LmiStatus::Solved)
    d.crosscheck_rel_diff = relative_difference(d.crosscheck.P, d.analytic_center.P);
  else
    d.crosscheck_rel_diff = -1.0;  // reported as "no cross-check available"
}

}  // namespace

EquilibriumCoefficients equilibrium_coefficients(const Circuit& c) {
  // iL* = vo* (vo*/Ro + p2) / p1 (DESIGN.md §2).
  return {c.vo_ref_V * c.vo_ref_V / c.Ro_ohm.nominal, c.vo_ref_V, 0.01 * c.vin_V.min};
}

DesignResult synthesize(const Config& cfg) {
  DesignResult result;
  Design& d = result.design;
  d.config = cfg;
  const Circuit& c = cfg.circuit;

  // §2: a lossy converter has a maximum gain (docs/plant.md §2): vo* must be within it at every
  // corner of the box, or there is no equilibrium to design for.
  const ReachCheck reach = check_reachable(c);
  if (!reach.reachable) {
    result.status = DesignStatus::Infeasible;
    result.message = "circuit.vo_ref = " + six_digits(c.vo_ref_V) +
                     " V is beyond the lossy converter's maximum gain at vin = " + six_digits(reach.vin_V) +
                     " V, iload = " + six_digits(reach.iload_A) + " A, Ro = " + six_digits(reach.Ro_ohm) +
                     " ohm" + parasitics_text(c, reach.parasitics) + ": the largest reachable vo there is " +
                     six_digits(reach.vo_max_V) +
                     " V (lower the parasitics, raise vin.min or lower vo_ref)";
    return result;
  }
  // §2: duty bounds and the nominal equilibrium, with its residual.
  d.duty = duty_bounds(c);
  const Vector2 p_nom = nominal_parameters(c);
  d.x_star = equilibrium(c, p_nom);
  d.x_star_residual = equilibrium_residual(c, p_nom, d.x_star, c.Ro_ohm.nominal);

  // §5 first: an unobservable exo-model is a config error, not a design outcome.
  d.exo = {cfg.estimator.A_p, cfg.estimator.C_p};
  const Matrix2 G = input_matrix(c);
  const EstimatorGain gain = estimator_gain(d.exo, G, cfg.estimator.lambda_per_s);
  if (gain.status != GainStatus::Ok) throw ConfigError("estimator", "A_p/C_p", gain.message);
  d.kappa = gain.kappa;
  d.estimator_poles = estimator_poles(d.exo, G, d.kappa);
  d.theta = filter_gain(cfg.estimator.lambda_per_s, cfg.estimator.gamma);
  // The r filters change the error dynamics: A_p - κGC_p Hurwitz is not enough, the whole
  // filtered estimator (its state matrix F, DESIGN.md §5) must be stable too.
  {
    const Eigen::VectorXcd ev = Eigen::EigenSolver<Eigen::MatrixXd>(
        filtered_estimator_realization(c, d.exo, d.kappa, d.theta, cfg.estimator.r).F).eigenvalues();
    double max_re = -HUGE_VAL;
    for (Eigen::Index i = 0; i < ev.size(); ++i) max_re = std::max(max_re, ev(i).real());
    d.estimator_max_real_part = max_re;
    if (!(max_re < 0.0))
      throw ConfigError("estimator", "gamma = " + six_digits(cfg.estimator.gamma) + ", r = " + std::to_string(cfg.estimator.r),
                        "the filtered estimator is unstable with this model, gamma and r (largest real part of "
                        "its poles = " + six_digits(max_re) + " 1/s): raise gamma or lower r");
  }

  // §3: ᾱ always, then the analytic center at the requested α.
  d.vertices = lmi_vertices(c);
  d.lmi_problem = boost_lmi_problem(c, cfg.controller.alpha_per_s);
  d.alpha_bound = max_decay_rate(d.lmi_problem);
  // α at or above the smallest α proven infeasible needs no solver: it is infeasible, however
  // large (1e308 overflows the shifted LMI). Proven: the bisection's upper end when every test was
  // conclusive, else the single-vertex Lyapunov bound alone.
  const double proven_infeasible = d.alpha_bound.conclusive ? d.alpha_bound.alpha_upper_per_s
                                                            : d.alpha_bound.alpha_single_vertex_per_s;
  if (d.alpha_bound.feasible_at_zero && cfg.controller.alpha_per_s >= proven_infeasible) {
    result.status = DesignStatus::Infeasible;
    result.message = "controller.alpha = " + six_digits(cfg.controller.alpha_per_s) +
                     " 1/s is not feasible: the largest feasible decay rate is alpha_max = " +
                     six_digits(d.alpha_bound.alpha_max_per_s) + " 1/s (alpha >= " +
                     six_digits(proven_infeasible) + " 1/s is proven infeasible)";
    return result;
  }
  solve_lmi(d.lmi_problem, d);
  if (d.analytic_center.status != LmiStatus::Solved) {
    const bool infeasible = d.analytic_center.status == LmiStatus::Infeasible ||
                            d.crosscheck.status == LmiStatus::Infeasible;
    result.status = infeasible ? DesignStatus::Infeasible : DesignStatus::SolverFailure;
    result.message = infeasible
        ? "controller.alpha = " + six_digits(cfg.controller.alpha_per_s) +
              " 1/s is not feasible: the largest feasible decay rate is alpha_max = " +
              six_digits(d.alpha_bound.alpha_max_per_s) + " 1/s"
        : "both LMI solvers failed: ipopt: " + d.crosscheck.message + "; nlopt: " +
              d.analytic_center.message;
    return result;
  }
  d.lmi = d.analytic_center;
  d.sliding_analytic_center = sliding_points(c, d.analytic_center.P);

  // §4b: optionally move P inside the feasible set to speed up the slowest sliding pole.
  if (cfg.lmi.objective == LmiObjective::FastSliding) {
    const FastSlidingResult fast =
        optimize_fast_sliding(c, d.lmi_problem, d.analytic_center, report_points(c), cfg.lmi.margin_rel);
    // A failed search keeps the (certified) analytic center; the report says which P was emitted.
    d.fast_sliding_applied = fast.status == LmiStatus::Solved && fast.solution.certificate.valid;
    d.fast_sliding_message = fast.message;
    if (d.fast_sliding_applied) d.lmi = fast.solution;
  }
  d.P = d.lmi.P;
  d.sliding = sliding_points(c, d.P);

  // §4: hysteresis width for the target fs, its schedule, and what a fixed h would give.
  d.fs_target_Hz = cfg.controller.fs_Hz;
  d.h_formula_nominal = hysteresis_width(c, d.P, p_nom, d.fs_target_Hz);
  d.schedule_formula =
      hysteresis_schedule(c, d.P, d.fs_target_Hz, cfg.hysteresis.grid_vin, cfg.hysteresis.grid_iload);
  d.schedule_formula.vo_offset.assign(d.schedule_formula.h.size(), 0.0);
  d.fs_range_fixed_h = fixed_h_frequency_range(c, d.P, d.h_formula_nominal, d.schedule_formula);
  d.schedule = d.schedule_formula;
  d.h_nominal = d.h_formula_nominal;
  d.vo_offset_nominal_V = 0.0;
  // The controller's tables at the implementation's rate (the calibration runs this controller).
  d.realization = realize_controller(d, cfg.simulation.controller_period_s, false);
  if (cfg.hysteresis.calibration == HysteresisCalibration::Implementation) {
    d.calibration = calibrate_hysteresis(d);
    if (d.calibration.status != CalibrationStatus::Ok) {
      result.status = DesignStatus::Infeasible;
      result.message = d.calibration.message;
      return result;
    }
    for (size_t k = 0; k < d.calibration.nodes.size(); ++k) {
      d.schedule.h[k] = d.calibration.nodes[k].h;
      d.schedule.vo_offset[k] = d.calibration.nodes[k].vo_offset_V;
    }
    d.h_nominal = d.schedule.lookup(p_nom(0), p_nom(1));
    d.vo_offset_nominal_V = d.schedule.offset(p_nom(0), p_nom(1));
    d.realization = realize_controller(d, cfg.simulation.controller_period_s, false);
  }
  d.rest_points_in_band = rest_points_in_band(d);

  result.status = DesignStatus::Done;
  return result;
}

std::vector<Design::RestPoint> rest_points_in_band(const Design& d) {
  const Circuit& c = d.config.circuit;
  const Matrix2 PD = d.P * switch_difference(c);
  std::vector<Design::RestPoint> out;
  for (size_t iv = 0; iv < d.schedule.vin_V.size(); ++iv)
    for (size_t ii = 0; ii < d.schedule.iload_A.size(); ++ii) {
      const size_t k = iv * d.schedule.iload_A.size() + ii;
      const Vector2 p(d.schedule.vin_V[iv], d.schedule.iload_A[ii]);
      const double v_r = c.vo_ref_V + d.schedule.vo_offset[k];
      const Vector2 x_star = reference_equilibrium(c, p, v_r);
      // Mode 0 rests where A_0 x + G p = 0: iL = vin/Ro + iLoad, vo = vin (mode 1 has no rest point).
      const Vector2 x_rest(p(0) / c.Ro_ohm.nominal + p(1), p(0));
      const double s = (x_rest - x_star).dot(PD * x_rest);
      if (std::fabs(s) < d.schedule.h[k]) out.push_back({p(0), p(1), s, d.schedule.h[k]});
    }
  return out;
}

}  // namespace boostdesign
