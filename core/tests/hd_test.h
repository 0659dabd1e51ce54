/* Tiny test helper for the core's C tests (tests may use stdio; the core
 * may not). Every CHECK counts; main returns hd_test_done(). */
#ifndef HD_TEST_H
#define HD_TEST_H

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "homodiff/homodiff.h"

static long hd_checks_, hd_failures_;

#define CHECK(cond, ...)                                                        \
    do {                                                                        \
        ++hd_checks_;                                                           \
        if (!(cond)) {                                                          \
            if (++hd_failures_ <= 50) {                                         \
                fprintf(stderr, "%s:%d: CHECK(%s) failed: ", __FILE__, __LINE__, \
                        #cond);                                                 \
                fprintf(stderr, __VA_ARGS__);                                   \
                fputc('\n', stderr);                                            \
            }                                                                   \
        }                                                                       \
    } while (0)

/* |a - b| <= tol * max(1, |b|): the comparison scale of the reference
 * vectors (relative for large values, absolute near zero). */
static inline int hd_close(double a, double b, double tol)
{
    double scale = fabs(b) > 1.0 ? fabs(b) : 1.0;
    if (isnan(a) || isnan(b))
        return isnan(a) && isnan(b);
    if (isinf(a) || isinf(b))
        return a == b;
    return fabs(a - b) <= tol * scale;
}

/* Same bits (NaN == NaN); for "bitwise equal" properties. */
static inline int hd_same64(double a, double b) { return memcmp(&a, &b, sizeof a) == 0; }
static inline int hd_same32(float a, float b) { return memcmp(&a, &b, sizeof a) == 0; }

static inline int hd_test_done(const char *name)
{
    printf("%s: %ld checks, %ld failures\n", name, hd_checks_, hd_failures_);
    return hd_failures_ != 0;
}

/* Deterministic generator for test data (xorshift64*). */
static unsigned long long hd_rng_ = 0x9E3779B97F4A7C15ULL;
static inline double hd_uniform(void)
{
    hd_rng_ ^= hd_rng_ >> 12;
    hd_rng_ ^= hd_rng_ << 25;
    hd_rng_ ^= hd_rng_ >> 27;
    return (double)((hd_rng_ * 2685821657736338717ULL) >> 11) * (1.0 / 9007199254740992.0);
}

static const hd_method hd_all_methods[HD_METHOD_COUNT] = {
    HD_METHOD_BD, HD_METHOD_E2D, HD_METHOD_IMPLICIT, HD_METHOD_SIDES, HD_METHOD_SIDL,
    HD_METHOD_SIDP, HD_METHOD_SIDMP, HD_METHOD_SIHD1, HD_METHOD_SIHD2
};

static inline hd_params_f64 hd_p64(hd_method m, double h, double l1, double l2, double mu,
                            double alpha, double theta)
{
    hd_params_f64 p;
    p.method = m;
    p.h = h;
    p.lambda1 = l1;
    p.lambda2 = l2;
    p.mu = mu;
    p.alpha = alpha;
    p.theta = theta;
    return p;
}

/* double -> float without the undefined behaviour of an out-of-range
 * conversion: beyond the float range gives +-inf. */
static inline float hd_f32(double x)
{
    if (x > FLT_MAX)
        return HUGE_VALF;
    if (x < -FLT_MAX)
        return -HUGE_VALF;
    return (float)x;
}

static inline hd_params_f32 hd_p32(const hd_params_f64 *q)
{
    hd_params_f32 p;
    p.method = q->method;
    p.h = hd_f32(q->h);
    p.lambda1 = hd_f32(q->lambda1);
    p.lambda2 = hd_f32(q->lambda2);
    p.mu = hd_f32(q->mu);
    p.alpha = hd_f32(q->alpha);
    p.theta = hd_f32(q->theta);
    return p;
}

#endif
