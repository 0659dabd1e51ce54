/* Cascades ([P] Fig. 1, [M] Fig. 3): equal to the chain of single
 * differentiators (stage i reads stage i-1's z2), 2 to 4 stages, mixed
 * methods, validation, rejected samples, block == step, process_dt, in
 * place, reset; a parabola's acceleration. */
#include "step_compare.h"

#define N 400

static void chain_check(const hd_params_f64 *ps, unsigned k, const double *y, const double *dt)
{
    hd_cascade_f64 c;
    hd_diff_f64 d[HD_CASCADE_MAX_STAGES];
    double out[HD_CASCADE_MAX_STAGES + 1];
    static double blk[HD_CASCADE_MAX_STAGES + 1][N];
    double *outs[HD_CASCADE_MAX_STAGES + 1];
    unsigned j;
    int i, ok = 1, okb = 1;
    CHECK(hd_cascade_f64_init(&c, ps, k) == HD_OK, "cascade init");
    for (j = 0; j < k; ++j)
        hd_diff_f64_init(&d[j], &ps[j]);
    for (i = 0; i < N; ++i) {
        double u = y[i], z1, z2;
        hd_status st = dt ? hd_cascade_f64_step_dt(&c, y[i], dt[i], out)
                          : hd_cascade_f64_step(&c, y[i], out);
        for (j = 0; j < k; ++j) {
            hd_status sj = dt ? hd_diff_f64_step_dt(&d[j], u, dt[i], &z1, &z2)
                              : hd_diff_f64_step(&d[j], u, &z1, &z2);
            if (j == 0) {
                ok &= hd_same64(out[0], z1) && st == sj;
            }
            ok &= hd_same64(out[j + 1], z2);
            u = st == HD_OK ? z2 : (double)NAN;
        }
    }
    CHECK(ok, "cascade (%u stages, %s first) != chain of stages", k, hd_method_name(ps[0].method));
    /* the block functions give the same, in place too (out[0] aliases y) */
    for (j = 0; j <= k; ++j)
        outs[j] = blk[j];
    memcpy(blk[0], y, sizeof(double) * N);
    {
        hd_cascade_f64 c2;
        hd_cascade_f64_init(&c2, ps, k);
        if (dt)
            hd_cascade_f64_process_dt(&c2, blk[0], dt, outs, N);
        else
            hd_cascade_f64_process(&c2, blk[0], outs, N);
        for (j = 0; j < k; ++j)
            okb &= hd_same64(c2.stage[j].z1, c.stage[j].z1) && hd_same64(c2.stage[j].z2, c.stage[j].z2);
        okb &= hd_same64(blk[k][N - 1], out[k]);
    }
    CHECK(okb, "cascade process (in place) != step loop");
}

static void test_chains(void)
{
    static double y[N], dt[N];
    int trial, i;
    for (trial = 0; trial < 60; ++trial) {
        hd_params_f64 ps[HD_CASCADE_MAX_STAGES];
        unsigned k = 2 + (unsigned)trial % 3, j;
        for (j = 0; j < k; ++j) {
            ps[j] = random_params(hd_all_methods[(unsigned)(trial * 3 + (int)j * 5) % HD_METHOD_COUNT]);
            ps[j].h = 0.01;
        }
        make_signal(trial, 0.01, y, N);
        for (i = 0; i < N; ++i)
            dt[i] = 0.005 + 0.01 * hd_uniform();
        if (trial % 5 == 0)
            y[17] = (double)NAN;
        if (trial % 7 == 0)
            dt[40] = -1.0;
        chain_check(ps, k, y, NULL);
        chain_check(ps, k, y, dt);
    }
}

/* Two SIHD-2 stages with theta = 0 inside SD are two backward differences:
 * on the parabola y = t^2 (dyadic data), stage b's z2 is exactly 2. */
