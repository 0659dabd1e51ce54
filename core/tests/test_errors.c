/* Bad input: every invalid parameter gives its own code and leaves the
 * struct bytes untouched; NULL pointers; status strings and method names;
 * NaN/inf samples (state untouched, prediction, counter, resume with the
 * gap); invalid periods; set_state. Both flavours where it matters. */
#include <float.h>
#include <stdint.h>

#include "hd_test.h"

/* Fills a state with a byte pattern, so that "untouched" is a memcmp. */
#define POISON(x) memset(&(x), 0xA5, sizeof(x))

typedef struct bad_case {
    int field;   /* 0 h, 1 lambda1, 2 lambda2, 3 mu, 4 alpha, 5 theta */
    double value;
} bad_case;

static void set_field(hd_params_f64 *p, int field, double v)
{
    switch (field) {
    case 0: p->h = v; break;
    case 1: p->lambda1 = v; break;
    case 2: p->lambda2 = v; break;
    case 3: p->mu = v; break;
    case 4: p->alpha = v; break;
    default: p->theta = v; break;
    }
}

static void test_invalid_parameters(void)
{
    static const hd_status code[6] = {HD_ERR_H, HD_ERR_LAMBDA1, HD_ERR_LAMBDA2, HD_ERR_MU,
                                      HD_ERR_ALPHA, HD_ERR_THETA};
    const double inf = HUGE_VAL, nan = (double)NAN;
    const bad_case bad[] = {
        {0, 0.0}, {0, -1e-3}, {0, nan}, {0, inf}, {0, -inf},
        {1, 0.0}, {1, -2.0}, {1, nan}, {1, inf},
        {2, 0.0}, {2, -2.0}, {2, nan}, {2, inf},
        {3, 0.0}, {3, -1.0}, {3, nan}, {3, inf},
        {4, 0.49}, {4, 1.0000001}, {4, 0.0}, {4, nan}, {4, inf}, {4, -0.5},
        {5, -1e-9}, {5, 1.0}, {5, 1.5}, {5, nan}, {5, inf}};
    unsigned m, i;
    for (m = 0; m < HD_METHOD_COUNT; ++m) {
        hd_method meth = hd_all_methods[m];
        for (i = 0; i < sizeof bad / sizeof bad[0]; ++i) {
            hd_params_f64 p = hd_p64(meth, 0.01, 2.0, 3.0, 1.0, 0.7, 0.3);
            hd_params_f32 q;
            hd_diff_f64 d, ref;
            hd_diff_f32 f, ref32;
            int used = bad[i].field == 0 ||
                       (bad[i].field <= 4 && hd_method_uses_gains(meth)) ||
                       (bad[i].field == 5 && hd_method_uses_theta(meth));
            hd_status st, st32;
            set_field(&p, bad[i].field, bad[i].value);
            q = hd_p32(&p);
            POISON(d);
            POISON(ref);
            POISON(f);
            POISON(ref32);
            st = hd_diff_f64_init(&d, &p);
            st32 = hd_diff_f32_init(&f, &q);
            if (used) {
                CHECK(st == code[bad[i].field], "%s field %d = %g: got %d", hd_method_name(meth),
                      bad[i].field, bad[i].value, (int)st);
                CHECK(st32 == code[bad[i].field], "f32 %s field %d = %g: got %d",
                      hd_method_name(meth), bad[i].field, bad[i].value, (int)st32);
                CHECK(memcmp(&d, &ref, sizeof d) == 0, "state touched on error");
                CHECK(memcmp(&f, &ref32, sizeof f) == 0, "f32 state touched on error");
            } else {
                CHECK(st == HD_OK && st32 == HD_OK, "%s ignores field %d, got %d",
                      hd_method_name(meth), bad[i].field, (int)st);
            }
        }
        /* the first bad parameter in the documented order wins */
        if (hd_method_uses_gains(meth)) {
            hd_params_f64 p = hd_p64(meth, 0.01, -1.0, -1.0, -1.0, 2.0, 2.0);
            hd_diff_f64 d;
            CHECK(hd_diff_f64_init(&d, &p) == HD_ERR_LAMBDA1, "order lambda1");
            p.lambda1 = 1.0;
            CHECK(hd_diff_f64_init(&d, &p) == HD_ERR_LAMBDA2, "order lambda2");
            p.lambda2 = 1.0;
            CHECK(hd_diff_f64_init(&d, &p) == HD_ERR_MU, "order mu");
            p.mu = 1.0;
            CHECK(hd_diff_f64_init(&d, &p) == HD_ERR_ALPHA, "order alpha");
            p.alpha = 1.0;
            CHECK(hd_diff_f64_init(&d, &p) == (hd_method_uses_theta(meth) ? HD_ERR_THETA : HD_OK),
                  "order theta");
            p.h = 0;
            CHECK(hd_diff_f64_init(&d, &p) == HD_ERR_H, "h before theta");
        }
    }
    /* unknown method */
    {
        hd_params_f64 p = hd_p64((hd_method)HD_METHOD_COUNT, 0.01, 1, 1, 1, 0.7, 0);
        hd_diff_f64 d, ref;
        POISON(d);
        POISON(ref);
        CHECK(hd_diff_f64_init(&d, &p) == HD_ERR_METHOD, "method out of range");
        p.method = (hd_method)-1;
        CHECK(hd_diff_f64_init(&d, &p) == HD_ERR_METHOD, "negative method");
        CHECK(memcmp(&d, &ref, sizeof d) == 0, "state touched");
    }
    /* extremes of the valid ranges are accepted */
    {
        hd_params_f64 p = hd_p64(HD_METHOD_SIHD2, DBL_MIN, DBL_MAX, 5e-324, DBL_MAX, 0.5, 0.0);
        hd_diff_f64 d;
        CHECK(hd_diff_f64_init(&d, &p) == HD_OK, "extremes");
        CHECK(isfinite(d.k1) && isfinite(d.k2) && d.k1 > 0 && d.k2 > 0, "gains clamped finite");
        p.alpha = 1.0;
        p.theta = 1.0 - DBL_EPSILON / 2;
        CHECK(hd_diff_f64_init(&d, &p) == HD_OK, "alpha 1, theta just below 1");
    }
}

