/*
 * Template of one flavour of the single-differentiator API (homodiff.h,
 * homodiff_flavour.h). Included by diff.c once per flavour after hd_real.h.
 * The recursions live in the family templates included here; this file does
 * validation, the default start, the rejection rule, the fast path with the
 * saturating redo, and the counters.
 */
#include "kernel_common_impl.h"
#include "explicit_impl.h"
#include "implicit_impl.h"
#include "semi_implicit_impl.h"
#include "projector_impl.h"

static inline int HD_L(hd_positive)(HD_T x)
{
    return x > 0 && x <= HD_TMAX; /* (0, inf), finite; false for NaN */
}

/* Parameter checks in the documented order: method, h, lambda1, lambda2,
 * mu, alpha, theta; unused parameters are not looked at. */
static hd_status HD_L(hd_validate)(const HD_TYPE(params) *p)
{
    hd_method m = p->method;
    if ((unsigned)m >= HD_METHOD_COUNT)
        return HD_ERR_METHOD;
    if (!HD_L(hd_positive)(p->h))
        return HD_ERR_H;
    if (hd_method_uses_gains(m)) {
        if (!HD_L(hd_positive)(p->lambda1))
            return HD_ERR_LAMBDA1;
        if (!HD_L(hd_positive)(p->lambda2))
            return HD_ERR_LAMBDA2;
        if (!HD_L(hd_positive)(p->mu))
            return HD_ERR_MU;
        if (!(p->alpha >= HD_C(0.5) && p->alpha <= HD_C(1.0)))
            return HD_ERR_ALPHA;
    }
    if (hd_method_uses_theta(m)) {
        if (!(p->theta >= 0 && p->theta < HD_C(1.0)))
            return HD_ERR_THETA;
    }
    return HD_OK;
}

/* A gain product clamped to the positive normal range [HD_TMIN, HD_TMAX],
 * so that huge or tiny valid parameters give neither inf nor 0. */
static inline HD_T HD_L(hd_gain)(HD_T x)
{
    x = HD_L(hd_clamp)(x);
    return x < HD_TMIN ? HD_TMIN : x;
}

static void HD_L(hd_fresh)(HD_TYPE(diff) *s)
{
    s->z1 = s->z2 = s->eps = s->gap = 0;
    s->started = 0;
    s->diag.steps = s->diag.inside_sd = s->diag.inside_sd2 = 0;
    s->diag.rejected = s->diag.saturated = 0;
}

hd_status HD_FN(diff, init)(HD_TYPE(diff) *state, const HD_TYPE(params) *params)
{
    HD_TYPE(diff) s;
    hd_status st;
    if (state == 0 || params == 0)
        return HD_ERR_NULL;
    st = HD_L(hd_validate)(params);
    if (st != HD_OK)
        return st;
    s.p = *params;
    if (hd_method_uses_gains(s.p.method)) {
        s.k1 = HD_L(hd_gain)(s.p.lambda1 * s.p.mu);                     /* k1 = lambda1 mu   */
        s.k2 = HD_L(hd_gain)(HD_L(hd_clamp)(s.p.lambda2 * s.p.mu) * s.p.mu); /* k2 = lambda2 mu^2 */
    } else {
        s.k1 = s.k2 = 0;
    }
    HD_L(hd_fresh)(&s);
    *state = s;
    return HD_OK;
}

hd_status HD_FN(diff, reset)(HD_TYPE(diff) *state)
{
    if (state == 0)
        return HD_ERR_NULL;
    HD_L(hd_fresh)(state);
    return HD_OK;
}

hd_status HD_FN(diff, set_state)(HD_TYPE(diff) *state, HD_T z1, HD_T z2, HD_T eps)
{
    if (state == 0)
        return HD_ERR_NULL;
    if (!(isfinite(z1) && isfinite(z2) && isfinite(eps)))
        return HD_ERR_STATE;
    state->z1 = z1;
    state->z2 = z2;
    state->eps = eps;
    state->started = 1;
    return HD_OK;
}

/* One accepted step of the method, with the saturation flag. */
static inline void HD_L(hd_kernel)(const HD_TYPE(diff) *s, HD_T y, HD_T h, int sat,
                                   HD_L(hd_next) *o)
{
    switch (s->p.method) {
    case HD_METHOD_E2D: HD_L(hd_k_e2d)(s, y, h, sat, o); break;
    case HD_METHOD_IMPLICIT: HD_L(hd_k_implicit)(s, y, h, sat, o); break;
    case HD_METHOD_SIDES: HD_L(hd_k_sides)(s, y, h, sat, o); break;
    case HD_METHOD_SIDL: HD_L(hd_k_sidl)(s, y, h, sat, o); break;
    case HD_METHOD_SIDP:
    case HD_METHOD_SIDMP:
    case HD_METHOD_SIHD1:
    case HD_METHOD_SIHD2: HD_L(hd_k_projector)(s, y, h, sat, o); break;
    case HD_METHOD_BD:
    default: HD_L(hd_k_bd)(s, y, h, sat, o); break;
    }
}

