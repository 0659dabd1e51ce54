/* The power of the core, hd_vpow.h: |x|^(alpha-1) by our own exp/log
 * (double). Against libm's pow over a dense log-spaced sweep of x over the
 * whole positive range (subnormals to the largest value) and alpha over
 * [0.5, 1]; the special inputs; the group loop (vectorised) bitwise equal to
 * the one-channel step; the float flavour still libm's powf. Prints the
 * largest error measured. */
#include "hd_test.h"
#include "hd_vpow.h"

/* double: the method's error budget is a few 1e-16 (r to a few 1e-17
 * absolute, two series of ~1 ulp each); 1e-15 leaves room and still fails
 * on any lost bit of the large part of p log x (which would give >= 1e-14) */
#define VPOW_TOL64 1e-15
#define DENORM_MIN64 4.9406564584124654e-324 /* 2^-1074 */

/* alpha values of the sweeps: both ends, just inside them, a grid */
static double sweep_alpha(int i, int n)
{
    if (i == 0)
        return 0.5;
    if (i == 1)
        return 0.5 + 1e-9;
    if (i == 2)
        return 1.0 - 1e-9;
    if (i == 3)
        return 1.0 - DBL_EPSILON;
    return 0.5 + 0.5 * (double)(i - 4) / (double)(n - 5); /* ends with 1 */
}

static void check_double_sweep(void)
{
    const int na = 40;
    const double step = 0.0173; /* log2 step of x: ~61 000 x per alpha */
    double worst = 0, wx = 0, wa = 0;
    long count = 0;
    int i;
    for (i = 0; i < na; ++i) {
        const double a = sweep_alpha(i, na);
        double l2;
        for (l2 = -1074.0; l2 < 1024.0; l2 += step) {
            const double fl = floor(l2);
            double x = ldexp(exp2(l2 - fl), (int)fl), ref, got, err;
            if (!(x <= DBL_MAX) || x < DENORM_MIN64)
                continue;
            ref = pow(x, a - 1.0);
            got = hd_vpow1(x, a);
            err = fabs(got - ref) / ref;
            ++count;
            if (err > worst) {
                worst = err;
                wx = x;
                wa = a;
            }
        }
        /* the ends of the range themselves */
        CHECK(fabs(hd_vpow1(DENORM_MIN64, a) - pow(DENORM_MIN64, a - 1.0)) <=
                  VPOW_TOL64 * pow(DENORM_MIN64, a - 1.0),
              "x = 2^-1074, alpha = %.17g", a);
        CHECK(fabs(hd_vpow1(DBL_MAX, a) - pow(DBL_MAX, a - 1.0)) <=
                  VPOW_TOL64 * pow(DBL_MAX, a - 1.0),
              "x = DBL_MAX, alpha = %.17g", a);
        CHECK(fabs(hd_vpow1(DBL_MIN, a) - pow(DBL_MIN, a - 1.0)) <=
                  VPOW_TOL64 * pow(DBL_MIN, a - 1.0),
              "x = DBL_MIN, alpha = %.17g", a);
    }
    /* random alphas and random bit patterns of x (every mantissa) */
    for (i = 0; i < 400000; ++i) {
        const double a = 0.5 + 0.5 * hd_uniform();
        const double x = ldexp(0.5 + 0.5 * hd_uniform(), (int)(hd_uniform() * 2098.0) - 1073);
        double ref, err;
        if (!(x <= DBL_MAX) || x < DENORM_MIN64)
            continue;
        ref = pow(x, a - 1.0);
        err = fabs(hd_vpow1(x, a) - ref) / ref;
        ++count;
        if (err > worst) {
            worst = err;
            wx = x;
            wa = a;
        }
    }
    CHECK(worst <= VPOW_TOL64, "max relative error %.3g at x = %.17g, alpha = %.17g", worst, wx,
          wa);
    printf("double: %ld values, max relative error against pow %.3g (%.2f DBL_EPSILON)\n",
           count, worst, worst / DBL_EPSILON);
}

/* The float flavour keeps libm: powf itself away from the special cases. */
static void check_float_libm(void)
{
    int i;
    for (i = 0; i < 20000; ++i) {
        const float a = (float)(0.5 + 0.5 * hd_uniform());
        const float x = (float)ldexp(0.5 + 0.5 * hd_uniform(), (int)(hd_uniform() * 276.0) - 148);
        if (a == 1.0f || a == 0.5f || x == 0.0f)
            continue;
        CHECK(hd_same32(hd_lpowf1(x, a), powf(x, a - 1.0f)), "float x = %.9g, alpha = %.9g",
              (double)x, (double)a);
    }
}

/* The special inputs, as pow: |0|^0 = 1 (alpha = 1 gives 1 for every x),
 * 0 -> +inf, inf -> 0, NaN -> NaN; x = 1 gives 1 exactly. */
