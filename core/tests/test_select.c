/* Per-method builds (src/hd_select.h, docs/embedded.md): this program is
 * built twice, against the full library and against one compiled with
 * HD_METHODS = bd | sihd2 and HD_SCHEMES = taylor (HD_SELECTED = 1). Each
 * checks which inits succeed (the selected build refuses every other method
 * and scheme with HD_ERR_METHOD / HD_ERR_SCHEME, the full one none) and
 * prints the outputs of SIHD-2 (one channel stepped, three channels through
 * process_multi, float and double) and of Taylor order 2 as hex floats;
 * test_select.cmake runs both and requires the same bytes: leaving methods
 * out changes nothing in the ones kept. */
#include <math.h>
#include <stdio.h>

#include "homodiff/homodiff.h"

#ifndef HD_SELECTED
#define HD_SELECTED 0
#endif
#define N 3000
#define C 3

static int kept_method(int m) { return !HD_SELECTED || m == HD_METHOD_BD || m == HD_METHOD_SIHD2; }
static int kept_scheme(int s) { return !HD_SELECTED || s == HD_SCHEME_TAYLOR; }

int main(void)
{
    int m, bad = 0;
    size_t k;
    static double y[C * N], z1[C * N], z2[C * N];
    static float yf[N], z1f[N], z2f[N];
    hd_params_f64 p = {HD_METHOD_SIHD2, 1e-3, 2e4, 1e4, 1.0, 0.81, 0.9};
    hd_diff_f64 d, dm[C];
    hd_params_f32 pf = {HD_METHOD_SIHD2, 1e-3f, 2e4f, 1e4f, 1.0f, 0.81f, 0.9f};
    hd_diff_f32 df;
    hd_nparams_f64 np = {HD_SCHEME_TAYLOR, 2, 0, 1e-3, 2.0 / 3.0, {0}, 0.0, 1, 1.0};
    hd_ndiff_f64 nd;
    double kappa[HD_MAX_STATES], out[3];

    for (m = 0; m < HD_METHOD_COUNT; ++m) {
        hd_params_f64 q = p;
        hd_status want, got;
        q.method = (hd_method)m;
        want = kept_method(m) ? HD_OK : HD_ERR_METHOD;
        got = hd_diff_f64_init(&d, &q);
        if (got != want) {
            fprintf(stderr, "method %s: init %d, expected %d\n", hd_method_name(q.method), got, want);
            bad = 1;
        }
    }
    hd_levant_gains(2, kappa);
    for (k = 0; k < 3; ++k) np.gains[k] = kappa[k] * pow(10.0, (double)(k + 1) / 3.0);
    for (m = 0; m < HD_SCHEME_COUNT; ++m) {
        hd_nparams_f64 q = np;
        hd_status want, got;
        q.scheme = (hd_scheme)m;
        want = kept_scheme(m) ? HD_OK : HD_ERR_SCHEME;
        got = hd_ndiff_f64_init(&nd, &q);
        if (got != want) {
            fprintf(stderr, "scheme %s: init %d, expected %d\n", hd_scheme_name(q.scheme), got, want);
            bad = 1;
        }
    }
    if (bad)
        return 1;

    for (k = 0; k < C * N; ++k)
        y[k] = (1.0 + (double)(k / N)) * sin(2e-3 * 3.0 * (double)(k % N)) + 1e-3 * cos(0.7 * (double)k);
    for (k = 0; k < N; ++k)
        yf[k] = (float)y[k];
    if (hd_diff_f64_init(&d, &p) || hd_diff_f32_init(&df, &pf) || hd_ndiff_f64_init(&nd, &np))
        return 1;
    for (k = 0; k < (size_t)C; ++k)
        dm[k] = d;
    for (k = 0; k < N; ++k) {
        hd_diff_f64_step(&d, y[k], &z1[k], &z2[k]);
        printf("%a %a\n", z1[k], z2[k]);
    }
    hd_diff_f32_process(&df, yf, z1f, z2f, N);
    for (k = 0; k < N; ++k)
        printf("%a %a\n", (double)z1f[k], (double)z2f[k]);
    hd_diff_f64_process_multi(dm, C, y, N, 1, z1, z2, N, 1, N);
    for (k = 0; k < C * N; ++k)
        printf("%a %a\n", z1[k], z2[k]);
    for (k = 0; k < N; ++k) {
        hd_ndiff_f64_step(&nd, y[k], out);
        printf("%a %a %a\n", out[0], out[1], out[2]);
    }
    printf("steps %lu inside %lu\n", (unsigned long)d.diag.steps, (unsigned long)d.diag.inside_sd);
    return 0;
}
