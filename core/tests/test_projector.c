/* Projector methods: SIDP/SIDMP ([P] eq. 13), SIHD-1 ([S] eq. 10-11, 14),
 * SIHD-2 ([S] eq. 12-13, 15; [M] eq. 23-27). Every step against the literal
 * projectors of the transcription, the exact facts of docs/methods.md inside
 * SD and SD', the flag, and the lock-up detected by the counters. */
#include "step_compare.h"

#define N_SAMPLES 400

static void test_against_transcription(void)
{
    static double y[N_SAMPLES];
    static const hd_method m[4] = {HD_METHOD_SIDP, HD_METHOD_SIDMP, HD_METHOD_SIHD1,
                                   HD_METHOD_SIHD2};
    int trial;
    for (trial = 0; trial < 200; ++trial) {
        hd_params_f64 p = random_params(m[trial % 4]);
        if (p.method == HD_METHOD_SIDP && trial % 8 < 4)
            p.theta = 0; /* SIDP as in [P]; theta >= 0 is allowed */
        make_signal(trial / 4, p.h, y, N_SAMPLES);
        compare_run(&p, y, NULL, N_SAMPLES, "projector");
    }
}

/* SIHD-2, theta = 0, inside SD and SD': z2+ = z2 + e/h, z1+ = y + h z2+, so
 * from the second sample on z2+ is exactly (y_k - y_{k-1})/h. Dyadic data
 * and h make every operation exact, so the equality is bitwise. */
static void test_sihd2_backward_difference(void)
{
    hd_params_f64 p = hd_p64(HD_METHOD_SIHD2, 0.125, 1e6, 1e9, 1.0, 0.8, 0.0);
    hd_diff_f64 d;
    double prev = 0, z1, z2;
    int k, ok = 1;
    hd_diff_f64_init(&d, &p);
    for (k = 0; k < 200; ++k) {
        double y = (k + (k % 3) - 2.0 * (k % 7)) / 16.0;
        hd_diff_f64_step(&d, y, &z1, &z2);
        if (k >= 1)
            ok &= z2 == (y - prev) / p.h && z1 == y + p.h * z2;
        prev = y;
    }
    CHECK(ok, "sihd2 theta=0 inside SD is not the backward difference");
    CHECK(d.diag.inside_sd == 200 && d.diag.inside_sd2 == 200, "inside %llu %llu",
          (unsigned long long)d.diag.inside_sd, (unsigned long long)d.diag.inside_sd2);

    /* with theta: z2+ = z2 + (1-theta) e/h, z1+ = z1 + h z2+ + (1-theta) e */
    p.theta = 0.75;
    hd_diff_f64_init(&d, &p);
    ok = 1;
    for (k = 0; k < 200; ++k) {
        double y = (k + (k % 3)) / 16.0, o1 = d.z1, o2 = d.z2, e = y - o1;
        hd_diff_f64_step(&d, y, &z1, &z2);
        if (k >= 1)
            ok &= hd_close(z2, o2 + 0.25 * e / p.h, 1e-15) &&
                  hd_close(z1, o1 + p.h * z2 + 0.25 * e, 1e-15);
    }
    CHECK(ok, "sihd2 theta=0.75 inside SD is not the linear tracker");
}

/* SIHD-2 by hand through its three branches (docs/methods.md, SIHD-2 and the
 * projector), not from the generator. alpha = 0.5, theta = 0, h = 1, k1 = 2,
 * k2 = 1: l1 = k1 h = 2, l2 = k2 h^2 = 1; inside_1 <=> |e|^0.5 < 2 <=> |e| < 4,
 * inside_2 <=> |e| < 1; E = inside_1.
 *   z2+ = z2 + E h k2 |e|^0 N2,   z1+ = z1 + h (z2+ + k1 |e|^0.5 N1)
 *   y0 = 0:     start (0, 0), e = 0 (inside both)
 *   y1 = 0.25:  e = 0.25 inside both: N2 = e/l2, N1 = [e]^0.5/l1:
 *               z2 = 0.25, z1 = 0 + (0.25 + 2 * 0.5 * 0.25) = 0.5
 *   y2 = 2.5:   e = 2, inside_1 only: N2 = 1, k1 |e|^0.5 N1 = e:
 *               z2 = 0.25 + 1 = 1.25, z1 = 0.5 + (1.25 + 2) = 3.75
 *   y3 = 12.75: e = 9, outside SD: E = 0, N1 = 1, k1 |e|^0.5 = 6:
 *               z2 = 1.25, z1 = 3.75 + (1.25 + 6) = 11
 * Only the last step takes a power (sqrt 9 by the core's exp/log). */
