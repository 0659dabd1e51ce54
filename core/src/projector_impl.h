/*
 * Template (one per flavour): the projector methods SIDP/SIDMP ([P] eq. 13
 * and its theta version), SIHD-1 ([S] eq. 10-11, 14), SIHD-2 ([S] eq. 12-13,
 * 15; [M] eq. 23-27). docs/methods.md, The projector: for q in {1, 2},
 * p = q(1-a), l_q = lambda_q (mu h)^q = k_q h^q,
 *     inside_q  <=>  (1-theta) |e|^p < l_q,
 *     N_q = (1-theta) |e|^p sign(e) / l_q  inside,  sign(e) outside.
 * With ia = |e|^(a-1) (one pow-class call, hd_ipow): inside_q <=>
 * (1-theta) < l_q ia^q, and inside the products with the gains simplify
 * exactly:
 *     h k1 |e|^a N_1          = (1-theta) e
 *     h k2 |e|^(2a-1) N_2     = (1-theta) e / h
 *     h k2 |e|^(2a-1) N_1     = ((1-theta) k2 / k1) |e|^a sign(e)
 * Outside: h k1 |e|^a sign(e) and h k2 |e|^(2a-1) sign(e). Everything that
 * does not need the power ((1-theta) e / h, (1-theta) k2 / k1) is computed
 * beside it, so only multiplications, compares and selects follow the pow.
 *
 * SIHD-2 is the family's semi-implicit scheme at n = 1 with flags and the
 * weights c_0 = c_1 = 1 - theta (hd_fk_sihd, family_sihd_impl.h, through
 * the view of seed_member_impl.h). Inside SD and SD' it needs no power at
 * all: (1-theta) e and (1-theta) e / h. Its two tests are therefore bounds
 * on |e| (hd_sihd_bound):
 *     inside_q  <=>  |e| < b_q = (l_q / (1-theta))^(1/(q(1-a)))   (a < 1),
 * computed once per period h, so that the one-channel step branches on
 * them and computes the power only outside (the recursion's critical path
 * is then a few additions and one division). b_q is the same inequality
 * with the power moved to the constant side; it can decide differently from
 * the form with ia only when |e| is within a few ulps of b_q (a measure-zero
 * set; every path of the core uses the bounds, so the paths agree bitwise).
 * SIDP, SIDMP and SIHD-1 are not family members (N_1 in the velocity, or
 * no flag with theta): they need ia in every case (g21 |e|^a sign(e)
 * inside), so they keep the test on ia.
 */

/* b_1, b_2 of SIHD-2 for the period h (hd_sihd_bound with l_1 = h k1,
 * l_2 = (h k2) h and the weight om = 1 - theta), from (h, k1, k2, alpha,
 * 1-theta) only, so every path gets the same bounds. */
static inline void HD_L(hd_sd_bounds_of)(HD_T h, HD_T k1, HD_T k2, HD_T om, HD_T alpha,
                                         HD_T *b1, HD_T *b2)
{
    *b1 = HD_L(hd_sihd_bound)(h * k1, om, alpha, 1);
    *b2 = HD_L(hd_sihd_bound)((h * k2) * h, om, alpha, 2);
}

/* The bounds of a state for the period h, kept with h (sd_h). */
static inline void HD_L(hd_sd_bounds)(HD_TYPE(diff) *s, HD_T h)
{
    HD_L(hd_sd_bounds_of)(h, s->k1, s->k2, HD_C(1.0) - s->p.theta, s->p.alpha, &s->sd_b1,
                          &s->sd_b2);
    s->sd_h = h;
}

/* Makes the bounds of the state those of the period h (SIHD-2 only). */
static inline void HD_L(hd_sd_for)(HD_TYPE(diff) *s, hd_method method, HD_T h)
{
    if (method == HD_METHOD_SIHD2 && h != s->sd_h)
        HD_L(hd_sd_bounds)(s, h);
}

/* SIHD-2 on plain values: the family's semi-implicit kernel at n = 1 (see
 * above); in1, in2: e inside SD, inside SD and SD'. */
HD_ALWAYS_INLINE void HD_L(hd_lane_sihd2)(int vec, int sat, HD_T z1, HD_T z2, HD_T y, HD_T h,
                                          HD_T k1, HD_T k2, HD_T om, HD_T alpha, HD_T b1,
                                          HD_T b2, const HD_T *pre_ia, HD_T *nz1, HD_T *nz2,
                                          int *in1, int *in2)
{
    const HD_T z[2] = {z1, z2};
    HD_L(hd_seed) v;
    HD_L(hd_fk) K;
    HD_L(hd_fnext) o;
    HD_L(hd_seed_fk)(&v, &K, sat, h, k1, k2, alpha);
    HD_L(hd_seed_sihd2)(&v, &K, sat, h, om, b1, b2);
    HD_L(hd_fk_sihd)(vec, 1, z, &K, y, sat, pre_ia, &o);
    *nz1 = o.z[0];
    *nz2 = o.z[1];
    *in1 = o.depth >= 1;
    *in2 = o.depth >= 2;
}

