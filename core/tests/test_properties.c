/* Properties of every method, both flavours, random valid parameters:
 * chunked process == one pass (bitwise), step loop == process,
 * process_dt(constant h) == process, in place == out of place,
 * reset == fresh init, constant input stays put (z1 = y, z2 = 0 exactly),
 * float against double on smooth short runs, and finiteness under extreme
 * parameters and samples (saturation). */
#include <float.h>

#include "step_compare.h"

#define PT double
#define PD hd_diff_f64
#define PP hd_params_f64
#define PF(op) hd_diff_f64_##op
#define PSAME hd_same64
#include "props_impl.h"
#undef PT
#undef PD
#undef PP
#undef PF
#undef PSAME
#undef PN

#define PT float
#define PD hd_diff_f32
#define PP hd_params_f32
#define PF(op) hd_diff_f32_##op
#define PSAME hd_same32
#include "props_impl.h"

/* Float against double: on a smooth signal with h >= 1e-3 and over 300
 * steps, float's rounding (6e-8 relative) divided by h stays far below 1e-3
 * of the scale; chattering methods could legitimately diverge further on
 * long horizons, hence the short, smooth runs. */
#define TOL_F32 2e-3

static void test_float_vs_double(hd_method m)
{
    static double y[PN], z1[PN], z2[PN];
    static float yf[PN], g1[PN], g2[PN];
    hd_params_f64 p = hd_p64(m, 0.005, 8.0, 30.0, 1.0, 0.8, 0.3);
    hd_params_f32 q = hd_p32(&p);
    hd_diff_f64 d;
    hd_diff_f32 f;
    size_t i;
    int ok = 1;
    for (i = 0; i < PN; ++i) {
        y[i] = sin(2.0 * (double)i * p.h) + 0.5;
        yf[i] = (float)y[i];
        y[i] = (double)yf[i]; /* same input */
    }
    hd_diff_f64_init(&d, &p);
    hd_diff_f32_init(&f, &q);
    p = hd_p64(m, (double)q.h, (double)q.lambda1, (double)q.lambda2, (double)q.mu,
               (double)q.alpha, (double)q.theta);
    hd_diff_f64_init(&d, &p);
    hd_diff_f64_process(&d, y, z1, z2, PN);
    hd_diff_f32_process(&f, yf, g1, g2, PN);
    for (i = 0; i < PN; ++i)
        ok &= hd_close(g1[i], z1[i], TOL_F32) && hd_close(g2[i], z2[i], TOL_F32);
    CHECK(ok, "%s: float vs double beyond %g (last %g %g vs %g %g)", hd_method_name(m), TOL_F32,
          g1[PN - 1], g2[PN - 1], z1[PN - 1], z2[PN - 1]);
}

/* Extreme valid parameters and finite samples: the state stays finite. */
static void test_extremes(hd_method m)
{
    static const double hs[] = {1e-300, 1e-6, 1.0, 1e6, 1e300};
    static const double gains[] = {1e-300, 1e-3, 1.0, 1e8, 1e300};
    static const double alphas[] = {0.5, 0.5 + 1e-12, 0.75, 1.0 - 1e-12, 1.0};
    static const double ys[] = {0.0, 1e-300, -1e-300, 1.0, -3.0, 1e300, -1e300, DBL_MAX,
                                -DBL_MAX, 5e-324};
    int i, k, ok = 1, ok32 = 1;
    for (i = 0; i < 200; ++i) {
        hd_params_f64 p = hd_p64(m, hs[i % 5], gains[(i / 5) % 5], gains[(i / 25 + i) % 5],
                                 gains[(i / 3) % 5], alphas[(i / 7) % 5], (i % 4) * 0.33);
        hd_params_f32 q = hd_p32(&p);
        hd_diff_f64 d;
        hd_diff_f32 f;
        if (q.h == 0 || isinf(q.h))
            q.h = 1.0f; /* out of float range: not valid for the float flavour */
        if (q.lambda1 == 0 || isinf(q.lambda1))
            q.lambda1 = 1.0f;
        if (q.lambda2 == 0 || isinf(q.lambda2))
            q.lambda2 = 1.0f;
        if (q.mu == 0 || isinf(q.mu))
            q.mu = 1.0f;
        CHECK(hd_diff_f64_init(&d, &p) == HD_OK && hd_diff_f32_init(&f, &q) == HD_OK,
              "extreme params refused");
        for (k = 0; k < 300; ++k) {
            double y = ys[(k * 7 + i) % 10] * (hd_uniform() < 0.5 ? 1 : hd_uniform());
            hd_diff_f64_step_dt(&d, y, hs[(k + i) % 5] * (1 + hd_uniform()), NULL, NULL);
            hd_diff_f32_step(&f, hd_f32(y), NULL, NULL);
            ok &= isfinite(d.z1) && isfinite(d.z2) && isfinite(d.eps) && isfinite(d.gap);
            ok32 &= isfinite(f.z1) && isfinite(f.z2) && isfinite(f.eps);
        }
    }
    CHECK(ok, "%s: extreme double run left the finite range", hd_method_name(m));
    CHECK(ok32, "%s: extreme float run left the finite range", hd_method_name(m));
}

int main(void)
{
    static double y[PN];
    static float yf[PN];
    unsigned m;
    int trial;
    size_t i;
    for (m = 0; m < HD_METHOD_COUNT; ++m) {
        for (trial = 0; trial < 12; ++trial) {
            hd_params_f64 p = random_params(hd_all_methods[m]);
            hd_params_f32 q = hd_p32(&p);
            make_signal(trial, p.h, y, PN);
            for (i = 0; i < PN; ++i)
                yf[i] = (float)y[i];
            hd_diff_f64_properties(&p, y, "f64");
            hd_diff_f32_properties(&q, yf, "f32");
        }
        test_float_vs_double(hd_all_methods[m]);
        test_extremes(hd_all_methods[m]);
    }
    return hd_test_done("test_properties");
}
