/*
 * The offline (zero-lag) mode's backward pass, fused with the combination of
 * the two passes (docs/methods.md, "Offline mode"): the two-filter form of a
 * fixed-interval smoother, D = M_f F + M_b R per sample, after
 * [FP69] D. C. Fraser and J. E. Potter, "The optimum linear smoother as a
 * combination of two optimum linear filters", IEEE Trans. Automatic
 * Control 14(4), 1969.
 *
 * F are the forward pass's outputs (the caller ran the causal method over
 * the record), R the outputs of the same method run over the time-reversed
 * record (y(-t)) at the same sample, both K values per sample; M_f, M_b are
 * constant K x K matrices (row-major). The backward pass reads the record
 * from its last sample to its first in place (no reversed copy), runs the
 * state over it in blocks of HD_OFFLINE_BLOCK samples whose outputs stay in
 * a small buffer on the stack, and at each sample overwrites F with D: no
 * backward output array. Each D_i is summed in a fixed order,
 *     acc = 0; acc += M_b[i][j] R_j (j = 0 .. K-1); acc += M_f[i][j] F_j,
 * so the result does not depend on the blocks, nor on how the caller cuts
 * the record into chunks (called on the chunks from the last to the first,
 * the states carried, it equals one call).
 *
 * Conventions of homodiff.h: caller-owned states (the states of the
 * backward pass, already warmed up or fresh), no allocation. The state
 * after the call is that of the backward pass after the record's first
 * sample. The formula is applied at every sample, rejected ones included
 * (where a pass has no estimate, NaN, the combination is NaN: a caller that
 * fills it from the other pass keeps the backward outputs itself).
 *
 * Sample k of channel c is y[c * y_ch_stride + k] (k = 0 .. n-1, forward
 * time); output i of it is fwd[i][c * fwd_ch_stride + k] (i = 0 .. K-1),
 * which must not overlap y. K: 2 for a single differentiator (z1, z2),
 * n_stages + 1 for a cascade (homodiff.h: out[0] position, out[i] stage
 * i-1's z2), order + 1 for the family (z_0 ... z_n).
 *
 * Returns HD_ERR_NULL (a NULL pointer where values are needed),
 * HD_ERR_STAGES (cascades of different lengths), HD_ERR_ORDER (family
 * states of different orders), HD_ERR_METHOD (single differentiators of
 * different methods; nothing is changed after any of these), else HD_OK if
 * every sample was accepted by every channel, or a rejection status.
 */
#ifndef HOMODIFF_OFFLINE_H
#define HOMODIFF_OFFLINE_H

#include "homodiff/homodiff.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Outputs K the combination takes: the family's largest order + 1. */
#define HD_OFFLINE_MAX_OUTPUTS HD_MAX_STATES
/* Samples of one block of the backward pass (its outputs on the stack). */
#define HD_OFFLINE_BLOCK 64

#define HD_OFFLINE_API(T, S)                                                               \
    hd_status hd_offline_diff_##S##_backward(                                              \
        hd_diff_##S *states, size_t n_channels, const T *y, ptrdiff_t y_ch_stride,         \
        const T *mf, const T *mb, T *const *fwd, ptrdiff_t fwd_ch_stride, size_t n);       \
    hd_status hd_offline_cascade_##S##_backward(                                           \
        hd_cascade_##S *states, size_t n_channels, const T *y, ptrdiff_t y_ch_stride,      \
        const T *mf, const T *mb, T *const *fwd, ptrdiff_t fwd_ch_stride, size_t n);       \
    hd_status hd_offline_ndiff_##S##_backward(                                             \
        hd_ndiff_##S *states, size_t n_channels, const T *y, ptrdiff_t y_ch_stride,        \
        const T *mf, const T *mb, T *const *fwd, ptrdiff_t fwd_ch_stride, size_t n);

HD_OFFLINE_API(double, f64)
HD_OFFLINE_API(float, f32)
#undef HD_OFFLINE_API

#ifdef __cplusplus
}
#endif

#endif /* HOMODIFF_OFFLINE_H */