/* Output of a rejected sample: the prediction (z1 + gap z2, z2), NaN before
 * the first accepted sample. */
static hd_status HD_L(hd_reject)(HD_TYPE(diff) *s, hd_status why, HD_T *z1_out, HD_T *z2_out)
{
    HD_T p1 = (HD_T)NAN, p2 = (HD_T)NAN;
    s->diag.rejected++;
    if (s->started) {
        p1 = HD_L(hd_clamp)(s->z1 + s->gap * s->z2);
        p2 = s->z2;
    }
    if (z1_out)
        *z1_out = p1;
    if (z2_out)
        *z2_out = p2;
    return why;
}

/* One sample with period h_k (already known valid when dt = 0). */
static inline hd_status HD_L(hd_step)(HD_TYPE(diff) *s, HD_T y, HD_T h_k, int dt,
                                      HD_T *z1_out, HD_T *z2_out)
{
    HD_L(hd_next) n;
    HD_T h;
    int h_ok = !dt || HD_L(hd_positive)(h_k);
    if (!isfinite(y)) {
        if (s->started && h_ok)
            s->gap = HD_L(hd_clamp)(s->gap + h_k); /* estimate at this sample's time */
        return HD_L(hd_reject)(s, HD_REJECTED_SAMPLE, z1_out, z2_out);
    }
    if (!s->started) {
        /* Default start: z1 = y0, z2 = 0, eps = 0; the period is ignored. */
        s->z1 = y;
        s->z2 = s->eps = s->gap = 0;
        s->started = 1;
        h = s->p.h;
    } else if (!h_ok) {
        return HD_L(hd_reject)(s, HD_REJECTED_PERIOD, z1_out, z2_out);
    } else {
        h = s->gap == 0 ? h_k : h_k + s->gap;
    }
    HD_L(hd_kernel)(s, y, h, 0, &n);
    if (!(isfinite(n.z1) && isfinite(n.z2) && isfinite(n.eps))) {
        HD_L(hd_kernel)(s, y, HD_L(hd_clamp)(h), 1, &n);
        s->diag.saturated++;
    }
    s->z1 = n.z1;
    s->z2 = n.z2;
    s->eps = n.eps;
    s->gap = 0;
    s->diag.steps++;
    s->diag.inside_sd += (uint64_t)(n.in1 != 0);
    s->diag.inside_sd2 += (uint64_t)(n.in1 && n.in2);
    if (z1_out)
        *z1_out = n.z1;
    if (z2_out)
        *z2_out = n.z2;
    return HD_OK;
}

hd_status HD_FN(diff, step)(HD_TYPE(diff) *state, HD_T y, HD_T *z1_out, HD_T *z2_out)
{
    if (state == 0)
        return HD_ERR_NULL;
    return HD_L(hd_step)(state, y, state->p.h, 0, z1_out, z2_out);
}

hd_status HD_FN(diff, step_dt)(HD_TYPE(diff) *state, HD_T y, HD_T h_k,
                               HD_T *z1_out, HD_T *z2_out)
{
    if (state == 0)
        return HD_ERR_NULL;
    return HD_L(hd_step)(state, y, h_k, 1, z1_out, z2_out);
}

hd_status HD_FN(diff, process)(HD_TYPE(diff) *state, const HD_T *y,
                               HD_T *z1_out, HD_T *z2_out, size_t n)
{
    hd_status last = HD_OK;
    size_t i;
    if (state == 0 || (y == 0 && n > 0))
        return HD_ERR_NULL;
    for (i = 0; i < n; ++i) {
        HD_T v1, v2;
        hd_status st = HD_L(hd_step)(state, y[i], state->p.h, 0, &v1, &v2);
        if (st != HD_OK)
            last = st;
        if (z1_out)
            z1_out[i] = v1;
        if (z2_out)
            z2_out[i] = v2;
    }
    return last;
}

hd_status HD_FN(diff, process_dt)(HD_TYPE(diff) *state, const HD_T *y, const HD_T *h,
                                  HD_T *z1_out, HD_T *z2_out, size_t n)
{
    hd_status last = HD_OK;
    size_t i;
    if (state == 0 || ((y == 0 || h == 0) && n > 0))
        return HD_ERR_NULL;
    for (i = 0; i < n; ++i) {
        HD_T v1, v2;
        hd_status st = HD_L(hd_step)(state, y[i], h[i], 1, &v1, &v2);
        if (st != HD_OK)
            last = st;
        if (z1_out)
            z1_out[i] = v1;
        if (z2_out)
            z2_out[i] = v2;
    }
    return last;
}
