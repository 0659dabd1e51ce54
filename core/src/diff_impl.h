/*
 * Template of one flavour of the single-differentiator API (homodiff.h,
 * homodiff_flavour.h). Included by diff.c once per flavour after hd_real.h.
 * The recursions live in the kernel templates included here (E2D, implicit
 * Euler and SIHD-2 in the family's, at n = 1: seed_member_impl.h); this file
 * does validation, the default start, the rejection rule, the fast path with
 * the saturating redo, and the counters.
 */
#include "hd_select.h"
#include "kernel_common_impl.h"
#include "family_kernel_common_impl.h" /* E2D, implicit Euler, SIHD-2: the family's */
#include "family_taylor_impl.h"        /* kernels at n = 1 (seed_member_impl.h)    */
#include "family_implicit_impl.h"
#include "family_sihd_impl.h"
#include "seed_member_impl.h"
#include "explicit_impl.h"
#include "implicit_impl.h"
#include "semi_implicit_impl.h"
#include "projector_impl.h"
#include "group.h"

static inline int HD_L(hd_positive)(HD_T x)
{
    return x > 0 && x <= HD_TMAX; /* (0, inf), finite; false for NaN */
}

/* Parameter checks in the documented order: method, h, lambda1, lambda2,
 * mu, alpha, theta; unused parameters are not looked at. */
