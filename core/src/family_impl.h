/*
 * Template of one flavour of the family API (homodiff_family.h). Included by
 * family.c once per flavour after hd_real.h. The recursions live in the
 * scheme templates included here (one file per discretization); this file
 * does validation, the constants of a period, the default start, the
 * rejection rule, the saturating redo, the counters and the block loops.
 */
#include "hd_select.h"
#include "kernel_common_impl.h"
#include "family_kernel_common_impl.h"
#include "family_taylor_impl.h"
#include "family_implicit_impl.h"
#include "family_sihd_impl.h"
#include "family_filtering_impl.h"
#include "family_equivalent_impl.h"

static inline int HD_L(hd_fpositive)(HD_T x)
{
    return x > 0 && x <= HD_TMAX;
}

/* Checks in the documented order: scheme, order (and n_filter), h, alpha,
 * gains, theta, flags, r. */
static hd_status HD_L(hd_fvalidate)(const HD_TYPE(nparams) *p)
{
    unsigned i, ng;
    if ((unsigned)p->scheme >= HD_SCHEME_COUNT || !HD_HAS_SCHEME(p->scheme)) /* hd_select.h */
        return HD_ERR_SCHEME;
    if (p->order < 1 || p->order > HD_MAX_ORDER)
        return HD_ERR_ORDER;
    if (p->scheme == HD_SCHEME_FILTERING && p->n_filter > HD_MAX_ORDER - p->order)
        return HD_ERR_ORDER;
    if (!HD_L(hd_fpositive)(p->h))
        return HD_ERR_H;
    if (p->scheme != HD_SCHEME_FILTERING) {
        const HD_T lo = (HD_T)p->order / (HD_T)(p->order + 1);
        if (!(p->alpha >= lo && p->alpha <= HD_C(1.0)))
            return HD_ERR_ALPHA;
    }
    ng = p->order + (p->scheme == HD_SCHEME_FILTERING ? p->n_filter : 0);
    if (p->scheme != HD_SCHEME_EQUIVALENT) /* its gains come from zeta */
        for (i = 0; i <= ng; ++i)
            if (!HD_L(hd_fpositive)(p->gains[i]))
                return HD_ERR_GAINS;
    if (p->scheme == HD_SCHEME_SIHD) {
        if (!(p->theta >= 0 && p->theta < HD_C(1.0)))
            return HD_ERR_THETA;
        if (p->flags != 0 && p->flags != 1)
            return HD_ERR_FLAGS;
    }
    if (p->scheme == HD_SCHEME_EQUIVALENT && !HD_L(hd_fpositive)(p->r))
        return HD_ERR_RATE;
    return HD_OK;
}

/* Number of gains a state uses (filtering: N + 1). */
static inline unsigned HD_L(hd_fngains)(const HD_TYPE(ndiff) *s)
{
    if (s->p.scheme == HD_SCHEME_EQUIVALENT)
        return 0;
    return s->p.order + 1 + (s->p.scheme == HD_SCHEME_FILTERING ? s->p.n_filter : 0);
}

/* The constants of the period tau into the arrays given (clamped: on the
 * fast path the caller uses them only when they are all finite, see
 * hd_fcache). */
