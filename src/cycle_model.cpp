#include "cycle_model.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace boostdesign {

double OpCount::instructions() const {
  return load + store + fmul + fadd + 2.0 * fcmp + cvt + alu + branch + 2.0 * call;
}

OpCount& OpCount::operator+=(const OpCount& o) {
  load += o.load;
  store += o.store;
  fmul += o.fmul;
  fadd += o.fadd;
  fcmp += o.fcmp;
  cvt += o.cvt;
  alu += o.alu;
  branch += o.branch;
  call += o.call;
  return *this;
}

namespace {

// "7.2 MHz": a rate for messages, 4 significant digits.
std::string readable_hz(double f) {
  char buf[48];
  if (f >= 1e6) std::snprintf(buf, sizeof buf, "%.4g MHz", f / 1e6);
  else if (f >= 1e3) std::snprintf(buf, sizeof buf, "%.4g kHz", f / 1e3);
  else std::snprintf(buf, sizeof buf, "%.4g Hz", f);
  return buf;
}

// Cycles per class (docs/firmware.md "Cycle budget" cites each number).
const CoreTiming kTimings[] = {
    // Arm DDI 0439B (Cortex-M4 TRM r0p1) Table 3-1 (LDR/STR 2, ALU 1, branch 1 + P with P = 1..3
    // taken as 1 on average over taken and not taken, BL + PUSH/POP 1 + N) and Table 7-1 (VLDR/VSTR 2,
    // VADD/VSUB/VMUL/VNEG/VCVT/VCMP/VMRS 1).
    {Core::CortexM4F, "cortex-m4f", 2, 2, 1, 1, 2, 1, 1, 2, 8,
     "Arm Cortex-M4 TRM (DDI 0439B) Tables 3-1 and 7-1"},
    // Arm publishes no instruction timing for the M7 (DDI 0489 has none): measured pairings on an
    // STM32H730 (quinapalus.com/cm7cycles.html): two integer ops issue together, one load or store
    // and one FP op per cycle, predicted branches 1.
    {Core::CortexM7, "cortex-m7", 1, 1, 1, 1, 2, 1, 0.5, 1, 4,
     "no vendor table; third-party measurements (quinapalus.com/cm7cycles.html), an estimate"},
    // TI SPRUHS1 (C28x Extended Instruction Sets) FPU pipeline: MPYF32/ADDF32/SUBF32 and conversions
    // 2p (one delay slot, counted unfilled), loads, stores, CMPF32 and MOVST0 1; SPRU430 branches
    // 7 cycles taken (counted taken), LCR + LRETR 4 + 4.
    {Core::C28x, "c28x", 1, 1, 2, 2, 2, 2, 1, 7, 8,
     "TI SPRUHS1 (FPU pipeline) and SPRU430 (branches); not checked against a C28x compiler"},
};

// Terms a linear combination emits: nonzero coefficients; ±1 multiply nothing.
struct Terms {
  double n = 0, mul = 0;
};
Terms row_terms(const Eigen::MatrixXd& M, Eigen::Index row, Terms t = {}) {
  for (Eigen::Index j = 0; j < M.cols(); ++j) {
    const double c = M(row, j);
    if (c == 0.0) continue;
    t.n += 1;
    if (c != 1.0 && c != -1.0) t.mul += 1;
  }
  return t;
}

// One uniform grid axis of the h lookup: clamp to the box, position, clamp, cell, fraction.
OpCount axis_ops() {
  OpCount o;
  o.load = 5;   // box ends, first node, reciprocal step, n - 1
  o.fcmp = 4;   // two clamps
  o.alu = 8;    // conditional selects, cell cap
  o.fadd = 2;
  o.fmul = 1;
  o.cvt = 2;
  return o;
}

}  // namespace

const CoreTiming& core_timing(Core core) {
  for (const CoreTiming& t : kTimings)
    if (t.core == core) return t;
  return kTimings[0];
}

double cycles(const OpCount& o, const CoreTiming& t) {
  return o.load * t.load + o.store * t.store + o.fmul * t.fmul + o.fadd * t.fadd + o.fcmp * t.fcmp + o.cvt * t.cvt +
         o.alu * t.alu + o.branch * t.branch + o.call * t.call;
}

