/*
 * Template (one per flavour): the projector methods SIDP/SIDMP ([P] eq. 13
 * and its theta version), SIHD-1 ([S] eq. 10-11, 14), SIHD-2 ([S] eq. 12-13,
 * 15; [M] eq. 23-27). methods.md, The projector: for q in {1, 2},
 * p = q(1-a), l_q = lambda_q (mu h)^q = k_q h^q,
 *     inside_q  <=>  (1-theta) |e|^p < l_q,
 *     N_q = (1-theta) |e|^p sign(e) / l_q  inside,  sign(e) outside.
 * With ia = |e|^(a-1) (one pow-class call, hd_powers): inside_q <=>
 * (1-theta) < l_q ia^q, and inside the products with the gains simplify
 * exactly:
 *     h k1 |e|^a N_1          = (1-theta) e
 *     h k2 |e|^(2a-1) N_2     = (1-theta) e / h
 *     h k2 |e|^(2a-1) N_1     = ((1-theta) k2 / k1) |e|^a sign(e)
 * Outside: h k1 |e|^a sign(e) and h k2 |e|^(2a-1) sign(e). Everything that
 * does not need the power ((1-theta) e / h, (1-theta) k2 / k1) is computed
 * beside it, so only multiplications, compares and selects follow the pow.
 * The selects stay branches: a correctly predicted one takes the pow off
 * the recursion's critical path when the taken side does not need it
 * (inside SD: dz1 = (1-theta) e), and branch-free bit selects measured
 * slower on the seeds' data (the sides are predictable there).
 * method: one of the four (a constant in the block loops); pre: NULL or
 * the power and gain ratio computed beforehand (hd_pre).
 */
static inline void HD_L(hd_k_projector)(hd_method method, const HD_TYPE(diff) *s, HD_T y,
                                        HD_T h, int sat, const HD_L(hd_pre) *pre,
                                        HD_L(hd_next) *o)
{
    const HD_T om = HD_C(1.0) - s->p.theta; /* 1 - theta, in (0, 1] */
    HD_T e = HD_SAT(y - s->z1), ia, ea, eb, dz1, dz2, dz2_sd2, g21;
    HD_T hk1 = HD_SAT(h * s->k1), hk2 = HD_SAT(h * s->k2), l2 = HD_SAT(hk2 * h);
    int in1, in2;
    HD_L(hd_powers)(e, s->p.alpha, pre ? &pre->ia : 0, &ia, &ea, &eb);
    in1 = om < HD_SAT(hk1 * ia);
    in2 = om < HD_SAT(HD_SAT(l2 * ia) * ia);
    /* h k1 |e|^a N_1 */
    dz1 = in1 ? om * e : HD_SAT(hk1 * ea);
    /* h k2 |e|^(2a-1) N_q, times the flag E = inside_1 for SIHD-1/2 */
    if (method == HD_METHOD_SIHD2) {
        dz2_sd2 = HD_SAT(om * e / h);
        dz2 = !in1 ? 0 : (in2 ? dz2_sd2 : HD_SAT(hk2 * eb));
    } else {
        g21 = sat ? HD_SAT(HD_SAT(s->k2 * om) / s->k1) : pre ? pre->g21 : HD_L(hd_g21)(s);
        dz2 = in1 ? HD_SAT(g21 * ea) : HD_SAT(hk2 * eb);
        if (method == HD_METHOD_SIHD1 && !in1)
            dz2 = 0;
    }
    /* z2+ = z2 + dz2,  z1+ = z1 + h z2+ + dz1 */
    o->z2 = HD_SAT(s->z2 + dz2);
    o->z1 = HD_SAT(s->z1 + HD_SAT(HD_SAT(h * o->z2) + dz1));
    o->eps = s->eps;
    o->in1 = in1;
    o->in2 = in2;
}