static void HD_L(hd_fconsts)(const HD_TYPE(ndiff) *s, HD_T tau, HD_T *tp, HD_T *tf, HD_T *tt,
                             HD_T *tk, HD_T *ci, HD_T *bq, int sat)
{
    const unsigned n = s->p.order, ng = HD_L(hd_fngains)(s);
    HD_T fact = HD_C(1.0);
    unsigned j;
    tp[0] = tf[0] = HD_C(1.0);
    tt[0] = 0;
    for (j = 1; j < HD_MAX_STATES; ++j) {
        fact *= (HD_T)j;
        tp[j] = j == 1 ? tau : HD_SAT(tp[j - 1] * tau);
        tf[j] = tp[j] / fact;
        tt[j] = tp[j - 1] / fact;
    }
    for (j = 0; j < HD_MAX_STATES; ++j) {
        tk[j] = j < ng ? HD_SAT(tau * s->k[j]) : 0;
        ci[j] = 0;
        bq[j] = 0;
    }
    if (s->p.scheme == HD_SCHEME_SIHD) {
        for (j = 0; j <= n; ++j)
            /* c_j / tau^j; a weight that underflowed to 0 stays 0 (not 0/0
             * when tau^j underflows too) */
            ci[j] = j == 0 ? s->c[0] : (s->c[j] == 0 ? HD_C(0.0) : HD_SAT(s->c[j] / tp[j]));
        HD_L(hd_fsihd_bounds)(s, tk, tp, bq);
    } else if (s->p.scheme == HD_SCHEME_EQUIVALENT) {
        for (j = 0; j <= n; ++j)
            ci[j] = j == 0 ? HD_C(1.0) : HD_SAT(HD_C(1.0) / tp[j]);
    }
}

/* Makes the state's cache that of the period tau. */
static inline void HD_L(hd_fcache)(HD_TYPE(ndiff) *s, HD_T tau)
{
    if (tau != s->ch) {
        HD_L(hd_fconsts)(s, tau, s->tp, s->tf, s->tt, s->tk, s->ci, s->bq, 0);
        s->ch = tau;
    }
}

static void HD_L(hd_ffresh)(HD_TYPE(ndiff) *s)
{
    unsigned i;
    for (i = 0; i < HD_MAX_STATES; ++i) {
        s->z[i] = s->w[i] = 0;
        s->diag.inside[i] = 0;
    }
    s->gap = 0;
    s->started = 0;
    s->diag.steps = s->diag.rejected = s->diag.saturated = 0;
}

hd_status HD_FN(ndiff, init)(HD_TYPE(ndiff) *state, const HD_TYPE(nparams) *params)
{
    HD_TYPE(ndiff) s;
    double c[HD_MAX_STATES], b[HD_MAX_STATES][HD_MAX_STATES];
    hd_status st;
    unsigned i, j, ng;
    if (state == 0 || params == 0)
        return HD_ERR_NULL;
    st = HD_L(hd_fvalidate)(params);
    if (st != HD_OK)
        return st;
    memset(&s, 0, sizeof s);
    s.p = *params;
    if (s.p.scheme != HD_SCHEME_FILTERING)
        s.p.n_filter = 0;
    ng = HD_L(hd_fngains)(&s);
    for (i = 0; i < HD_MAX_STATES; ++i) {
        HD_T k = i < ng ? HD_L(hd_clamp)(s.p.gains[i]) : 0;
        s.k[i] = (i < ng && k < HD_TMIN) ? HD_TMIN : k;
    }
    s.levant = s.p.scheme != HD_SCHEME_FILTERING &&
               s.p.alpha == (HD_T)s.p.order / (HD_T)(s.p.order + 1);
    if (s.p.scheme == HD_SCHEME_SIHD) {
        st = hd_sihd_weights(s.p.order, (double)s.p.theta, c);
        if (st != HD_OK)
            return st;
        for (i = 0; i <= s.p.order; ++i)
            s.c[i] = (HD_T)c[i];
    }
    if (s.p.scheme == HD_SCHEME_EQUIVALENT) {
        hd_family_b_rows(s.p.order, b);
        for (i = 0; i <= s.p.order; ++i)
            for (j = 0; j <= s.p.order; ++j)
                s.br[i][j] = (HD_T)b[i][j];
        s.bn[0] = HD_C(1.0);
        for (j = 1; j <= s.p.order + 1; ++j)
            s.bn[j] = s.bn[j - 1] * (HD_T)(s.p.order + 2 - j) / (HD_T)j;
    }
    HD_L(hd_ffresh)(&s);
    s.ch = 0;
    HD_L(hd_fcache)(&s, s.p.h);
    *state = s;
    return HD_OK;
}

hd_status HD_FN(ndiff, reset)(HD_TYPE(ndiff) *state)
{
    if (state == 0)
        return HD_ERR_NULL;
    HD_L(hd_ffresh)(state);
    return HD_OK;
}

