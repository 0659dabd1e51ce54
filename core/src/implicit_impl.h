/*
 * Template (one per flavour): fully implicit Euler ([S] eq. 9, [M] eq. 19;
 * docs/methods.md, Implicit Euler). Unknown e+ = y - z1+; with b = y - z1 - h z2,
 * e+ = sign(b) r where r >= 0 solves r + h k1 r^a + h^2 k2 r^(2a-1) = |b|;
 * then z2+ = z2 + h k2 |e+|^(2a-1) sign(e+), z1+ = y - e+. This is the
 * family's implicit scheme at n = 1 ([CR], [MBA21]; hd_fk_implicit,
 * family_implicit_impl.h, with its root solve hd_root_n and its closed forms
 * at a = 1/2 and a = 1), called through the view of seed_member_impl.h.
 */
static inline void HD_L(hd_k_implicit)(const HD_TYPE(diff) *s, HD_T y, HD_T h, int sat,
                                       HD_L(hd_next) *o)
{
    const HD_T z[2] = {s->z1, s->z2};
    HD_L(hd_seed) v;
    HD_L(hd_fk) K;
    HD_L(hd_fnext) f;
    HD_L(hd_seed_fk)(&v, &K, sat, h, s->k1, s->k2, s->p.alpha);
    HD_L(hd_fk_implicit)(1, z, &K, y, sat, &f);
    o->z1 = f.z[0];
    o->z2 = f.z[1];
    o->eps = s->eps;
    o->in1 = o->in2 = 0;
}
