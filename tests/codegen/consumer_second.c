/* Second translation unit of the consumer (see consumer_main.c). */
#include "dut.h"

int consumer_second_run(void);

int consumer_second_run(void)
{
    DUT_STATE st;
    BD_REAL vin_hat = DUT_LIT(0.0);
    BD_REAL iload_hat = DUT_LIT(0.0);
    DUT_INIT(&st, DUT_VIN_NOMINAL, DUT_ILOAD_NOMINAL);
    (void)DUT_STEP(&st, DUT_IL_NOMINAL, DUT_VO_REF);
    DUT_ESTIMATE(&st, &vin_hat, &iload_hat);
    /* After one step from the nominal guess the estimate is still the guess (p_hat = C_p zeta_hat). */
    return ((vin_hat > DUT_VIN_NOMINAL) || (vin_hat < DUT_VIN_NOMINAL)) ? 1 : 0;
}
