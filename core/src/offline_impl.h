/*
 * Template of one flavour of the offline backward pass (homodiff/offline.h;
 * docs/methods.md, "Offline mode"; [FP69]). Built on the public block calls
 * of the three state kinds, each run over the record backwards in blocks of
 * HD_OFFLINE_BLOCK samples (a negative time stride, or a reversed copy of
 * the block for the cascade, whose process call reads contiguous samples),
 * the block's outputs combined with the stored forward outputs in place.
 */

/* Channels of the seeds' differentiator run side by side per block (the
 * lanes of process_multi). */
#define HD_OFF_GROUP 8

/* D = M_f F + M_b R over the m samples of one block of one channel, the
 * block's sample s (its own, reversed, order) at forward index fo - s: R_j
 * at r[j * rs + s], F_j and D_j at f[j][fo - s]. k is a constant at every
 * call (hd_off_combine), so the sums unroll into registers. Every F of a
 * sample is read before any of its D is written (in place). */
HD_OFF_INLINE void HD_L(hd_off_combine_k)(unsigned k, const HD_T *mf, const HD_T *mb,
                                             const HD_T *r, size_t rs, HD_T *const *f,
                                             ptrdiff_t fo, size_t m)
{
    /* the matrices and row pointers in locals: the stores into f cannot
     * alias them, so they stay in registers over the block */
    HD_T a[HD_OFFLINE_MAX_OUTPUTS * HD_OFFLINE_MAX_OUTPUTS];
    HD_T b[HD_OFFLINE_MAX_OUTPUTS * HD_OFFLINE_MAX_OUTPUTS];
    HD_T *fr[HD_OFFLINE_MAX_OUTPUTS];
    size_t s;
    unsigned i, j;
    for (i = 0; i < k * k; ++i) {
        a[i] = mf[i];
        b[i] = mb[i];
    }
    for (j = 0; j < k; ++j)
        fr[j] = f[j];
    for (s = 0; s < m; ++s) {
        HD_T fv[HD_OFFLINE_MAX_OUTPUTS], rv[HD_OFFLINE_MAX_OUTPUTS];
        const ptrdiff_t at = fo - (ptrdiff_t)s;
        for (j = 0; j < k; ++j) {
            fv[j] = fr[j][at];
            rv[j] = r[j * rs + s];
        }
        for (i = 0; i < k; ++i) {
            HD_T acc = HD_C(0.0);
            for (j = 0; j < k; ++j)
                acc += b[i * k + j] * rv[j];
            for (j = 0; j < k; ++j)
                acc += a[i * k + j] * fv[j];
            fr[i][at] = acc;
        }
    }
}

#define HD_OFF_CASE(K)                                                                  \
    case K:                                                                             \
        HD_L(hd_off_combine_k)(K, mf, mb, r, rs, f, fo, m);                             \
        break

static void HD_L(hd_off_combine)(unsigned k, const HD_T *mf, const HD_T *mb, const HD_T *r,
                                 size_t rs, HD_T *const *f, ptrdiff_t fo, size_t m)
{
    switch (k) {
    HD_OFF_CASE(1);
    HD_OFF_CASE(2);
    HD_OFF_CASE(3);
    HD_OFF_CASE(4);
    HD_OFF_CASE(5);
    HD_OFF_CASE(6);
    HD_OFF_CASE(7);
    default:
        HD_L(hd_off_combine_k)(HD_OFFLINE_MAX_OUTPUTS, mf, mb, r, rs, f, fo, m);
        break;
    }
}
#undef HD_OFF_CASE

/* The pointers every kind needs (nc > 0, n > 0): HD_OK or HD_ERR_NULL. */
static hd_status HD_L(hd_off_check)(const HD_T *y, const HD_T *mf, const HD_T *mb,
                                    HD_T *const *fwd, unsigned k)
{
    unsigned j;
    if (y == 0 || mf == 0 || mb == 0 || fwd == 0)
        return HD_ERR_NULL;
    for (j = 0; j < k; ++j)
        if (fwd[j] == 0)
            return HD_ERR_NULL;
    return HD_OK;
}

/* Channel c's output rows: fwd[j] + c * fcs. */
static void HD_L(hd_off_rows)(HD_T *const *fwd, ptrdiff_t fcs, size_t c, unsigned k,
                              HD_T **rows)
{
    unsigned j;
    for (j = 0; j < k; ++j)
        rows[j] = fwd[j] + (ptrdiff_t)c * fcs;
}

hd_status HD_CAT3(hd_offline_diff, HD_S, backward)(HD_TYPE(diff) *states, size_t n_channels,
                                                   const HD_T *y, ptrdiff_t y_ch_stride,
                                                   const HD_T *mf, const HD_T *mb,
                                                   HD_T *const *fwd, ptrdiff_t fwd_ch_stride,
                                                   size_t n)
{
    HD_T r[2 * HD_OFF_GROUP * HD_OFFLINE_BLOCK]; /* z1 then z2 of the group's channels */
    HD_T *rows[2];
    const size_t rs = HD_OFF_GROUP * HD_OFFLINE_BLOCK;
    hd_status last = HD_OK, st;
    size_t g, c, done;
    if (n_channels == 0 || n == 0)
        return states == 0 && n_channels > 0 ? HD_ERR_NULL : HD_OK;
    if (states == 0)
        return HD_ERR_NULL;
    if ((st = HD_L(hd_off_check)(y, mf, mb, fwd, 2)) != HD_OK)
        return st;
    for (c = 1; c < n_channels; ++c)
        if (states[c].p.method != states[0].p.method)
            return HD_ERR_METHOD;
    for (g = 0; g < n_channels; g += HD_OFF_GROUP) {
        const size_t gm = n_channels - g < HD_OFF_GROUP ? n_channels - g : HD_OFF_GROUP;
        for (done = 0; done < n; done += HD_OFFLINE_BLOCK) {
            const size_t m = n - done < HD_OFFLINE_BLOCK ? n - done : HD_OFFLINE_BLOCK;
            const ptrdiff_t k0 = (ptrdiff_t)(n - 1 - done); /* the block's latest sample */
            st = HD_FN(diff, process_multi)(states + g, gm, y + (ptrdiff_t)g * y_ch_stride + k0,
                                            y_ch_stride, -1, r, r + rs, HD_OFFLINE_BLOCK, 1,
                                            m);
            if (st != HD_OK)
                last = st;
            for (c = 0; c < gm; ++c) {
                HD_L(hd_off_rows)(fwd, fwd_ch_stride, g + c, 2, rows);
                HD_L(hd_off_combine)(2, mf, mb, r + c * HD_OFFLINE_BLOCK, rs, rows, k0, m);
            }
        }
    }
    return last;
}

