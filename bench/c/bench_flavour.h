/*
 * One floating-point flavour of the C benchmark kernels. Included twice by
 * bench_core.c, with BT = double, BS = f64 and BT = float, BS = f32 (the same
 * pattern as core/include/homodiff/homodiff_flavour.h), so that each
 * benchmark loop is written once.
 *
 * No recursion of the differentiators is written here: every method runs
 * through the public C API of the core (hd_diff_*_process / _step).
 */
#if !defined(BT) || !defined(BS) || !defined(BPOW) || !defined(BFABS)
#error "bench_flavour.h is included by bench_core.c only"
#endif

#define BN(name) BCAT(name, BS)                  /* e.g. run_process_f64  */
#define HDIFF BCAT(hd_diff, BS)                   /* hd_diff_f64           */
#define HPARAMS BCAT(hd_params, BS)               /* hd_params_f64         */
#define HFN(op) BCAT(BCAT(hd_diff, BS), op)       /* hd_diff_f64_process   */

/* Initialises one state from a method configuration; exits on error (the
 * benchmark must not time a state that init refused). */
static void BN(make_state)(HDIFF *st, const method_cfg *m)
{
    HPARAMS p;
    hd_status s;
    p.method = m->method;
    p.h = (BT)m->h;
    p.lambda1 = (BT)m->lambda1;
    p.lambda2 = (BT)m->lambda2;
    p.mu = (BT)m->mu;
    p.alpha = (BT)m->alpha;
    p.theta = (BT)m->theta;
    s = HFN(init)(st, &p);
    if (s != HD_OK) {
        fprintf(stderr, "bench_core: init of %s (%s) failed: %s\n", m->name,
                BSTR(BS), hd_strerror(s));
        exit(2);
    }
}

/* One channel, one block: the library's own block loop. */
static void BN(run_process)(HDIFF *st, const BT *y, BT *z1, BT *z2, size_t n)
{
    HFN(reset)(st);
    (void)HFN(process)(st, y, z1, z2, n);
}

/* One channel, one call per sample (what a streaming user does in C). */
static void BN(run_step)(HDIFF *st, const BT *y, BT *z1, BT *z2, size_t n)
{
    size_t k;
    HFN(reset)(st);
    for (k = 0; k < n; ++k)
        (void)HFN(step)(st, y[k], &z1[k], &z2[k]);
}

/* NCH channels interleaved (y[k*NCH + c]), NCH independent states stepped
 * side by side inside the time loop with one step call each: what a user
 * without the multi-channel kernel would write. */
static void BN(run_steps_interleaved)(HDIFF *st, const BT *y, BT *z1, BT *z2, size_t n)
{
    size_t k;
    int c;
    for (c = 0; c < NCH; ++c)
        HFN(reset)(&st[c]);
    for (k = 0; k < n; ++k) {
        const size_t base = k * NCH;
        for (c = 0; c < NCH; ++c)
            (void)HFN(step)(&st[c], y[base + c], &z1[base + c], &z2[base + c]);
    }
}

/* NCH channels interleaved, one process_multi call (channel stride 1, time
 * stride NCH). */
static void BN(run_multi_interleaved)(HDIFF *st, const BT *y, BT *z1, BT *z2, size_t n)
{
    int c;
    for (c = 0; c < NCH; ++c)
        HFN(reset)(&st[c]);
    (void)HFN(process_multi)(st, NCH, y, 1, NCH, z1, z2, 1, NCH, n);
}

/* NCH channels planar (y[c*n + k]), one process_multi call (channel stride
 * n, time stride 1). */
static void BN(run_multi_planar)(HDIFF *st, const BT *y, BT *z1, BT *z2, size_t n)
{
    int c;
    for (c = 0; c < NCH; ++c)
        HFN(reset)(&st[c]);
    (void)HFN(process_multi)(st, NCH, y, (ptrdiff_t)n, 1, z1, z2, (ptrdiff_t)n, 1, n);
}

/* NCH channels stored one after the other (y[c*n + k]): one process call per
 * channel. */
static void BN(run_planar)(HDIFF *st, const BT *y, BT *z1, BT *z2, size_t n)
{
    int c;
    for (c = 0; c < NCH; ++c) {
        HFN(reset)(&st[c]);
        (void)HFN(process)(&st[c], y + (size_t)c * n, z1 + (size_t)c * n,
                           z2 + (size_t)c * n, n);
    }
}

/* Runs layout L (see bench_core.c) over planar input yp or interleaved
 * input yi into z1, z2 (laid out like the input). */
static void BN(run_layout)(int L, HDIFF *st, const BT *yp, const BT *yi, BT *z1, BT *z2,
                           size_t n)
{
    switch ((layout)L) {
    case L_PROCESS_1CH: BN(run_process)(&st[0], yp, z1, z2, n); break;
    case L_STEP_1CH: BN(run_step)(&st[0], yp, z1, z2, n); break;
    case L_INTERLEAVED: BN(run_multi_interleaved)(st, yi, z1, z2, n); break;
    case L_PLANAR: BN(run_multi_planar)(st, yp, z1, z2, n); break;
    case L_STEPS_INTERLEAVED: BN(run_steps_interleaved)(st, yi, z1, z2, n); break;
    case L_PROCESS_PLANAR:
    default: BN(run_planar)(st, yp, z1, z2, n); break;
    }
}

/* Floor 1: one pow per sample in a dependent chain (the next pow's argument
 * needs the previous result), like a single channel's recursion, where the
 * power of e_k = y_k - z1 needs the z1 of the previous step. */
static BT BN(floor_pow_dependent)(const BT *y, BT *out, size_t n, BT p)
{
    BT acc = 0;
    size_t k;
    for (k = 0; k < n; ++k) {
        acc = BPOW(BFABS(y[k] - (BT)0.5 * acc) + (BT)1e-3, p);
        out[k] = acc;
    }
    return acc;
}

/* Floor 2: one pow per value over independent values (what many channels
 * interleaved can approach: the pows of different channels overlap). */
static void BN(floor_pow_independent)(const BT *y, BT *out, size_t n, BT p)
{
    size_t k;
    for (k = 0; k < n; ++k)
        out[k] = BPOW(BFABS(y[k]) + (BT)1e-3, p);
}

/* Floor 3: the memory traffic of a block method: read one array, write two. */
static void BN(floor_stream)(const BT *y, BT *z1, BT *z2, size_t n)
{
    size_t k;
    for (k = 0; k < n; ++k) {
        z1[k] = y[k];
        z2[k] = y[k];
    }
}

/* Number of outputs that differ bitwise, and the largest |difference|
 * (NaN-safe: a NaN against a number counts as a mismatch). */
static size_t BN(count_mismatch)(const BT *a, const BT *b, size_t n, double *maxdiff)
{
    size_t k, bad = 0;
    double md = 0.0;
    for (k = 0; k < n; ++k) {
        if (memcmp(&a[k], &b[k], sizeof(BT)) != 0) {
            double d = fabs((double)a[k] - (double)b[k]);
            ++bad;
            if (!(d <= md))
                md = d; /* also takes NaN */
        }
    }
    *maxdiff = md;
    return bad;
}

#undef BN
#undef HDIFF
#undef HPARAMS
#undef HFN
