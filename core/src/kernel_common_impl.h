/*
 * Template (included once per flavour, after hd_real.h): what every method's
 * one-step kernel shares.
 *
 * Saturation: each kernel is written once, with a `sat` flag. With sat = 0
 * it is the plain recursion (the fast path); the caller checks that the new
 * state is finite and, only if not, redoes the step with sat = 1, where every
 * intermediate that may overflow goes through HD_SAT and is clamped to
 * +-HD_TMAX. With every intermediate finite, no inf - inf, 0 * inf or
 * inf / inf can arise, so the saturated step cannot produce NaN.
 */

#include "hd_vpow.h" /* hd_vpow1, hd_lpowf1: the power of hd_ipow */

#ifndef HD_ALWAYS_INLINE
#if defined(__GNUC__) || defined(__clang__)
#define HD_ALWAYS_INLINE static inline __attribute__((always_inline))
#define HD_NOINLINE static __attribute__((noinline))
#else
#define HD_ALWAYS_INLINE static inline
#define HD_NOINLINE static
#endif
#endif

/* The result of one accepted step. */
typedef struct HD_L(hd_next) {
    HD_T z1, z2, eps; /* new state                                          */
    int in1, in2;     /* projector methods: inside_1, inside_2 (else 0)     */
} HD_L(hd_next);

static inline HD_T HD_L(hd_clamp)(HD_T x)
{
    return x > HD_TMAX ? HD_TMAX : (x < -HD_TMAX ? -HD_TMAX : x);
}

#ifndef HD_SAT
#define HD_SAT(x) (sat ? HD_L(hd_clamp)(x) : (x))
#endif

static inline HD_T HD_L(hd_sign)(HD_T x)
{
    return x > 0 ? HD_C(1.0) : (x < 0 ? HD_C(-1.0) : HD_C(0.0));
}

/* (1-theta) k2 / k1 of a projector state (not saturated: the fast path). */
static inline HD_T HD_L(hd_g21)(const HD_TYPE(diff) *s)
{
    return (s->k2 * (HD_C(1.0) - s->p.theta)) / s->k1;
}

/* ia = |x|^(alpha-1), the one power of a step (hd_fpowers,
 * family_kernel_common_impl.h, builds every |x|^(p_i) sign(x) from it), by
 * hd_vpow1 (hd_vpow.h: exp/log of our own in double, libm's powf in float);
 * the group loop (group_impl.h) computes the same function lane by lane,
 * vectorised, and hands it to the step (pre_ia of the lanes). The family's
 * translation unit (family.c: HD_IPOW_ALWAYS_INLINE) inlines it always, so
 * that its hot path's copies keep the power in their loop; the seeds' leaves
 * the choice to the compiler, whose budget for their one large dispatch
 * function then goes to the methods' steps (measured faster). The same
 * operations either way. */
#ifdef HD_IPOW_ALWAYS_INLINE
HD_ALWAYS_INLINE
#else
static inline
#endif
HD_T HD_L(hd_ipow)(HD_T x, HD_T alpha)
{
    return HD_VPOW1(HD_FABS(x), alpha);
}

/* c ? a : b on the bits, with integer operations only. The group loop
 * (hd_run_group, vec = 1) selects this way: a select between two computed
 * floating-point values is otherwise if-converted only without
 * -ftrapping-math (GCC keeps the branch, and the loop stays scalar). Exact:
 * the same value as the ternary. */
static inline HD_T HD_L(hd_bitsel)(int c, HD_T a, HD_T b)
{
    const HD_UT m = (HD_UT)0 - (HD_UT)(c != 0);
    HD_UT ua, ub;
    memcpy(&ua, &a, sizeof a);
    memcpy(&ub, &b, sizeof b);
    ua = (ua & m) | (ub & ~m);
    memcpy(&a, &ua, sizeof a);
    return a;
}

/* The select of a kernel: a branch or cmov in the one-channel step, the bit
 * select in the group loop (vec, a constant at every call). */
#define HD_SEL(c, a, b) (vec ? HD_L(hd_bitsel)((c), (a), (b)) : ((c) ? (a) : (b)))

/* Positive root s of s^2 + p s - c = 0 (p >= 0, c > 0), written without the
 * cancellation of (-p + sqrt(p^2 + 4c)) / 2: s = 2c / (p + sqrt(p^2 + 4c)).
 * Used by the closed forms at alpha = 0.5 ([P] eq. 8-9; implicit Euler). */
static inline HD_T HD_L(hd_quad_root)(HD_T p, HD_T c, int sat)
{
    HD_T disc = HD_SAT(HD_SAT(p * p) + HD_SAT(HD_C(4.0) * c));
    return HD_SAT(HD_SAT(HD_C(2.0) * c) / HD_SAT(p + HD_SQRT(disc)));
}

/* Iteration bound of the root solve. Measured on 2e5 random cases with
 * B in [1e-300, 1e300], c1, c2 in [1e-30, 1e30], alpha in (0.5, 1) (also
 * 0.5 + 1e-9 and 1 - 1e-9): 3.1 iterations on average, 17 at most; on the
 * seeds' scales about 5, at most 11. The bound only guards against a
 * pathological input (the result is then still inside the bracket). */
#define HD_ROOT_MAXIT 100
/* Most terms of hd_root_n (the family's order + 1). */
#ifndef HD_ROOT_MAXTERMS
#define HD_ROOT_MAXTERMS 8
#endif