hd_status HD_FN(ndiff, set_state)(HD_TYPE(ndiff) *state, const HD_T *z, const HD_T *w)
{
    unsigned i;
    const unsigned nf = state ? state->p.n_filter : 0;
    if (state == 0 || z == 0 || (nf > 0 && w == 0))
        return HD_ERR_NULL;
    for (i = 0; i <= state->p.order; ++i)
        if (!isfinite(z[i]))
            return HD_ERR_STATE;
    for (i = 0; i < nf; ++i)
        if (!isfinite(w[i]))
            return HD_ERR_STATE;
    for (i = 0; i <= state->p.order; ++i)
        state->z[i] = z[i];
    for (i = 0; i < nf; ++i)
        state->w[i] = w[i];
    state->started = 1;
    return HD_OK;
}

/* One accepted step of the scheme. */
static inline void HD_L(hd_fkernel)(const HD_TYPE(ndiff) *s, const HD_L(hd_fk) *K, HD_T y,
                                    int sat, HD_L(hd_fnext) *o)
{
    /* a scheme not built in (hd_select.h) is refused by init, never reached:
     * its kernel is not referenced, the outputs only zeroed */
    static const HD_L(hd_fnext) unreached;
    switch (s->p.scheme) {
    case HD_SCHEME_EULER:
        if (HD_HAS_SCHEME(HD_SCHEME_EULER)) HD_L(hd_fk_taylor)(0, 0, s->p.order, s->z, K, y, sat, 0, o);
        else *o = unreached;
        break;
    case HD_SCHEME_TAYLOR:
        if (HD_HAS_SCHEME(HD_SCHEME_TAYLOR)) HD_L(hd_fk_taylor)(0, 1, s->p.order, s->z, K, y, sat, 0, o);
        else *o = unreached;
        break;
    case HD_SCHEME_IMPLICIT:
        if (HD_HAS_SCHEME(HD_SCHEME_IMPLICIT)) HD_L(hd_fk_implicit)(s->p.order, s->z, K, y, sat, o);
        else *o = unreached;
        break;
    case HD_SCHEME_SIHD:
        if (HD_HAS_SCHEME(HD_SCHEME_SIHD)) HD_L(hd_fk_sihd)(0, s->p.order, s->z, K, y, sat, 0, o);
        else *o = unreached;
        break;
    case HD_SCHEME_FILTERING:
        if (HD_HAS_SCHEME(HD_SCHEME_FILTERING))
            HD_L(hd_fk_filtering)(s->p.order, s->p.n_filter, s, s->z, s->w, K, y, sat, o);
        else *o = unreached;
        break;
    case HD_SCHEME_EQUIVALENT:
    default:
        if (HD_HAS_SCHEME(HD_SCHEME_EQUIVALENT)) HD_L(hd_fk_equivalent)(s, K, y, sat, o);
        else *o = unreached;
        break;
    }
}

static inline int HD_L(hd_ffinite)(const HD_TYPE(ndiff) *s, const HD_L(hd_fnext) *o)
{
    unsigned i;
    int ok = 1;
    for (i = 0; i <= s->p.order; ++i)
        ok &= HD_FABS(o->z[i]) <= HD_TMAX;
    for (i = 0; i < s->p.n_filter; ++i)
        ok &= HD_FABS(o->w[i]) <= HD_TMAX;
    return ok;
}

/* Output of a rejected sample: the Taylor prediction over the gap,
 * z_i + sum_j gap^j/j! z_{i+j} (the seeds' z1 + gap z2 at n = 1), NaN before
 * the first accepted sample. */
static hd_status HD_L(hd_freject)(HD_TYPE(ndiff) *s, hd_status why, HD_T *out)
{
    const unsigned n = s->p.order;
    unsigned i, j;
    s->diag.rejected++;
    if (!out)
        return why;
    for (i = 0; i <= n; ++i) {
        HD_T v = (HD_T)NAN;
        if (s->started) {
            HD_T g = HD_C(1.0);
            v = s->z[i];
            for (j = 1; i + j <= n; ++j) {
                g = HD_L(hd_clamp)(g * s->gap / (HD_T)j);
                v = HD_L(hd_clamp)(v + g * s->z[i + j]);
            }
        }
        out[i] = v;
    }
    return why;
}