static void test_sihd2_hand_steps(void)
{
    static const double y[4] = {0.0, 0.25, 2.5, 12.75};
    static const double w1[4] = {0.0, 0.5, 3.75, 11.0}, w2[4] = {0.0, 0.25, 1.25, 1.25};
    hd_params_f64 p = hd_p64(HD_METHOD_SIHD2, 1.0, 2.0, 1.0, 1.0, 0.5, 0.0);
    hd_diff_f64 d;
    int k;
    hd_diff_f64_init(&d, &p);
    for (k = 0; k < 4; ++k) {
        double z1, z2;
        hd_diff_f64_step(&d, y[k], &z1, &z2);
        /* exact but for the power of the last step: a few ulps */
        CHECK(hd_close(z1, w1[k], 1e-15) && hd_close(z2, w2[k], 1e-15),
              "sihd2 by hand, step %d: got %.17g %.17g, want %g %g", k, z1, z2, w1[k], w2[k]);
    }
    CHECK(d.diag.inside_sd == 3 && d.diag.inside_sd2 == 2, "sihd2 by hand: inside %llu %llu",
          (unsigned long long)d.diag.inside_sd, (unsigned long long)d.diag.inside_sd2);
}

/* The flag E = inside_1: outside SD, SIHD-1 and SIHD-2 keep z2; SIDP does not. */
static void test_flag(void)
{
    static const hd_method m[3] = {HD_METHOD_SIHD1, HD_METHOD_SIHD2, HD_METHOD_SIDP};
    int i;
    for (i = 0; i < 3; ++i) {
        hd_params_f64 p = hd_p64(m[i], 0.01, 1.0, 1.0, 1.0, 0.75, 0.0);
        hd_diff_f64 d;
        double z1, z2;
        hd_diff_f64_init(&d, &p);
        hd_diff_f64_set_state(&d, 0.0, 0.5, 0.0);
        hd_diff_f64_step(&d, 10.0, &z1, &z2); /* |e|^0.25 = 1.78 > k1 h = 0.01 */
        CHECK(d.diag.inside_sd == 0, "%s: e = 10 is outside SD", hd_method_name(m[i]));
        if (m[i] == HD_METHOD_SIDP) {
            CHECK(hd_close(z2, 0.5 + 0.01 * pow(10.0, 0.5), 1e-15), "sidp z2 %.17g", z2);
        } else {
            CHECK(z2 == 0.5, "%s: flag 0 must freeze z2, got %.17g", hd_method_name(m[i]), z2);
        }
        CHECK(hd_close(z1, 0.01 * (z2 + pow(10.0, 0.75)), 1e-15), "%s z1 %.17g",
              hd_method_name(m[i]), z1);
    }
    /* SIDP and SIDMP are the same recursion */
    {
        hd_params_f64 p = hd_p64(HD_METHOD_SIDP, 0.002, 30.0, 200.0, 1.1, 0.7, 0.4), q = p;
        hd_diff_f64 a, b;
        int k, same = 1;
        q.method = HD_METHOD_SIDMP;
        hd_diff_f64_init(&a, &p);
        hd_diff_f64_init(&b, &q);
        for (k = 0; k < 500; ++k) {
            double y = sin(0.01 * k), a1, a2, b1, b2;
            hd_diff_f64_step(&a, y, &a1, &a2);
            hd_diff_f64_step(&b, y, &b1, &b2);
            same &= hd_same64(a1, b1) && hd_same64(a2, b2);
        }
        CHECK(same && a.diag.inside_sd == b.diag.inside_sd, "sidp != sidmp");
    }
}

/* docs/methods.md: outside SD the flag freezes z2; on a ramp of slope v above
 * v* = k1^(1/(1-a)) (h/(1-theta))^(a/(1-a)) the error never enters SD and z2
 * never moves. The counters show it (inside_sd stays 0). */
