/*
 * Host driver for the numerical agreement test (tests/test_codegen_numeric.cpp): replays a
 * measured trajectory through the generated controller and prints, per step,
 *   sigma  vin_hat  iload_hat  s  h  h_used  center  vin_used
 * with s = s_scaled / vin_used and h_used = h_scaled / vin_used, the threshold of the decision
 * (dithered, 0 when stalled; divisions in the test driver only), and the band centre of the
 * timing-error shaping after the step, as the state holds it (times vin_used). Input file:
 *   n_steps vin0 iload0, then n_steps lines "iL vo".
 */
#include <stdio.h>

#include "dut.h"

#if BD_REAL_IS_FLOAT
#define DUT_FMT "%d %.9g %.9g %.9g %.9g %.9g %.9g %.9g\n"
#else
#define DUT_FMT "%d %.17g %.17g %.17g %.17g %.17g %.17g %.17g\n"
#endif

int main(int argc, char **argv)
{
    FILE *in;
    FILE *out;
    long n = 0;
    long k;
    double vin0 = 0.0;
    double iload0 = 0.0;
    DUT_STATE st;
    if (argc != 3) {
        return 2;
    }
    in = fopen(argv[1], "r");
    out = fopen(argv[2], "w");
    if ((in == NULL) || (out == NULL)) {
        return 2;
    }
    if (fscanf(in, "%ld %lf %lf", &n, &vin0, &iload0) != 3) {
        return 3;
    }
    DUT_INIT(&st, (BD_REAL)vin0, (BD_REAL)iload0);
    for (k = 0; k < n; ++k) {
        double iL = 0.0;
        double vo = 0.0;
        int sigma;
        BD_REAL vin_hat;
        BD_REAL iload_hat;
        if (fscanf(in, "%lf %lf", &iL, &vo) != 2) {
            return 3;
        }
        sigma = DUT_STEP(&st, (BD_REAL)iL, (BD_REAL)vo);
        DUT_ESTIMATE(&st, &vin_hat, &iload_hat);
        fprintf(out, DUT_FMT, sigma, (double)vin_hat, (double)iload_hat, (double)st.s_scaled / (double)st.vin_used,
                (double)st.h, (double)st.h_scaled / (double)st.vin_used, (double)st.center, (double)st.vin_used);
    }
    fclose(in);
    return fclose(out) == 0 ? 0 : 4;
}