static void HD_L(hd_fcommit)(HD_TYPE(ndiff) *s, const HD_L(hd_fnext) *o, HD_T *out)
{
    unsigned i;
    for (i = 0; i <= s->p.order; ++i)
        s->z[i] = o->z[i];
    for (i = 0; i < s->p.n_filter; ++i)
        s->w[i] = o->w[i];
    s->gap = 0;
    s->diag.steps++;
    for (i = 0; i < o->depth; ++i)
        s->diag.inside[i]++;
    if (out)
        for (i = 0; i <= s->p.order; ++i)
            out[i] = o->z[i];
}

/* The kernel's view of the state and its cache for the period tau. */
static inline void HD_L(hd_fk_of)(const HD_TYPE(ndiff) *s, HD_T tau, HD_L(hd_fk) *K)
{
    K->alpha = s->p.alpha;
    K->levant = s->levant;
    K->flags = s->p.flags;
    K->k = s->k;
    K->c = s->c;
    K->tau = tau;
    K->tp = s->tp;
    K->tf = s->tf;
    K->tt = s->tt;
    K->tk = s->tk;
    K->ci = s->ci;
    K->bq = s->bq;
}

/* The full rule for one sample with period h_k (valid when dt = 0). */
static hd_status HD_L(hd_fstep)(HD_TYPE(ndiff) *s, HD_T y, HD_T h_k, int dt, HD_T *out)
{
    HD_L(hd_fnext) o;
    HD_L(hd_fk) K;
    HD_T tau;
    const int h_ok = !dt || HD_L(hd_fpositive)(h_k);
    if (!isfinite(y)) {
        if (s->started && h_ok)
            s->gap = HD_L(hd_clamp)(s->gap + h_k);
        return HD_L(hd_freject)(s, HD_REJECTED_SAMPLE, out);
    }
    if (!s->started) {
        unsigned i;
        for (i = 0; i < HD_MAX_STATES; ++i)
            s->z[i] = s->w[i] = 0;
        s->z[0] = y;
        s->gap = 0;
        s->started = 1;
        tau = s->p.h;
    } else if (!h_ok) {
        return HD_L(hd_freject)(s, HD_REJECTED_PERIOD, out);
    } else {
        tau = s->gap == 0 ? h_k : h_k + s->gap;
    }
    HD_L(hd_fcache)(s, tau);
    HD_L(hd_fk_of)(s, tau, &K);
    HD_L(hd_fkernel)(s, &K, y, 0, &o);
    if (!HD_L(hd_ffinite)(s, &o)) {
        /* the saturating redo: clamped period and constants, every
         * intermediate clamped (kernel_common_impl.h, Saturation) */
        HD_T tp[HD_MAX_STATES], tf[HD_MAX_STATES], tt[HD_MAX_STATES], tk[HD_MAX_STATES];
        HD_T ci[HD_MAX_STATES], bq[HD_MAX_STATES];
        tau = HD_L(hd_clamp)(tau);
        HD_L(hd_fconsts)(s, tau, tp, tf, tt, tk, ci, bq, 1);
        K.tau = tau;
        K.tp = tp;
        K.tf = tf;
        K.tt = tt;
        K.tk = tk;
        K.ci = ci;
        K.bq = bq;
        HD_L(hd_fkernel)(s, &K, y, 1, &o);
        s->diag.saturated++;
    }
    HD_L(hd_fcommit)(s, &o, out);
    return HD_OK;
}