static void test_lockup(void)
{
    static const hd_method m[2] = {HD_METHOD_SIHD1, HD_METHOD_SIHD2};
    const double alpha = 0.75, h = 0.01, l1 = 2.0, mu = 1.5, k1 = l1 * mu;
    int i, th;
    for (th = 0; th < 2; ++th) {
        double theta = th ? 0.5 : 0.0;
        double vstar = pow(k1, 1 / (1 - alpha)) * pow(h / (1 - theta), alpha / (1 - alpha));
        /* from a zero error the first step's error is v h; it is outside SD
         * when (1-theta)(v h)^(1-a) >= k1 h, i.e. v >= vfirst */
        double vfirst = pow(k1 * h / (1 - theta), 1 / (1 - alpha)) / h;
        double vlock = 2.0 * (vstar > vfirst ? vstar : vfirst);
        for (i = 0; i < 2; ++i) {
            hd_params_f64 p = hd_p64(m[i], h, l1, 1.0, mu, alpha, theta);
            hd_diff_f64 d;
            double z1, z2 = 0;
            int k, moved = 0;
            hd_diff_f64_init(&d, &p);
            hd_diff_f64_set_state(&d, 0.0, 0.0, 0.0);
            for (k = 1; k <= 5000; ++k) {
                hd_diff_f64_step(&d, vlock * h * k, &z1, &z2);
                moved |= z2 != 0;
            }
            CHECK(!moved && d.diag.inside_sd == 0, "%s theta=%g: v=%g locks up (inside_sd %llu)",
                  hd_method_name(m[i]), theta, vlock, (unsigned long long)d.diag.inside_sd);
            /* theta > 0 and v* < v < vfirst: from a zero error the first steps
             * are inside SD, z2 moves a little, then the error leaves SD for
             * good: the share of steps inside SD (counters) shows the lock-up */
            if (theta > 0 && vfirst > 1.5 * vstar) {
                hd_diff_f64_init(&d, &p);
                hd_diff_f64_set_state(&d, 0.0, 0.0, 0.0);
                for (k = 1; k <= 5000; ++k)
                    hd_diff_f64_step(&d, 1.5 * vstar * h * k, &z1, &z2);
                CHECK(d.diag.inside_sd <= 3 && fabs(z2) < 0.2 * 1.5 * vstar,
                      "%s: v = 1.5 v* locks up after a few steps (inside_sd %llu, z2 %g)",
                      hd_method_name(m[i]), (unsigned long long)d.diag.inside_sd, z2);
            }
            /* well below v* the error enters SD and z2 tracks the slope */
            hd_diff_f64_init(&d, &p);
            hd_diff_f64_set_state(&d, 0.0, 0.0, 0.0);
            for (k = 1; k <= 20000; ++k)
                hd_diff_f64_step(&d, 0.25 * vstar * h * k, &z1, &z2);
            CHECK(d.diag.inside_sd > 10000 && hd_close(z2, 0.25 * vstar, 1e-3 * vstar),
                  "%s theta=%g: v=%g should be tracked (inside_sd %llu, z2 %g)", hd_method_name(m[i]),
                  theta, 0.25 * vstar, (unsigned long long)d.diag.inside_sd, z2);
        }
    }
}

/* SIHD-2 decides inside SD / SD' on bounds of |e| (projector_impl.h,
 * hd_sd_bounds_of): the same decision as docs/methods.md's (1-theta)|e|^(q(1-a))
 * < l_q, computed here with pow, for every error not within BOUND_MARGIN
 * (relative, in the power) of the boundary; also at e = 0, at alpha = 1, and
 * with step_dt periods (the bounds follow h). One step from set_state each. */
#define BOUND_MARGIN 1e-9 /* far above both sides' rounding (a few 1e-14) */
static void test_sihd2_bounds(void)
{
    int t, checked = 0, bad = 0;
    for (t = 0; t < 20000; ++t) {
        const double alpha = t % 10 == 0 ? 1.0 : (t % 10 == 1 ? 0.5 : 0.5 + 0.5 * hd_uniform());
        const double theta = hd_uniform() < 0.3 ? 0.0 : 0.99 * hd_uniform();
        const double h = pow(10.0, -4.0 + 3.0 * hd_uniform());
        const double hk = t % 2 ? h : h * (0.5 + hd_uniform()); /* step_dt period */
        const double l1 = pow(10.0, 6.0 * hd_uniform()), l2 = pow(10.0, 8.0 * hd_uniform());
        const double e = t % 7 == 0 ? 0.0 : (hd_uniform() - 0.5) * pow(10.0, -9.0 + 9.0 * hd_uniform());
        const double om = 1.0 - theta, ae = fabs(e);
        hd_params_f64 p = hd_p64(HD_METHOD_SIHD2, h, l1, l2, 1.0, alpha, theta);
        hd_diff_f64 d;
        double r1, r2;
        int in1, in2;
        hd_diff_f64_init(&d, &p);
        hd_diff_f64_set_state(&d, 0.0, 1.0, 0.0); /* z1 = 0: the step sees e exactly */
        if (t % 2)
            hd_diff_f64_step(&d, e, NULL, NULL);
        else
            hd_diff_f64_step_dt(&d, e, hk, NULL, NULL);
        /* the reference predicate: (1-theta) |e|^(q(1-a)) < k_q hk^q */
        r1 = om * pow(ae, 1.0 - alpha) / (l1 * hk);
        r2 = om * pow(ae, 2.0 * (1.0 - alpha)) / (l2 * hk * hk);
        in1 = r1 < 1.0;
        in2 = r2 < 1.0;
        if ((fabs(r1 - 1.0) > BOUND_MARGIN || ae == 0) && (fabs(r2 - 1.0) > BOUND_MARGIN || ae == 0)) {
            /* e = 0: inside for alpha < 1 (|0|^p = 0 < l_q), as the ia form */
            ++checked;
            bad += (int)d.diag.inside_sd != in1 || (int)d.diag.inside_sd2 != (in1 && in2);
        }
    }
    CHECK(bad == 0, "sihd2 bounds: %d of %d decisions differ from the reference", bad, checked);
    CHECK(checked > 15000, "sihd2 bounds: only %d cases checked", checked);
}

int main(void)
{
    test_against_transcription();
    test_sihd2_backward_difference();
    test_sihd2_hand_steps();
    test_flag();
    test_lockup();
    test_sihd2_bounds();
    return hd_test_done("test_projector");
}
