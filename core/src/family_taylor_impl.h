/*
 * Template (one per flavour): the explicit schemes of the family.
 *
 * Euler [L03]:   z_i+ = z_i + tau (z_{i+1} + k_i |e|^(p_i) sign e),
 * Taylor [LL14]: z_i+ = z_i + sum_{j=1}^{n-i} tau^j/j! z_{i+j}
 *                           + tau k_i |e|^(p_i) sign e,
 * e = y - z_0, z_{n+1} = 0 (docs/methods.md, "Euler", "Taylor"). Both are
 * written as z_i + tau (S_i + k_i ea_i), S_i = z_{i+1} + sum_{j>=2}
 * tau^(j-1)/j! z_{i+j} (Euler: S_i = z_{i+1}); the top state as
 * z_n + (tau k_n) ea_n. At n = 1 both are the seeds' E2D ([P] eq. 3, [M]
 * eq. 17), and Euler at n = 1 is how the seeds' E2D steps
 * (explicit_impl.h).
 * [L03] A. Levant, Int. J. Control 76 (2003). [LL14] M. Livne, A. Levant,
 * "Proper discretization of homogeneous differentiators", Automatica 50
 * (2014).
 */
/* n: the order (a constant in the hot path's copies, family_impl.h, and 1
 * for the seeds' E2D, explicit_impl.h); z: the estimates; pre_ia: NULL or
 * hd_ipow(e, alpha) computed beforehand (the seeds' group loop); vec: see
 * hd_fpowers. Always inlined so that the loops unroll. */
HD_ALWAYS_INLINE void HD_L(hd_fk_taylor)(int vec, int taylor, unsigned n, const HD_T *z,
                                         const HD_L(hd_fk) *K, HD_T y, int sat,
                                         const HD_T *pre_ia, HD_L(hd_fnext) *o)
{
    const HD_T e = HD_SAT(y - z[0]);
    HD_T ea[HD_MAX_STATES];
    unsigned i;
    HD_L(hd_fpowers)(vec, n, e, K->alpha, K->levant,
                     pre_ia ? *pre_ia : HD_L(hd_ipow)(e, K->alpha), ea);
    HD_FUNROLL
    for (i = 0; i < n; ++i) {
        const HD_T S = taylor ? HD_L(hd_fsum)(sat, z + i, K->tt, n - i) : z[i + 1];
        o->z[i] = HD_SAT(z[i] + HD_SAT(K->tau * HD_SAT(S + HD_SAT(K->k[i] * ea[i]))));
    }
    o->z[n] = HD_SAT(z[n] + HD_SAT(K->tk[n] * ea[n]));
    o->depth = 0;
}