static void test_null_and_names(void)
{
    hd_params_f64 p = hd_p64(HD_METHOD_SIHD2, 0.01, 1, 1, 1, 0.7, 0);
    hd_diff_f64 d;
    hd_cascade_f64 c;
    hd_method m;
    double y = 1.0;
    int s, t;
    CHECK(hd_diff_f64_init(NULL, &p) == HD_ERR_NULL, "init NULL state");
    CHECK(hd_diff_f64_init(&d, NULL) == HD_ERR_NULL, "init NULL params");
    CHECK(hd_diff_f64_reset(NULL) == HD_ERR_NULL, "reset NULL");
    CHECK(hd_diff_f64_set_state(NULL, 0, 0, 0) == HD_ERR_NULL, "set_state NULL");
    CHECK(hd_diff_f64_step(NULL, 1, NULL, NULL) == HD_ERR_NULL, "step NULL");
    CHECK(hd_diff_f64_step_dt(NULL, 1, 1, NULL, NULL) == HD_ERR_NULL, "step_dt NULL");
    hd_diff_f64_init(&d, &p);
    CHECK(hd_diff_f64_process(&d, NULL, NULL, NULL, 3) == HD_ERR_NULL, "process NULL y");
    CHECK(hd_diff_f64_process(&d, NULL, NULL, NULL, 0) == HD_OK, "process n = 0");
    CHECK(hd_diff_f64_process_dt(&d, &y, NULL, NULL, NULL, 1) == HD_ERR_NULL, "process_dt NULL h");
    CHECK(d.diag.steps == 0 && !d.started, "NULL calls changed the state");
    CHECK(hd_diff_f64_process(&d, &y, NULL, NULL, 1) == HD_OK && d.diag.steps == 1,
          "NULL outputs are allowed");
    CHECK(hd_cascade_f64_init(&c, NULL, 2) == HD_ERR_NULL, "cascade NULL stages");
    CHECK(hd_cascade_f64_init(NULL, &p, 1) == HD_ERR_NULL, "cascade NULL");
    CHECK(hd_cascade_f64_step(NULL, 1, NULL) == HD_ERR_NULL, "cascade step NULL");

    for (s = -10; s <= 2; ++s) {
        const char *msg = hd_strerror((hd_status)s);
        CHECK(msg != NULL && msg[0] != '\0', "strerror(%d)", s);
        for (t = -10; t < s; ++t)
            CHECK(strcmp(msg, hd_strerror((hd_status)t)) != 0, "strerror(%d) == strerror(%d)", s, t);
    }
    CHECK(hd_strerror((hd_status)99) != NULL, "strerror of an unknown code");
    CHECK(strstr(hd_strerror(HD_ERR_ALPHA), "[0.5, 1]") != NULL, "alpha message names its range");
    CHECK(strstr(hd_strerror(HD_ERR_THETA), "[0, 1)") != NULL, "theta message names its range");
    for (s = 0; s < HD_METHOD_COUNT; ++s) {
        const char *name = hd_method_name((hd_method)s);
        CHECK(name != NULL && hd_method_from_name(name, &m) == HD_OK && m == (hd_method)s,
              "name round trip %d", s);
    }
    CHECK(hd_method_name((hd_method)HD_METHOD_COUNT) == NULL, "name of unknown method");
    CHECK(hd_method_from_name("SIHD2", &m) == HD_ERR_METHOD, "names are lower case");
    CHECK(hd_method_from_name("sihd", &m) == HD_ERR_METHOD, "prefix is not a name");
    CHECK(hd_method_from_name("sihd22", &m) == HD_ERR_METHOD, "longer is not a name");
    CHECK(hd_method_from_name(NULL, &m) == HD_ERR_NULL, "NULL name");
    CHECK(!hd_method_uses_gains(HD_METHOD_BD) && hd_method_uses_gains(HD_METHOD_SIDL), "uses_gains");
    CHECK(hd_method_uses_theta(HD_METHOD_SIDP) && !hd_method_uses_theta(HD_METHOD_SIDES),
          "uses_theta");
    CHECK(hd_method_has_projector(HD_METHOD_SIHD1) && !hd_method_has_projector(HD_METHOD_E2D),
          "has_projector");
}

