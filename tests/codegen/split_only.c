/*
 * The multi-rate paths alone, as external symbols, for the instruction counts of each path
 * against the cycle model (tests/test_codegen_compile.cpp, docs/firmware.md "Cycle budget").
 */
#include "dut.h"

int dut_step_fast_extern(DUT_STATE *st, BD_REAL iL_meas, BD_REAL vo_meas);
int dut_step_slow_extern(DUT_STATE *st);

int dut_step_fast_extern(DUT_STATE *st, BD_REAL iL_meas, BD_REAL vo_meas)
{
    return DUT_STEP_FAST(st, iL_meas, vo_meas);
}

int dut_step_slow_extern(DUT_STATE *st)
{
    return DUT_STEP_SLOW(st);
}
