/*
 * Template (one per flavour): the projector methods SIDP/SIDMP ([P] eq. 13
 * and its theta version), SIHD-1 ([S] eq. 10-11, 14), SIHD-2 ([S] eq. 12-13,
 * 15; [M] eq. 23-27). methods.md, The projector: for q in {1, 2},
 * p = q(1-a), l_q = lambda_q (mu h)^q = k_q h^q,
 *     inside_q  <=>  (1-theta) |e|^p < l_q,
 *     N_q = (1-theta) |e|^p sign(e) / l_q  inside,  sign(e) outside.
 * With a = |e|^(1-a) (one pow-class call): |e|^p = a (q = 1), a^2 (q = 2),
 * and inside the products with the gains simplify exactly:
 *     h k1 |e|^a N_1          = (1-theta) e
 *     h k2 |e|^(2a-1) N_2     = (1-theta) e / h
 *     h k2 |e|^(2a-1) N_1     = (k2 / k1) (1-theta) |e|^a sign(e)
 * Outside: h k1 |e|^a sign(e) and h k2 |e|^(2a-1) sign(e).
 * method: one of the four (a constant in the block loops).
 */
static inline void HD_L(hd_k_projector)(hd_method method, const HD_TYPE(diff) *s, HD_T y,
                                        HD_T h, int sat, HD_L(hd_next) *o)
{
    const HD_T om = HD_C(1.0) - s->p.theta; /* 1 - theta, in (0, 1] */
    HD_T e = HD_SAT(y - s->z1), a, ea, eb, dz1, dz2;
    HD_T hk1 = HD_SAT(h * s->k1), hk2 = HD_SAT(h * s->k2);
    int in1, in2;
    HD_L(hd_powers)(e, s->p.alpha, &a, &ea, &eb);
    in1 = om * a < hk1;
    in2 = om * (a * a) < HD_SAT(hk2 * h);
    /* h k1 |e|^a N_1 */
    dz1 = in1 ? om * e : HD_SAT(hk1 * ea);
    /* h k2 |e|^(2a-1) N_q, times the flag E = inside_1 for SIHD-1/2 */
    if (method == HD_METHOD_SIHD2) {
        dz2 = !in1 ? 0 : (in2 ? HD_SAT(om * e / h) : HD_SAT(hk2 * eb));
    } else {
        dz2 = in1 ? HD_SAT(HD_SAT(s->k2 * (om * ea)) / s->k1) : HD_SAT(hk2 * eb);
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