/* A NaN/inf sample: state untouched, prediction out, counted, and the next
 * sample uses the period 2h (the gap), exactly as a step_dt(y, 2h). */
static void test_bad_samples(void)
{
    const double bad[3] = {(double)NAN, HUGE_VAL, -HUGE_VAL};
    unsigned m;
    int b;
    for (m = 0; m < HD_METHOD_COUNT; ++m) {
        hd_params_f64 p = hd_p64(hd_all_methods[m], 0.01, 5.0, 20.0, 1.0, 0.7, 0.2);
        hd_params_f32 q = hd_p32(&p);
        for (b = 0; b < 3; ++b) {
            hd_diff_f64 d, e, before;
            hd_diff_f32 f, before32;
            double z1, z2, w1, w2;
            float g1, g2;
            int k;
            hd_diff_f64_init(&d, &p);
            hd_diff_f32_init(&f, &q);
            /* before the first accepted sample: NaN out, gap stays 0 */
            CHECK(hd_diff_f64_step(&d, bad[b], &z1, &z2) == HD_REJECTED_SAMPLE, "first rejected");
            CHECK(isnan(z1) && isnan(z2) && d.gap == 0 && !d.started && d.diag.rejected == 1,
                  "before start");
            CHECK(hd_diff_f32_step(&f, (float)bad[b], &g1, &g2) == HD_REJECTED_SAMPLE && isnan(g1),
                  "f32 before start");
            for (k = 0; k < 20; ++k) {
                hd_diff_f64_step(&d, sin(0.3 * k), NULL, NULL);
                hd_diff_f32_step(&f, (float)sin(0.3 * k), NULL, NULL);
            }
            e = d;
            before = d;
            before32 = f;
            CHECK(hd_diff_f64_step(&d, bad[b], &z1, &z2) == HD_REJECTED_SAMPLE, "rejected");
            CHECK(d.z1 == before.z1 && d.z2 == before.z2 && d.eps == before.eps &&
                  d.diag.steps == before.diag.steps && d.diag.rejected == before.diag.rejected + 1,
                  "%s: state changed by a rejected sample", hd_method_name(p.method));
            CHECK(d.gap == p.h && z1 == d.z1 + p.h * d.z2 && z2 == d.z2, "prediction");
            hd_diff_f32_step(&f, (float)bad[b], &g1, &g2);
            CHECK(f.z1 == before32.z1 && f.z2 == before32.z2 && f.gap == q.h &&
                  g1 == f.z1 + q.h * f.z2, "f32 rejected sample");
            /* a second one: gap 2h */
            hd_diff_f64_step(&d, bad[b], &z1, &z2);
            CHECK(d.gap == 2 * p.h && z1 == d.z1 + 2 * p.h * d.z2, "second rejected");
            /* resume: the same as one step of period 3h from the state before */
            hd_diff_f64_step(&d, 0.25, &z1, &z2);
            hd_diff_f64_step_dt(&e, 0.25, 3 * p.h, &w1, &w2);
            CHECK(hd_same64(z1, w1) && hd_same64(z2, w2) && d.gap == 0,
                  "%s: resume after the gap %.17g %.17g vs %.17g %.17g", hd_method_name(p.method),
                  z1, z2, w1, w2);
            CHECK(d.diag.rejected == 3 && d.diag.steps == 21, "counters %llu %llu",
                  (unsigned long long)d.diag.rejected, (unsigned long long)d.diag.steps);
        }
    }
}