/*
 * One projector step on plain values: the one-channel step (vec = 0) and the
 * group loop over channels (vec = 1, hd_run_group: the compiler vectorises
 * it) run this same code, and the selects pick between computed values, so
 * both give the same bits. method: one of the four (a constant at every
 * call); pre_ia: NULL or hd_ipow(e, alpha) computed beforehand (required
 * with vec = 1); g21 = (1-theta) k2 / k1 (unused by SIHD-2); b1, b2: the
 * bounds of SIHD-2 for this h (unused by the others). in2_out: for SIHD-2
 * inside SD and SD', else inside SD'.
 */
HD_ALWAYS_INLINE void HD_L(hd_lane_projector)(hd_method method, int vec, int sat, HD_T z1,
                                              HD_T z2, HD_T y, HD_T h, HD_T k1, HD_T k2,
                                              HD_T om, HD_T alpha, HD_T g21, HD_T b1, HD_T b2,
                                              const HD_T *pre_ia, HD_T *nz1, HD_T *nz2,
                                              int *in1_out, int *in2_out)
{
    const HD_T e = HD_SAT(y - z1), hk1 = HD_SAT(h * k1), hk2 = HD_SAT(h * k2);
    const HD_T a1 = om * e; /* h k1 |e|^a N_1 inside SD: (1-theta) e (|om| <= 1) */
    const HD_T l2 = HD_SAT(hk2 * h);
    HD_T ia, ea[2], o1, o2, g, dz1, dz2;
    int in1, in2;
    if (method == HD_METHOD_SIHD2) {
        HD_L(hd_lane_sihd2)(vec, sat, z1, z2, y, h, k1, k2, om, alpha, b1, b2, pre_ia, nz1, nz2,
                            in1_out, in2_out);
        return;
    }
    ia = pre_ia ? *pre_ia : HD_L(hd_ipow)(e, alpha);
    HD_L(hd_fpowers)(vec, 1, e, alpha, alpha == HD_C(0.5), ia, ea);
    in1 = om < HD_SAT(hk1 * ia);
    in2 = om < HD_SAT(HD_SAT(l2 * ia) * ia);
    o1 = HD_SAT(hk1 * ea[0]);
    o2 = HD_SAT(hk2 * ea[1]);
    g = HD_SAT(g21 * ea[0]); /* h k2 |e|^(2a-1) N_1 inside SD */
    dz1 = HD_SEL(in1, a1, o1);
    /* SIHD-1: times the flag E = inside_1 */
    dz2 = HD_SEL(in1, g, method == HD_METHOD_SIHD1 ? HD_C(0.0) : o2);
    /* z2+ = z2 + dz2,  z1+ = z1 + h z2+ + dz1 */
    *nz2 = HD_SAT(z2 + dz2);
    *nz1 = HD_SAT(z1 + HD_SAT(HD_SAT(h * *nz2) + dz1));
    *in1_out = in1;
    *in2_out = in2;
}

/* SIHD-2's step of one state (s read only: the caller has made its bounds
 * those of h, hd_sd_for). Apart from the other projector methods' step so
 * that each stays small enough for the compiler to inline into the block
 * loops. */
HD_ALWAYS_INLINE void HD_L(hd_k_sihd2)(const HD_TYPE(diff) *s, HD_T y, HD_T h, int sat,
                                    HD_L(hd_next) *o)
{
    HD_L(hd_lane_sihd2)(0, sat, s->z1, s->z2, y, h, s->k1, s->k2, HD_C(1.0) - s->p.theta,
                        s->p.alpha, s->sd_b1, s->sd_b2, 0, &o->z1, &o->z2, &o->in1, &o->in2);
    o->eps = s->eps;
}

/* The step of one state of SIDP, SIDMP or SIHD-1 (s read only). */
HD_ALWAYS_INLINE void HD_L(hd_k_projector)(hd_method method, const HD_TYPE(diff) *s, HD_T y,
                                        HD_T h, int sat, HD_L(hd_next) *o)
{
    const HD_T om = HD_C(1.0) - s->p.theta; /* 1 - theta, in (0, 1] */
    const HD_T g21 = sat ? HD_SAT(HD_SAT(s->k2 * om) / s->k1) : HD_L(hd_g21)(s);
    HD_L(hd_lane_projector)(method, 0, sat, s->z1, s->z2, y, h, s->k1, s->k2, om, s->p.alpha,
                            g21, s->sd_b1, s->sd_b2, 0, &o->z1, &o->z2,
                            &o->in1, &o->in2);
    o->eps = s->eps;
}
