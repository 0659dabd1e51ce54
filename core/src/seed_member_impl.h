/*
 * Template (one per flavour, after the family's kernel templates): the
 * seeds' two-state differentiator (hd_diff_*) seen by the family's kernels
 * as their n = 1 member. E2D, implicit Euler and SIHD-2 have no recursion of
 * their own: their steps (explicit_impl.h, implicit_impl.h, projector_impl.h)
 * are the family's Euler ([P] eq. 3, [M] eq. 17), implicit ([S] eq. 9,
 * [M] eq. 19) and semi-implicit ([S] eq. 12-13, 15) kernels at n = 1 with
 *     k_0 = k1, k_1 = k2, tau = h,
 * and for SIHD-2 flags on and the seeds' weights c_0 = c_1 = 1 - theta
 * (the family's default weights are (1 - theta, (1 - sqrt(theta))^2): the
 * same at theta = 0 only; docs/methods.md, "Semi-implicit with projectors").
 * The seeds' state keeps its public layout, its own rules (validation,
 * default start, rejection, saturating redo, counters) and its group loop
 * over channels; only the constants of the period, which the family caches
 * in its state, are computed here per step as the seeds always did
 * (HD_SAT: clamped on the saturating redo).
 */

/* Storage of the n = 1 view; the kernels read it through an hd_fk. */
typedef struct HD_L(hd_seed) {
    HD_T k[2];  /* k1, k2                                    */
    HD_T tp[2]; /* 1, h                                      */
    HD_T tk[2]; /* h k1, h k2                                */
    HD_T c[2];  /* SIHD-2: 1 - theta, 1 - theta              */
    HD_T ci[2]; /* SIHD-2: c_i / h^i                         */
    HD_T bq[2]; /* SIHD-2: its bounds b_1, b_2 for h (hd_sd_bounds_of) */
} HD_L(hd_seed);

/* The view of a seeds' state with gains k1, k2 and exponent alpha for the
 * period h (levant at n = 1: alpha = 1/2). tau^j/j! and tau^(j-1)/j! are
 * read from j = 2 on only: not at n = 1. */
HD_ALWAYS_INLINE void HD_L(hd_seed_fk)(HD_L(hd_seed) *v, HD_L(hd_fk) *K, int sat, HD_T h,
                                       HD_T k1, HD_T k2, HD_T alpha)
{
    v->k[0] = k1;
    v->k[1] = k2;
    v->tp[0] = HD_C(1.0);
    v->tp[1] = h;
    v->tk[0] = HD_SAT(h * k1);
    v->tk[1] = HD_SAT(h * k2);
    K->alpha = alpha;
    K->levant = alpha == HD_C(0.5);
    K->flags = 0;
    K->k = v->k;
    K->c = 0;
    K->tau = h;
    K->tp = v->tp;
    K->tf = K->tt = 0;
    K->tk = v->tk;
    K->ci = K->bq = 0;
}

/* SIHD-2's part of the view: om = 1 - theta, the bounds b1, b2 of h. */
HD_ALWAYS_INLINE void HD_L(hd_seed_sihd2)(HD_L(hd_seed) *v, HD_L(hd_fk) *K, int sat, HD_T h,
                                          HD_T om, HD_T b1, HD_T b2)
{
    v->c[0] = v->c[1] = om;
    v->ci[0] = om;
    v->ci[1] = HD_SAT(om / h); /* off the recursion's critical path */
    v->bq[0] = b1;
    v->bq[1] = b2;
    K->flags = 1;
    K->c = v->c;
    K->ci = v->ci;
    K->bq = v->bq;
}
