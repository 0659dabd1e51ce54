/*
 * Template (one per flavour): implicit Euler at any order ([CR], [MBA21];
 * docs/methods.md, "Implicit"):
 *     z_i+ = z_i + tau (z_{i+1}+ + k_i |e+|^(p_i) sign e+),  e+ = y - z_0+.
 * Back-substituted: b = y - sum_j tau^j z_j, sign(e+) = sign(b), r = |e+|
 * the root of r + sum_j c_j r^(p_j) = |b|, c_j = tau^(j+1) k_j (hd_root_n,
 * kernel_common_impl.h: the seeds' root at any number of terms).
 * At alpha = n/(n+1), p_n = 0 and the last sign is set-valued: when
 * |b| <= c_n, e+ = 0 and that term is b / c_n. Then, from the top down,
 * z_n+ = z_n + tau k_n E_n, z_i+ = z_i + tau (z_{i+1}+ + k_i E_i),
 * z_0+ = y - e+. At n = 1 this is the seeds' implicit Euler ([S] eq. 9,
 * [M] eq. 19), including its closed form at alpha = 1/2 and its limits, and
 * it is how the seeds' implicit Euler steps (implicit_impl.h).
 * [CR] J. E. Carvajal-Rubio, J. D. Sanchez-Torres, M. Defoort, A. G.
 * Loukianov et al., implicit discretizations of homogeneous
 * differentiators, Int. J. Robust Nonlinear Control (2021).
 * [MBA21] M. R. Mojallizadeh, B. Brogliato, V. Acary, "Discrete-time
 * differentiators: design and comparative analysis" (2021).
 */
/* n: the order (1 for the seeds' implicit Euler); z: the estimates. */
static inline void HD_L(hd_fk_implicit)(unsigned n, const HD_T *z, const HD_L(hd_fk) *K, HD_T y,
                                        int sat, HD_L(hd_fnext) *o)
{
    const HD_T alpha = K->alpha;
    HD_T b = HD_SAT(y - z[0]), B, sb, ep = 0, top;
    HD_T c[HD_MAX_STATES], E[HD_MAX_STATES];
    int direct = 0; /* the top correction is b / tau^n (e+ -> 0 limits) */
    int keep = 0;   /* b = 0: z_n+ = z_n exactly (also its sign of zero)  */
    unsigned i;
    for (i = 1; i <= n; ++i)
        b = HD_SAT(b - HD_SAT(K->tp[i] * z[i]));
    B = HD_FABS(b);
    sb = HD_L(hd_sign)(b);
    for (i = 0; i <= n; ++i)
        c[i] = HD_SAT(K->tk[i] * K->tp[i]);
    for (i = 0; i <= n; ++i)
        E[i] = 0;
    if (K->levant && alpha != HD_C(1.0)) {
        if (B <= c[n]) {
            direct = 1; /* sliding: e+ = 0, the set-valued sign is b / c_n */
        } else if (n == 1) {
            /* sqrt(r) solves s^2 + tau k_0 s - (|b| - tau^2 k_1) = 0 */
            HD_T sq = HD_L(hd_quad_root)(c[0], HD_SAT(B - c[1]), sat);
            ep = HD_SAT(sb * HD_SAT(sq * sq));
            E[1] = sb;
        } else {
            int tiny;
            HD_T r = HD_L(hd_root_n)(HD_SAT(B - c[n]), c, n, alpha, &tiny);
            ep = tiny ? 0 : sb * r;
            if (!tiny) {
                HD_L(hd_fpowers)(0, n, ep, alpha, 1, HD_L(hd_ipow)(ep, alpha), E);
            }
            E[n] = sb;
            if (tiny) /* the smallest exponent below the top carries |b| - c_n */
                E[n - 1] = HD_SAT(sb * HD_SAT(HD_SAT(B - c[n]) / c[n - 1]));
        }
    } else if (B == 0) {
        ep = 0; /* every E_j = 0 */
        keep = 1;
    } else if (alpha == HD_C(1.0)) {
        HD_T d = HD_C(1.0);
        for (i = 0; i <= n; ++i)
            d = HD_SAT(d + c[i]);
        ep = b / d; /* the linear solve */
        for (i = 0; i <= n; ++i)
            E[i] = ep;
    } else {
        int tiny;
        HD_T r = HD_L(hd_root_n)(B, c, n + 1, alpha, &tiny);
        if (tiny) {
            direct = 1; /* r -> 0: the top term carries all of |b| */
        } else {
            ep = sb * r;
            HD_L(hd_fpowers)(0, n, ep, alpha, 0, HD_L(hd_ipow)(ep, alpha), E);
        }
    }
    if (direct) {
        ep = 0;
        /* tau k_n (b / c_n); b = 0 is itself (b / tau^n, also when tau^n
         * underflows to 0) */
        top = b == 0 ? b : HD_SAT(b / K->tp[n]);
        for (i = 0; i < n; ++i)
            E[i] = 0;
    } else {
        top = HD_SAT(K->tk[n] * E[n]);
    }
    o->z[n] = keep ? z[n] : HD_SAT(z[n] + top);
    for (i = n; i-- > 1;)
        o->z[i] = HD_SAT(z[i] + HD_SAT(K->tau * HD_SAT(o->z[i + 1] + HD_SAT(K->k[i] * E[i]))));
    o->z[0] = HD_SAT(y - ep);
    o->depth = 0;
}
