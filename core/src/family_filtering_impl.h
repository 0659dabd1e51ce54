/*
 * Template (one per flavour): Levant and Livne's filtering differentiator
 * [LL20], written with sigma = z_0 - y (their sign), differentiation order
 * n, filtering order n_f, N = n + n_f, gains k_j = kappa_j L^((j+1)/(N+1))
 * (docs/methods.md, "Filtering differentiator"). phi = w_1 if n_f > 0, else
 * sigma; with psi = |phi|^(-1/(N+1)) (the one power of the step),
 * |phi|^((N+1-m)/(N+1)) sign(phi) = phi psi^m:
 *   w_i+    = w_i + tau (-k_{i-1} [w_1]^((N+1-i)/(N+1)) + w_{i+1}),  i < n_f,
 *   w_nf+   = w_nf + tau (-k_{nf-1} [w_1]^((n+1)/(N+1)) + sigma),
 *   z_i+    = z_i + sum_{j=1}^{n-i} tau^j/j! z_{i+j}
 *                 - tau k_{nf+i} [phi]^((n-i)/(N+1)).
 * With n_f = 0 it is the Taylor scheme at alpha = n/(n+1).
 * [LL20] A. Levant, M. Livne, "Robust exact filtering differentiators",
 * European Journal of Control 55 (2020).
 */
/* n = s->p.order, nf = s->p.n_filter, z = s->z, w = s->w (or the hot
 * path's copies of them, family_impl.h, hd_fhot); always inlined so that
 * the hot path's copies with a constant n unroll. */
HD_ALWAYS_INLINE void HD_L(hd_fk_filtering)(unsigned n, unsigned nf, const HD_TYPE(ndiff) *s,
                                            const HD_T *z, const HD_T *w,
                                            const HD_L(hd_fk) *K, HD_T y, int sat,
                                            HD_L(hd_fnext) *o)
{
    const unsigned N = n + nf;
    const HD_T sigma = HD_SAT(z[0] - y);
    const HD_T phi = nf > 0 ? w[0] : sigma;
    const HD_T aN = (HD_T)N / (HD_T)(N + 1); /* |phi|^(aN - 1) = psi */
    HD_T pw[HD_MAX_STATES + 1];               /* pw[m] = [phi]^((N+1-m)/(N+1)) */
    unsigned i, m;
    if (phi == 0) {
        HD_FUNROLL
        for (m = 0; m <= N + 1; ++m)
            pw[m] = 0;
    } else {
        const HD_T psi = HD_L(hd_ipow)(phi, aN);
        pw[0] = phi;
        HD_FUNROLL
        for (m = 1; m <= N; ++m)
            pw[m] = pw[m - 1] * psi;
        pw[N + 1] = HD_L(hd_sign)(phi);
    }
    HD_FUNROLL
    for (i = 1; i <= nf; ++i) { /* w_i is w[i-1] */
        const HD_T next = i < nf ? w[i] : sigma;
        o->w[i - 1] = HD_SAT(w[i - 1] +
                             HD_SAT(K->tau * HD_SAT(next - HD_SAT(s->k[i - 1] * pw[i]))));
    }
    HD_FUNROLL
    for (i = 0; i < n; ++i) {
        const HD_T S = HD_L(hd_fsum)(sat, z + i, K->tt, n - i);
        o->z[i] = HD_SAT(z[i] + HD_SAT(K->tau * HD_SAT(S - HD_SAT(s->k[nf + i] * pw[nf + i + 1]))));
    }
    o->z[n] = HD_SAT(z[n] - HD_SAT(K->tk[nf + n] * pw[N + 1]));
    o->depth = 0;
}
