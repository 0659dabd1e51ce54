/* Implicit Euler ([S] eq. 9, [M] eq. 19): the root solve against bisection
 * over extreme ranges, the closed forms at alpha = 0.5 (set-valued sign,
 * sliding) and alpha = 1 (2x2 linear solve), and every step against the
 * transcription. */
#include "step_compare.h"

/* The core's internal root solver, both flavours. */
#define HD_REAL 64
#include "hd_real.h"
#include "kernel_common_impl.h"
#undef HD_REAL
#define HD_REAL 32
#include "hd_real.h"
#include "kernel_common_impl.h"

#define N_SAMPLES 400
/* Root solve vs bisection to adjacent doubles: both at a few ulps of r. */
#define TOL_ROOT 1e-12
/* Float root vs the double root: a few float ulps (eps_f32 = 1.2e-7). */
#define TOL_ROOT_F32 1e-5

static void test_root(void)
{
    int i, bad = 0, bad32 = 0, tiny_seen = 0;
    for (i = 0; i < 20000; ++i) {
        double B = pow(10.0, -300 + 600 * hd_uniform());
        double c1 = pow(10.0, -30 + 60 * hd_uniform());
        double c2 = (i % 3 == 0) ? 0.0 : pow(10.0, -30 + 60 * hd_uniform());
        double u = hd_uniform();
        double alpha = u < 0.1 ? 0.5 + 1e-9 : (u < 0.2 ? 1.0 - 1e-9 : 0.5 + 0.5 * hd_uniform());
        int tiny;
        double r, ref;
        if (alpha <= 0.5 || alpha >= 1.0)
            continue;
        r = hd_root_f64(B, c1, c2, alpha, &tiny);
        ref = ref_bisect(c1, alpha, c2, 2 * alpha - 1, B);
        if (tiny) {
            /* only allowed when the root is below the normal range */
            ++tiny_seen;
            if (!(ref < 1e-300))
                ++bad;
        } else if (!(fabs(r - ref) <= TOL_ROOT * ref)) {
            if (++bad <= 5)
                CHECK(0, "root B=%g c1=%g c2=%g a=%.12g: %.17g vs %.17g", B, c1, c2, alpha, r, ref);
        }
        if (B > 1e-30 && B < 1e30 && c1 < 1e20 && c2 < 1e20 && alpha > 0.55) {
            float rf = hd_root_f32((float)B, (float)c1, (float)c2, (float)alpha, &tiny);
            double rr = ref_bisect((float)c1, (float)alpha, (float)c2, 2 * (double)(float)alpha - 1,
                                   (float)B);
            if (!tiny && rr > 1e-30 && !(fabs(rf - rr) <= TOL_ROOT_F32 * rr)) {
                if (++bad32 <= 5)
                    CHECK(0, "root f32 B=%g c1=%g c2=%g a=%g: %.9g vs %.9g", B, c1, c2, alpha, rf, rr);
            }
        }
    }
    CHECK(bad == 0, "%d root solves off", bad);
    CHECK(bad32 == 0, "%d float root solves off", bad32);
    printf("root: %d cases below the normal range\n", tiny_seen);
}

static void test_alpha_half(void)
{
    /* b = y - z1 - h z2; with h = 0.5, k2 = 8: h^2 k2 = 2 */
    hd_params_f64 p = hd_p64(HD_METHOD_IMPLICIT, 0.5, 3.0, 8.0, 1.0, 0.5, 0.0);
    hd_diff_f64 d;
    double z1, z2, y;
    hd_diff_f64_init(&d, &p);
    hd_diff_f64_set_state(&d, 1.0, 2.0, 0.0);
    y = 3.5; /* b = 3.5 - 1 - 1 = 1.5 <= 2: sliding, e+ = 0 */
    hd_diff_f64_step(&d, y, &z1, &z2);
    CHECK(z1 == y, "sliding: z1 = y exactly, got %.17g", z1);
    CHECK(z2 == 2.0 + 1.5 / 0.5, "sliding: z2 + b/h, got %.17g", z2);

    hd_diff_f64_set_state(&d, 1.0, 2.0, 0.0);
    y = 2.0 + 2.0 + 6.0; /* b = 8 > 2: sqrt(r) solves s^2 + 1.5 s - 6 = 0 */
    hd_diff_f64_step(&d, y, &z1, &z2);
    {
        double s = (-1.5 + sqrt(1.5 * 1.5 + 24.0)) / 2;
        CHECK(hd_close(z1, y - s * s, 1e-15), "outside: z1 %.17g vs %.17g", z1, y - s * s);
        CHECK(z2 == 2.0 + 0.5 * 8.0, "outside: z2 + h k2 sign(b), got %.17g", z2);
        /* e+ = r solves r + h k1 sqrt(r) + h^2 k2 = |b| */
        CHECK(hd_close((y - z1) + 1.5 * sqrt(y - z1) + 2.0, 8.0, 1e-14), "residual");
    }

    /* on a slow ramp from a matching state the scheme slides every step */
    {
        int i, slid = 0;
        hd_diff_f64_init(&d, &p);
        for (i = 0; i < 100; ++i) {
            double before1 = d.z1, before2 = d.z2;
            double yy = 0.3 * i * p.h, bb = yy - before1 - p.h * before2;
            hd_diff_f64_step(&d, yy, &z1, &z2);
            if (i > 0 && fabs(bb) <= p.h * p.h * 8.0) {
                ++slid;
                CHECK(z1 == yy, "ramp step %d: z1 %.17g != y %.17g", i, z1, yy);
            }
        }
        CHECK(slid == 99, "slid %d of 99 steps", slid);
        CHECK(hd_close(z2, 0.3, 1e-12), "sliding on a ramp gives its slope, got %.17g", z2);
    }
}