/*
 * The monotone scalar equation of the implicit schemes, with m terms:
 *     g(r) = r + sum_{j<m} c_j r^(p_j) - B = 0,  r in [0, B],
 *     p_j = (j+1) alpha - j,
 * B > 0, c_j >= 0, every p_j in (0, 1] (the set-valued term p = 0 of
 * alpha = n/(n+1) is handled by the callers). g is increasing and concave
 * on (0, B], g(0) = -B, g(B) >= 0: one root. Implicit Euler ([S] eq. 9,
 * [M] eq. 19) has m = 2, c_0 = h k1, c_1 = h^2 k2; SIDES ([P] eq. 4-7) has
 * c_1 = 0; the family's implicit scheme (family_implicit_impl.h) any m.
 *
 * Bracket: at the root some term is at least B/t (t = 1 + the number of
 * terms with c_j > 0, counted as m + 1 when the last one is), so
 * r* >= L = min(B/t, (B/(t c_j))^(1/p_j)). Newton on a concave increasing
 * function started left of the root stays left of it and increases
 * monotonically (quadratically near the root); a step leaving the bracket
 * (overflow, NaN) or one that did not halve |g| is replaced by the
 * geometric mean of the bracket, which halves the bracket's exponent range.
 * Stops when g is down to its rounding (8 eps B: the terms of g sum to
 * about B near the root), or the Newton step or the bracket is below a few
 * ulps, after HD_ROOT_MAXIT steps at most.
 *
 * Returns r; *tiny = 1 (and r = 0) when r* is below the smallest normal
 * number, where r itself is not representable to relative precision: the
 * callers then use the limit r -> 0 of the equation.
 */
/* Out of line: a call per solve is nothing beside its powers, and inlined
 * it would crowd the callers' steps out of their block loops (the
 * compiler's growth limits of the seeds' dispatch, diff_impl.h). */
#if defined(__GNUC__) || defined(__clang__)
__attribute__((noinline, unused))
#endif
static HD_T HD_L(hd_root_n)(HD_T B, const HD_T *c, unsigned m, HD_T alpha, int *tiny)
{
    const HD_T tol = HD_C(4.0) * HD_TEPS;
    const HD_T noise = HD_C(8.0) * HD_TEPS * B; /* rounding of g near the root */
    HD_T p[HD_ROOT_MAXTERMS] = {0}; /* (initialised: GCC cannot see m <= HD_ROOT_MAXTERMS) */
    HD_T lo, hi = B, r, t, gprev = HD_TMAX;
    const HD_T nt = (HD_T)m + (c[m - 1] > 0 ? HD_C(1.0) : HD_C(0.0));
    unsigned j;
    int it;
    for (j = 0; j < m; ++j)
        p[j] = (HD_T)(j + 1) * alpha - (HD_T)j;
    r = B / nt;
    for (j = 0; j < m; ++j) {
        if (c[j] > 0) {
            t = HD_POW(B / (nt * c[j]), HD_C(1.0) / p[j]);
            if (t < r)
                r = t;
        }
    }
    if (!(r >= HD_TMIN))
        r = HD_TMIN;
    lo = 0;
    *tiny = 0;
    for (it = 0; it < HD_ROOT_MAXIT; ++it) {
        HD_T q = HD_POW(r, HD_C(1.0) - alpha); /* r^(1-alpha) > 0 */
        HD_T rp = r / q, g = r - B, dg = HD_C(1.0), rn;
        for (j = 0; j < m; ++j) { /* rp = r^(p_j) */
            if (j > 0)
                rp = rp / q;
            g = g + c[j] * rp;
            /* g'(r) = 1 + sum_j p_j c_j r^(p_j - 1) */
            dg = dg + p[j] * c[j] * (rp / r);
        }
        if (HD_FABS(g) <= noise) /* g is down to the rounding of its terms */
            return r;
        if (g < 0) {
            lo = r;
        } else {
            if (r == HD_TMIN && it == 0) { /* root below the normal range */
                *tiny = 1;
                return 0;
            }
            hi = r; /* also a NaN g (cannot happen with finite data) */
        }
        rn = r - g / dg;
        /* converged: the Newton step is down to the rounding of g */
        if (HD_FABS(rn - r) <= tol * r)
            return (rn >= lo && rn <= hi) ? rn : r;
        /* log-bisection when the step leaves the bracket (overflow, NaN) or
         * Newton is slow (|g| not halved: far from the root, where a term
         * with a tiny exponent dominates g') */
        if (rn > hi) /* by rounding only: Newton from the left stays <= r* */
            rn = hi;
        if (!(rn > lo) || HD_FABS(g) > HD_C(0.5) * gprev)
            rn = lo > 0 ? HD_SQRT(lo) * HD_SQRT(hi) : HD_C(0.5) * hi;
        gprev = HD_FABS(g);
        if (hi - lo <= tol * hi)
            return rn;
        r = rn;
    }
    return r;
}

/* The two-term form r + c1 r^alpha + c2 r^(2alpha-1) = B (SIDES with
 * c2 = 0; implicit Euler calls hd_root_n through the family's kernel). */
static inline HD_T HD_L(hd_root)(HD_T B, HD_T c1, HD_T c2, HD_T alpha, int *tiny)
{
    const HD_T c[2] = {c1, c2};
    return HD_L(hd_root_n)(B, c, 2, alpha, tiny);
}
