/*
 * Template (one per flavour, after hd_real.h and kernel_common_impl.h): what
 * the family's one-step kernels share. docs/methods.md, "Arbitrary order".
 * The kernels of the Euler, implicit and semi-implicit schemes are also the
 * steps of the seeds' E2D, implicit Euler and SIHD-2, their n = 1 members
 * (seed_member_impl.h): each recursion is written once.
 */

/* Full unrolling of the kernels' loops over the states: their bound is the
 * order, a constant in the hot path's copies (family_impl.h, hd_fhot), and
 * GCC at -O2 unrolls a loop completely only when that does not grow the
 * code. A request, not a change of the operations or of their order. */
#if defined(__clang__)
#define HD_FUNROLL _Pragma("unroll 8")
#elif defined(__GNUC__) && __GNUC__ >= 8
#define HD_FUNROLL _Pragma("GCC unroll 8")
#else
#define HD_FUNROLL
#endif

/* What a kernel reads besides the estimates: the differentiator's own
 * constants and those of one period tau (the family's state and its cache
 * on the fast path, clamped copies on the saturating redo: family_impl.h,
 * hd_fk_of; the seeds' two-state state at n = 1: seed_member_impl.h). */
typedef struct HD_L(hd_fk) {
    HD_T alpha;     /* exponent                                 */
    int levant;     /* alpha == n/(n+1): p_n = 0                */
    int flags;      /* sihd: E_q gates state q-1                */
    const HD_T *k;  /* gains k_0 ... k_n                        */
    const HD_T *c;  /* sihd: weights c_0 ... c_n                */
    HD_T tau;
    const HD_T *tp; /* tau^j            */
    const HD_T *tf; /* tau^j / j!       */
    const HD_T *tt; /* tau^(j-1) / j!   */
    const HD_T *tk; /* tau k_i          */
    const HD_T *ci; /* sihd: c_i / tau^i; equivalent: 1 / tau^i */
    const HD_T *bq; /* sihd: the bounds of inside_q            */
} HD_L(hd_fk);

/* The result of one accepted step. */
typedef struct HD_L(hd_fnext) {
    HD_T z[HD_MAX_STATES];
    HD_T w[HD_MAX_STATES];
    unsigned depth; /* sihd: e inside projectors 1 ... depth (else 0) */
} HD_L(hd_fnext);

/*
 * All the powers |e|^(p_i) sign(e), p_i = (i+1) alpha - i, i = 0 ... n, from
 * the one power ia = |e|^(alpha-1) (hd_ipow, kernel_common_impl.h; the speed
 * rule of the core: docs/methods.md, Notation):  ea_0 = e ia,
 * ea_i = ea_{i-1} ia. The negative exponent leaves only multiplications
 * after the power (no division on the recursion's critical path); each
 * intermediate is |e|^(p_i) <= max(|e|, 1): no overflow. At e = 0 every
 * value is 0 (sign 0; ia = +inf there); at alpha = 1 every value is e; at
 * alpha = n/(n+1) (levant) ea_n = sign(e) exactly. For finite e != 0 every
 * value is finite (|e| >= the smallest subnormal and alpha - 1 >= -1/2 give
 * ia < 2^538). The seeds' xa = ea_0, xb = ea_1 (n = 1, levant at
 * alpha = 0.5).
 * vec = 1 (the seeds' group loop over channels, group_impl.h: a constant at
 * every call) computes every candidate and bit-selects (HD_SEL), so that the
 * loop over the lanes vectorises; vec = 0 branches on the same conditions
 * (predictable: alpha is fixed and e = 0 is rare), which keeps the selects
 * off the recursion's critical path. Both give the same values.
 */
HD_ALWAYS_INLINE void HD_L(hd_fpowers)(int vec, unsigned n, HD_T e, HD_T alpha, int levant,
                                       HD_T ia, HD_T *ea)
{
    unsigned i;
    if (vec) {
        const int one = alpha == HD_C(1.0), zero = e == 0;
        const HD_T sg = HD_SEL(e > 0, HD_C(1.0), HD_SEL(e < 0, HD_C(-1.0), HD_C(0.0)));
        HD_T p = e * ia;
        HD_FUNROLL
        for (i = 0; i <= n; ++i) {
            const HD_T v = i == n ? HD_SEL(levant, sg, p) : p;
            ea[i] = HD_SEL(one, e, HD_SEL(zero, HD_C(0.0), v));
            p = p * ia;
        }
    } else if (alpha == HD_C(1.0)) {
        HD_FUNROLL
        for (i = 0; i <= n; ++i)
            ea[i] = e;
    } else if (e == 0) {
        HD_FUNROLL
        for (i = 0; i <= n; ++i)
            ea[i] = 0;
    } else {
        ea[0] = e * ia;
        HD_FUNROLL
        for (i = 1; i <= n; ++i)
            ea[i] = ea[i - 1] * ia;
        if (levant)
            ea[n] = HD_L(hd_sign)(e);
    }
}

/* sum_{j=1}^{m} co[j] x[j] as x[1] + co[2] x[2] + ... (co[1] = 1 implied):
 * the Taylor sums, one multiply-add per term after the first. */
HD_ALWAYS_INLINE HD_T HD_L(hd_fsum)(int sat, const HD_T *x, const HD_T *co, unsigned m)
{
    HD_T acc = x[1];
    unsigned j;
    HD_FUNROLL
    for (j = 2; j <= m; ++j)
        acc = HD_SAT(acc + HD_SAT(co[j] * x[j]));
    return acc;
}