double CycleBudget::fast_cycles(const CoreTiming& t, double fs_Hz) const {
  const double switches_per_sample = 2.0 * fs_Hz / f_fast_Hz;
  return cycles(fast, t) + switches_per_sample * cycles(fast_switch, t) + cycles(fast_block, t) / slow_divider;
}

double CycleBudget::cycles_per_second(const CoreTiming& t, double fs_Hz) const {
  return f_fast_Hz * fast_cycles(t, fs_Hz) + f_slow_Hz * slow_cycles(t);
}

CycleBudget cycle_budget(const Design& d) {
  const ControllerRealization& rz = d.realization;
  const SlowPath& sp = rz.slow;
  CycleBudget b;
  b.slow_divider = sp.divider;
  b.f_fast_Hz = 1.0 / rz.period_s;
  b.f_slow_Hz = b.f_fast_Hz / sp.divider;

  // step_fast, common path (docs/firmware.md lists the code).
  OpCount& f = b.fast;
  f.load = 11;   // sigma, six coefficients, two sums, count, the two thresholds
  f.store = 4;   // two sums, count, sigma
  f.fmul = 5;    // x'Ax - b'x in Horner form
  f.fadd = 6;    // four of the surface, two sums
  f.fcmp = 2;    // s <= thr_lo, s >= thr_hi
  f.alu = 4;     // sum address, count - 1, sigma constant, sigma != before
  f.branch = 4;  // the two decisions, the two rare calls
  f.call = 1;

  OpCount& w = b.fast_switch;  // on_switch
  w.load = 4 + 2;   // + centre and h for the thresholds
  w.store = 4 + 2;  // + thr_lo, thr_hi
  w.fadd = 2 + 2;
  w.alu = 2;
  w.branch = 2;
  w.call = 1;
  if (rz.dither_rel > 0.0) {  // timing-error shaping: h_v, the other half-overshoot; two stores
    w.load += 3;
    w.store += 2;
    w.fadd += 4;  // c ± h_v, s - that, the sum, its negation
    w.fmul += 1;  // × 0.5
    w.branch += 2;
    w.alu += 3;
  }

  OpCount& e = b.fast_block;  // block_end: take next, hand the block over, clear it
  e.load = 2 + 7 + 1 + 10;
  e.store = 1 + 7 + 1 + 13 + 1 + 10;
  e.alu = 5;
  e.branch = 4;
  e.call = 1;

  // step_slow with a block.
  OpCount& s = b.slow;
  const Eigen::Index n = rz.estimator.F.rows();
  s.load = 1 + 12;   // flag; sums, ends, rise, the commands at the ends
  s.fadd = 10;       // S_all, ends, rise, S_1 - R
  s.alu = 4;
  s.branch = 2;
  s.call = 1;
  s.load += static_cast<double>(n);  // xi
  for (Eigen::Index k = 0; k < n; ++k) {
    Terms t = row_terms(sp.PhiN_minus_I, k);
    for (const Eigen::MatrixXd* W : {&sp.W_all, &sp.W_ends, &sp.W_prev1, &sp.W_curr1}) t = row_terms(*W, k, t);
    s.load += t.mul;  // the coefficients
    s.fmul += t.mul;
    s.fadd += std::max(0.0, t.n - 1.0);
    // compensated xi += d
    s.load += 1;
    s.fadd += 4;
    s.store += 2;
  }
  s.load += 3;  // x_first, sigma_first from the block
  s.store += 3;
  const Eigen::MatrixXd& H = rz.estimator.H;
  for (Eigen::Index i = 0; i < 2; ++i) {
    Terms t = row_terms(H, i);
    t = row_terms(rz.estimator.J, i, t);
    s.load += t.mul;
    s.fmul += t.mul;
    s.fadd += std::max(0.0, t.n - 1.0);
  }
  s.load += 1;  // stall rule
  s.alu += 2;
  s.branch += 2;
  s.store += 1;
  // publish: h and the correction, x*, the dither, the coefficients.
  if (rz.h_scheduled) {
    const int axes = (rz.schedule.vin_V.size() > 1 ? 1 : 0) + (rz.schedule.iload_A.size() > 1 ? 1 : 0);
    for (int a = 0; a < axes; ++a) s += axis_ops();
    const double nodes = axes == 2 ? 4 : (axes == 1 ? 2 : 1);
    s.load += 2 * nodes;  // the two tables
    s.alu += 2 * (axes + 1);
    s.fadd += 2 * (nodes - 1 + (axes == 2 ? 2 : 0));
    s.fmul += 2 * axes + (axes == 2 ? 2 : 0);
  } else {
    s.load += 1;
  }
  s.load += 4;   // vo_ref, p1_floor, inv_Ro, dither_rel
  s.fadd += 2;   // v_r, iL_num
  s.fmul += 3;   // iL_num, vrp
  s.fcmp += 1;   // v = max(p1, floor)
  s.alu += 2;
  s.load += 1;   // dither state
  s.alu += 7;    // xorshift32, move to the FPU
  s.store += 1;
  s.cvt += 1;
  s.fmul += 3;
  s.fadd += 2;
  s.load += 4;   // PD
  s.fmul += 7;   // A and b
  s.fadd += 3;
  s.store += 7 + 4 + 2;  // next, p_hat, vin_used, h, the two flags
  s.alu += 3;
  s.branch += 1;
  return b;
}

