/*
 * Template (one per flavour, after hd_real.h): the group loop's plain steps
 * (group.h). Each sample is a few loops over the HD_GROUP lanes with a
 * constant trip count, which the compiler vectorises: the samples and their
 * check, the powers (our exp/log, hd_vpow1, in double; libm's powf, a
 * scalar loop, in float), the step (hd_lane_e2d / hd_lane_projector with
 * vec = 1: bit selects, no branch), the check of the result, the commit.
 * The lanes compute exactly what the one-channel step computes.
 */
#include "hd_select.h"
#include "kernel_common_impl.h"
#include "family_kernel_common_impl.h" /* E2D, SIHD-2: the family's kernels at n = 1 */
#include "family_taylor_impl.h"
#include "family_sihd_impl.h"
#include "seed_member_impl.h"
#include "explicit_impl.h"
#include "projector_impl.h"

/* contig (a constant): the lanes are channels 0..HD_GROUP-1 of interleaved
 * data (lane c at y[c], its outputs at z1o[c], z2o[c], both outputs given):
 * one vector load and two vector stores per sample instead of a loop of
 * scalar ones. */
HD_ALWAYS_INLINE size_t HD_L(hd_gsteps)(hd_method method, int dt, int contig, HD_L(hd_lanes) *L,
                                        const HD_T *y, ptrdiff_t yts, const HD_T *h, HD_T *z1o,
                                        HD_T *z2o, ptrdiff_t ocs, ptrdiff_t ots, size_t m,
                                        size_t n)
{
    enum { G = HD_GROUP };
    HD_T z1[G], z2[G], hv[G], b1[G], b2[G], yv[G], ia[G], n1[G], n2[G];
    int i1[G], i2[G];
    uint64_t sd[G], sd2[G];
    size_t k, c;
    for (c = 0; c < G; ++c) {
        z1[c] = L->z1[c];
        z2[c] = L->z2[c];
        hv[c] = L->hv[c];
        b1[c] = L->b1[c];
        b2[c] = L->b2[c];
        sd[c] = sd2[c] = 0;
    }
    for (k = 0; k < n; ++k) {
        const HD_T *yk = y + (ptrdiff_t)k * yts;
        int bad = 0;
        if (dt) {
            const HD_T hk = h[k];
            if (!(hk > 0 && hk <= HD_TMAX))
                break;
            for (c = 0; c < G; ++c)
                hv[c] = hk;
            if (method == HD_METHOD_SIHD2 && hk != L->hb) { /* the bounds of this period */
                for (c = 0; c < G; ++c)
                    HD_L(hd_sd_bounds_of)(hk, L->k1[c], L->k2[c], L->om[c], L->al[c], &b1[c],
                                          &b2[c]);
                L->hb = hk;
            }
        }
        for (c = 0; c < G; ++c) {
            yv[c] = contig ? yk[c] : yk[L->yo[c]];
            bad |= !(HD_FABS(yv[c]) <= HD_TMAX);
        }
        if (bad)
            break;
        /* ia = hd_ipow(y - z1, alpha) of each lane. With libm's power (a
         * scalar loop anyway), SIHD-2's lanes inside SD and SD' skip it: their
         * step does not read ia (hd_lane_projector selects (1-theta) e and
         * (1-theta) e / h), so any finite value gives the same bits. */
        for (c = 0; c < G; ++c) {
            const HD_T ae = HD_FABS(yv[c] - z1[c]);
            if (HD_VPOW_LIBM && method == HD_METHOD_SIHD2 && ae < b1[c] && ae < b2[c])
                ia[c] = HD_C(1.0);
            else
                ia[c] = HD_VPOW1(ae, L->al[c]);
        }
        if (method == HD_METHOD_E2D)
            for (c = 0; c < G; ++c) {
                HD_L(hd_lane_e2d)(1, 0, z1[c], z2[c], yv[c], hv[c], L->k1[c], L->k2[c],
                                  L->al[c], &ia[c], &n1[c], &n2[c]);
                i1[c] = i2[c] = 0;
            }
        else
            for (c = 0; c < G; ++c)
                HD_L(hd_lane_projector)(method, 1, 0, z1[c], z2[c], yv[c], hv[c], L->k1[c],
                                        L->k2[c], L->om[c], L->al[c], L->g21[c], b1[c], b2[c],
                                        &ia[c], &n1[c], &n2[c], &i1[c], &i2[c]);
        for (c = 0; c < G; ++c)
            bad |= !((HD_FABS(n1[c]) <= HD_TMAX) & (HD_FABS(n2[c]) <= HD_TMAX));
        if (bad)
            break;
        for (c = 0; c < G; ++c) {
            z1[c] = n1[c];
            z2[c] = n2[c];
            sd[c] += (uint64_t)(i1[c] != 0);
            sd2[c] += (uint64_t)((i1[c] != 0) & (i2[c] != 0));
        }
        if (contig) {
            HD_T *o1 = z1o + (ptrdiff_t)k * ots, *o2 = z2o + (ptrdiff_t)k * ots;
            for (c = 0; c < G; ++c) {
                o1[c] = n1[c];
                o2[c] = n2[c];
            }
        } else {
            for (c = 0; c < m; ++c) {
                const ptrdiff_t o = (ptrdiff_t)c * ocs + (ptrdiff_t)k * ots;
                if (z1o)
                    z1o[o] = n1[c];
                if (z2o)
                    z2o[o] = n2[c];
            }
        }
    }
    for (c = 0; c < G; ++c) {
        L->z1[c] = z1[c];
        L->z2[c] = z2[c];
        L->b1[c] = b1[c];
        L->b2[c] = b2[c];
        L->sd[c] += sd[c];
        L->sd2[c] += sd2[c];
    }
    return k;
}

#define HD_GSTEPS_CASE(M)                                                                 \
    case M:                                                                               \
        if (!HD_HAS_METHOD(M)) /* not built in (hd_select.h) */                           \
            return 0;                                                                     \
        return dt       ? HD_L(hd_gsteps)(M, 1, 0, L, y, yts, h, z1o, z2o, ocs, ots, m, n)      \
               : contig ? HD_L(hd_gsteps)(M, 0, 1, L, y, yts, h, z1o, z2o, ocs, ots, m, n)      \
                        : HD_L(hd_gsteps)(M, 0, 0, L, y, yts, h, z1o, z2o, ocs, ots, m, n)

HD_VP_CLONES
size_t HD_L(hd_group_steps)(hd_method method, int dt, HD_L(hd_lanes) *L, const HD_T *y,
                            ptrdiff_t yts, const HD_T *h, HD_T *z1o, HD_T *z2o, ptrdiff_t ocs,
                            ptrdiff_t ots, size_t m, size_t n)
{
    /* interleaved full group with both outputs: lanes 0..G-1 at offsets
     * 0..G-1 (yo), outputs one element apart */
    int contig = m == HD_GROUP && ocs == 1 && z1o && z2o, c;
    for (c = 0; c < HD_GROUP; ++c)
        contig &= L->yo[c] == c;
    switch (method) {
    HD_GSTEPS_CASE(HD_METHOD_E2D);
    HD_GSTEPS_CASE(HD_METHOD_SIDP);
    HD_GSTEPS_CASE(HD_METHOD_SIDMP);
    HD_GSTEPS_CASE(HD_METHOD_SIHD1);
    HD_GSTEPS_CASE(HD_METHOD_SIHD2);
    default: return 0; /* not a grouped method: nothing stepped */
    }
}
#undef HD_GSTEPS_CASE
