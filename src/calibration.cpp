// Hysteresis calibration (docs/calibration.md). Three ways to the exact steady state of the loop:
// - continuous comparator without noise, two-phase plant: the periodic orbit of the two affine
//   flows between the band edges s = -h and s = +h, solved by Newton on closed-form flows (smooth
//   in h, so the calibration converges to rounding);
// - continuous comparator without noise, a diode, ESR or a dead time: the exact event-driven
//   engine (exact_steady_state, sim_exact.cpp) settles and measures the loop with no time grid;
// - sampled comparator or noise: the orbit lives on the sample grid (on- and off-times are whole
//   samples and dither between neighbours to realise the exact duty), so it is a long-run
//   average; a seeded exact simulation of the loop (exact per-mode propagation, the controller
//   as implemented, the same noise process as the simulator) measures it over whole cycles.
#include "calibration.hpp"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "boostdesign/design.hpp"
#include "controller.hpp"
#include "hysteresis.hpp"
#include "noise.hpp"
#include "sim_exact.hpp"
#include "sim_loop.hpp"
#include "sliding.hpp"
#include "units.hpp"

namespace boostdesign {

Vector2 reference_equilibrium(const Circuit& c, const Vector2& p, double v_r) {
  const double Io = v_r / c.Ro_ohm.nominal + p(1);
  return {v_r * Io / equivalent_input_voltage(loss_coefficients(c), p(0), p(1), v_r, Io), v_r};
}

const char* to_string(SteadyStateMethod m) {
  switch (m) {
    case SteadyStateMethod::PeriodicOrbit:
      return "periodic-orbit";
    case SteadyStateMethod::ExactSimulation:
      return "exact-simulation";
    case SteadyStateMethod::Simulation:
      break;
  }
  return "simulation";
}

LoopModel loop_model(const Design& d) {
  const SimulationSettings& s = d.config.simulation;
  LoopModel L;
  L.period_s = s.controller_period_s;
  L.Ts_s = s.Ts_s;
  L.continuous_comparator = s.event_located;
  L.noise_to_comparator = s.noise.seen_by == NoiseSeenBy::Both || s.noise.seen_by == NoiseSeenBy::Controller;
  L.noise = s.noise.power > 0.0 && L.noise_to_comparator;
  L.noise_power = s.noise.power;
  L.noise_highpass_Hz = s.noise.highpass_Hz;
  L.seed = s.noise.seed;
  L.ctrl_every = std::max(1, static_cast<int>(std::lround(L.period_s / L.Ts_s)));
  if (d.config.measurement.given) {
    L.chain = true;
    L.meas = measurement_chain(d.config, L.ctrl_every, L.Ts_s);
    if (L.meas.noise_per_channel) {  // unit deviates (σ² = power / Ts = 1), white, as the simulator
      L.noise = L.noise_to_comparator;
      L.noise_power = L.Ts_s;
      L.noise_highpass_Hz = 0.0;
    }
  }
  const Parasitics& q = d.config.circuit.parasitics;
  L.two_phase_plant = q.rectifier == Rectifier::Synchronous && q.r_C_ohm == 0.0 && q.t_dead_s == 0.0;
  return L;
}

namespace {

using Eigen::Matrix4d;
using Eigen::Vector4d;

// ---------------------------------------------------------------- periodic orbit

struct Flow {
  Matrix2 Phi;
  Vector2 gamma;  // x(t) = Φ x0 + γ
};

Flow flow(const Matrix2& A, const Vector2& g, double t) {
  Matrix2 D;
  Vector2 Gam;
  affine_expm1<2, 1>(A, g, t, D, Gam);
  return {Matrix2::Identity() + D, Gam};
}

struct OrbitProblem {
  Matrix2 A[2];
  Vector2 g[2];  // G_σ p + f_σ (docs/plant.md §1)
  Matrix2 M;   // P D
  Vector2 xs;  // x*
  double h = 0;
  double s(const Vector2& x) const { return (x - xs).dot(M * x); }
  Vector2 grad(const Vector2& x) const { return M * x + M.transpose() * (x - xs); }
  Vector2 f(int sg, const Vector2& x) const { return A[sg] * x + g[sg]; }
};

// Time average and extremes of the orbit xa →(mode 1, t1) xb →(mode 0, t0) xa.
void orbit_statistics(const OrbitProblem& o, const Vector2& xa, double t1, double t0, SteadyState& out) {
  constexpr int kPoints = 64;  // per phase, for the extremes
  Vector2 integral = Vector2::Zero();
  double iL_lo = HUGE_VAL, iL_hi = -HUGE_VAL, vo_lo = HUGE_VAL, vo_hi = -HUGE_VAL;
  Vector2 x = xa;
  for (int sg : {1, 0}) {
    const double t = sg ? t1 : t0;
    // ∫ x dt over the phase: with the drift as a state, z = [x; 1], z' = [A g; 0 0] z, and
    // ∫_0^t z = (∫_0^t e^{Ãs} ds) z(0), which is affine_expm1's Γ for the input z(0).
    Eigen::Matrix3d Az = Eigen::Matrix3d::Zero(), D;
    Eigen::Vector3d z0, Gam;
    Az.topLeftCorner<2, 2>() = o.A[sg];
    Az.topRightCorner<2, 1>() = o.g[sg];
    z0 << x, 1.0;
    affine_expm1<3, 1>(Az, z0, t, D, Gam);
    integral += Gam.head<2>();
    const Flow step = flow(o.A[sg], o.g[sg], t / kPoints);
    for (int i = 0; i < kPoints; ++i) {
      iL_lo = std::min(iL_lo, x(0));
      iL_hi = std::max(iL_hi, x(0));
      vo_lo = std::min(vo_lo, x(1));
      vo_hi = std::max(vo_hi, x(1));
      x = step.Phi * x + step.gamma;
    }
  }
  const double period = t1 + t0;
  out.fs_Hz = 1.0 / period;
  out.iL_mean_A = integral(0) / period;
  out.vo_mean_V = integral(1) / period;
  out.iL_ripple_pp_A = iL_hi - iL_lo;
  out.vo_ripple_pp_V = vo_hi - vo_lo;
}

SteadyState periodic_orbit(const Design& d, const Vector2& p, double h, double vo_offset_V) {
  const Circuit& c = d.config.circuit;
  OrbitProblem o;
  o.A[0] = mode_matrix(c, 0, c.Ro_ohm.nominal);
  o.A[1] = mode_matrix(c, 1, c.Ro_ohm.nominal);
  for (int sg = 0; sg < 2; ++sg) o.g[sg] = mode_drift(c, sg, Vector2::Zero(), p);
  o.M = d.P * switch_difference(c);
  o.xs = reference_equilibrium(c, p, c.vo_ref_V + vo_offset_V);
  o.h = h;
  SteadyState out;
  // Start from the linear-ramp picture of DESIGN.md §4: the band crossed at the rates w'b_σ.
  const Vector2 w = o.grad(o.xs);
  const double r1 = w.dot(o.f(1, o.xs)), r0 = -w.dot(o.f(0, o.xs));
  if (!(r1 > 0.0 && r0 > 0.0)) {
    out.why = "the surface is not crossed in both modes at x*";
    return out;
  }
  Vector4d z;
  z << o.xs - o.f(1, o.xs) * (h / r1), 2.0 * h / r1, 2.0 * h / r0;
  const double x_scale = o.xs.cwiseAbs().maxCoeff();
  auto residual = [&](const Vector4d& v, Flow& f1, Flow& f0, Vector2& xb, Vector2& xa2) {
    const Vector2 xa = v.head<2>();
    f1 = flow(o.A[1], o.g[1], v(2));
    xb = f1.Phi * xa + f1.gamma;
    f0 = flow(o.A[0], o.g[0], v(3));
    xa2 = f0.Phi * xb + f0.gamma;
    Vector4d r;
    r << (o.s(xa) + h) / h, (o.s(xb) - h) / h, (xa2 - xa) / x_scale;
    return r;
  };
  Flow f1, f0;
  Vector2 xb, xa2;
  Vector4d r = residual(z, f1, f0, xb, xa2);
  for (int it = 0; it < 40 && r.lpNorm<Eigen::Infinity>() > 1e-13; ++it) {
    Matrix4d J = Matrix4d::Zero();
    const Vector2 xa = z.head<2>();
    J.block<1, 2>(0, 0) = o.grad(xa).transpose() / h;
    J.block<1, 2>(1, 0) = o.grad(xb).transpose() * f1.Phi / h;
    J(1, 2) = o.grad(xb).dot(o.f(1, xb)) / h;
    J.block<2, 2>(2, 0) = (f0.Phi * f1.Phi - Matrix2::Identity()) / x_scale;
    J.block<2, 1>(2, 2) = f0.Phi * o.f(1, xb) / x_scale;
    J.block<2, 1>(2, 3) = o.f(0, xa2) / x_scale;
    const Vector4d dz = J.partialPivLu().solve(-r);
    if (!dz.allFinite()) break;
    // Damped: keep both phase times positive and the residual decreasing.
    double step = 1.0;
    for (int k = 0; k < 30; ++k, step *= 0.5) {
      const Vector4d zt = z + step * dz;
      if (!(zt(2) > 0.0 && zt(3) > 0.0)) continue;
      Flow g1, g0;
      Vector2 yb, ya2;
      const Vector4d rt = residual(zt, g1, g0, yb, ya2);
      if (rt.allFinite() && rt.lpNorm<Eigen::Infinity>() < r.lpNorm<Eigen::Infinity>()) {
        z = zt;
        r = rt;
        f1 = g1;
        f0 = g0;
        xb = yb;
        xa2 = ya2;
        break;
      }
    }
    if (step < 1e-8) break;
  }
  if (!(r.lpNorm<Eigen::Infinity>() <= 1e-10)) {
    out.why = "no periodic orbit between the band edges (Newton residual " + format_number(r.lpNorm<Eigen::Infinity>()) + ")";
    return out;
  }
  orbit_statistics(o, z.head<2>(), z(2), z(3), out);
  out.ok = true;
  return out;
}

// ---------------------------------------------------------------- simulation

using WarmStart = SteadyWarmStart;
using SimulationBudget = SteadyBudget;

// On the band edge where σ = 1 starts, in the linear-ramp picture (DESIGN.md §4): the cold start.
Vector2 band_edge_start(const Design& d, const Vector2& p, double h, double vo_offset_V) {
  const Circuit& c = d.config.circuit;
  const Vector2 xs = reference_equilibrium(c, p, c.vo_ref_V + vo_offset_V);
  const Matrix2 M = d.P * switch_difference(c);
  const Vector2 b1 = mode_drift(c, 1, xs, p);
  const double r1 = (M * xs).dot(b1);
  return xs - b1 * (r1 > 0.0 ? h / r1 : 0.0);
}

// The loop over whole control periods: the SwitchingController as implemented (p̂ = p, fixed h and
// correction), exact plant flows, the simulator's noise process advanced every Ts and seen at the
// samples (and held over each Ts step by a continuous comparator, whose crossings are located on
// the exact series solution as in the simulator), and the simulator's measurement chain (ADCs,
// sample instant, decision delay, comparator delay: MeasurementChain, PendingDecisions and the
// event location of sim_loop.hpp, as run_loop applies them). Measures over whole cycles between
// the first and the last 0→1 switch of the plant in the window.
SteadyState simulate_steady(const Design& d, const LoopModel& L, SwitchingController& ctrl, const Vector2& p,
                            double h, double vo_offset_V, const SimulationBudget& budget, WarmStart& warm) {
  const Circuit& c = d.config.circuit;
  const double fs = d.fs_target_Hz;
  // Noise-free and sampled: the mode is constant over a control period, one exact step does.
  // A diode's conduction changes are located inside the steps of Ts, as in the simulator.
  const PlantOutput po = plant_output(c, c.Ro_ohm.nominal);
  const bool fine = L.fine_steps() || po.events;
  const double dt = fine ? L.Ts_s : L.period_s;
  const int substeps = fine ? L.ctrl_every : 1;
  const ExactModes<2> modes = converter_modes(c, dt);
  NoiseGenerator noise(L.noise ? L.noise_power : 0.0, L.noise_highpass_Hz, L.Ts_s, L.seed);
  // The chain on the grid of dt (whole periods on the coarse grid: LoopModel::fine_steps). On the
  // coarse grid the sample is at the period start: with the delay a whole number of periods the
  // loop is the fine one shifted by the sample offset, and means over whole cycles do not see that.
  const MeasurementChain& mc = L.meas;
  const int sample_at = fine ? mc.sample_offset : 0;
  const long delay_dt = fine ? mc.delay_steps : mc.delay_steps / L.ctrl_every;
  const bool sample_delayed = !L.continuous_comparator && delay_dt > 0;
  const bool comparator_delayed = L.continuous_comparator && mc.comparator_delay_s > 0.0;
  const double cdelay_whole = std::floor(mc.comparator_delay_s / dt);
  PendingDecisions pending;

  ctrl.set_known_parameters(p(0), p(1));
  ctrl.set_fixed_width(h, vo_offset_V);
  ctrl.init(p(0), p(1));
  Vector2 x;
  int sigma = 1, mode = kModeOn;
  double dead_left = 0.0;
  if (warm.valid) {
    x = warm.x;
    sigma = warm.sigma;
  } else {
    x = band_edge_start(d, p, h, vo_offset_V);
  }
  ctrl.resume_in_mode(sigma);
  if (warm.valid) {
    mode = warm.mode;
    dead_left = warm.dead_left_s;
  }
  int decided = sigma;  // the controller's (or comparator's) σ; `sigma` is the plant's

  const long period_samples = std::max(1L, std::lround(1.0 / (fs * L.period_s)));
  const long settle = std::lround(budget.settle_periods * period_samples);
  const long window = std::lround(budget.window_periods * period_samples);
  const long cap = settle + 2 * window + 100 * period_samples;
  typename ExactModes<2>::Series series;
  long rises = 0;
  double t_first = 0, t_last = 0;
  Vector2 sum_first = Vector2::Zero(), sum = Vector2::Zero();  // sums at the first and last rise
  Vector2 sum_last = Vector2::Zero();
  long n_first = 0, n = 0, n_last = 0;
  double iL_lo = HUGE_VAL, iL_hi = -HUGE_VAL, vo_lo = HUGE_VAL, vo_hi = -HUGE_VAL;
  SteadyState out;
  bool done = false;
  auto on_rise = [&](long k, double t) {
    if (rises == 0) {
      t_first = t;
      sum_first = sum;
      n_first = n;
    }
    ++rises;
    t_last = t;
    sum_last = sum;
    n_last = n;
    done = k >= settle + window && rises >= 3;  // the window ends on a switch-on
  };
  auto apply = [&](int next, long k, long g) {  // the plant takes σ = next at the start of step g
    if (next == sigma) return;
    sigma = next;
    mode = po.mode_at_switch(sigma, x(0));
    dead_left = po.t_dead_s;
    if (sigma == 1 && k >= settle) on_rise(k, static_cast<double>(g) * dt);
  };
  NoiseGenerator* const source = L.noise ? &noise : nullptr;
  for (long k = 0; k < cap; ++k) {
    const bool measuring = k >= settle;
    for (int j = 0; j < substeps; ++j) {
      const long g = k * substeps + j;  // step index on the grid of dt
      double nu_iL = 0.0, nu_vo = 0.0;
      mc.draw_noise(source, nu_iL, nu_vo);
      const double nc_iL = L.noise_to_comparator ? nu_iL : 0.0, nc_vo = L.noise_to_comparator ? nu_vo : 0.0;
      if (j == sample_at) {
        const int next = ctrl.step(mc.iL(x(0) + nc_iL), mc.vo(po.vo(x, mode, p) + nc_vo));
        if (sample_delayed || comparator_delayed) {
          if (next != decided) {
            decided = next;
            const bool queued = sample_delayed ? pending.push(g + delay_dt, 0.0, next)
                                               : pending.push(g + static_cast<long>(cdelay_whole),
                                                              mc.comparator_delay_s - cdelay_whole * dt, next);
            if (!queued) {
              out.why = "more decisions in flight than the delay queue holds";
              return out;
            }
          }
        } else {
          apply(next, k, g);
        }
      }
      if (sample_delayed && pending.due(g)) {
        const int next = pending.front().sigma;
        pending.pop();
        apply(next, k, g);
      }
      if (done) break;
      if (measuring) {
        const double vo = po.vo(x, mode, p);
        sum += Vector2(x(0), vo);
        ++n;
        iL_lo = std::min(iL_lo, x(0));
        iL_hi = std::max(iL_hi, x(0));
        vo_lo = std::min(vo_lo, vo);
        vo_hi = std::max(vo_hi, vo);
      }
      Vector2 x_end = modes.step(mode, x, p);
      const double ec_iL = L.continuous_comparator ? nc_iL : 0.0, ec_vo = L.continuous_comparator ? nc_vo : 0.0;
      const bool switch_due =
          L.continuous_comparator &&
          ctrl.switch_condition(x_end(0) + ec_iL, po.vo(x_end, mode, p) + ec_vo, comparator_delayed ? decided : sigma) >=
              0.0;
      if (switch_due || dead_left > 0.0 || (po.events && po.diode_event(x_end, mode, p) > 0.0) ||
          (comparator_delayed && pending.due(g))) {
        double on = 0.0;
        bool rose = false;
        const int crossings =
            comparator_delayed
                ? locate_events_delayed(ctrl, modes, po, g, mc.comparator_delay_s, x, p, ec_iL, ec_vo, dt, 16, decided,
                                        sigma, mode, dead_left, pending, x_end, on, rose, series)
                : locate_events(ctrl, modes, po, L.continuous_comparator, x, p, ec_iL, ec_vo, dt, 16, sigma, mode,
                                dead_left, x_end, on, rose, series);
        if (crossings < 0) {
          out.why = "chattering: more than 16 comparator or diode events inside one simulation step";
          return out;
        }
        if (rose && measuring) on_rise(k, static_cast<double>(g + 1) * dt);
      }
      x = x_end;
      if (!x.allFinite()) {
        out.why = "the state became non-finite";
        return out;
      }
    }
    if (done) break;
  }
  warm.valid = true;
  warm.x = x;
  warm.sigma = sigma;
  warm.mode = mode;
  warm.dead_left_s = dead_left;
  if (rises < 3 || !(t_last > t_first)) {
    out.why = "the loop does not switch (" + std::to_string(rises) + " switch-ons in the window)";
    return out;
  }
  out.fs_Hz = static_cast<double>(rises - 1) / (t_last - t_first);
  const Vector2 mean = (sum_last - sum_first) / static_cast<double>(n_last - n_first);
  out.iL_mean_A = mean(0);
  out.vo_mean_V = mean(1);
  out.iL_ripple_pp_A = iL_hi - iL_lo;
  out.vo_ripple_pp_V = vo_hi - vo_lo;
  out.ok = true;
  return out;
}

// Settling of the slow (sliding) motion, in target periods, so that the window carries no trace
// of the start: 3 time constants of the sliding pole from the band edge at x* (the start is off
// the steady cycle by about the reference correction, a few 1e-4 of vo*), 1.5 from the previous
// iterate (off by the last change of h and the correction). Window: 500 periods with noise
// (statistical error ≈ 0.4 % in fs for the paper's noise), 300 without (the threshold dither's
// statistical error is smaller than the noise's).
// Simulated steps a calibration may take: ~40 s at 50 M steps/s.
constexpr double kMaxCalibrationSteps = 2e9;

SimulationBudget budget_for(const Design& d, const LoopModel& L, const Vector2& p, bool warm) {
  const double pole = std::fabs(sliding_pole(d.config.circuit, d.P, p));
  const double tau_periods = d.fs_target_Hz / std::max(pole, 1e-9);
  SimulationBudget b;
  b.settle_periods = std::min(std::max(20.0, (warm ? 1.5 : 3.0) * tau_periods), 20000.0);
  b.window_periods = L.noise ? 500.0 : 300.0;
  return b;
}

// Calibration tolerances by method: rounding-level for the smooth orbit; for the simulation the
// statistical error of a window (noise, or the sampled comparator's threshold dither).
struct Tolerance {
  double fs_rel, vo_rel;
};
Tolerance tolerance_for(const LoopModel& L) {
  if (L.method() == SteadyStateMethod::PeriodicOrbit) return {1e-9, 1e-9};
  if (L.method() == SteadyStateMethod::ExactSimulation) return {1e-6, 1e-7};
  if (L.noise) return {6e-3, 5e-5};
  return {4e-3, 2e-5};
}

// The continuous loop on the exact engine (sim_exact.cpp) with simulate_steady's budget and warm
// start; a cold start on the band edge.
SteadyState exact_steady(const Design& d, const LoopModel& L, SwitchingController& ctrl, const Vector2& p, double h,
                         double vo_offset_V, WarmStart& warm) {
  const SimulationBudget budget = budget_for(d, L, p, warm.valid);
  if (!warm.valid) {
    warm = WarmStart{};
    warm.x = band_edge_start(d, p, h, vo_offset_V);
  }
  return exact_steady_state(d, ctrl, p, h, vo_offset_V, budget, warm);
}

// The controller as the loop runs it, p̂ = p known; a continuous comparator has no dither, no
// shaping and no decision delay (use_continuous_comparator, as simulate() sets it).
SwitchingController loop_controller(const Design& d, const LoopModel& L) {
  SwitchingController ctrl(d, EstimatorForm::None);
  if (L.continuous_comparator) ctrl.use_continuous_comparator();
  return ctrl;
}

std::string node_text(const Vector2& p) {
  return "vin = " + format_number(p(0)) + " V, iload = " + format_number(p(1)) + " A";
}

}  // namespace

SteadyState steady_state(const Design& d, const LoopModel& L, const Vector2& p, double h, double vo_offset_V) {
  if (L.method() == SteadyStateMethod::PeriodicOrbit) return periodic_orbit(d, p, h, vo_offset_V);
  SwitchingController ctrl = loop_controller(d, L);
  WarmStart warm;
  if (L.method() == SteadyStateMethod::ExactSimulation) return exact_steady(d, L, ctrl, p, h, vo_offset_V, warm);
  return simulate_steady(d, L, ctrl, p, h, vo_offset_V, budget_for(d, L, p, false), warm);
}

CalibrationResult calibrate_hysteresis(const Design& d) {
  const Circuit& c = d.config.circuit;
  const LoopModel L = loop_model(d);
  const Tolerance tol = tolerance_for(L);
  if (L.method() == SteadyStateMethod::Simulation) {
    // Bounded work (issue 11): the simulated steps of a typical calibration (4 evaluations a node
    // at the cold budget of the slowest sliding pole of the box), refused before the first step.
    double periods = 0.0;
    for (const Vector2& p : report_points(c)) {
      const SimulationBudget b = budget_for(d, L, p, false);
      periods = std::max(periods, b.settle_periods + b.window_periods);
    }
    const double step_s = L.fine_steps() ? L.Ts_s : L.period_s;
    const double steps = 4.0 * static_cast<double>(d.schedule.h.size()) * periods / (d.fs_target_Hz * step_s);
    if (!(steps <= kMaxCalibrationSteps))
      throw ConfigError("hysteresis.calibration", "\"implementation\"",
                        "the calibration would simulate about " + format_number(std::round(steps)) +
                            " steps (simulation step " + format_number(step_s) + " s), beyond the bound of " +
                            format_number(kMaxCalibrationSteps) +
                            ": lengthen simulation.Ts or the control period, or use \"formula\"");
  }
  const double fs_target = d.fs_target_Hz, vo_ref = c.vo_ref_V;
  CalibrationResult res;
  res.method = L.method();
  SwitchingController ctrl = loop_controller(d, L);
  const HysteresisSchedule& grid = d.schedule;
  // The previous node's solution, as h/h_formula and the correction, starts the next node's
  // iteration: neighbouring nodes need nearly the same relative change.
  double h_ratio_prev = 1.0, offset_prev = 0.0;
  for (size_t iv = 0; iv < grid.vin_V.size(); ++iv)
    for (size_t ii = 0; ii < grid.iload_A.size(); ++ii) {
      const Vector2 p(grid.vin_V[iv], grid.iload_A[ii]);
      CalibrationNode node;
      node.vin_V = p(0);
      node.iload_A = p(1);
      node.h_formula = grid.h[iv * grid.iload_A.size() + ii];
      WarmStart warm;
      auto evaluate = [&](double h, double off) {
        ++node.evaluations;
        if (L.method() == SteadyStateMethod::PeriodicOrbit) return periodic_orbit(d, p, h, off);
        if (L.method() == SteadyStateMethod::ExactSimulation) return exact_steady(d, L, ctrl, p, h, off, warm);
        return simulate_steady(d, L, ctrl, p, h, off, budget_for(d, L, p, warm.valid), warm);
      };
      // Residuals in period (s) and mean vo (V); unknowns h and the correction. Newton with the
      // Jacobian of the formula's picture (period 2h/factor, vo moving with the reference) as the
      // start, refined by Broyden updates where the steady state is smooth (the orbit, the exact
      // engine) and by clipped secants of the diagonal where it is a finite-window measurement.
      const double factor = switching_rate_factor(c, d.P, p);
      Matrix2 J;
      J << 2.0 / factor, 0.0, 0.0, 1.0;
      const Matrix2 J0 = J;
      double h = node.h_formula, off = 0.0;
      SteadyState st = evaluate(h, off);
      node.formula = st;
      if (!st.ok) {
        res.status = CalibrationStatus::Unreachable;
        res.message = "hysteresis calibration at " + node_text(p) + ": " + st.why;
        return res;
      }
      const double h_min = 1e-6 * node.h_formula;
      // fs falls as h grows: a bracket [h_lo, h_hi] of widths switching too fast / too slowly
      // safeguards the Newton steps (bisection inside it). A sampled comparator without noise
      // makes fs a staircase in h: the loop locks to whole samples per period, in steps of the
      // denominator of σ* (3 samples at σ* = 1/3). When the bracket closes on a step, h stays on
      // the side nearer the target and only the correction is iterated on.
      double h_lo = 0.0, h_hi = HUGE_VAL, fs_at_lo = HUGE_VAL, fs_at_hi = 0.0;
      bool h_frozen = false;
      double best_h = h, best_off = off, best_score = HUGE_VAL;
      SteadyState best = st;
      auto score = [&](const SteadyState& x) {
        const double fs_part = h_frozen ? 0.0 : std::fabs(x.fs_Hz / fs_target - 1.0) / tol.fs_rel;
        return std::max(fs_part, std::fabs(x.vo_mean_V / vo_ref - 1.0) / tol.vo_rel);
      };
      auto keep_best = [&] {
        if (score(st) >= best_score) return;
        best_score = score(st);
        best_h = h;
        best_off = off;
        best = st;
      };
      for (int it = 0; it < 16; ++it) {
        const Vector2 r(1.0 / st.fs_Hz - 1.0 / fs_target, st.vo_mean_V - vo_ref);
        keep_best();
        if (best_score <= 1.0) break;
        if (!h_frozen) {
          if (st.fs_Hz > fs_target) {
            if (h >= h_lo) fs_at_lo = st.fs_Hz;
            h_lo = std::max(h_lo, h);
          } else {
            if (h <= h_hi) fs_at_hi = st.fs_Hz;
            h_hi = std::min(h_hi, h);
          }
          // On a step of the staircase (a simulated, sampled loop only: the orbit is smooth in h).
          if (L.method() == SteadyStateMethod::Simulation && h_hi < HUGE_VAL && h_hi - h_lo <= 1e-3 * h_hi) {
            h_frozen = true;
            h = std::fabs(fs_at_lo / fs_target - 1.0) < std::fabs(fs_at_hi / fs_target - 1.0) ? h_lo : h_hi;
            best_score = HUGE_VAL;  // rescored without the fs part
          }
        }
        Vector2 dz = -J.fullPivLu().solve(r);
        if (it == 0 && !res.nodes.empty())
          dz = Vector2(h_ratio_prev * node.h_formula - h, offset_prev - off);
        double h_new = h_frozen ? h : h + dz(0);
        const bool safeguard = L.method() == SteadyStateMethod::Simulation;  // the orbit is smooth: plain Newton
        if (safeguard && !h_frozen && (h_new <= h_lo || h_new >= h_hi)) {
          if (h_lo > 0.0 && h_hi < HUGE_VAL) {
            h_new = 0.5 * (h_lo + h_hi);
          } else if (h_new >= h_hi) {
            h_new = 0.5 * (h + h_hi);
          } else if (h_lo > 0.0) {
            h_new = 0.5 * (h + h_lo);
          }
        }
        if (h_new < h_min) {
          if (h <= h_min * 1.0000001) {  // even h → 0 switches too slowly
            res.status = CalibrationStatus::Unreachable;
            res.message = "hysteresis calibration at " + node_text(p) + ": no h reaches fs = " +
                          format_number(fs_target) + " Hz: at h → 0 the loop as implemented switches at " +
                          format_number(st.fs_Hz) + " Hz (control period " + format_number(L.period_s) +
                          " s too long for this operating point)";
            return res;
          }
          h_new = std::max(h_min, 0.25 * h);
        }
        const double off_new = off + dz(1);
        const SteadyState st_new = evaluate(h_new, off_new);
        if (!st_new.ok) {
          res.status = CalibrationStatus::Unreachable;
          res.message = "hysteresis calibration at " + node_text(p) + ": " + st_new.why;
          return res;
        }
        const Vector2 dzz(h_new - h, off_new - off);
        const Vector2 dr = Vector2(1.0 / st_new.fs_Hz - 1.0 / fs_target, st_new.vo_mean_V - vo_ref) - r;
        if (L.method() != SteadyStateMethod::Simulation) {  // smooth in (h, correction): no window statistics
          J += (dr - J * dzz) * dzz.transpose() / dzz.squaredNorm();  // Broyden
        } else {
          if (std::fabs(dzz(0)) > 1e-3 * h) J(0, 0) = std::clamp(dr(0) / dzz(0), 0.2 * J0(0, 0), 5.0 * J0(0, 0));
          if (std::fabs(dzz(1)) > 1e-4 * vo_ref) J(1, 1) = std::clamp(dr(1) / dzz(1), 0.5, 2.0);
        }
        h = h_new;
        off = off_new;
        st = st_new;
      }
      keep_best();
      h = best_h;
      off = best_off;
      st = best;
      // Accept the best within the tolerance, or within 10× it (a finite window), or, on a
      // sampled comparator's staircase, within the noise-free validation criterion of fs.
      const double fs_dev = std::fabs(st.fs_Hz / fs_target - 1.0), vo_dev = std::fabs(st.vo_mean_V / vo_ref - 1.0);
      const double fs_accept = h_frozen ? defaults::kValidationFsTolRel : 10 * tol.fs_rel;
      if (fs_dev > fs_accept || vo_dev > 10 * tol.vo_rel) {
        res.status = CalibrationStatus::Unreachable;
        res.message = "hysteresis calibration at " + node_text(p) + " did not converge: fs " +
                      format_number(st.fs_Hz) + " Hz, mean vo " + format_number(st.vo_mean_V) + " V" +
                      (h_frozen ? " (the sampled loop locks to whole samples per period; no lock is within " +
                                      format_number(100 * fs_accept) + " % of the target)"
                                : "");
        return res;
      }
      node.h = h;
      node.vo_offset_V = off;
      node.calibrated = st;
      h_ratio_prev = h / node.h_formula;
      offset_prev = off;
      res.evaluations += node.evaluations;
      res.worst_fs_dev_formula = std::max(res.worst_fs_dev_formula, std::fabs(node.formula.fs_Hz / fs_target - 1.0));
      res.worst_vo_dev_formula = std::max(res.worst_vo_dev_formula, std::fabs(node.formula.vo_mean_V / vo_ref - 1.0));
      res.worst_fs_dev = std::max(res.worst_fs_dev, std::fabs(st.fs_Hz / fs_target - 1.0));
      res.worst_vo_dev = std::max(res.worst_vo_dev, std::fabs(st.vo_mean_V / vo_ref - 1.0));
      res.nodes.push_back(node);
    }
  return res;
}

}  // namespace boostdesign