/*
 * The hot path of the explicit, semi-implicit and filtering schemes (the
 * seeds' hd_step idea, diff_impl.h). While the state is started, has no
 * pending gap and holds the constants of its nominal period, and while the
 * sample and the step's result are finite, a step is the scheme's kernel and
 * the commit, nothing else: the kernel is the very function the full rule
 * calls (hd_fk_taylor, hd_fk_sihd, hd_fk_filtering), inlined with a constant
 * scheme and order (sc, n: the callers below pass literals; the filtering
 * order n_f stays a variable) so that its loops unroll, and it reads the
 * estimates (and the filtering states w) from local copies that stay in
 * registers. Any other sample
 * (the first one, a rejected one, a gap, a saturated step) goes through
 * hd_fstep with the state written back first. The same operations in the
 * same order: the same bits, counters included (core/tests/test_family.c
 * checks process and step against process_dt with a constant period, which
 * never comes here). y, out: strides ys, os, offset ob (hd_fblock); out NULL
 * or n+1 pointers, each NULL or written.
 */
HD_ALWAYS_INLINE hd_status HD_L(hd_fhot)(HD_TYPE(ndiff) *s, const hd_scheme sc,
                                         const unsigned n, const HD_T *y, ptrdiff_t ys,
                                         HD_T *const *out, ptrdiff_t ob, ptrdiff_t os,
                                         size_t nsamp)
{
    const HD_T h = s->p.h;
    const unsigned nf = sc == HD_SCHEME_FILTERING ? s->p.n_filter : 0;
    hd_status last = HD_OK;
    HD_T z[HD_MAX_STATES], w[HD_MAX_STATES];
    HD_L(hd_fk) K;
    uint64_t hot = 0;
    int ready = s->started && s->gap == 0 && s->ch == h;
    size_t k;
    unsigned i;
    HD_FUNROLL
    for (i = 0; i <= n; ++i)
        z[i] = s->z[i];
    for (i = 0; i < nf; ++i)
        w[i] = s->w[i];
    HD_L(hd_fk_of)(s, h, &K);
    for (k = 0; k < nsamp; ++k) {
        const HD_T yk = y[(ptrdiff_t)k * ys];
        HD_L(hd_fnext) o;
        if (ready & (HD_FABS(yk) <= HD_TMAX)) {
            int ok = 1;
            if (sc == HD_SCHEME_SIHD)
                HD_L(hd_fk_sihd)(0, n, z, &K, yk, 0, 0, &o);
            else if (sc == HD_SCHEME_FILTERING)
                HD_L(hd_fk_filtering)(n, nf, s, z, w, &K, yk, 0, &o);
            else
                HD_L(hd_fk_taylor)(0, sc == HD_SCHEME_TAYLOR, n, z, &K, yk, 0, 0, &o);
            HD_FUNROLL
            for (i = 0; i <= n; ++i)
                ok &= HD_FABS(o.z[i]) <= HD_TMAX;
            for (i = 0; i < nf; ++i) /* hd_ffinite */
                ok &= HD_FABS(o.w[i]) <= HD_TMAX;
            if (ok) {
                HD_FUNROLL
                for (i = 0; i <= n; ++i)
                    z[i] = o.z[i];
                for (i = 0; i < nf; ++i)
                    w[i] = o.w[i];
                ++hot;
                if (sc == HD_SCHEME_SIHD)
                    for (i = 0; i < o.depth; ++i) /* depth <= n + 1 */
                        s->diag.inside[i]++;
                if (out) {
                    HD_FUNROLL
                    for (i = 0; i <= n; ++i)
                        if (out[i])
                            out[i][ob + (ptrdiff_t)k * os] = z[i];
                }
                continue;
            }
        }
        {
            HD_T v[HD_MAX_STATES];
            hd_status st;
            HD_FUNROLL
            for (i = 0; i <= n; ++i)
                s->z[i] = z[i];
            for (i = 0; i < nf; ++i)
                s->w[i] = w[i];
            st = HD_L(hd_fstep)(s, yk, h, 0, v);
            if (st != HD_OK)
                last = st;
            if (out) {
                HD_FUNROLL
                for (i = 0; i <= n; ++i)
                    if (out[i])
                        out[i][ob + (ptrdiff_t)k * os] = v[i];
            }
            HD_FUNROLL
            for (i = 0; i <= n; ++i)
                z[i] = s->z[i];
            for (i = 0; i < nf; ++i)
                w[i] = s->w[i];
            ready = s->started && s->gap == 0 && s->ch == h;
        }
    }
    HD_FUNROLL
    for (i = 0; i <= n; ++i)
        s->z[i] = z[i];
    for (i = 0; i < nf; ++i)
        s->w[i] = w[i];
    s->diag.steps += hot;
    return last;
}