FitCheck check_fit(const Design& d, const CycleBudget& b) {
  const FirmwareSettings& fw = d.config.firmware;
  FitCheck fc;
  if (!(fw.core_clock_Hz > 0.0)) return fc;
  fc.checked = true;
  const CoreTiming& t = core_timing(fw.core);
  const double fs = d.fs_target_Hz, f = b.f_fast_Hz, N = b.slow_divider;
  fc.cycles_per_s = b.cycles_per_second(t, fs);
  fc.load = fc.cycles_per_s / fw.core_clock_Hz;
  fc.fits = fc.load <= fw.load_limit;
  // cycles/s = f (c_fast + (c_block + c_slow)/N) + 2 fs c_switch: linear in f and in 1/N.
  const double budget = fw.load_limit * fw.core_clock_Hz;
  const double c_fast = cycles(b.fast, t), c_switch = cycles(b.fast_switch, t);
  const double c_rate = cycles(b.fast_block, t) + cycles(b.slow, t);
  const double switching = 2.0 * fs * c_switch;
  fc.max_f_ctrl_Hz = std::max(0.0, (budget - switching) / (c_fast + c_rate / N));
  const double room = budget - switching - f * c_fast;
  fc.min_divider = room > 0.0 ? static_cast<long>(std::ceil(f * c_rate / room - 1e-12)) : 0;
  if (fc.min_divider > limits::kMaxSlowDivider) fc.min_divider = 0;
  if (fc.min_divider < 1 && room > 0.0) fc.min_divider = 1;
  char buf[640];
  std::snprintf(buf, sizeof buf, "the controller needs %.4g cycles/s on %s (fast path %.1f, slow path %.1f cycles), "
                "%.1f %% of the core clock", fc.cycles_per_s, t.name, b.fast_cycles(t, fs), b.slow_cycles(t),
                100.0 * fc.load);
  fc.message = buf;
  if (fc.fits) {
    std::snprintf(buf, sizeof buf, ": fits within the limit of %.0f %% (firmware.load_limit)", 100.0 * fw.load_limit);
    fc.message += buf;
    return fc;
  }
  const double f_min = min_control_rate_Hz(d.config.circuit, fs);
  std::snprintf(buf, sizeof buf, ", above the limit of %.0f %% (firmware.load_limit); the largest f_ctrl that fits "
                "at slow_divider %d is %s", 100.0 * fw.load_limit, b.slow_divider, readable_hz(fc.max_f_ctrl_Hz).c_str());
  fc.message += buf;
  if (fc.max_f_ctrl_Hz < f_min)
    fc.message += ", below the minimum control rate " + readable_hz(f_min) + " of this box (no rate fits this core)";
  if (fc.min_divider > 0) {
    std::snprintf(buf, sizeof buf, "; the smallest slow_divider that fits at f_ctrl = %s is %ld",
                  readable_hz(f).c_str(), fc.min_divider);
  } else {
    std::snprintf(buf, sizeof buf, "; no slow_divider fits at f_ctrl = %s: the fast path alone takes %.1f %% of the "
                  "core clock", readable_hz(f).c_str(), 100.0 * (f * c_fast + switching) / fw.core_clock_Hz);
  }
  fc.message += buf;
  return fc;
}

}  // namespace boostdesign
