/*
 * A separate consumer of the generated controller (tests/test_codegen_compile.cpp): compiled
 * as C99/C11 and as C++11/14/17 with strict warnings, for both scalar types, and linked with
 * consumer_second.c, which includes the same headers (no duplicate symbols across units).
 * dut.h is written by the test: it includes <name>_controller.h and maps DUT_* to the
 * design's prefixed symbols.
 */
#include "dut.h"

int consumer_second_run(void);

static DUT_STATE controller_a;

int main(void)
{
    BD_REAL vin_hat = DUT_LIT(0.0);
    BD_REAL iload_hat = DUT_LIT(0.0);
    int k;
    int switches = 0;
    int sigma_prev = 0;
    DUT_INIT(&controller_a, DUT_VIN_NOMINAL, DUT_ILOAD_NOMINAL);
    for (k = 0; k < 1000; ++k) {
        /* A sawtooth around the nominal equilibrium so that both thresholds are crossed. */
        const BD_REAL ramp = (BD_REAL)(k % 100) * DUT_LIT(0.02);
        const int sigma = DUT_STEP(&controller_a, DUT_IL_NOMINAL + ramp - DUT_LIT(1.0), DUT_VO_REF);
        if (sigma != sigma_prev) {
            ++switches;
        }
        sigma_prev = sigma;
    }
    DUT_ESTIMATE(&controller_a, &vin_hat, &iload_hat);
    /* Exit status 0 only when the controller switched, the estimate stayed in a sane range
     * (a NaN fails every comparison) and the second unit agrees. */
    return ((switches > 0) && (vin_hat > DUT_LIT(0.0)) && (iload_hat > -DUT_LIT(1000.0)) &&
            (iload_hat < DUT_LIT(1000.0)) && (consumer_second_run() == 0)) ? 0 : 1;
}
