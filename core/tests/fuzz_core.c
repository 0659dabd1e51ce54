/*
 * libFuzzer target of the core: random parameters (valid ranges including
 * their extremes, and raw bit patterns that init must refuse without
 * touching the state), random samples (finite, NaN, inf, huge, tiny, raw
 * bits), random periods (valid, zero, negative, NaN, inf, huge, tiny), both
 * flavours, single differentiators and cascades. Asserts after every call:
 * the state stays finite, rejected calls leave the estimate untouched and
 * output the prediction, the counters add up. A second body runs a few
 * channels (one method, random gains) through process_multi(_dt), interleaved,
 * and requires bitwise the outputs, states, counters and status of one step
 * call per sample and channel. Two more bodies do the same for the
 * arbitrary-order family (hd_ndiff, FUZZ_FAMILY), both flavours.
 *
 *   clang -fsanitize=fuzzer,address,undefined (core/run-tests.sh builds it)
 */
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "homodiff/homodiff.h"

typedef struct rd {
    const uint8_t *p;
    size_t n;
} rd;

static uint8_t u8(rd *r)
{
    uint8_t v = 0;
    if (r->n) {
        v = *r->p++;
        r->n--;
    }
    return v;
}

static uint64_t u64(rd *r)
{
    uint64_t v = 0;
    int i;
    for (i = 0; i < 8; ++i)
        v = (v << 8) | u8(r);
    return v;
}

static double unit(rd *r) { return (double)(u64(r) >> 11) * (1.0 / 9007199254740992.0); }

static double raw64(rd *r)
{
    uint64_t b = u64(r);
    double d;
    memcpy(&d, &b, sizeof d);
    return d;
}

/* A positive parameter: typical, log-uniform over the whole range, or an
 * extreme; top == the flavour's largest finite value. */
static double positive(rd *r, double top, double bottom)
{
    switch (u8(r) % 6) {
    case 0: return exp(log(bottom) + (log(top) - log(bottom)) * unit(r)) * (1 - 1e-15);
    case 1: return top;
    case 2: return bottom;
    case 3: return 1.0;
    default: return pow(10.0, -4.0 + 8.0 * unit(r));
    }
}

static double alpha_of(rd *r)
{
    switch (u8(r) % 6) {
    case 0: return 0.5;
    case 1: return 1.0;
    case 2: return 0.5 + 1e-7 * unit(r);
    case 3: return 1.0 - 1e-7 * unit(r);
    default: return 0.5 + 0.5 * unit(r);
    }
}

static double theta_of(rd *r)
{
    switch (u8(r) % 4) {
    case 0: return 0.0;
    case 1: return 0.9999999 + 1e-8 * unit(r);
    default: return 0.999 * unit(r);
    }
}

static double sample(rd *r, double top)
{
    switch (u8(r) % 10) {
    case 0: return (double)NAN;
    case 1: return HUGE_VAL;
    case 2: return -HUGE_VAL;
    case 3: return (u8(r) & 1 ? 1 : -1) * top * unit(r);
    case 4: return (u8(r) & 1 ? 1 : -1) * 1e-30 * unit(r);
    case 5: {
        return raw64(r);
    }
    default: return 10.0 * (unit(r) - 0.5);
    }
}

static double period(rd *r, double h, double top)
{
    switch (u8(r) % 10) {
    case 0: return 0.0;
    case 1: return -h;
    case 2: return (double)NAN;
    case 3: return HUGE_VAL;
    case 4: return top;
    case 5: return h * 1e-20;
    default: return h * (0.5 + unit(r));
    }
}

/* Finite values beyond the flavour's range are clamped to it before the
 * conversion (an out-of-range double -> float conversion is undefined). */
static double fit(double v, double top)
{
    if (isfinite(v) && fabs(v) > top)
        return v > 0 ? top : -top;
    return v;
}

#define REQUIRE(c)     \
    do {               \
        if (!(c))      \
            abort();   \
    } while (0)

