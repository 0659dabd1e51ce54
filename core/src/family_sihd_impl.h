/*
 * Template (one per flavour): the semi-implicit scheme with projectors at
 * any order (docs/methods.md, "Semi-implicit with projectors"; the seeds'
 * idea [S] eq. 12-15, [M] eq. 23-27, generalised; [SIHD3] is a third-order
 * instance). For q = 1 ... n+1 (state i = q-1), l_q = k_{q-1} tau^q:
 *     inside_q  <=>  c_{q-1} |e|^(q(1-a)) < l_q  <=>  |e| < b_q,
 *     b_q = (l_q / c_{q-1})^(1/(q(1-a)))         (cached per period),
 *     N_q = c_{q-1} |e|^(q(1-a)) sign(e) / l_q inside, sign(e) outside,
 *     E_1 = 1, E_q = inside_1 and ... and inside_{q-1}  (flags; else 1),
 * and from the top state down, with backward Taylor terms,
 *     z_i+ = z_i + tau sum_{j=1}^{n-i} (-tau)^(j-1)/j! z_{i+j}+
 *                + E_{i+1} tau k_i |e|^(p_i) N_{i+1}.
 * Inside projector i+1 the correction is exactly c_i e / tau^i (no power);
 * outside it is tau k_i |e|^(p_i) sign(e). Inside every projector the scheme
 * is z+ = Phi (z + e (c_i / tau^i)_i), with poles at sqrt(theta) for the
 * weights of hd_sihd_weights. At n = 1 with flags and the weights
 * c_0 = c_1 = 1 - theta it is the seeds' SIHD-2 ([S] eq. 12-13, 15) at any
 * theta, and it is how SIHD-2 steps (projector_impl.h, seed_member_impl.h);
 * the default weights are c = (1 - theta, (1 - sqrt(theta))^2), the same
 * at theta = 0 only.
 * [S] L. Michel, Y. Aoustin, J.-P. Barbot et al., semi-implicit homogeneous
 * discretized differentiators on a cable-driven parallel robot (CRAFT).
 * [M] Mechanics & Industry 25 (2024), SIHD-2 on CRAFT.
 * [SIHD3] L. Michel et al., a third-order semi-implicit homogeneous
 * differentiator, arXiv:2408.00497 (2024).
 */

/* One bound b_q = (l_q / c_{q-1})^(1/(q(1-a))) of inside_q (q = 1, 2, ...;
 * the seeds' SIHD-2 has q = 1, 2, weights 1 - theta): e = 0 is inside
 * exactly when the form with the power says so (l_q |e|^(-q(1-a)) = +inf
 * > c for a < 1 and l_q > 0); b_q = 0 (never) or +inf (always) where the
 * test does not depend on |e|; a non-positive weight is always inside. */
static inline HD_T HD_L(hd_sihd_bound)(HD_T l, HD_T c, HD_T alpha, unsigned q)
{
    const HD_T tiny = HD_TMIN * HD_TEPS; /* smallest subnormal, exact */
    if (!(c > 0))
        return (HD_T)HUGE_VAL;
    if (alpha == HD_C(1.0) || !(l > 0))
        return c < l ? (HD_T)HUGE_VAL : HD_C(0.0);
    {
        /* 1/(q(1-a)) with 1-a exact in (0, 1/2] */
        const HD_T ex = HD_C(1.0) / ((HD_T)q * (HD_C(1.0) - alpha));
        const HD_T v = HD_POW(l / c, ex);
        return v > tiny ? v : tiny; /* not NaN: l > 0, c > 0 */
    }
}

/* The bounds b_q (q = 1 ... n+1) of a family state for the period tau. */
static inline void HD_L(hd_fsihd_bounds)(const HD_TYPE(ndiff) *s, const HD_T *tk,
                                         const HD_T *tp, HD_T *bq)
{
    unsigned q;
    for (q = 0; q <= s->p.order; ++q) /* l_{q+1} = (tau k_q) tau^q */
        bq[q] = HD_L(hd_sihd_bound)(tk[q] * tp[q], s->c[q], s->p.alpha, q + 1);
}

/* n: the order (a constant in the hot path's copies, family_impl.h, and 1
 * for SIHD-2); z: the estimates; pre_ia: NULL or hd_ipow(e, alpha) computed
 * beforehand (the seeds' group loop). vec = 0 (one channel) computes the
 * power only when some projector is left; vec = 1 (the seeds' group loop,
 * vectorised over channels) always, and selects on the bits (hd_fpowers):
 * the same values. Always inlined so that the loops unroll. */
HD_ALWAYS_INLINE void HD_L(hd_fk_sihd)(int vec, unsigned n, const HD_T *z,
                                       const HD_L(hd_fk) *K, HD_T y, int sat,
                                       const HD_T *pre_ia, HD_L(hd_fnext) *o)
{
    const HD_T e = HD_SAT(y - z[0]), ae = HD_FABS(e);
    HD_T dz[HD_MAX_STATES], ea[HD_MAX_STATES], nb[HD_MAX_STATES];
    unsigned i, depth = 0, q;
    int in[HD_MAX_STATES] = {0}, all = 1; /* (initialised: GCC cannot see q <= n) */
    HD_FUNROLL
    for (q = 0; q <= n; ++q)
        in[q] = ae < K->bq[q];
    /* e inside projectors 1 ... depth: counted without a branch for the
     * lanes (vec), with an early exit in one channel */
    if (vec) {
        HD_FUNROLL
        for (q = 0; q <= n; ++q) {
            all &= in[q];
            depth += (unsigned)all;
        }
    } else {
        while (depth <= n && in[depth])
            ++depth;
    }
    /* inside projector i+1: c_i e / tau^i (c_0 e for i = 0) */
    dz[0] = K->c[0] * e;
    HD_FUNROLL
    for (i = 1; i <= n; ++i)
        dz[i] = HD_SAT(e * K->ci[i]);
    if (vec || depth <= n) { /* some projector is left: the power is needed */
        HD_L(hd_fpowers)(vec, n, e, K->alpha, K->levant,
                         pre_ia ? *pre_ia : HD_L(hd_ipow)(e, K->alpha), ea);
        HD_FUNROLL
        for (i = 0; i <= n; ++i) {
            /* outside: tau k_i |e|^p_i sign e */
            dz[i] = HD_SEL(in[i], dz[i], HD_SAT(K->tk[i] * ea[i]));
            if (K->flags) /* E_{i+1} = 0: a projector below i+1 is left */
                dz[i] = HD_SEL(i > depth, HD_C(0.0), dz[i]);
        }
    }
    /* from the top down; backward Taylor coefficients (-1)^(j-1) tau^(j-1)/j! */
    HD_FUNROLL
    for (i = 2; i <= n; ++i)
        nb[i] = (i % 2 == 0) ? -K->tt[i] : K->tt[i];
    o->z[n] = HD_SAT(z[n] + dz[n]);
    HD_FUNROLL
    for (i = n; i-- > 0;) {
        const HD_T S = HD_L(hd_fsum)(sat, o->z + i, nb, n - i);
        o->z[i] = HD_SAT(z[i] + HD_SAT(HD_SAT(K->tau * S) + dz[i]));
    }
    o->depth = depth;
}
