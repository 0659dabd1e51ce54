/* BD and E2D ([P] eq. 3, [M] eq. 17): agreement with the transcription,
 * hand-computed steps, and the saturation of a diverging E2D. */
#include <stdlib.h>

#include "step_compare.h"

#define N_SAMPLES 400

static void test_against_transcription(void)
{
    static double y[N_SAMPLES];
    int trial;
    for (trial = 0; trial < 60; ++trial) {
        hd_params_f64 p = random_params(trial % 2 ? HD_METHOD_E2D : HD_METHOD_BD);
        if (p.method == HD_METHOD_E2D) {
            /* keep E2D stable here (h k1 < 1); divergence is tested below */
            p.lambda1 = 0.5 / p.h * hd_uniform();
            p.lambda2 = 0.2 / (p.h * p.h) * hd_uniform() + 1e-3;
            p.mu = 1.0;
        }
        make_signal(trial, p.h, y, N_SAMPLES);
        compare_run(&p, y, NULL, N_SAMPLES, "explicit");
    }
}

static void test_hand_steps(void)
{
    /* dyadic numbers: every operation below is exact */
    hd_params_f64 p = hd_p64(HD_METHOD_E2D, 0.5, 2.0, 4.0, 1.0, 1.0, 0.0);
    hd_diff_f64 d;
    double z1, z2;
    hd_diff_f64_init(&d, &p);
    hd_diff_f64_set_state(&d, 0.0, 1.0, 0.0);
    hd_diff_f64_step(&d, 1.0, &z1, &z2);
    /* e = 1: z1+ = 0 + 0.5 (1 + 2*1) (old z2), z2+ = 1 + 0.5*4*1 */
    CHECK(z1 == 1.5 && z2 == 3.0, "e2d alpha=1: got %g %g", z1, z2);

    p.alpha = 0.5; /* |e|^0.5 sign(e), |e|^0 sign(e) */
    hd_diff_f64_init(&d, &p);
    hd_diff_f64_set_state(&d, 0.0, 0.0, 0.0);
    hd_diff_f64_step(&d, -4.0, &z1, &z2);
    CHECK(z1 == 0.5 * (2.0 * -2.0) && z2 == 0.5 * 4.0 * -1.0, "e2d alpha=0.5: %g %g", z1, z2);

    p = hd_p64(HD_METHOD_BD, 0.25, 0, 0, 0, 0, 0);
    hd_diff_f64_init(&d, &p);
    hd_diff_f64_step(&d, 3.0, &z1, &z2);
    CHECK(z1 == 3.0 && z2 == 0.0, "bd first sample: %g %g", z1, z2);
    hd_diff_f64_step(&d, 3.5, &z1, &z2);
    CHECK(z1 == 3.5 && z2 == 2.0, "bd: (3.5-3)/0.25 = 2, got %g", z2);
    hd_diff_f64_step_dt(&d, 4.5, 0.5, &z1, &z2);
    CHECK(z2 == 2.0, "bd with h_k = 0.5: got %g", z2);
}

/* E2D with alpha = 1 and h k1 = 100 (error factor |1 - h k1| = 99 per step)
 * diverges; the core clamps at +-max and counts; the state must stay finite.
 * (With alpha < 1 E2D does not diverge: it chatters with an amplitude of
 * about (h k1)^(1/(1-alpha)).) */
static void test_e2d_saturation(void)
{
    hd_params_f64 p = hd_p64(HD_METHOD_E2D, 0.1, 1000.0, 5e5, 1.0, 1.0, 0.0);
    hd_params_f32 q = hd_p32(&p);
    hd_diff_f64 d;
    hd_diff_f32 f;
    int i, finite = 1, finite32 = 1;
    hd_diff_f64_init(&d, &p);
    hd_diff_f32_init(&f, &q);
    for (i = 0; i < 3000; ++i) {
        double z1, z2, y = sin(0.01 * i);
        float g1, g2;
        hd_diff_f64_step(&d, y, &z1, &z2);
        hd_diff_f32_step(&f, (float)y, &g1, &g2);
        finite &= isfinite(z1) && isfinite(z2) && isfinite(d.z1) && isfinite(d.z2);
        finite32 &= isfinite(g1) && isfinite(g2) && isfinite(f.z1) && isfinite(f.z2);
    }
    CHECK(finite, "double state left the finite range");
    CHECK(finite32, "float state left the finite range");
    CHECK(d.diag.saturated > 0 && d.diag.saturated <= d.diag.steps, "double saturated = %llu",
          (unsigned long long)d.diag.saturated);
    CHECK(f.diag.saturated > 0, "float saturated = %llu", (unsigned long long)f.diag.saturated);
    CHECK(d.diag.steps == 3000 && d.diag.rejected == 0, "counters");
    /* huge but finite samples too */
    hd_diff_f64_init(&d, &p);
    for (i = 0; i < 100; ++i) {
        hd_diff_f64_step(&d, (i % 2 ? 1.0 : -1.0) * 1.7e308, NULL, NULL);
        finite &= isfinite(d.z1) && isfinite(d.z2);
    }
    CHECK(finite && d.diag.saturated > 0, "huge samples: finite %d saturated %llu", finite,
          (unsigned long long)d.diag.saturated);
}

int main(void)
{
    test_against_transcription();
    test_hand_steps();
    test_e2d_saturation();
    return hd_test_done("test_explicit");
}