/* The fuzzing body for one flavour, written once as a template. */
#define FUZZ_FLAVOUR(T, S, TMAX, TMIN)                                                          \
    static void fuzz_##S(rd *r)                                                                 \
    {                                                                                           \
        hd_params_##S ps[HD_CASCADE_MAX_STAGES];                                                \
        hd_cascade_##S c, before;                                                               \
        unsigned k = 1 + u8(r) % HD_CASCADE_MAX_STAGES, j;                                      \
        int use_cascade = u8(r) & 1, steps = 0;                                                 \
        uint64_t calls = 0;                                                                     \
        double h = fit(positive(r, TMAX, TMIN), TMAX);                                                     \
        for (j = 0; j < k; ++j) {                                                               \
            ps[j].method = (hd_method)(u8(r) % HD_METHOD_COUNT);                                \
            ps[j].h = (T)h;                                                                     \
            ps[j].lambda1 = (T)fit(positive(r, TMAX, TMIN), TMAX);                                         \
            ps[j].lambda2 = (T)fit(positive(r, TMAX, TMIN), TMAX);                                         \
            ps[j].mu = (T)fit(positive(r, TMAX, TMIN), TMAX);                                              \
            ps[j].alpha = (T)alpha_of(r);                                                       \
            ps[j].theta = (T)theta_of(r);                                                       \
            if (ps[j].alpha < (T)0.5) ps[j].alpha = (T)0.5;                                     \
            if (ps[j].theta >= (T)1) ps[j].theta = 0;                                           \
        }                                                                                       \
        if (!use_cascade)                                                                       \
            k = 1;                                                                              \
        /* a raw-bits parameter: init either accepts or refuses untouched */                    \
        if (u8(r) % 4 == 0) {                                                                   \
            hd_params_##S bad = ps[0];                                                          \
            double v = raw64(r);                                                                \
            hd_status st;                                                                       \
            T tv = (T)fit(v, TMAX);                            \
            switch (u8(r) % 6) {                                                                \
            case 0: bad.h = tv; break;                                                          \
            case 1: bad.lambda1 = tv; break;                                                    \
            case 2: bad.lambda2 = tv; break;                                                    \
            case 3: bad.mu = tv; break;                                                         \
            case 4: bad.alpha = tv; break;                                                      \
            default: bad.theta = tv; break;                                                     \
            }                                                                                   \
            memset(&c, 0x3C, sizeof c);                                                         \
            before = c;                                                                         \
            st = hd_cascade_##S##_init(&c, &bad, 1);                                            \
            REQUIRE(st == HD_OK || (st < 0 && memcmp(&c, &before, sizeof c) == 0));             \
        }                                                                                       \
        REQUIRE(hd_cascade_##S##_init(&c, ps, k) == HD_OK);                                     \
        while (r->n > 0 && steps < 4096) {                                                      \
            T out[HD_CASCADE_MAX_STAGES + 1];                                                   \
            T y = (T)fit(sample(r, TMAX), TMAX);                                                           \
            int dt = u8(r) & 1;                                                                 \
            T hk = (T)fit(period(r, h, TMAX), TMAX);                                                       \
            hd_status st;                                                                       \
            before = c;                                                                         \
            st = dt ? hd_cascade_##S##_step_dt(&c, y, hk, out) : hd_cascade_##S##_step(&c, y, out); \
            ++calls;                                                                            \
            ++steps;                                                                            \
            REQUIRE(st == HD_OK || st == HD_REJECTED_SAMPLE || st == HD_REJECTED_PERIOD);       \
            for (j = 0; j < k; ++j) {                                                           \
                const hd_diff_##S *d = &c.stage[j], *b = &before.stage[j];                      \
                REQUIRE(isfinite(d->z1) && isfinite(d->z2) && isfinite(d->eps));                \
                REQUIRE(isfinite(d->gap) && d->gap >= 0);                                       \
                REQUIRE(d->diag.steps + d->diag.rejected == calls);                             \
                REQUIRE(d->diag.inside_sd2 <= d->diag.inside_sd);                               \
                REQUIRE(d->diag.inside_sd <= d->diag.steps);                                    \
                REQUIRE(d->diag.saturated <= d->diag.steps);                                    \
                REQUIRE(hd_method_has_projector(d->p.method) || d->diag.inside_sd == 0);        \
                if (st != HD_OK) {                                                              \
                    REQUIRE(memcmp(&d->z1, &b->z1, sizeof d->z1) == 0);                         \
                    REQUIRE(memcmp(&d->z2, &b->z2, sizeof d->z2) == 0);                         \
                    REQUIRE(memcmp(&d->eps, &b->eps, sizeof d->eps) == 0);                      \
                    REQUIRE(d->diag.rejected == b->diag.rejected + 1);                          \
                    REQUIRE(b->started ? out[j + 1] == d->z2 : isnan(out[j + 1]));              \
                } else {                                                                        \
                    REQUIRE(d->started && d->gap == 0 && isfinite(out[j + 1]));                 \
                }                                                                               \
            }                                                                                   \
            if (st == HD_OK && c.stage[0].p.method == HD_METHOD_BD)                             \
                REQUIRE(out[0] == y);                                                           \
        }                                                                                       \
        REQUIRE(hd_cascade_##S##_reset(&c) == HD_OK && !c.stage[0].started);                    \
    }

FUZZ_FLAVOUR(double, f64, DBL_MAX, DBL_MIN)
FUZZ_FLAVOUR(float, f32, FLT_MAX, FLT_MIN)

#define SAME(a, b) (memcmp(&(a), &(b), sizeof(a)) == 0)
/* process_multi(_dt) against per-sample steps, for one flavour. */
#define FUZZ_MULTI(T, S, TMAX, TMIN)                                                            \
    static void fuzz_multi_##S(rd *r)                                                           \
    {                                                                                           \
        enum { NCM = 3, NM = 96 };                                                              \
        T y[NCM * NM], hk[NM], z1[NCM * NM], z2[NCM * NM];                                      \
        hd_diff_##S a[NCM], b[NCM];                                                             \
        hd_params_##S p;                                                                        \
        hd_status st, want = HD_OK;                                                             \
        const double h = fit(positive(r, TMAX, TMIN), TMAX);                                    \
        const int dt = u8(r) & 1;                                                               \
        size_t c, i;                                                                            \
        p.method = (hd_method)(u8(r) % HD_METHOD_COUNT);                                        \
        p.h = (T)h;                                                                             \
        for (c = 0; c < NCM; ++c) {                                                             \
            p.lambda1 = (T)fit(positive(r, TMAX, TMIN), TMAX);                                  \
            p.lambda2 = (T)fit(positive(r, TMAX, TMIN), TMAX);                                  \
            p.mu = (T)fit(positive(r, TMAX, TMIN), TMAX);                                       \
            p.alpha = (T)alpha_of(r);                                                           \
            p.theta = (T)theta_of(r);                                                           \
            if (p.alpha < (T)0.5) p.alpha = (T)0.5;                                             \
            if (p.theta >= (T)1) p.theta = 0;                                                   \
            REQUIRE(hd_diff_##S##_init(&a[c], &p) == HD_OK);                                    \
            REQUIRE(hd_diff_##S##_init(&b[c], &p) == HD_OK);                                    \
        }                                                                                       \
        for (i = 0; i < NM; ++i) {                                                              \
            hk[i] = (T)fit(period(r, h, TMAX), TMAX);                                           \
            for (c = 0; c < NCM; ++c)                                                           \
                y[i * NCM + c] = (T)fit(sample(r, TMAX), TMAX);                                 \
        }                                                                                       \
        st = dt ? hd_diff_##S##_process_multi_dt(a, NCM, y, 1, NCM, hk, z1, z2, 1, NCM, NM)    \
                : hd_diff_##S##_process_multi(a, NCM, y, 1, NCM, z1, z2, 1, NCM, NM);          \
        for (i = 0; i < NM; ++i)                                                                \
            for (c = 0; c < NCM; ++c) {                                                         \
                T v1, v2;                                                                       \
                hd_status s2 = dt ? hd_diff_##S##_step_dt(&b[c], y[i * NCM + c], hk[i], &v1, &v2) \
                                  : hd_diff_##S##_step(&b[c], y[i * NCM + c], &v1, &v2);        \
                if (s2 != HD_OK)                                                                \
                    want = s2;                                                                  \
                REQUIRE(SAME(v1, z1[i * NCM + c]) && SAME(v2, z2[i * NCM + c]));               \
            }                                                                                   \
        REQUIRE(st == want);                                                                    \
        for (c = 0; c < NCM; ++c)                                                               \
            REQUIRE(SAME(a[c].z1, b[c].z1) && SAME(a[c].z2, b[c].z2) &&                         \
                    SAME(a[c].eps, b[c].eps) && SAME(a[c].gap, b[c].gap) &&                     \
                    a[c].started == b[c].started && SAME(a[c].diag, b[c].diag));                \
    }

FUZZ_MULTI(double, f64, DBL_MAX, DBL_MIN)
FUZZ_MULTI(float, f32, FLT_MAX, FLT_MIN)

/* The arbitrary-order family: random scheme, order, n_filter, alpha in
 * [n/(n+1), 1] (and its extremes), gains, theta, flags, r, samples and
 * periods. After every call: the state is finite, a rejected call leaves
 * z and w untouched, the counters add up; a copy of the same channel run
 * by process_multi(_dt) in a planar block of 2 channels equals the steps
 * bitwise; with the nominal period, so does a copy run by process_dt with
 * that period in every sample (the full rule, never the hot path of
 * family_impl.h: euler, taylor, sihd, filtering), w and counters included.
 * FT: flavour type, S: suffix. */
#define FUZZ_FAMILY(FT, S, TOP, BOTTOM)                                                   \
    static void fuzz_family_##S(rd *r)                                                   \
    {                                                                                    \
        hd_nparams_##S p;                                                                \
        hd_ndiff_##S d, m[2], full;                                                      \
        FT ys[64], hs[64], hc[64], out[HD_MAX_STATES][128];                              \
        FT *ptr[HD_MAX_STATES];                                                          \
        unsigned i, n, N, calls = 0;                                                     \
        int k, use_dt = u8(r) & 1, len = 1 + u8(r) % 64;                                 \
        memset(&p, 0, sizeof p);                                                         \
        p.scheme = (hd_scheme)(u8(r) % (HD_SCHEME_COUNT + 1));                           \
        p.order = u8(r) % (HD_MAX_ORDER + 2);                                            \
        p.n_filter = u8(r) % 4;                                                          \
        p.h = (FT)positive(r, TOP, BOTTOM);                                              \
        n = p.order < 1 ? 1 : p.order;                                                   \
        p.alpha = (FT)(u8(r) % 4 == 0 ? (double)n / (n + 1)                              \
                                      : (double)n / (n + 1) + unit(r) / (n + 1));        \
        if (u8(r) % 8 == 0)                                                              \
            p.alpha = (FT)raw64(r);                                                      \
        for (i = 0; i < HD_MAX_STATES; ++i)                                              \
            p.gains[i] = (FT)positive(r, TOP, BOTTOM);                                   \
        p.theta = (FT)theta_of(r);                                                       \
        p.flags = u8(r) % 3 == 0 ? 0 : 1;                                                \
        p.r = (FT)positive(r, TOP, BOTTOM);                                              \
        memset(&d, 0x5a, sizeof d);                                                      \
        {                                                                                \
            hd_ndiff_##S before = d;                                                     \
            if (hd_ndiff_##S##_init(&d, &p) != HD_OK) {                                  \
                REQUIRE(memcmp(&before, &d, sizeof d) == 0);                             \
                return;                                                                  \
            }                                                                            \
        }                                                                                \
        N = d.p.n_filter;                                                                \
        m[0] = d;                                                                        \
        m[1] = d;                                                                        \
        full = d;                                                                        \
        for (k = 0; k < len; ++k) {                                                      \
            FT v[HD_MAX_STATES], z0[HD_MAX_STATES];                                      \
            hd_status st;                                                                \
            ys[k] = (FT)fit(sample(r, TOP), TOP);                                        \
            hs[k] = (FT)fit(period(r, (double)p.h, TOP), TOP);                           \
            memcpy(z0, d.z, sizeof z0);                                                  \
            st = use_dt ? hd_ndiff_##S##_step_dt(&d, ys[k], hs[k], v)                    \
                        : hd_ndiff_##S##_step(&d, ys[k], v);                             \
            ++calls;                                                                     \
            for (i = 0; i <= d.p.order; ++i) {                                           \
                REQUIRE(isfinite(d.z[i]));                                               \
                out[i][k] = v[i];                                                        \
            }                                                                            \
            for (i = 0; i < N; ++i)                                                      \
                REQUIRE(isfinite(d.w[i]));                                               \
            if (st != HD_OK)                                                             \
                REQUIRE(memcmp(z0, d.z, sizeof z0) == 0);                                \
            REQUIRE(d.diag.steps + d.diag.rejected == calls);                            \
            for (i = 1; i <= d.p.order; ++i)                                             \
                REQUIRE(d.diag.inside[i] <= d.diag.inside[i - 1]);                       \
        }                                                                                \
        for (i = 0; i < HD_MAX_STATES; ++i)                                              \
            ptr[i] = i <= d.p.order ? out[i] + 64 : 0;                                   \
        if (use_dt)                                                                      \
            hd_ndiff_##S##_process_multi_dt(m, 1, ys, 0, 1, hs, ptr, 0, 1, (size_t)len);  \
        else                                                                             \
            hd_ndiff_##S##_process_multi(m, 1, ys, 0, 1, ptr, 0, 1, (size_t)len);        \
        for (k = 0; k < len; ++k)                                                        \
            for (i = 0; i <= d.p.order; ++i)                                             \
                REQUIRE(memcmp(&out[i][k], &out[i][64 + k], sizeof(FT)) == 0);           \
        REQUIRE(memcmp(m[0].z, d.z, sizeof d.z) == 0);                                   \
        REQUIRE(memcmp(m[0].w, d.w, sizeof d.w) == 0);                                   \
        REQUIRE(m[0].diag.steps == d.diag.steps && m[0].diag.rejected == d.diag.rejected); \
        if (!use_dt) {                                                                   \
            for (k = 0; k < len; ++k)                                                    \
                hc[k] = d.p.h;                                                           \
            hd_ndiff_##S##_process_dt(&full, ys, hc, ptr, (size_t)len);                  \
            for (k = 0; k < len; ++k)                                                    \
                for (i = 0; i <= d.p.order; ++i)                                         \
                    REQUIRE(memcmp(&out[i][k], &out[i][64 + k], sizeof(FT)) == 0);       \
            REQUIRE(memcmp(full.z, d.z, sizeof d.z) == 0);                               \
            REQUIRE(memcmp(full.w, d.w, sizeof d.w) == 0);                               \
            REQUIRE(memcmp(&full.diag, &d.diag, sizeof d.diag) == 0);                    \
        }                                                                                \
    }
FUZZ_FAMILY(double, f64, DBL_MAX, DBL_MIN)
FUZZ_FAMILY(float, f32, FLT_MAX, FLT_MIN)

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    rd r;
    r.p = data;
    r.n = size;
    switch (u8(&r) % 6) {
    case 0: fuzz_f64(&r); break;
    case 1: fuzz_f32(&r); break;
    case 2: fuzz_multi_f64(&r); break;
    case 3: fuzz_multi_f32(&r); break;
    case 4: fuzz_family_f64(&r); break;
    default: fuzz_family_f32(&r); break;
    }
    return 0;
}