static void check_specials(void)
{
    static const double xs[] = {0.0, DENORM_MIN64, 1e-300, 0.5, 1.0, 3.0, 1e300, DBL_MAX, HUGE_VAL};
    static const double as[] = {0.5, 0.7, 0.99, 1.0};
    size_t i, j;
    for (j = 0; j < sizeof as / sizeof as[0]; ++j) {
        const double a = as[j];
        const float af = (float)a;
        for (i = 0; i < sizeof xs / sizeof xs[0]; ++i) {
            const double x = xs[i];
            const double want = a == 1.0 ? 1.0 : (x == 0 ? HUGE_VAL : (isinf(x) ? 0.0 : -1.0));
            if (want >= 0) {
                CHECK(hd_vpow1(x, a) == want, "x = %g, alpha = %g: %g", x, a, hd_vpow1(x, a));
                if (x == 0 || isinf(x) || a == 1.0)
                    CHECK(hd_lpowf1((float)x, af) == (float)want, "float x = %g, alpha = %g", x,
                          a);
            }
        }
        CHECK(hd_vpow1(1.0, a) == 1.0, "x = 1, alpha = %g", a);
        CHECK(hd_lpowf1(1.0f, af) == 1.0f, "float x = 1, alpha = %g", a);
        CHECK(a == 1.0 ? hd_vpow1(NAN, a) == 1.0 : isnan(hd_vpow1(NAN, a)), "NaN, alpha = %g", a);
        CHECK(a == 1.0 ? hd_lpowf1(NAN, af) == 1.0f : isnan(hd_lpowf1(NAN, af)),
              "float NaN, alpha = %g", a);
    }
    /* alpha = 0.5 is 1/sqrt(x) */
    CHECK(fabs(hd_vpow1(2.0, 0.5) * sqrt(2.0) - 1.0) <= VPOW_TOL64, "1/sqrt(2)");
}

/* The group loop (group_impl.h: the power lane by lane, vectorised, possibly
 * another instruction set chosen at load time) gives bitwise the one-channel
 * results, through the public API: 8 E2D channels over samples whose errors
 * hit the power's special inputs (e = 0 from repeated samples, subnormal and
 * huge errors, alpha = 1 and 0.5), process_multi against one process call
 * per channel. */
#define GROUP_N 4000
static void check_group_bitwise(void)
{
    static double y[8 * GROUP_N], a1[8 * GROUP_N], a2[8 * GROUP_N], b1[GROUP_N], b2[GROUP_N];
    hd_diff_f64 multi[8], one;
    int c, k, bad = 0;
    for (c = 0; c < 8; ++c) {
        const double al = c == 0 ? 1.0 : (c == 1 ? 0.5 : 0.5 + 0.5 * hd_uniform());
        hd_params_f64 p = hd_p64(HD_METHOD_E2D, 1e-3, 1.0 + 10 * hd_uniform(), 1.0, 1.0, al, 0.0);
        CHECK(hd_diff_f64_init(&multi[c], &p) == HD_OK, "init");
    }
    for (k = 0; k < GROUP_N; ++k)
        for (c = 0; c < 8; ++c) {
            const double u = hd_uniform();
            double v;
            if (u < 0.2 && k > 0)
                v = y[(k - 1) * 8 + c]; /* repeated: e = 0 when z1 caught up */
            else if (u < 0.3)
                v = DENORM_MIN64 * (double)(int)(1 + 1000 * hd_uniform());
            else if (u < 0.35)
                v = hd_uniform() < 0.5 ? DBL_MAX : -DBL_MAX; /* e overflows: saturated steps */
            else
                v = ldexp(hd_uniform() - 0.5, (int)(hd_uniform() * 200.0) - 100);
            y[k * 8 + c] = v;
        }
    hd_diff_f64_process_multi(multi, 8, y, 1, 8, a1, a2, 1, 8, GROUP_N);
    for (c = 0; c < 8; ++c) {
        int j;
        one = multi[c];
        CHECK(hd_diff_f64_init(&one, &one.p) == HD_OK, "init one");
        for (k = 0; k < GROUP_N; ++k)
            b1[k] = y[k * 8 + c];
        hd_diff_f64_process(&one, b1, b1, b2, GROUP_N);
        for (j = 0; j < GROUP_N; ++j)
            bad += !hd_same64(a1[j * 8 + c], b1[j]) || !hd_same64(a2[j * 8 + c], b2[j]);
        CHECK(one.diag.steps == multi[c].diag.steps &&
                  one.diag.saturated == multi[c].diag.saturated,
              "channel %d: counters differ", c);
    }
    /* alpha = 1 follows the +-DBL_MAX jumps: e overflows, the redo runs */
    CHECK(multi[0].diag.saturated > 0, "channel 0: no saturated step tested");
    CHECK(bad == 0, "group loop: %d values differ from one process call per channel", bad);
}

int main(void)
{
    check_specials();
    check_group_bitwise();
    check_double_sweep();
    check_float_libm();
    return hd_test_done("test_vpow");
}
