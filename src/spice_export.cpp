// ngspice netlist of the closed loop at one operating point (spice.hpp, docs/spice.md).
#include "boostdesign/spice.hpp"

#include <cmath>
#include <sstream>
#include <string>

#include "boostdesign/codegen.hpp"
#include "boostdesign/config.hpp"
#include "controller.hpp"
#include "sliding.hpp"
#include "units.hpp"

namespace boostdesign {

namespace {

// The comparator input is u = -K s / h, so the band |s| < h is |u| < K. ngspice's switch
// truncation (SWtrunc) lets the control overshoot a threshold by about 0.05 V; with K = 1000 that
// is 2.5e-5 of the band 2K, where u = -s/h would overshoot by 2.5 % of it.
constexpr double kBandVolts = 1000.0;
// Switch resistances: the on-resistance when circuit.parasitics.r_on is 0 (its drop at 100 A is
// 1e-4 V) and the off-resistance (leakage vo/ROFF, 0.45 µA at 450 V).
constexpr double kIdealRon_ohm = 1e-6;
constexpr double kRoff_ohm = 1e9;
// Maximum time step: this fraction of the target switching period (the ripple waveform between
// switching instants; the instants themselves are located by the switch truncation).
constexpr double kStepsPerPeriod = 200.0;
// Horizon: start-up for this many sliding time constants 1/|pole(p)| (power-up: the initial error
// vo* - vin decays to e^-8 = 3e-4 of itself; from x*: the half-ripple offset to e^-3), then a
// steady-state window of this many target periods.
constexpr double kSettleTimeConstantsPowerUp = 8.0;
constexpr double kSettleTimeConstantsEquilibrium = 3.0;
constexpr double kWindowPeriods = 200.0;
// Diode model (docs/spice.md "Diode"): a Shockley diode whose junction drop is v_f at the mean
// inductor current I_op and changes by n Vt ln(i / I_op) around it, with n Vt = v_f / 40; RS = r_d.
constexpr double kDiodeSlopeDivisor = 40.0;
constexpr double kDiodeMinVf_V = 0.025;  // v_f below it: n Vt of this (a 25 mV drop at I_op)
constexpr double kThermalVoltage27C_V = 0.025852;  // kT/q at 27 °C, ngspice's default temperature

std::string num(double v) { return format_number(v); }

void check_in(const char* option, double v, const Range& r, const char* unit) {
  if (!std::isfinite(v) || v < r.min || v > r.max)
    throw ConfigError(option, num(v), std::string("must lie in the design box [") + num(r.min) + ", " + num(r.max) +
                                          "] " + unit);
}

}  // namespace

std::string spice_netlist_name(const Design& design) { return design.config.name + ".cir"; }
std::string spice_results_name(const Design& design) { return design.config.name + "_results.txt"; }
std::string spice_waveform_name(const Design& design) { return design.config.name + "_waveform.txt"; }

SpiceExport export_spice(const Design& design, const SpiceExportOptions& o) {
  const Config& cfg = design.config;
  const Circuit& c = cfg.circuit;
  const Parasitics& par = c.parasitics;
  const ControllerRealization& rz = design.realization;
  SpiceExport e;
  e.vin_V = o.vin_V.value_or(c.vin_V.nominal);
  e.iload_A = o.iload_A.value_or(c.iload_A.nominal);
  check_in("--vin", e.vin_V, c.vin_V, "V");
  check_in("--iload", e.iload_A, c.iload_A, "A");
  if (!(o.plant_Ro_ohm >= 0.0) || !std::isfinite(o.plant_Ro_ohm))
    throw ConfigError("plant_Ro", num(o.plant_Ro_ohm), "must be finite and > 0 (0: circuit.Ro.nominal)");
  if (!(o.t_end_s >= 0.0) || !(o.window_s >= 0.0) || !std::isfinite(o.t_end_s) || !std::isfinite(o.window_s))
    throw ConfigError("t_end", num(o.t_end_s), "horizon and window must be finite and ≥ 0 (0: automatic)");
  e.Ro_plant_ohm = o.plant_Ro_ohm > 0.0 ? o.plant_Ro_ohm : c.Ro_ohm.nominal;

  // h and the reference correction exactly as the controller's update_equilibrium takes them at
  // p̂ = p (controller.hpp step 3-4); a continuous comparator has no dither and no shaping (c = 0).
  const SwitchingController ctrl(design, EstimatorForm::None);
  double offset = rz.vo_offset_nominal_V;
  e.h = rz.h_scheduled ? ctrl.lookup_h(e.vin_V, e.iload_A, offset) : rz.h_nominal;
  e.vo_offset_V = offset;
  const double v_r = rz.vo_ref_V + offset;
  // x* in the controller's form (DESIGN.md §2; the lossy converter's equivalent input voltage u,
  // docs/plant.md §2).
  const double Io = v_r * rz.inv_Ro_per_ohm + e.iload_A;
  const double p1c = std::max(equivalent_input_voltage(rz.loss, e.vin_V, e.iload_A, v_r, Io), rz.p1_floor_V);
  e.x_star = Vector2(v_r * Io / p1c, v_r);
  if (!(e.h > 0.0) || !std::isfinite(e.h))
    throw std::invalid_argument("export_spice: hysteresis width h = " + num(e.h) + " at the operating point");

  const double T = 1.0 / design.fs_target_Hz;
  e.max_step_s = T / kStepsPerPeriod;
  const double pole = sliding_pole(c, design.P, Vector2(e.vin_V, e.iload_A));
  const double tau = std::isfinite(pole) && pole < 0.0 ? 1.0 / -pole : 1e3 * T;
  const double window = o.window_s > 0.0 ? o.window_s : kWindowPeriods * T;
  e.t_end_s = o.t_end_s > 0.0 ? o.t_end_s
                              : (o.start_at_equilibrium ? kSettleTimeConstantsEquilibrium : kSettleTimeConstantsPowerUp) *
                                        tau +
                                    window;
  if (window >= e.t_end_s)
    throw ConfigError("window", num(window), "the steady-state window must be shorter than the horizon " + num(e.t_end_s));
  e.t_window_start_s = e.t_end_s - window;

  e.r_on_used_ohm = par.r_on_ohm > 0.0 ? par.r_on_ohm : kIdealRon_ohm;
  const bool diode = par.rectifier == Rectifier::Diode;
  // The dead time is not exported: a body diode beside the synchronous switch, with the gates
  // delayed by a lossless line, did not converge in ngspice 39 at the switching instants
  // (docs/spice.md). The built-in simulator models it (docs/plant.md).
  if (par.t_dead_s > 0.0)
    throw ConfigError("circuit.parasitics.t_dead", num(par.t_dead_s) + " s",
                      "the SPICE export does not model the dead time (ngspice 39 did not converge with body diodes "
                      "beside the synchronous switches): export a copy with t_dead = 0, docs/spice.md");
  const double iL0 = o.start_at_equilibrium ? e.x_star(0) : 0.0;
  const double vc0 = o.start_at_equilibrium ? e.x_star(1) : e.vin_V;
  const Matrix2& M = rz.PD;
  // s at the initial state (vo measured at the output node: vC + r_C iC, iC = iL·(1-σ) - vo/Ro -
  // iLoad; the first decision has no band, as the controller's start-up rule).
  auto surface = [&](double iL, double vo) {
    return (iL - e.x_star(0)) * (M(0, 0) * iL + M(0, 1) * vo) + (vo - v_r) * (M(1, 0) * iL + M(1, 1) * vo);
  };
  const bool start_on = surface(iL0, vc0) <= 0.0;

  std::ostringstream n;
  const std::string name = cfg.name;
  n << "* " << name << ": closed loop of the boost converter at one operating point (boostdesign "
    << BOOSTDESIGN_VERSION << ", " << config_hash(design) << ")\n"
    << "* Generated by 'boostdesign export spice'; docs/spice.md. Run: ngspice -b " << spice_netlist_name(design) << "\n"
    << "*\n"
    << "* Operating point p = [vin, iLoad] = [" << num(e.vin_V) << " V, " << num(e.iload_A) << " A], plant Ro = "
    << num(e.Ro_plant_ohm) << " ohm (controller: Ro nominal = " << num(c.Ro_ohm.nominal) << " ohm)\n"
    << "* The parameter estimator is left out: p is known (the controller at p_hat = p, DESIGN.md §5).\n"
    << "* Switching law (DESIGN.md §4): s(x) = (x - x*)' P D x, x = [iL, vo]; sigma = 1 when s <= -h,\n"
    << "*   sigma = 0 when s >= +h, held inside the band (continuous comparator: no dither, no shaping).\n"
    << "* P   = [[" << num(design.P(0, 0)) << ", " << num(design.P(0, 1)) << "], [" << num(design.P(1, 0)) << ", "
    << num(design.P(1, 1)) << "]]\n"
    << "* P D = [[" << num(M(0, 0)) << ", " << num(M(0, 1)) << "], [" << num(M(1, 0)) << ", " << num(M(1, 1)) << "]]\n"
    << "* x*(p) = [" << num(e.x_star(0)) << " A, " << num(e.x_star(1)) << " V]: v_r = vo* + vo_offset = "
    << num(rz.vo_ref_V) << " + " << num(e.vo_offset_V) << " V (calibrated reference correction at p)\n"
    << "* h(p) = " << num(e.h) << " (" << (rz.h_scheduled ? "hysteresis schedule, bilinear at p" : "h_nominal")
    << "; calibration: " << (cfg.hysteresis.calibration == HysteresisCalibration::Formula ? "formula" : "implementation")
    << ", for the " << (rz.continuous_comparator ? "continuous" : "sampled") << " comparator)\n"
    << "* Initial state: " << (o.start_at_equilibrium ? "x*(p)" : "power-up, iL = 0, vo = vin") << ", sigma = "
    << (start_on ? 1 : 0) << " (the first decision has no band, as the controller's).\n"
    << "* Comparator: u = -" << num(kBandVolts) << " s / h drives switch Slatch (VT = 0, VH = " << num(kBandVolts)
    << "): on at u > " << num(kBandVolts) << " (s < -h),\n"
    << "*   off at u < -" << num(kBandVolts) << " (s > h); its state is node sig (1 V: sigma = 1). Stall rule: after\n"
    << "*   " << num(static_cast<double>(rz.stall_samples) * rz.period_s)
    << " s without a switch (timers t1, t0) the band is dropped (u shifted by K) until sigma changes.\n"
    << "* .tran: maximum step T/" << num(kStepsPerPeriod) << " = " << num(e.max_step_s)
    << " s (T = 1/fs target); the switch's time-step truncation (SWtrunc) approaches each\n"
    << "*   threshold in shrinking steps, so a switching instant is located within 0.05 V of u (2.5e-5 of the band).\n"
    << "* Measurements over the steady-state window [" << num(e.t_window_start_s) << ", " << num(e.t_end_s)
    << "] s into " << spice_results_name(design) << ":\n"
    << "*   vo_mean, vo_pp, il_mean, il_min, il_max, fs (whole cycles between the first and last rise of sig), n_rise;\n"
    << "*   waveform (time, iL, vo, sig) of the whole run into " << spice_waveform_name(design) << ".\n"
    << "* Parasitics: r_L = " << num(par.r_L_ohm) << ", r_C = " << num(par.r_C_ohm) << ", r_on = " << num(par.r_on_ohm)
    << (par.r_on_ohm > 0.0 ? "" : " (RON = " + num(kIdealRon_ohm) + " ohm stands for 0)") << " ohm; rectifier "
    << (diode ? "diode (v_f = " + num(par.v_f_V) + " V, r_d = " + num(par.r_d_ohm) + " ohm)"
              : std::string("synchronous (complementary switch, iL may go negative)"))
    << "\n\n";

  n << ".options reltol=1e-6 abstol=1e-9 vntol=1e-6 itl4=100\n\n";
  n << "* Power stage\n";
  n << "Vin in 0 DC " << num(e.vin_V) << "\n";
  // iL is the current of the 0 V source VIL (into node sw).
  if (par.r_L_ohm > 0.0) {
    n << "L1 in nl " << num(c.L_H) << " IC=" << num(iL0) << "\n";
    n << "RL nl nil " << num(par.r_L_ohm) << "\n";
  } else {
    n << "L1 in nil " << num(c.L_H) << " IC=" << num(iL0) << "\n";
  }
  n << "VIL nil sw DC 0\n";
  n << "S1 sw 0 gm 0 SWPOWER\n";
  if (diode) {
    n << "D1 sw out DRECT\n";
  } else {
    n << "S2 sw out gr 0 SWPOWER\n";
  }
  if (par.r_C_ohm > 0.0) {
    n << "C1 nc 0 " << num(c.C_F) << " IC=" << num(vc0) << "\n";
    n << "RC out nc " << num(par.r_C_ohm) << "\n";
  } else {
    n << "C1 out 0 " << num(c.C_F) << " IC=" << num(vc0) << "\n";
  }
  n << "Ro out 0 " << num(e.Ro_plant_ohm) << "\n";
  n << "Iload out 0 DC " << num(e.iload_A) << "\n\n";

  n << "* Switching law s(x) and the hysteretic latch\n";
  const std::string iL = "i(VIL)", vo = "v(out)";
  // The stall rule (controller.hpp step 4, realization.hpp): after stall_samples samples without a
  // switch the band is dropped until the command changes. Timers t1, t0 (1 V at the stall time
  // t_stall) count the time since the latch entered σ = 1, σ = 0 and are reset within a nanosecond
  // when it leaves; a stalled latch sees u shifted by ±K, so it switches at s = 0. The shift ramps
  // in over 1 % of t_stall, and every source here is continuous in the node voltages: with
  // ternaries of v(sig) Newton did not converge at the switching instants. 1 pF timers keep their
  // charge far below the power stage's, so their reset does not set the charge-based truncation
  // error (chgtol) of the run. A running loop switches twice a period and never reaches t_stall; a
  // start-up from power-up may, and a diode converter in DCM does (iL clamped at 0 holds s inside
  // the band).
  const double t_stall = static_cast<double>(rz.stall_samples) * rz.period_s;
  const double c_timer = 1e-12, charge = c_timer / t_stall, reset = c_timer / 1e-9;
  n << "Bt1 0 t1 I = " << num(charge) << " * v(sig) - " << num(reset) << " * (1 - v(sig)) * v(t1)\n";
  n << "Ct1 t1 0 " << num(c_timer) << " IC=0\n";
  n << "Bt0 0 t0 I = " << num(charge) << " * (1 - v(sig)) - " << num(reset) << " * v(sig) * v(t0)\n";
  n << "Ct0 t0 0 " << num(c_timer) << " IC=0\n";
  n << "Bu u 0 V = v(us) + " << num(kBandVolts) << " * min(max(100 * (v(t0) - 1), 0), 1) - " << num(kBandVolts)
    << " * min(max(100 * (v(t1) - 1), 0), 1)\n";
  n << "Bs us 0 V = " << num(-kBandVolts / e.h) << " * ((" << iL << " - " << num(e.x_star(0)) << ") * (" << num(M(0, 0))
    << " * " << iL << " + " << num(M(0, 1)) << " * " << vo << ") + (" << vo << " - " << num(v_r) << ") * ("
    << num(M(1, 0)) << " * " << iL << " + " << num(M(1, 1)) << " * " << vo << "))\n";
  n << "Vone one 0 DC 1\n";
  n << "Slatch one sig u 0 SWLATCH " << (start_on ? "ON" : "OFF") << "\n";
  n << "Rsig sig 0 1\n";
  n << "Bgm gm 0 V = v(sig)\n";
  if (!diode) n << "Bgr gr 0 V = 1 - v(sig)\n";
  n << "\n.model SWLATCH SW(VT=0 VH=" << num(kBandVolts) << " RON=1e-6 ROFF=1e12)\n";
  n << ".model SWPOWER SW(VT=0.5 VH=0 RON=" << num(e.r_on_used_ohm) << " ROFF=" << num(kRoff_ohm) << ")\n";
  if (diode) {
    const double I_op = std::max(std::fabs(e.x_star(0)), 1e-6);
    const double nvt = std::max(par.v_f_V, kDiodeMinVf_V) / kDiodeSlopeDivisor;
    const double is = I_op * std::exp(-std::max(par.v_f_V, kDiodeMinVf_V) / nvt);
    n << "* Diode: drop v_f + r_d i at i = I_op = " << num(I_op) << " A (mean iL), n Vt = v_f/"
      << num(kDiodeSlopeDivisor) << " = " << num(nvt) << " V per e-fold of current around it\n";
    n << ".model DRECT D(IS=" << num(is) << " N=" << num(nvt / kThermalVoltage27C_V) << " RS=" << num(par.r_d_ohm)
      << " CJO=0 TT=0)\n";
  }

  const std::string from = " from=" + num(e.t_window_start_s) + " to=" + num(e.t_end_s);
  n << "\n.control\n"
    << "set numdgt=12\n"
    << "tran " << num(e.max_step_s) << " " << num(e.t_end_s) << " 0 " << num(e.max_step_s) << " uic\n"
    << "meas tran vo_mean avg v(out)" << from << "\n"
    << "meas tran vo_pp pp v(out)" << from << "\n"
    << "meas tran il_mean avg i(VIL)" << from << "\n"
    << "meas tran il_min min i(VIL)" << from << "\n"
    << "meas tran il_max max i(VIL)" << from << "\n"
    << "meas tran t_first when v(sig)=0.5 rise=1 td=" << num(e.t_window_start_s) << "\n"
    << "meas tran t_last when v(sig)=0.5 rise=last\n"
    << "* rises of sig at or after the window start: n_rise, and fs over whole cycles\n"
    << "let sg = v(sig) gt 0.5\n"
    << "let np = length(sg)\n"
    << "let before = sg[0,np-2]\n"
    << "let after = sg[1,np-1]\n"
    << "let inwin = time[1,np-1] ge " << num(e.t_window_start_s) << "\n"
    << "let rises = after * (1 - before) * inwin\n"
    << "let n_rise = mean(rises) * length(rises)\n"
    << "let fs = (n_rise - 1) / (t_last - t_first)\n"
    << "print vo_mean vo_pp il_mean il_min il_max fs n_rise > " << spice_results_name(design) << "\n"
    << "set wr_singlescale\n"
    << "set wr_vecnames\n"
    << "wrdata " << spice_waveform_name(design) << " i(VIL) v(out) v(sig)\n"
    << "* exit status 0 (batch mode exits 1 for a netlist without a dot-analysis line); a failed\n"
    << "* measurement leaves the results file unwritten\n"
    << "quit 0\n"
    << ".endc\n"
    << ".end\n";
  e.netlist = n.str();

  std::ostringstream r;
  r << "# ngspice netlist of " << name << "\n\n"
    << "`" << spice_netlist_name(design) << "` is the closed loop of the design `" << name
    << "` at vin = " << num(e.vin_V) << " V, iLoad = " << num(e.iload_A) << " A,\n"
    << "written by `boostdesign export spice` (method, elements and accuracy: docs/spice.md in the\n"
    << "boostdesign sources). The parameter estimator is left out: the controller knows p.\n\n"
    << "Run it in this folder:\n\n"
    << "    ngspice -b " << spice_netlist_name(design) << "\n\n"
    << "It simulates " << num(e.t_end_s) << " s (maximum step " << num(e.max_step_s) << " s) and writes, in the\n"
    << "current directory:\n\n"
    << "- `" << spice_results_name(design) << "`: one `name = value` line per measurement over the steady-state\n"
    << "  window [" << num(e.t_window_start_s) << ", " << num(e.t_end_s) << "] s: `vo_mean` (V, time average), `vo_pp`\n"
    << "  (V, peak to peak), `il_mean`, `il_min`, `il_max` (A), `fs` (Hz: rises of the switch command\n"
    << "  in the window minus one, over the time between the first and the last) and `n_rise`;\n"
    << "- `" << spice_waveform_name(design) << "`: columns time (s), i(VIL) = iL (A), v(out) = vo (V), v(sig) = sigma\n"
    << "  (1 V: switch on), one row per time point of the whole run, a header row first.\n\n"
    << "Designed values at this point: x* = [" << num(e.x_star(0)) << " A, " << num(e.x_star(1)) << " V],\n"
    << "h = " << num(e.h) << ", target fs = " << num(design.fs_target_Hz) << " Hz.\n";
  e.readme = r.str();
  return e;
}

}  // namespace boostdesign