hd_status HD_CAT3(hd_offline_cascade, HD_S, backward)(HD_TYPE(cascade) *states,
                                                      size_t n_channels, const HD_T *y,
                                                      ptrdiff_t y_ch_stride, const HD_T *mf,
                                                      const HD_T *mb, HD_T *const *fwd,
                                                      ptrdiff_t fwd_ch_stride, size_t n)
{
    HD_T r[(HD_CASCADE_MAX_STAGES + 1) * HD_OFFLINE_BLOCK], yr[HD_OFFLINE_BLOCK];
    HD_T *out[HD_CASCADE_MAX_STAGES + 1], *rows[HD_CASCADE_MAX_STAGES + 1];
    hd_status last = HD_OK, st;
    size_t c, done, s;
    unsigned j, k;
    if (n_channels == 0 || n == 0)
        return states == 0 && n_channels > 0 ? HD_ERR_NULL : HD_OK;
    if (states == 0)
        return HD_ERR_NULL;
    k = states[0].n_stages + 1;
    if (k < 2 || k > HD_CASCADE_MAX_STAGES + 1)
        return HD_ERR_STAGES;
    if ((st = HD_L(hd_off_check)(y, mf, mb, fwd, k)) != HD_OK)
        return st;
    for (c = 1; c < n_channels; ++c)
        if (states[c].n_stages != states[0].n_stages)
            return HD_ERR_STAGES;
    for (j = 0; j < k; ++j)
        out[j] = r + (size_t)j * HD_OFFLINE_BLOCK;
    for (c = 0; c < n_channels; ++c) {
        const HD_T *yc = y + (ptrdiff_t)c * y_ch_stride;
        HD_L(hd_off_rows)(fwd, fwd_ch_stride, c, k, rows);
        for (done = 0; done < n; done += HD_OFFLINE_BLOCK) {
            const size_t m = n - done < HD_OFFLINE_BLOCK ? n - done : HD_OFFLINE_BLOCK;
            const ptrdiff_t k0 = (ptrdiff_t)(n - 1 - done);
            for (s = 0; s < m; ++s)
                yr[s] = yc[k0 - (ptrdiff_t)s];
            st = HD_FN(cascade, process)(&states[c], yr, out, m);
            if (st != HD_OK)
                last = st;
            HD_L(hd_off_combine)(k, mf, mb, r, HD_OFFLINE_BLOCK, rows, k0, m);
        }
    }
    return last;
}

hd_status HD_CAT3(hd_offline_ndiff, HD_S, backward)(HD_TYPE(ndiff) *states, size_t n_channels,
                                                    const HD_T *y, ptrdiff_t y_ch_stride,
                                                    const HD_T *mf, const HD_T *mb,
                                                    HD_T *const *fwd, ptrdiff_t fwd_ch_stride,
                                                    size_t n)
{
    HD_T r[HD_MAX_STATES * HD_OFFLINE_BLOCK];
    HD_T *out[HD_MAX_STATES], *rows[HD_MAX_STATES];
    unsigned k, j;
    hd_status last = HD_OK, st;
    size_t c, done;
    if (n_channels == 0 || n == 0)
        return states == 0 && n_channels > 0 ? HD_ERR_NULL : HD_OK;
    if (states == 0)
        return HD_ERR_NULL;
    if (states[0].p.order < 1 || states[0].p.order > HD_MAX_ORDER)
        return HD_ERR_ORDER;
    k = states[0].p.order + 1;
    if ((st = HD_L(hd_off_check)(y, mf, mb, fwd, k)) != HD_OK)
        return st;
    for (c = 1; c < n_channels; ++c)
        if (states[c].p.order != states[0].p.order)
            return HD_ERR_ORDER;
    for (j = 0; j < HD_MAX_STATES; ++j)
        out[j] = j < k ? r + (size_t)j * HD_OFFLINE_BLOCK : 0;
    for (c = 0; c < n_channels; ++c) {
        HD_L(hd_off_rows)(fwd, fwd_ch_stride, c, k, rows);
        for (done = 0; done < n; done += HD_OFFLINE_BLOCK) {
            const size_t m = n - done < HD_OFFLINE_BLOCK ? n - done : HD_OFFLINE_BLOCK;
            const ptrdiff_t k0 = (ptrdiff_t)(n - 1 - done);
            st = HD_FN(ndiff, process_multi)(&states[c], 1,
                                             y + (ptrdiff_t)c * y_ch_stride + k0, 0, -1, out,
                                             0, 1, m);
            if (st != HD_OK)
                last = st;
            HD_L(hd_off_combine)(k, mf, mb, r, HD_OFFLINE_BLOCK, rows, k0, m);
        }
    }
    return last;
}

#undef HD_OFF_GROUP
