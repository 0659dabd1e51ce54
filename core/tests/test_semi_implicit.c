/* SIDES ([P] eq. 4-9) and SIDL ([P] eq. 10-12): every step against the
 * transcription, the closed form of SIDES at alpha = 0.5, SIDL's regularised
 * form against the singular 2x2 form, and SIDL's fixed point eps = 0. */
#include "step_compare.h"

#define N_SAMPLES 400

static void test_against_transcription(void)
{
    static double y[N_SAMPLES];
    int trial;
    for (trial = 0; trial < 120; ++trial) {
        hd_params_f64 p = random_params(trial % 2 ? HD_METHOD_SIDES : HD_METHOD_SIDL);
        /* SIDES updates z2 explicitly: keep h^2 k2 small so that it does not
         * diverge here (saturation is tested in test_properties) */
        if (p.method == HD_METHOD_SIDES && p.lambda2 * p.mu * p.mu * p.h * p.h > 0.5)
            p.lambda2 = 0.5 / (p.mu * p.mu * p.h * p.h) * hd_uniform();
        make_signal(trial, p.h, y, N_SAMPLES);
        compare_run(&p, y, NULL, N_SAMPLES, "semi-implicit");
    }
}

static void test_sides(void)
{
    /* alpha = 0.5: s = sqrt(r) solves s^2 + h k1 s = |e|; r^0 = 1 */
    hd_params_f64 p = hd_p64(HD_METHOD_SIDES, 0.5, 2.0, 4.0, 1.0, 0.5, 0.0);
    hd_diff_f64 d;
    double z1, z2, s = (-1.0 + sqrt(1.0 + 4.0 * 3.0)) / 2; /* h k1 = 1, |e| = 3 */
    hd_diff_f64_init(&d, &p);
    hd_diff_f64_set_state(&d, 1.0, 0.5, 0.0);
    hd_diff_f64_step(&d, -2.0, &z1, &z2); /* e = -3 */
    CHECK(z2 == 0.5 - 0.5 * 4.0, "sides z2+ = z2 + h k2 sign(e): %.17g", z2);
    CHECK(hd_close(z1, 1.0 + 0.5 * (2.0 * s * -1.0 + z2), 1e-15), "sides z1+: %.17g", z1);

    /* general alpha: r solves r + h k1 r^a = |e| (check the residual) */
    p.alpha = 0.7;
    hd_diff_f64_init(&d, &p);
    hd_diff_f64_set_state(&d, 0.0, 0.0, 0.0);
    hd_diff_f64_step(&d, 5.0, &z1, &z2);
    {
        /* z2+ = h k2 r^(2a-1), z1+ = h (k1 r^a + z2+)  =>  r^a from z1+ */
        double ra = (z1 / 0.5 - z2) / 2.0, r = pow(ra, 1 / 0.7);
        CHECK(hd_close(r + 1.0 * ra, 5.0, 1e-13), "sides root residual %.17g", r + ra);
        CHECK(hd_close(z2, 0.5 * 4.0 * pow(r, 0.4), 1e-13), "sides z2 %.17g", z2);
    }
}

static void test_sidl(void)
{
    int i;
    double eps0[] = {0.3, -2.0, 1e-6};
    /* regularised form == the 2x2 solve of eq. 10-12 with the gains frozen
     * at eps != 0: g1 = k1 |eps|^(a-1), g2 = k2 |eps|^(2(a-1)),
     * e+ = b / (1 + h g1 + h^2 g2), z2+ = z2 + h g2 e+ */
    for (i = 0; i < 3; ++i) {
        hd_params_f64 p = hd_p64(HD_METHOD_SIDL, 0.01, 7.0, 30.0, 1.2, 0.75, 0.0);
        double k1 = 7.0 * 1.2, k2 = 30.0 * 1.2 * 1.2, h = 0.01, z1 = 0.1, z2 = 0.4, y = 0.25;
        double g1 = k1 * pow(fabs(eps0[i]), 0.75 - 1), g2 = k2 * pow(fabs(eps0[i]), 2 * (0.75 - 1));
        double b = y - z1 - h * z2, ep = b / (1 + h * g1 + h * h * g2), o1, o2;
        hd_diff_f64 d;
        hd_diff_f64_init(&d, &p);
        hd_diff_f64_set_state(&d, z1, z2, eps0[i]);
        hd_diff_f64_step(&d, y, &o1, &o2);
        CHECK(hd_close(d.eps, ep, 1e-13), "sidl eps %.17g vs %.17g", d.eps, ep);
        CHECK(hd_close(o1, y - ep, 1e-13), "sidl z1 %.17g vs %.17g", o1, y - ep);
        CHECK(hd_close(o2, z2 + h * g2 * ep, 1e-12), "sidl z2 %.17g vs %.17g", o2, z2 + h * g2 * ep);
    }
    /* default start: eps = 0 is a fixed point, SIDL is the backward difference */
    {
        hd_params_f64 p = hd_p64(HD_METHOD_SIDL, 0.01, 1.5, 0.625, 1.0, 0.75, 0.0);
        hd_diff_f64 d;
        double prev = 0, z1, z2;
        int ok = 1;
        hd_diff_f64_init(&d, &p);
        for (i = 0; i < 500; ++i) {
            double y = sin(0.05 * i) + 0.01 * (hd_uniform() - 0.5);
            hd_diff_f64_step(&d, y, &z1, &z2);
            if (i > 0)
                ok &= d.eps == 0 && z1 == y && hd_close(z2, (y - prev) / p.h, 1e-12);
            prev = y;
        }
        CHECK(ok, "sidl from the default start is the backward difference");
    }
    /* from eps != 0 on a constant signal, eps converges (after an overshoot)
     * to the fixed point 0 and stays there, z1 = y, z2 = 0 */
    {
        hd_params_f64 p = hd_p64(HD_METHOD_SIDL, 0.01, 1.5, 0.625, 1.0, 0.75, 0.0);
        hd_diff_f64 d;
        int reached = -1;
        hd_diff_f64_init(&d, &p);
        hd_diff_f64_set_state(&d, 0.0, 0.0, 1.0);
        for (i = 0; i < 5000; ++i) {
            hd_diff_f64_step(&d, 1.0, NULL, NULL);
            if (d.eps == 0 && reached < 0)
                reached = i;
            if (reached >= 0)
                CHECK(d.eps == 0 && d.z1 == 1.0, "sidl left the fixed point at step %d", i);
        }
        CHECK(reached > 0 && d.z2 == 0, "sidl: eps reached 0 at step %d, z2 %.3g", reached, d.z2);
    }
}

int main(void)
{
    test_against_transcription();
    test_sides();
    test_sidl();
    return hd_test_done("test_semi_implicit");
}
