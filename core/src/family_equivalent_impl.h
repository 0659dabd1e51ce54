/*
 * Template (one per flavour): Koch and Reichhartinger's discrete-time
 * equivalent [KR18] (docs/methods.md, "Discrete-time equivalent"):
 *     z+ = Phi z + g(zeta) (y - z_0),  Phi_ij = tau^(j-i)/(j-i)!,
 *     zeta = exp(-tau r |e|^(alpha-1))   (exact mapping of the eigenvalue),
 * g placing every eigenvalue of Phi - g e_1^T at zeta: g_i = gamma_i / tau^i
 * with gamma from the unit triangular system of hd_pole_gains in
 * delta = 1 - zeta = -expm1(-tau r |e|^(alpha-1)) (no cancellation for
 * small delta). At alpha = 1 a linear observer with every pole at
 * exp(-tau r).
 * [KR18] S. Koch, M. Reichhartinger, "Discrete-time equivalent homogeneous
 * differentiators", 15th Int. Workshop on Variable Structure Systems (2018).
 */
static inline void HD_L(hd_fk_equivalent)(const HD_TYPE(ndiff) *s, const HD_L(hd_fk) *K,
                                          HD_T y, int sat, HD_L(hd_fnext) *o)
{
    const unsigned n = s->p.order;
    const HD_T *z = s->z;
    const HD_T e = HD_SAT(y - z[0]);
    HD_T x, delta, dp, gam[HD_MAX_STATES];
    unsigned i, j;
    if (s->p.alpha == HD_C(1.0))
        x = HD_SAT(K->tau * s->p.r);
    else if (e == 0)
        x = (HD_T)HUGE_VAL; /* |0|^(alpha-1) = inf: zeta = 0 (and e = 0 corrects nothing) */
    else
        x = HD_SAT(HD_SAT(K->tau * s->p.r) * HD_L(hd_ipow)(e, s->p.alpha));
    delta = -(HD_T)expm1(-(double)x); /* in [0, 1] */
    /* gamma_k = C(n+1, k+1) delta^(k+1) - sum_{j>k} (B^k)_0j gamma_j */
    dp = delta;
    for (i = 0; i <= n; ++i) { /* dp = delta^(i+1), stored first */
        gam[i] = dp;
        dp *= delta;
    }
    for (i = n + 1; i-- > 0;) {
        HD_T v = s->bn[i + 1] * gam[i];
        for (j = i + 1; j <= n; ++j)
            v -= s->br[i][j] * gam[j];
        gam[i] = v;
    }
    for (i = 0; i < n; ++i) {
        const HD_T S = HD_L(hd_fsum)(sat, z + i, K->tt, n - i);
        o->z[i] = HD_SAT(z[i] + HD_SAT(HD_SAT(K->tau * S) + HD_SAT(HD_SAT(gam[i] * K->ci[i]) * e)));
    }
    o->z[n] = HD_SAT(z[n] + HD_SAT(HD_SAT(gam[n] * K->ci[n]) * e));
    o->depth = 0;
}
