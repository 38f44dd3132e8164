// The cycle budget of the generated controller (docs/firmware.md "Cycle budget"): the operations
// each path of the emitted C performs, counted from the realization the generator prints (the
// same zero-skipping rules), priced with a per-core table.
#pragma once

#include <string>

#include "boostdesign/config.hpp"
#include "boostdesign/design.hpp"

namespace boostdesign {

// Operations of one path, one count per machine instruction class of a single-precision FPU
// core (an FP compare counts its flag transfer, VMRS on Arm, MOVST0 on C28x).
struct OpCount {
  double load = 0;     // integer or FP load (state, table entry, literal)
  double store = 0;    // integer or FP store
  double fmul = 0;     // FP multiply
  double fadd = 0;     // FP add, subtract, negate
  double fcmp = 0;     // FP compare + flag transfer
  double cvt = 0;      // int <-> float conversion
  double alu = 0;      // integer ALU, move, conditional select
  double branch = 0;   // conditional or unconditional branch
  double call = 0;     // call + return pair (entry/exit of a function: its prologue and epilogue)
  double instructions() const;  // the Arm instruction count these make (fcmp = 2, call = 4)
  OpCount& operator+=(const OpCount& o);
};

// Cycles per operation class on one core.
struct CoreTiming {
  Core core;
  const char* name;
  double load, store, fmul, fadd, fcmp, cvt, alu, branch, call;
  const char* source;  // the vendor reference the numbers come from
};
const CoreTiming& core_timing(Core core);
double cycles(const OpCount& ops, const CoreTiming& t);

struct CycleBudget {
  int slow_divider = 1;
  double f_fast_Hz = 0, f_slow_Hz = 0;
  OpCount fast;         // step_fast, common path (no switch, no block end)
  OpCount fast_switch;  // added at a switch (on_switch), twice a switching period
  OpCount fast_block;   // added at a block end (block_end), once a slow period
  OpCount slow;         // step_slow with a block to process
  OpCount single;       // the single-rate step (slow_divider = 1 only)
  // Per core: cycles of the fast path per sample averaged over switches and block ends, and of
  // one slow call.
  double fast_cycles(const CoreTiming& t, double fs_Hz) const;
  double slow_cycles(const CoreTiming& t) const { return cycles(slow, t); }
  // Load f_fast c_fast + f_slow c_slow in cycles per second; the single-rate step at N = 1 when
  // `single_rate` (what bd_step runs there).
  double cycles_per_second(const CoreTiming& t, double fs_Hz) const;
};

CycleBudget cycle_budget(const Design& design);

// The fit check (docs/firmware.md "Does it fit"): nothing to say without firmware.core_clock.
struct FitCheck {
  bool checked = false;         // core_clock given
  bool fits = true;
  double load = 0;              // cycles per second / core clock
  double cycles_per_s = 0;
  double max_f_ctrl_Hz = 0;     // largest f_ctrl at this divider within the limit
  long min_divider = 0;         // smallest slow_divider at this f_ctrl within the limit (0: none)
  std::string message;          // one line: the load, and when it does not fit, the two fixes
};
FitCheck check_fit(const Design& design, const CycleBudget& budget);

}  // namespace boostdesign
