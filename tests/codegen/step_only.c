/*
 * The step function alone, as an external symbol, for arm-none-eabi-size and for the check
 * that the float build calls no library routine (tests/test_codegen_compile.cpp).
 */
#include "dut.h"

int dut_step_extern(DUT_STATE *st, BD_REAL iL_meas, BD_REAL vo_meas);

int dut_step_extern(DUT_STATE *st, BD_REAL iL_meas, BD_REAL vo_meas)
{
    return DUT_STEP(st, iL_meas, vo_meas);
}