/* One copy of hd_fhot per scheme with a hot path and order (n = 1 ...
 * HD_MAX_ORDER); returns 0 (and does nothing) for the other schemes. */
#define HD_FHOT_CASE(SC, N)                                                               \
    case N:                                                                               \
        *st = HD_L(hd_fhot)(s, SC, N, y, ys, out, ob, os, nsamp);                         \
        return 1;
#define HD_FHOT_ORDERS(SC)                                                                \
    switch (s->p.order) {                                                                 \
        HD_FHOT_CASE(SC, 1) HD_FHOT_CASE(SC, 2) HD_FHOT_CASE(SC, 3) HD_FHOT_CASE(SC, 4)   \
        HD_FHOT_CASE(SC, 5) HD_FHOT_CASE(SC, 6) HD_FHOT_CASE(SC, 7)                       \
    default: return 0;                                                                    \
    }
static int HD_L(hd_fhot_dispatch)(HD_TYPE(ndiff) *s, const HD_T *y, ptrdiff_t ys,
                                  HD_T *const *out, ptrdiff_t ob, ptrdiff_t os, size_t nsamp,
                                  hd_status *st)
{
#if HD_MAX_ORDER != 7
#error "hd_fhot_dispatch lists the orders 1 ... 7"
#endif
#if defined(HD_FAMILY_NO_HOT) || defined(__OPTIMIZE_SIZE__)
    /* Size-optimised builds (-Os, e.g. a microcontroller; or on request)
     * leave out the 28 specialised copies: every sample takes the full rule,
     * which computes the same bits (core/tests/test_family.c checks it). */
    (void)s; (void)y; (void)ys; (void)out; (void)ob; (void)os; (void)nsamp; (void)st;
    return 0;
#endif
    switch (s->p.scheme) {
    case HD_SCHEME_EULER:
        if (!HD_HAS_SCHEME(HD_SCHEME_EULER)) return 0; /* not built in (hd_select.h) */
        HD_FHOT_ORDERS(HD_SCHEME_EULER)
    case HD_SCHEME_TAYLOR:
        if (!HD_HAS_SCHEME(HD_SCHEME_TAYLOR)) return 0;
        HD_FHOT_ORDERS(HD_SCHEME_TAYLOR)
    case HD_SCHEME_SIHD:
        if (!HD_HAS_SCHEME(HD_SCHEME_SIHD)) return 0;
        HD_FHOT_ORDERS(HD_SCHEME_SIHD)
    case HD_SCHEME_FILTERING:
        if (!HD_HAS_SCHEME(HD_SCHEME_FILTERING)) return 0;
        HD_FHOT_ORDERS(HD_SCHEME_FILTERING)
    default: return 0;
    }
}
#undef HD_FHOT_CASE
#undef HD_FHOT_ORDERS

hd_status HD_FN(ndiff, step)(HD_TYPE(ndiff) *state, HD_T y, HD_T *out)
{
    HD_T *o[HD_MAX_STATES];
    hd_status st;
    unsigned i;
    if (state == 0)
        return HD_ERR_NULL;
    for (i = 0; i < HD_MAX_STATES; ++i)
        o[i] = out ? out + i : 0;
    if (HD_L(hd_fhot_dispatch)(state, &y, 1, out ? o : 0, 0, 0, 1, &st))
        return st;
    return HD_L(hd_fstep)(state, y, state->p.h, 0, out);
}

hd_status HD_FN(ndiff, step_dt)(HD_TYPE(ndiff) *state, HD_T y, HD_T h_k, HD_T *out)
{
    if (state == 0)
        return HD_ERR_NULL;
    return HD_L(hd_fstep)(state, y, h_k, 1, out);
}