static void test_bad_periods(void)
{
    const double bad[5] = {0.0, -0.01, (double)NAN, HUGE_VAL, -HUGE_VAL};
    hd_params_f64 p = hd_p64(HD_METHOD_SIHD2, 0.01, 5.0, 20.0, 1.0, 0.7, 0.2);
    hd_diff_f64 d, before;
    double z1, z2, y[3] = {1.0, 2.0, 3.0}, h[3] = {0.01, 0.01, 0.01};
    int b;
    hd_diff_f64_init(&d, &p);
    /* the first period of a fresh state is ignored */
    CHECK(hd_diff_f64_step_dt(&d, 1.0, -5.0, &z1, &z2) == HD_OK && z1 == 1.0 && z2 == 0,
          "first period ignored");
    hd_diff_f64_step_dt(&d, 1.5, 0.01, NULL, NULL);
    for (b = 0; b < 5; ++b) {
        before = d;
        CHECK(hd_diff_f64_step_dt(&d, 2.0, bad[b], &z1, &z2) == HD_REJECTED_PERIOD,
              "period %g rejected", bad[b]);
        CHECK(d.z1 == before.z1 && d.z2 == before.z2 && d.gap == before.gap &&
                  d.diag.rejected == before.diag.rejected + 1 && d.diag.steps == before.diag.steps,
              "period %g: state changed", bad[b]);
        CHECK(z1 == d.z1 && z2 == d.z2, "period rejected: prediction with gap 0");
        /* NaN sample and bad period: a rejected sample, gap unchanged */
        CHECK(hd_diff_f64_step_dt(&d, (double)NAN, bad[b], &z1, &z2) == HD_REJECTED_SAMPLE &&
                  d.gap == before.gap, "NaN sample with a bad period");
    }
    /* process / process_dt return the last rejection */
    h[1] = -1.0;
    CHECK(hd_diff_f64_process_dt(&d, y, h, NULL, NULL, 3) == HD_REJECTED_PERIOD, "process_dt");
    y[2] = (double)NAN;
    CHECK(hd_diff_f64_process(&d, y, NULL, NULL, 3) == HD_REJECTED_SAMPLE, "process");
    /* set_state refuses non-finite values and changes nothing */
    before = d;
    CHECK(hd_diff_f64_set_state(&d, (double)NAN, 0, 0) == HD_ERR_STATE, "set_state NaN z1");
    CHECK(hd_diff_f64_set_state(&d, 0, HUGE_VAL, 0) == HD_ERR_STATE, "set_state inf z2");
    CHECK(hd_diff_f64_set_state(&d, 0, 0, -HUGE_VAL) == HD_ERR_STATE, "set_state inf eps");
    CHECK(memcmp(&d, &before, sizeof d) == 0, "set_state error changed the state");
    {
        hd_diff_f32 f;
        hd_params_f32 q = hd_p32(&p);
        hd_diff_f32_init(&f, &q);
        CHECK(hd_diff_f32_set_state(&f, (float)NAN, 0, 0) == HD_ERR_STATE && !f.started,
              "f32 set_state");
        CHECK(hd_diff_f32_set_state(&f, 1, 2, 3) == HD_OK && f.started && f.z2 == 2, "f32 set");
    }
}

int main(void)
{
    test_invalid_parameters();
    test_null_and_names();
    test_bad_samples();
    test_bad_periods();
    return hd_test_done("test_errors");
}