static void test_alpha_one(void)
{
    /* 2x2 linear solve of z1+ = z1 + h(z2+ + k1 e+), z2+ = z2 + h k2 e+,
     * e+ = y - z1+, by Cramer's rule on the unknowns (z1+, z2+) */
    hd_params_f64 p = hd_p64(HD_METHOD_IMPLICIT, 0.01, 40.0, 300.0, 1.5, 1.0, 0.0);
    double k1 = 60.0, k2 = 300.0 * 2.25, h = 0.01, z1 = 0.3, z2 = -1.0, y = 0.7;
    /* (1 + h k1) z1+ - h z2+ = z1 + h k1 y ; h k2 z1+ + z2+ = z2 + h k2 y */
    double a11 = 1 + h * k1, a12 = -h, a21 = h * k2, a22 = 1;
    double r1 = z1 + h * k1 * y, r2 = z2 + h * k2 * y, det = a11 * a22 - a12 * a21;
    double x1 = (r1 * a22 - a12 * r2) / det, x2 = (a11 * r2 - a21 * r1) / det, o1, o2;
    hd_diff_f64 d;
    hd_diff_f64_init(&d, &p);
    hd_diff_f64_set_state(&d, z1, z2, 0.0);
    hd_diff_f64_step(&d, y, &o1, &o2);
    CHECK(hd_close(o1, x1, 1e-14) && hd_close(o2, x2, 1e-14), "linear: %.17g %.17g vs %.17g %.17g",
          o1, o2, x1, x2);
}

/* alpha just above 0.5 and |b| << h^2 k2: the root r is far below the
 * smallest double (1e-932 in this case), h k2 r^(2a-1) -> |b|/h, and the
 * step tends to the sliding step of the set-valued alpha = 0.5 closed form,
 * z1+ = y, z2+ = z2 + b/h (checked against a 60-digit solve of the
 * equation in log space: z2+ = 0.5000000000000014666). */
static void test_underflowing_root(void)
{
    hd_params_f64 p = hd_p64(HD_METHOD_IMPLICIT, 0.058981767545347827, 11.594022856823445,
                             34.203766867476261, 1.8245929154574636, 0.50180934101551644, 0);
    hd_params_f64 q = p;
    hd_diff_f64 d, e;
    double z1, z2, w1, w2;
    q.alpha = 0.5;
    hd_diff_f64_init(&d, &p);
    hd_diff_f64_init(&e, &q);
    hd_diff_f64_set_state(&d, 1.1501444671342826, 0.49713855556907749, 0);
    hd_diff_f64_set_state(&e, 1.1501444671342826, 0.49713855556907749, 0);
    hd_diff_f64_step(&d, 1.1796353509069566, &z1, &z2);
    hd_diff_f64_step(&e, 1.1796353509069566, &w1, &w2);
    CHECK(z1 == w1 && hd_close(z2, w2, 1e-15), "alpha -> 0.5+: %.17g %.17g vs %.17g %.17g", z1,
          z2, w1, w2);
}

static void test_against_transcription(void)
{
    static double y[N_SAMPLES];
    int trial;
    for (trial = 0; trial < 60; ++trial) {
        hd_params_f64 p = random_params(HD_METHOD_IMPLICIT);
        make_signal(trial, p.h, y, N_SAMPLES);
        compare_run(&p, y, NULL, N_SAMPLES, "implicit");
    }
}

int main(void)
{
    test_root();
    test_alpha_half();
    test_alpha_one();
    test_underflowing_root();
    test_against_transcription();
    return hd_test_done("test_implicit");
}