/* The block loop of one channel; y, outputs with strides (elements). */
static hd_status HD_L(hd_fblock)(HD_TYPE(ndiff) *s, const HD_T *y, ptrdiff_t ys,
                                 const HD_T *h, HD_T *const *out, ptrdiff_t ob, ptrdiff_t os,
                                 size_t n)
{
    const unsigned m = s->p.order;
    hd_status last = HD_OK;
    HD_T v[HD_MAX_STATES];
    size_t k;
    unsigned i;
    if (!h && HD_L(hd_fhot_dispatch)(s, y, ys, out, ob, os, n, &last))
        return last;
    for (k = 0; k < n; ++k) {
        const HD_T yk = y[(ptrdiff_t)k * ys];
        hd_status st = h ? HD_L(hd_fstep)(s, yk, h[k], 1, v)
                         : HD_L(hd_fstep)(s, yk, s->p.h, 0, v);
        if (st != HD_OK)
            last = st;
        if (out)
            for (i = 0; i <= m; ++i)
                if (out[i])
                    out[i][ob + (ptrdiff_t)k * os] = v[i];
    }
    return last;
}

hd_status HD_FN(ndiff, process)(HD_TYPE(ndiff) *state, const HD_T *y, HD_T *const *out,
                                size_t n)
{
    if (state == 0 || (y == 0 && n > 0))
        return HD_ERR_NULL;
    return HD_L(hd_fblock)(state, y, 1, 0, out, 0, 1, n);
}

hd_status HD_FN(ndiff, process_dt)(HD_TYPE(ndiff) *state, const HD_T *y, const HD_T *h,
                                   HD_T *const *out, size_t n)
{
    if (state == 0 || ((y == 0 || h == 0) && n > 0))
        return HD_ERR_NULL;
    return HD_L(hd_fblock)(state, y, 1, h, out, 0, 1, n);
}

/* Channels one after the other: each channel's recursion is sequential in
 * time anyway, and a channel's whole block stays in its cache; the results
 * are those of one process call per channel by construction. */
static hd_status HD_L(hd_fmulti)(HD_TYPE(ndiff) *states, size_t nc, const HD_T *y,
                                 ptrdiff_t ycs, ptrdiff_t yts, const HD_T *h,
                                 HD_T *const *out, ptrdiff_t ocs, ptrdiff_t ots, size_t n)
{
    hd_status last = HD_OK;
    size_t c;
    if ((states == 0 && nc > 0) || (y == 0 && n > 0))
        return HD_ERR_NULL;
    for (c = 0; c < nc; ++c) {
        hd_status st = HD_L(hd_fblock)(&states[c], y + (ptrdiff_t)c * ycs, yts, h, out,
                                       (ptrdiff_t)c * ocs, ots, n);
        if (st != HD_OK)
            last = st;
    }
    return last;
}

hd_status HD_FN(ndiff, process_multi)(HD_TYPE(ndiff) *states, size_t n_channels,
                                      const HD_T *y, ptrdiff_t y_ch_stride,
                                      ptrdiff_t y_t_stride, HD_T *const *out,
                                      ptrdiff_t out_ch_stride, ptrdiff_t out_t_stride,
                                      size_t n)
{
    return HD_L(hd_fmulti)(states, n_channels, y, y_ch_stride, y_t_stride, 0, out,
                           out_ch_stride, out_t_stride, n);
}

hd_status HD_FN(ndiff, process_multi_dt)(HD_TYPE(ndiff) *states, size_t n_channels,
                                         const HD_T *y, ptrdiff_t y_ch_stride,
                                         ptrdiff_t y_t_stride, const HD_T *h,
                                         HD_T *const *out, ptrdiff_t out_ch_stride,
                                         ptrdiff_t out_t_stride, size_t n)
{
    if (h == 0 && n > 0)
        return HD_ERR_NULL;
    return HD_L(hd_fmulti)(states, n_channels, y, y_ch_stride, y_t_stride, h, out,
                           out_ch_stride, out_t_stride, n);
}
