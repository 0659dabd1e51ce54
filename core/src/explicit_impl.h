/*
 * Template (one per flavour): the explicit methods, BD and E2D.
 * s: state (read only), y: sample, h: period of this step, sat: saturate.
 */

/* Backward difference: v_k = (y_k - y_{k-1}) / h (docs/methods.md, BD); z1 holds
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
 *   z1+ = z1 + h (z2 + k1 |e|^a sign e),  z2+ = z2 + h k2 |e|^(2a-1) sign e:
 * the family's Euler scheme at n = 1 ([L03]; hd_fk_taylor,
 * family_taylor_impl.h, through the view of seed_member_impl.h), on plain
 * values: the one-channel step (vec = 0) and the group loop over channels
 * (vec = 1, hd_run_group, vectorised by the compiler) run this same code.
 * pre_ia: NULL or hd_ipow(e, alpha) computed beforehand. */
HD_ALWAYS_INLINE void HD_L(hd_lane_e2d)(int vec, int sat, HD_T z1, HD_T z2, HD_T y, HD_T h, HD_T k1,
                                        HD_T k2, HD_T alpha, const HD_T *pre_ia, HD_T *nz1,
                                        HD_T *nz2)
{
    const HD_T z[2] = {z1, z2};
    HD_L(hd_seed) v;
    HD_L(hd_fk) K;
    HD_L(hd_fnext) o;
    HD_L(hd_seed_fk)(&v, &K, sat, h, k1, k2, alpha);
    HD_L(hd_fk_taylor)(vec, 0, 1, z, &K, y, sat, pre_ia, &o);
    *nz1 = o.z[0];
    *nz2 = o.z[1];
}
static inline void HD_L(hd_k_e2d)(const HD_TYPE(diff) *s, HD_T y, HD_T h, int sat,
                                  HD_L(hd_next) *o)
{
    HD_L(hd_lane_e2d)(0, sat, s->z1, s->z2, y, h, s->k1, s->k2, s->p.alpha, 0, &o->z1,
                      &o->z2);
    o->eps = s->eps;
    o->in1 = o->in2 = 0;
}