static void test_parabola(void)
{
    hd_params_f64 ps[2];
    hd_cascade_f64 c;
    double out[3];
    int k, ok = 1;
    ps[0] = hd_p64(HD_METHOD_SIHD2, 0.125, 1e6, 1e9, 1.0, 0.8, 0.0);
    ps[1] = ps[0];
    hd_cascade_f64_init(&c, ps, 2);
    for (k = 0; k < 100; ++k) {
        double t = 0.125 * k;
        hd_cascade_f64_step(&c, t * t, out);
        if (k >= 2)
            ok &= out[2] == 2.0 && out[1] == (t * t - (t - 0.125) * (t - 0.125)) / 0.125;
    }
    CHECK(ok, "parabola: acceleration %g", out[2]);
}

static void test_validation(void)
{
    hd_params_f64 ps[5];
    hd_cascade_f64 c, ref;
    hd_cascade_f32 cf, ref32;
    hd_params_f32 qs[2];
    unsigned j;
    for (j = 0; j < 5; ++j)
        ps[j] = hd_p64(HD_METHOD_SIHD2, 0.01, 2, 3, 1, 0.7, 0.1);
    memset(&c, 0x5A, sizeof c);
    ref = c;
    CHECK(hd_cascade_f64_init(&c, ps, 0) == HD_ERR_STAGES, "0 stages");
    CHECK(hd_cascade_f64_init(&c, ps, 5) == HD_ERR_STAGES, "5 stages");
    ps[1].h = 0.02;
    CHECK(hd_cascade_f64_init(&c, ps, 2) == HD_ERR_STAGES, "h differ");
    ps[1].h = 0.01;
    ps[1].alpha = 2.0;
    CHECK(hd_cascade_f64_init(&c, ps, 2) == HD_ERR_ALPHA, "bad stage");
    ps[2].h = 0.03;
    CHECK(hd_cascade_f64_init(&c, ps, 3) == HD_ERR_ALPHA, "stage errors come before h");
    CHECK(memcmp(&c, &ref, sizeof c) == 0, "cascade touched on error");
    ps[1].alpha = 0.7;
    CHECK(hd_cascade_f64_init(&c, ps, 1) == HD_OK && c.n_stages == 1, "1 stage");
    CHECK(hd_cascade_f64_init(&c, ps, 2) == HD_OK && c.n_stages == 2, "2 stages");
    qs[0] = hd_p32(&ps[0]);
    qs[1] = qs[0];
    qs[1].theta = 1.0f;
    memset(&cf, 0x5A, sizeof cf);
    ref32 = cf;
    CHECK(hd_cascade_f32_init(&cf, qs, 2) == HD_ERR_THETA && memcmp(&cf, &ref32, sizeof cf) == 0,
          "f32 bad stage");
    qs[1].theta = 0.5f;
    CHECK(hd_cascade_f32_init(&cf, qs, 2) == HD_OK, "f32 ok");

    /* rejected samples: every stage rejects, outputs are predictions */
    {
        double out[3];
        int k;
        for (k = 0; k < 10; ++k)
            hd_cascade_f64_step(&c, 0.1 * k, out);
        CHECK(hd_cascade_f64_step(&c, (double)NAN, out) == HD_REJECTED_SAMPLE, "NaN");
        CHECK(c.stage[0].diag.rejected == 1 && c.stage[1].diag.rejected == 1, "every stage");
        CHECK(out[0] == c.stage[0].z1 + c.stage[0].gap * c.stage[0].z2 &&
                  out[1] == c.stage[0].z2 && out[2] == c.stage[1].z2 &&
                  c.stage[1].gap == c.stage[0].gap,
              "predictions");
        CHECK(hd_cascade_f64_step_dt(&c, 1.0, 0.0, out) == HD_REJECTED_PERIOD, "bad period");
        CHECK(c.stage[1].diag.rejected == 2, "period rejected by every stage");
        CHECK(hd_cascade_f64_reset(&c) == HD_OK && !c.stage[0].started &&
                  c.stage[1].diag.rejected == 0, "reset");
        CHECK(hd_cascade_f64_step(&c, (double)NAN, out) == HD_REJECTED_SAMPLE && isnan(out[0]) &&
                  isnan(out[2]), "NaN before start");
        CHECK(hd_cascade_f64_step(&c, 2.0, NULL) == HD_OK, "NULL out");
    }
}

int main(void)
{
    test_chains();
    test_parabola();
    test_validation();
    return hd_test_done("test_cascade");
}