static hd_status HD_L(hd_validate)(const HD_TYPE(params) *p)
{
    hd_method m = p->method;
    if ((unsigned)m >= HD_METHOD_COUNT || !HD_HAS_METHOD(m)) /* not built in: hd_select.h */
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
    HD_L(hd_sd_bounds)(&s, s.p.h); /* SIHD-2's tests for the nominal period */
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

/* One accepted step of the method, with the saturation flag. `method` is a
 * compile-time constant in the block loops (the switch folds away there). */
HD_ALWAYS_INLINE void HD_L(hd_kernel)(hd_method method, const HD_TYPE(diff) *s, HD_T y,
                                      HD_T h, int sat, HD_L(hd_next) *o)
{
    /* a method not built in (hd_select.h: a constant 0) is never reached
     * (its init refuses it): its kernel is not referenced, the outputs only
     * zeroed to keep them defined */
    static const HD_L(hd_next) unreached;
    switch (method) {
    case HD_METHOD_E2D:
        if (HD_HAS_METHOD(HD_METHOD_E2D)) HD_L(hd_k_e2d)(s, y, h, sat, o); else *o = unreached;
        break;
    case HD_METHOD_IMPLICIT:
        if (HD_HAS_METHOD(HD_METHOD_IMPLICIT)) HD_L(hd_k_implicit)(s, y, h, sat, o);
        else *o = unreached;
        break;
    case HD_METHOD_SIDES:
        if (HD_HAS_METHOD(HD_METHOD_SIDES)) HD_L(hd_k_sides)(s, y, h, sat, o); else *o = unreached;
        break;
    case HD_METHOD_SIDL:
        if (HD_HAS_METHOD(HD_METHOD_SIDL)) HD_L(hd_k_sidl)(s, y, h, sat, o); else *o = unreached;
        break;
    case HD_METHOD_SIDP:
    case HD_METHOD_SIDMP:
    case HD_METHOD_SIHD1:
        if (HD_ANY_PROJECTOR) HD_L(hd_k_projector)(method, s, y, h, sat, o); else *o = unreached;
        break;
    case HD_METHOD_SIHD2:
        if (HD_HAS_METHOD(HD_METHOD_SIHD2)) HD_L(hd_k_sihd2)(s, y, h, sat, o);
        else *o = unreached;
        break;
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

/* Commits an accepted step: new state, counters, outputs. */
HD_ALWAYS_INLINE void HD_L(hd_commit)(HD_TYPE(diff) *s, const HD_L(hd_next) *n,
                                      HD_T *z1_out, HD_T *z2_out)
{
    s->z1 = n->z1;
    s->z2 = n->z2;
    s->eps = n->eps;
    s->gap = 0;
    s->diag.steps++;
    s->diag.inside_sd += (uint64_t)(n->in1 != 0);
    s->diag.inside_sd2 += (uint64_t)(n->in1 && n->in2);
    *z1_out = n->z1;
    *z2_out = n->z2;
}

/* The full rule for one sample with period h_k (already known valid when
 * dt = 0): rejection, default start, gap, saturating redo. The hot path
 * below handles the common case itself and comes here for everything else;
 * both compute the same thing, so which one runs never changes a result. */
HD_NOINLINE hd_status HD_L(hd_step_full)(HD_TYPE(diff) *s, HD_T y, HD_T h_k, int dt,
                                         HD_T *z1_out, HD_T *z2_out)
{
    const hd_method method = s->p.method;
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
    HD_L(hd_sd_for)(s, method, h);
    HD_L(hd_kernel)(method, s, y, h, 0, &n);
    if (!(isfinite(n.z1) && isfinite(n.z2) && isfinite(n.eps))) {
        h = HD_L(hd_clamp)(h);
        HD_L(hd_sd_for)(s, method, h);
        HD_L(hd_kernel)(method, s, y, h, 1, &n);
        s->diag.saturated++;
    }
    HD_L(hd_commit)(s, &n, z1_out, z2_out);
    return HD_OK;
}

/* One sample: the hot path (a started state with no pending gap, a finite
 * sample and period, a finite result: the plain recursion, one compare per
 * value) or else the full rule. */
HD_ALWAYS_INLINE hd_status HD_L(hd_step)(HD_TYPE(diff) *s, hd_method method, HD_T y,
                                         HD_T h_k, int dt, HD_T *z1_out,
                                         HD_T *z2_out)
{
    if (s->started & (s->gap == 0) & (HD_FABS(y) <= HD_TMAX) &
        (!dt || HD_L(hd_positive)(h_k))) {
        /* Only SIDL changes eps: for the other methods n.eps is the started
         * state's eps, finite (set_state, the start and SIDL steps keep it
         * so), and gap is already 0; neither is checked nor written again. */
        const int has_eps = method == HD_METHOD_SIDL;
        HD_L(hd_next) n;
        HD_L(hd_sd_for)(s, method, h_k);
        HD_L(hd_kernel)(method, s, y, h_k, 0, &n);
        if ((HD_FABS(n.z1) <= HD_TMAX) & (HD_FABS(n.z2) <= HD_TMAX) &
            (!has_eps || HD_FABS(n.eps) <= HD_TMAX)) {
            s->z1 = n.z1;
            s->z2 = n.z2;
            if (has_eps)
                s->eps = n.eps;
            s->diag.steps++;
            s->diag.inside_sd += (uint64_t)(n.in1 != 0);
            s->diag.inside_sd2 += (uint64_t)(n.in1 && n.in2);
            *z1_out = n.z1;
            *z2_out = n.z2;
            return HD_OK;
        }
    }
    return HD_L(hd_step_full)(s, y, h_k, dt, z1_out, z2_out);
}

/* Backward difference of one channel (docs/methods.md, BD) with the state in
 * locals and the step counter added once at the end: z2 = (y_k - y_{k-1})/h,
 * z1 = y_k. Any other case (not started, gap, bad sample, overflow) goes
 * through hd_step_full with the state written back first, so the results and
 * counters are those of the per-sample rule. y, z1_out, z2_out: strides ys,
 * os (elements); outputs may be NULL. */
static hd_status HD_L(hd_bd_block)(HD_TYPE(diff) *s, const HD_T *y, ptrdiff_t ys,
                                   HD_T *z1_out, HD_T *z2_out, ptrdiff_t os, size_t n)
{
    const HD_T h = s->p.h;
    hd_status last = HD_OK;
    uint64_t hot = 0;
    HD_T z1 = s->z1; /* the only value carried from sample to sample */
    int ready = s->started && s->gap == 0; /* hot path allowed */
    size_t k;
    for (k = 0; k < n; ++k) {
        const HD_T yk = y[(ptrdiff_t)k * ys];
        HD_T v1 = yk, v2 = (yk - z1) / h;
        if (ready & (HD_FABS(yk) <= HD_TMAX) & (HD_FABS(v2) <= HD_TMAX)) {
            z1 = yk;
            s->z2 = v2; /* a store, not a register: keeps the division off the
                           loop-carried chain */
            ++hot;
        } else {
            HD_T w1, w2;
            hd_status st;
            s->z1 = z1;
            st = HD_L(hd_step_full)(s, yk, h, 0, &w1, &w2);
            if (st != HD_OK)
                last = st;
            v1 = w1;
            v2 = w2;
            z1 = s->z1;
            ready = s->started && s->gap == 0;
        }
        if (z1_out)
            z1_out[(ptrdiff_t)k * os] = v1;
        if (z2_out)
            z2_out[(ptrdiff_t)k * os] = v2;
    }
    s->z1 = z1;
    s->diag.steps += hot;
    return last;
}

/* The methods with one power per step and no root solve: the group loop. */
static inline int HD_L(hd_grouped)(hd_method m)
{
    return m == HD_METHOD_E2D || hd_method_has_projector(m);
}

/* Lanes <- states: what a lane keeps for the whole call (lanes past the
 * group's m channels repeat channel 0). */
static void HD_L(hd_lanes_init)(HD_L(hd_lanes) *L, const HD_TYPE(diff) *st, size_t m,
                                hd_method method, ptrdiff_t ycs)
{
    size_t c;
    for (c = 0; c < HD_GROUP; ++c) {
        const HD_TYPE(diff) *s = &st[c < m ? c : 0];
        L->hv[c] = s->p.h;
        L->k1[c] = s->k1;
        L->k2[c] = s->k2;
        L->om[c] = HD_C(1.0) - s->p.theta;
        L->al[c] = s->p.alpha;
        L->g21[c] = hd_method_has_projector(method) ? HD_L(hd_g21)(s) : HD_C(0.0);
        L->sd[c] = L->sd2[c] = 0;
        L->yo[c] = (ptrdiff_t)(c < m ? c : 0) * ycs;
    }
}

/* Lanes <- states: what a step of the states' own rule may change (at the
 * start and after each such step): the estimates and SIHD-2's bounds. */
static void HD_L(hd_lanes_sync)(HD_L(hd_lanes) *L, HD_TYPE(diff) *st, size_t m,
                                hd_method method)
{
    size_t c;
    for (c = 0; c < HD_GROUP; ++c) {
        HD_TYPE(diff) *s = &st[c < m ? c : 0];
        L->z1[c] = s->z1;
        L->z2[c] = s->z2;
        HD_L(hd_sd_for)(s, method, s->p.h); /* SIHD-2: the bounds of p.h */
        L->b1[c] = s->sd_b1;
        L->b2[c] = s->sd_b2;
    }
    L->hb = HD_C(0.0); /* dt: the bounds of the next period are computed */
}

/* States <- lanes: the estimates, and the counters of the `steps` samples
 * stepped by the lanes since the last store. */
static void HD_L(hd_lanes_store)(HD_L(hd_lanes) *L, HD_TYPE(diff) *st, size_t m, size_t steps)
{
    size_t c;
    for (c = 0; c < m; ++c) {
        HD_TYPE(diff) *s = &st[c];
        s->z1 = L->z1[c];
        s->z2 = L->z2[c];
        s->diag.steps += steps;
        s->diag.inside_sd += L->sd[c];
        s->diag.inside_sd2 += L->sd2[c];
        L->sd[c] = L->sd2[c] = 0;
    }
}

/*
 * The time loop of one group of m <= HD_GROUP channels of a grouped method
 * side by side (group.h): the lanes step every sample that is the plain case
 * for all of them (hd_group_steps_*, vectorised over the lanes); any other
 * sample (a channel not started or with a pending gap, a non-finite sample,
 * a bad period, a non-finite result) is stepped by each channel's own
 * hd_step from the states written back (the full rule, with the saturating
 * redo), and the lanes are reloaded. The lanes compute what the one-channel
 * step computes, so every value and counter is the one of one process call
 * per channel. gl, glk: the group's last rejection and its sample.
 */
static void HD_L(hd_run_group)(HD_TYPE(diff) *st, size_t m, hd_method method, int dt,
                               const HD_T *y, ptrdiff_t ycs, ptrdiff_t yts, const HD_T *hk,
                               HD_T *z1o, HD_T *z2o, ptrdiff_t ocs, ptrdiff_t ots, size_t n,
                               hd_status *gl, size_t *glk)
{
    HD_L(hd_lanes) L;
    size_t k = 0, c;
    HD_L(hd_lanes_init)(&L, st, m, method, ycs);
    HD_L(hd_lanes_sync)(&L, st, m, method);
    while (k < n) {
        int ready = 1;
        for (c = 0; c < m; ++c)
            ready &= st[c].started & (st[c].gap == 0);
        if (ready) {
            const ptrdiff_t ok = (ptrdiff_t)k * ots;
            size_t done = HD_L(hd_group_steps)(method, dt, &L, y + (ptrdiff_t)k * yts, yts,
                                               dt ? hk + k : hk, z1o ? z1o + ok : z1o,
                                               z2o ? z2o + ok : z2o, ocs, ots, m, n - k);
            HD_L(hd_lanes_store)(&L, st, m, done);
            k += done;
            if (k == n)
                break;
        }
        /* sample k is not the plain case for every channel: each one's own
         * step (from the states, up to date), then the lanes synced */
        for (c = 0; c < m; ++c) {
            const ptrdiff_t o = (ptrdiff_t)c * ocs + (ptrdiff_t)k * ots;
            HD_TYPE(diff) *s = &st[c];
            HD_T v1, v2;
            hd_status r = HD_L(hd_step)(s, method, y[(ptrdiff_t)c * ycs + (ptrdiff_t)k * yts],
                                        dt ? hk[k] : s->p.h, dt, &v1, &v2);
            if (r != HD_OK) {
                *gl = r;
                *glk = k;
            }
            if (z1o)
                z1o[o] = v1;
            if (z2o)
                z2o[o] = v2;
        }
        HD_L(hd_lanes_sync)(&L, st, m, method);
        ++k;
    }
}

/* The block loop over channels side by side: time outer, channel inner, so
 * that the independent recursions of the channels overlap. Sample k of
 * channel c is y[c*ycs + k*yts]; its outputs z1[c*ocs + k*ots] (same for
 * z2). hk: one period per sample shared by the channels (dt = 1), or unused.
 * method and dt are compile-time constants at every call (see hd_block). */
HD_ALWAYS_INLINE hd_status HD_L(hd_run)(HD_TYPE(diff) *st, size_t nc, hd_method method, int dt,
                                        const HD_T *y, ptrdiff_t ycs, ptrdiff_t yts,
                                        const HD_T *hk, HD_T *z1, HD_T *z2, ptrdiff_t ocs,
                                        ptrdiff_t ots, size_t n)
{
    /* Several channels of a grouped method: groups of HD_GROUP channels in
     * the group loop. The groups are independent, so each runs its whole
     * time loop in turn. */
    const int grouped = nc > 1 && HD_L(hd_grouped)(method);
    hd_status last = HD_OK; /* last rejection in time, then channel, order */
    size_t last_k = 0, k, c, g;
    for (g = 0; g < nc; g += HD_GROUP) {
        const size_t ge = nc - g < HD_GROUP ? nc : g + HD_GROUP;
        hd_status gl = HD_OK; /* last rejection of this group, at sample glk */
        size_t glk = 0;
        if (grouped) {
            const ptrdiff_t oc = (ptrdiff_t)g * ocs;
            HD_L(hd_run_group)(st + g, ge - g, method, dt, y + (ptrdiff_t)g * ycs, ycs, yts, hk,
                               z1 ? z1 + oc : z1, z2 ? z2 + oc : z2, ocs, ots, n, &gl, &glk);
        } else {
            for (k = 0; k < n; ++k) {
                const ptrdiff_t yk = (ptrdiff_t)k * yts, ok = (ptrdiff_t)k * ots;
                for (c = g; c < ge; ++c) {
                    HD_T v1, v2;
                    HD_TYPE(diff) *s = &st[c];
                    hd_status r = HD_L(hd_step)(s, method, y[yk + (ptrdiff_t)c * ycs],
                                                dt ? hk[k] : s->p.h, dt, &v1, &v2);
                    if (r != HD_OK) {
                        gl = r;
                        glk = k;
                    }
                    if (z1)
                        z1[ok + (ptrdiff_t)c * ocs] = v1;
                    if (z2)
                        z2[ok + (ptrdiff_t)c * ocs] = v2;
                }
            }
        }
        /* a later group has the later channels: it wins a tie on the sample */
        if (gl != HD_OK && (last == HD_OK || glk >= last_k)) {
            last = gl;
            last_k = glk;
        }
    }
    return last;
}

/* One instance of hd_run per method (and per channel count 1 / many, per dt):
 * one recursion per method, specialised by constant folding. */
#define HD_RUN_NC(M, DT)                                                                 \
    (nc == 1 ? HD_L(hd_run)(st, 1, M, DT, y, ycs, yts, hk, z1, z2, ocs, ots, n)              \
             : HD_L(hd_run)(st, nc, M, DT, y, ycs, yts, hk, z1, z2, ocs, ots, n))
#define HD_RUN_CASE(M)                                                                   \
    case M:                                                                              \
        if (!HD_HAS_METHOD(M)) /* not built in (hd_select.h): refused by init */        \
            return HD_ERR_METHOD;                                                        \
        return dt ? HD_RUN_NC(M, 1) : HD_RUN_NC(M, 0)

/* The one dispatch on (method, dt, channel count); hk is NULL when dt = 0. */
static hd_status HD_L(hd_dispatch)(HD_TYPE(diff) *st, size_t nc, hd_method method, int dt,
                                   const HD_T *y, ptrdiff_t ycs, ptrdiff_t yts, const HD_T *hk,
                                   HD_T *z1, HD_T *z2, ptrdiff_t ocs, ptrdiff_t ots, size_t n)
{
    switch (method) {
    HD_RUN_CASE(HD_METHOD_E2D);
    HD_RUN_CASE(HD_METHOD_IMPLICIT);
    HD_RUN_CASE(HD_METHOD_SIDES);
    HD_RUN_CASE(HD_METHOD_SIDL);
    HD_RUN_CASE(HD_METHOD_SIDP);
    HD_RUN_CASE(HD_METHOD_SIDMP);
    HD_RUN_CASE(HD_METHOD_SIHD1);
    HD_RUN_CASE(HD_METHOD_SIHD2);
    case HD_METHOD_BD:
    default:
        return dt ? HD_L(hd_run)(st, nc, HD_METHOD_BD, 1, y, ycs, yts, hk, z1, z2, ocs, ots, n)
                  : HD_L(hd_run)(st, nc, HD_METHOD_BD, 0, y, ycs, yts, hk, z1, z2, ocs, ots, n);
    }
}
#undef HD_RUN_CASE
#undef HD_RUN_NC

static hd_status HD_L(hd_block_h)(HD_TYPE(diff) *st, size_t nc, hd_method method,
                                  const HD_T *y, ptrdiff_t ycs, ptrdiff_t yts, HD_T *z1,
                                  HD_T *z2, ptrdiff_t ocs, ptrdiff_t ots, size_t n)
{
    const int dt = 0;
    const HD_T *hk = 0;
    if (method == HD_METHOD_BD && (nc == 1 || yts == 1)) {
        /* BD channels one after the other, each with its samples contiguous:
         * the channels are independent and BD (no dt) can only reject
         * samples, so the results and the status are the same as side by
         * side. */
        hd_status last = HD_OK;
        size_t c;
        for (c = 0; c < nc; ++c) {
            const ptrdiff_t oc = (ptrdiff_t)c * ocs;
            hd_status r = HD_L(hd_bd_block)(&st[c], y + (ptrdiff_t)c * ycs, yts,
                                            z1 ? z1 + oc : z1, z2 ? z2 + oc : z2, ots, n);
            if (r != HD_OK)
                last = r;
        }
        return last;
    }
    return HD_L(hd_dispatch)(st, nc, method, dt, y, ycs, yts, hk, z1, z2, ocs, ots, n);
}

static hd_status HD_L(hd_block_dt)(HD_TYPE(diff) *st, size_t nc, hd_method method,
                                   const HD_T *y, ptrdiff_t ycs, ptrdiff_t yts, const HD_T *hk,
                                   HD_T *z1, HD_T *z2, ptrdiff_t ocs, ptrdiff_t ots, size_t n)
{
    const int dt = 1;
    return HD_L(hd_dispatch)(st, nc, method, dt, y, ycs, yts, hk, z1, z2, ocs, ots, n);
}

/* Checks of the multi-channel calls: pointers, and one method for all. */
static hd_status HD_L(hd_multi_check)(const HD_TYPE(diff) *st, size_t nc, const HD_T *y,
                                      const HD_T *h, int dt, size_t n)
{
    size_t c;
    if (nc == 0)
        return HD_OK;
    if (st == 0 || (n > 0 && (y == 0 || (dt && h == 0))))
        return HD_ERR_NULL;
    for (c = 1; c < nc; ++c)
        if (st[c].p.method != st[0].p.method)
            return HD_ERR_METHOD;
    return HD_OK;
}

/* Outputs of the single-sample calls may be NULL; the internal steps always
 * write both. */
HD_ALWAYS_INLINE hd_status HD_L(hd_step_api)(HD_TYPE(diff) *s, HD_T y, HD_T h_k, int dt,
                                             HD_T *z1_out, HD_T *z2_out)
{
    HD_T v1, v2;
    hd_status st = HD_L(hd_step)(s, s->p.method, y, h_k, dt, &v1, &v2);
    if (z1_out)
        *z1_out = v1;
    if (z2_out)
        *z2_out = v2;
    return st;
}

hd_status HD_FN(diff, step)(HD_TYPE(diff) *state, HD_T y, HD_T *z1_out, HD_T *z2_out)
{
    if (state == 0)
        return HD_ERR_NULL;
    return HD_L(hd_step_api)(state, y, state->p.h, 0, z1_out, z2_out);
}

hd_status HD_FN(diff, step_dt)(HD_TYPE(diff) *state, HD_T y, HD_T h_k,
                               HD_T *z1_out, HD_T *z2_out)
{
    if (state == 0)
        return HD_ERR_NULL;
    return HD_L(hd_step_api)(state, y, h_k, 1, z1_out, z2_out);
}

hd_status HD_FN(diff, process)(HD_TYPE(diff) *state, const HD_T *y,
                               HD_T *z1_out, HD_T *z2_out, size_t n)
{
    if (state == 0 || (y == 0 && n > 0))
        return HD_ERR_NULL;
    return HD_L(hd_block_h)(state, 1, state->p.method, y, 0, 1, z1_out, z2_out, 0, 1, n);
}

hd_status HD_FN(diff, process_dt)(HD_TYPE(diff) *state, const HD_T *y, const HD_T *h,
                                  HD_T *z1_out, HD_T *z2_out, size_t n)
{
    if (state == 0 || ((y == 0 || h == 0) && n > 0))
        return HD_ERR_NULL;
    return HD_L(hd_block_dt)(state, 1, state->p.method, y, 0, 1, h, z1_out, z2_out, 0, 1, n);
}

hd_status HD_FN(diff, process_multi)(HD_TYPE(diff) *states, size_t n_channels, const HD_T *y,
                                     ptrdiff_t y_ch_stride, ptrdiff_t y_t_stride,
                                     HD_T *z1_out, HD_T *z2_out, ptrdiff_t out_ch_stride,
                                     ptrdiff_t out_t_stride, size_t n)
{
    hd_status st = HD_L(hd_multi_check)(states, n_channels, y, 0, 0, n);
    if (st != HD_OK || n_channels == 0)
        return st;
    return HD_L(hd_block_h)(states, n_channels, states[0].p.method, y, y_ch_stride, y_t_stride,
                            z1_out, z2_out, out_ch_stride, out_t_stride, n);
}

hd_status HD_FN(diff, process_multi_dt)(HD_TYPE(diff) *states, size_t n_channels,
                                        const HD_T *y, ptrdiff_t y_ch_stride,
                                        ptrdiff_t y_t_stride, const HD_T *h, HD_T *z1_out,
                                        HD_T *z2_out, ptrdiff_t out_ch_stride,
                                        ptrdiff_t out_t_stride, size_t n)
{
    hd_status st = HD_L(hd_multi_check)(states, n_channels, y, h, 1, n);
    if (st != HD_OK || n_channels == 0)
        return st;
    return HD_L(hd_block_dt)(states, n_channels, states[0].p.method, y, y_ch_stride,
                             y_t_stride, h, z1_out, z2_out, out_ch_stride, out_t_stride, n);
}
