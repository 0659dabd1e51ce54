/*
 * Template (one per flavour): the explicit methods, BD and E2D.
 * s: state (read only), y: sample, h: period of this step, sat: saturate.
 */

/* Backward difference: v_k = (y_k - y_{k-1}) / h (methods.md, BD); z1 holds
 * the previous sample. */
static inline void HD_L(hd_k_bd)(const HD_TYPE(diff) *s, HD_T y, HD_T h, int sat,
                                 HD_L(hd_next) *o)
{
    o->z1 = y;
    o->z2 = HD_SAT(HD_SAT(y - s->z1) / h);
    o->eps = s->eps;
    o->in1 = o->in2 = 0;
}

/* Explicit Euler, [P] eq. 3, [M] eq. 17 (old z2 in z1+):
 *   z1+ = z1 + h (z2 + k1 |e|^a sign e),  z2+ = z2 + h k2 |e|^(2a-1) sign e.
 * pre: NULL or the power computed beforehand (hd_pre). */
static inline void HD_L(hd_k_e2d)(const HD_TYPE(diff) *s, HD_T y, HD_T h, int sat,
                                  const HD_L(hd_pre) *pre, HD_L(hd_next) *o)
{
    HD_T e = HD_SAT(y - s->z1), ia, ea, eb;
    HD_L(hd_powers)(e, s->p.alpha, pre ? &pre->ia : 0, &ia, &ea, &eb);
    o->z1 = HD_SAT(s->z1 + HD_SAT(h * HD_SAT(s->z2 + HD_SAT(s->k1 * ea))));
    o->z2 = HD_SAT(s->z2 + HD_SAT(HD_SAT(h * s->k2) * eb));
    o->eps = s->eps;
    o->in1 = o->in2 = 0;
}
