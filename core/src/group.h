/*
 * Internal: the group loop's plain steps (group.c, group_impl.h). A group is
 * up to HD_GROUP channels of one grouped method (E2D and the projectors)
 * stepped side by side, each channel's state in a lane of small arrays
 * (hd_lanes_*); diff_impl.h (hd_run_group) loads the lanes from the states,
 * calls hd_group_steps_* for as many samples as are the plain case for every
 * lane, steps any other sample with each channel's own full rule, and writes
 * the lanes back.
 */
#ifndef HD_GROUP_H
#define HD_GROUP_H

#include <stddef.h>
#include <stdint.h>

#include "homodiff/homodiff.h"

/* Lanes per group: 8 doubles = one AVX-512 vector (two AVX2, four SSE2). */
#define HD_GROUP 8

#define HD_LANES_DECL(T, S)                                                                  \
    typedef struct hd_lanes_##S {                                                            \
        T z1[HD_GROUP], z2[HD_GROUP];  /* the states                                      */ \
        T hv[HD_GROUP];                /* period of each lane (dt = 0)                    */ \
        T k1[HD_GROUP], k2[HD_GROUP];  /* gains                                           */ \
        T om[HD_GROUP], al[HD_GROUP];  /* 1 - theta, alpha                                */ \
        T g21[HD_GROUP];               /* (1-theta) k2 / k1 (projectors but SIHD-2)       */ \
        T b1[HD_GROUP], b2[HD_GROUP];  /* SIHD-2's bounds for the period of the lane      */ \
        T hb;                          /* dt = 1: the period of b1, b2 (0: none yet)      */ \
        uint64_t sd[HD_GROUP], sd2[HD_GROUP]; /* steps inside SD, inside SD and SD'       */ \
        ptrdiff_t yo[HD_GROUP];        /* offset of each lane's channel in a sample row   */ \
    } hd_lanes_##S;                                                                          \
    /* From sample 0 of y (sample k at k*yts, lane c at yo[c]) and h[0] (dt),          */    \
    /* steps every lane while the sample is the plain case for all of them: finite     */    \
    /* samples, a valid period (dt), a finite result. Writes the outputs of channels   */    \
    /* 0..m-1 (z1o/z2o may be NULL; channel c of sample k at c*ocs + k*ots), adds to   */    \
    /* sd, sd2, and returns the number of samples stepped (< n: sample returned is not */    \
    /* the plain case; the lanes are those before it).                                  */    \
    size_t hd_group_steps_##S(hd_method method, int dt, hd_lanes_##S *L, const T *y,          \
                              ptrdiff_t yts, const T *h, T *z1o, T *z2o, ptrdiff_t ocs,      \
                              ptrdiff_t ots, size_t m, size_t n);

HD_LANES_DECL(double, f64)
HD_LANES_DECL(float, f32)

#undef HD_LANES_DECL

#endif
