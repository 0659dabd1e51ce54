/* The offline backward pass fused with the combination (offline.c,
 * homodiff/offline.h): for the three state kinds (single differentiator of
 * every method, cascades, family schemes), both flavours, the fused call
 * gives bitwise D = M_f F + M_b R of the reference (R by the public process
 * call over a reversed copy of the record, the sum written out here in the
 * documented order), the same final state, on records shorter and longer
 * than a block, cut into chunks from the end (= one call), with many
 * channels and strides, NaN samples (status and the formula's NaN); bad
 * calls return their error and change nothing. */
#include <stddef.h>
#include <stdlib.h>

#include "hd_test.h"
#include "homodiff/offline.h"

#define N 1000            /* > many blocks of HD_OFFLINE_BLOCK, not a multiple */
#define NC 11             /* more channels than one group of the kernel (8) */
#define STRIDE (N + 3)    /* channel stride of the multi-channel cases */
#define K_MAX HD_OFFLINE_MAX_OUTPUTS

static double g_y[NC * STRIDE];
static double g_f[K_MAX][NC * STRIDE], g_d[K_MAX][NC * STRIDE], g_ref[K_MAX][NC * STRIDE];
static double g_r[K_MAX][N], g_yr[N];
static double g_mf[K_MAX * K_MAX], g_mb[K_MAX * K_MAX];

/* A noisy sine per channel; nan_at >= 0: that sample (of every channel) NaN. */
static void make_signal(long nan_at)
{
    size_t c, k;
    for (c = 0; c < NC; ++c)
        for (k = 0; k < STRIDE; ++k)
            g_y[c * STRIDE + k] =
                sin(0.01 * (double)k + 0.3 * (double)c) + 1e-3 * (hd_uniform() - 0.5);
    if (nan_at >= 0)
        for (c = 0; c < NC; ++c)
            g_y[c * STRIDE + (size_t)nan_at] = NAN;
}

/* Arbitrary matrices (the kernel is any constant linear combination). */
static void make_matrices(unsigned k)
{
    unsigned i;
    for (i = 0; i < k * k; ++i) {
        g_mf[i] = 2.0 * hd_uniform() - 1.0;
        g_mb[i] = 2.0 * hd_uniform() - 1.0;
    }
}

/* The reference combination of channel c: R of the reversed record in
 * g_r[j][n-1-k], F in g_f; the documented order of the sums. */
static void ref_combine(unsigned k, size_t c, size_t n)
{
    size_t s;
    unsigned i, j;
    for (s = 0; s < n; ++s)
        for (i = 0; i < k; ++i) {
            double acc = 0.0;
            for (j = 0; j < k; ++j)
                acc += g_mb[i * k + j] * g_r[j][n - 1 - s];
            for (j = 0; j < k; ++j)
                acc += g_mf[i * k + j] * g_f[j][c * STRIDE + s];
            g_ref[i][c * STRIDE + s] = acc;
        }
}

/* The reference of channel c: its record reversed, run by ``run`` (the
 * public process call of the kind) from ``state`` into g_r, combined. */
typedef hd_status (*run_fn)(void *state, const double *yr);
static double *g_out[K_MAX]; /* g_r's rows, the outputs of run */

static void reference(unsigned k, size_t c, run_fn run, void *state)
{
    size_t i;
    for (i = 0; i < N; ++i)
        g_yr[i] = g_y[c * STRIDE + N - 1 - i];
    for (i = 0; i < K_MAX; ++i)
        g_out[i] = g_r[i];
    run(state, g_yr);
    ref_combine(k, c, N);
}

static hd_status run_diff(void *s, const double *yr)
{
    return hd_diff_f64_process((hd_diff_f64 *)s, yr, g_out[0], g_out[1], N);
}

static hd_status run_cascade(void *s, const double *yr)
{
    return hd_cascade_f64_process((hd_cascade_f64 *)s, yr, g_out, N);
}

static hd_status run_ndiff(void *s, const double *yr)
{
    hd_ndiff_f64 *d = (hd_ndiff_f64 *)s;
    unsigned i;
    for (i = d->p.order + 1; i < K_MAX; ++i)
        g_out[i] = 0;
    return hd_ndiff_f64_process(d, yr, g_out, N);
}

/* g_d back to the forward outputs g_f. */
static void reset_forward(unsigned k)
{
    unsigned j;
    for (j = 0; j < k; ++j)
        memcpy(g_d[j], g_f[j], sizeof g_d[j]);
}

/* The forward outputs g_f (arbitrary values: the kernel only combines) and
 * their copy g_d, which the fused call overwrites. */
static void make_forward(unsigned k)
{
    unsigned j;
    size_t i;
    for (j = 0; j < k; ++j)
        for (i = 0; i < NC * STRIDE; ++i)
            g_d[j][i] = g_f[j][i] = 3.0 * hd_uniform() - 1.5;
}

static void same_rows(unsigned k, size_t nc, size_t n, const char *what)
{
    unsigned j;
    size_t c, s, bad = 0;
    for (j = 0; j < k; ++j)
        for (c = 0; c < nc; ++c)
            for (s = 0; s < n; ++s)
                if (!hd_same64(g_d[j][c * STRIDE + s], g_ref[j][c * STRIDE + s]) && bad++ == 0)
                    fprintf(stderr, "%s: output %u channel %lu sample %lu: %.17g != %.17g\n",
                            what, j, (unsigned long)c, (unsigned long)s,
                            g_d[j][c * STRIDE + s], g_ref[j][c * STRIDE + s]);
    CHECK(bad == 0, "%s: %lu outputs differ from the reference", what, (unsigned long)bad);
}

static double *g_rows[K_MAX];
static double *const *rows_at(unsigned k, size_t a)
{
    unsigned j;
    for (j = 0; j < k; ++j)
        g_rows[j] = g_d[j] + a;
    return g_rows;
}

/* ---- single differentiator ---------------------------------------------- */

static int same_diff(const hd_diff_f64 *a, const hd_diff_f64 *b)
{
    return hd_same64(a->z1, b->z1) && hd_same64(a->z2, b->z2) && hd_same64(a->eps, b->eps) &&
           hd_same64(a->gap, b->gap) && a->started == b->started &&
           a->diag.steps == b->diag.steps && a->diag.rejected == b->diag.rejected &&
           a->diag.inside_sd == b->diag.inside_sd && a->diag.saturated == b->diag.saturated;
}

/* Channel c of a fresh state with gains scaled by c (the channels differ). */
static hd_diff_f64 diff_state(hd_method m, size_t c)
{
    hd_params_f64 p = hd_p64(m, 1e-2, 3.0 * (1.0 + 0.1 * (double)c), 2.0, 1.0, 0.75, 0.3);
    hd_diff_f64 d;
    if (!hd_method_has_projector(m))
        p.theta = 0.0;
    CHECK(hd_diff_f64_init(&d, &p) == HD_OK, "init method %d", (int)m);
    return d;
}

static void check_diff(hd_method m, long nan_at)
{
    hd_diff_f64 fused[NC], ref[NC];
    static const size_t cuts[] = {1, 7, 64, 65, 333};
    size_t c, i;
    hd_status st, want = nan_at >= 0 ? HD_REJECTED_SAMPLE : HD_OK;
    char what[96];
    make_signal(nan_at);
    make_matrices(2);
    make_forward(2);
    for (c = 0; c < NC; ++c) {
        ref[c] = fused[c] = diff_state(m, c);
        /* a started state (the warm-up of the caller) */
        hd_diff_f64_set_state(&ref[c], g_y[c * STRIDE + N - 1], 0.2, 0.0);
        fused[c] = ref[c];
        reference(2, c, run_diff, &ref[c]);
    }
    /* one call, all channels side by side */
    st = hd_offline_diff_f64_backward(fused, NC, g_y, STRIDE, g_mf, g_mb, rows_at(2, 0), STRIDE,
                                      N);
    sprintf(what, "diff method %d nan %ld: multi-channel", (int)m, nan_at);
    CHECK(st == want, "%s: status %d", what, (int)st);
    same_rows(2, NC, N, what);
    for (c = 0; c < NC; ++c)
        CHECK(same_diff(&fused[c], &ref[c]), "%s: state of channel %lu", what,
              (unsigned long)c);
    /* channel 0 alone in chunks from the end: one call */
    for (i = 0; i < sizeof cuts / sizeof cuts[0]; ++i) {
        hd_diff_f64 s = diff_state(m, 0);
        size_t b = N;
        hd_diff_f64_set_state(&s, g_y[N - 1], 0.2, 0.0);
        reset_forward(2);
        while (b > 0) {
            const size_t a = b > cuts[i] ? b - cuts[i] : 0;
            hd_offline_diff_f64_backward(&s, 1, g_y + a, STRIDE, g_mf, g_mb, rows_at(2, a),
                                         STRIDE, b - a);
            b = a;
        }
        sprintf(what, "diff method %d nan %ld: chunks of %lu", (int)m, nan_at,
                (unsigned long)cuts[i]);
        same_rows(2, 1, N, what);
        CHECK(same_diff(&s, &ref[0]), "%s: state", what);
    }
}

/* ---- cascades ------------------------------------------------------------ */

static void check_cascade(unsigned stages)
{
    hd_params_f64 p[HD_CASCADE_MAX_STAGES];
    hd_cascade_f64 fused[3], ref[3];
    const unsigned k = stages + 1;
    unsigned j;
    size_t c;
    hd_status st;
    char what[64];
    for (j = 0; j < stages; ++j)
        p[j] = hd_p64(HD_METHOD_SIHD2, 1e-2, 30.0, 300.0, 1.0, 0.9, 0.2);
    make_signal(-1);
    make_matrices(k);
    make_forward(k);
    for (c = 0; c < 3; ++c) {
        CHECK(hd_cascade_f64_init(&ref[c], p, stages) == HD_OK, "cascade init");
        fused[c] = ref[c];
        reference(k, c, run_cascade, &ref[c]);
    }
    st = hd_offline_cascade_f64_backward(fused, 3, g_y, STRIDE, g_mf, g_mb, rows_at(k, 0),
                                         STRIDE, N);
    sprintf(what, "cascade of %u stages", stages);
    CHECK(st == HD_OK, "%s: status %d", what, (int)st);
    same_rows(k, 3, N, what);
    for (c = 0; c < 3; ++c)
        for (j = 0; j < stages; ++j)
            CHECK(same_diff(&fused[c].stage[j], &ref[c].stage[j]), "%s: state", what);
}

/* ---- family ------------------------------------------------------------- */

static hd_ndiff_f64 family_state(hd_scheme s, unsigned order)
{
    hd_nparams_f64 p;
    hd_ndiff_f64 d;
    double kappa[HD_MAX_STATES];
    unsigned i;
    memset(&p, 0, sizeof p);
    p.scheme = s;
    p.order = order;
    p.n_filter = s == HD_SCHEME_FILTERING ? 1 : 0;
    p.h = 1e-2;
    p.alpha = s == HD_SCHEME_FILTERING ? 0.5 : 1.0 - 0.5 / (double)(order + 1);
    hd_levant_gains(order + p.n_filter, kappa);
    for (i = 0; i <= order + p.n_filter; ++i)
        p.gains[i] = kappa[i] * pow(20.0, (double)(i + 1) / (double)(order + p.n_filter + 1));
    p.theta = 0.2;
    p.flags = 1;
    p.r = 5.0;
    CHECK(hd_ndiff_f64_init(&d, &p) == HD_OK, "family init scheme %d order %u", (int)s, order);
    return d;
}

static int same_ndiff(const hd_ndiff_f64 *a, const hd_ndiff_f64 *b)
{
    unsigned i;
    for (i = 0; i < HD_MAX_STATES; ++i)
        if (!hd_same64(a->z[i], b->z[i]) || !hd_same64(a->w[i], b->w[i]) ||
            a->diag.inside[i] != b->diag.inside[i])
            return 0;
    return hd_same64(a->gap, b->gap) && a->started == b->started &&
           a->diag.steps == b->diag.steps && a->diag.rejected == b->diag.rejected;
}

static void check_family(hd_scheme s, unsigned order, long nan_at)
{
    hd_ndiff_f64 fused[2], ref[2];
    const unsigned k = order + 1;
    size_t c;
    hd_status st;
    char what[80];
    make_signal(nan_at);
    make_matrices(k);
    make_forward(k);
    for (c = 0; c < 2; ++c) {
        ref[c] = family_state(s, order);
        fused[c] = ref[c];
        reference(k, c, run_ndiff, &ref[c]);
    }
    st = hd_offline_ndiff_f64_backward(fused, 2, g_y, STRIDE, g_mf, g_mb, rows_at(k, 0),
                                       STRIDE, N);
    sprintf(what, "family scheme %d order %u nan %ld", (int)s, order, nan_at);
    CHECK(st == (nan_at >= 0 ? HD_REJECTED_SAMPLE : HD_OK), "%s: status %d", what, (int)st);
    same_rows(k, 2, N, what);
    for (c = 0; c < 2; ++c)
        CHECK(same_ndiff(&fused[c], &ref[c]), "%s: state", what);
}

/* ---- float flavour: the same template ------------------------------------ */

static void check_f32(void)
{
    static float y[N], yr[N], f[2][N], d[2][N], r[2][N];
    float mf[4], mb[4], *rows[2];
    hd_params_f32 p;
    hd_params_f64 q = hd_p64(HD_METHOD_SIHD2, 1e-2, 3.0, 2.0, 1.0, 0.75, 0.3);
    hd_diff_f32 a, b;
    size_t k;
    unsigned i, j;
    int ok = 1;
    p = hd_p32(&q);
    for (i = 0; i < 4; ++i) {
        mf[i] = (float)(2.0 * hd_uniform() - 1.0);
        mb[i] = (float)(2.0 * hd_uniform() - 1.0);
    }
    for (k = 0; k < N; ++k) {
        y[k] = (float)sin(0.01 * (double)k);
        d[0][k] = f[0][k] = (float)hd_uniform();
        d[1][k] = f[1][k] = (float)hd_uniform();
    }
    CHECK(hd_diff_f32_init(&a, &p) == HD_OK, "f32 init");
    b = a;
    for (k = 0; k < N; ++k)
        yr[k] = y[N - 1 - k];
    hd_diff_f32_process(&b, yr, r[0], r[1], N);
    rows[0] = d[0];
    rows[1] = d[1];
    CHECK(hd_offline_diff_f32_backward(&a, 1, y, N, mf, mb, rows, N, N) == HD_OK, "f32 status");
    for (k = 0; k < N && ok; ++k)
        for (i = 0; i < 2; ++i) {
            float acc = 0.0f;
            for (j = 0; j < 2; ++j)
                acc += mb[i * 2 + j] * r[j][N - 1 - k];
            for (j = 0; j < 2; ++j)
                acc += mf[i * 2 + j] * f[j][k];
            if (!hd_same32(acc, d[i][k]))
                ok = 0;
        }
    CHECK(ok, "f32: fused = reference bitwise");
    CHECK(hd_same32(a.z1, b.z1) && hd_same32(a.z2, b.z2), "f32: state");
}

/* ---- bad calls ------------------------------------------------------------ */

static void check_errors(void)
{
    hd_diff_f64 d[2], keep[2];
    hd_cascade_f64 cs[2];
    hd_ndiff_f64 nd[2];
    hd_params_f64 p = hd_p64(HD_METHOD_E2D, 1e-2, 3.0, 2.0, 1.0, 0.75, 0.0);
    double before = 0.0;
    make_signal(-1);
    make_forward(K_MAX);
    d[0] = diff_state(HD_METHOD_E2D, 0);
    d[1] = diff_state(HD_METHOD_SIHD2, 1);
    keep[0] = d[0];
    keep[1] = d[1];
    before = g_d[0][0];
    CHECK(hd_offline_diff_f64_backward(d, 2, g_y, STRIDE, g_mf, g_mb, rows_at(2, 0), STRIDE,
                                       N) == HD_ERR_METHOD, "two methods refused");
    CHECK(same_diff(&d[0], &keep[0]) && same_diff(&d[1], &keep[1]) &&
              hd_same64(g_d[0][0], before), "a refused call changes nothing");
    CHECK(hd_offline_diff_f64_backward(0, 1, g_y, N, g_mf, g_mb, rows_at(2, 0), N, N) ==
              HD_ERR_NULL, "NULL states");
    CHECK(hd_offline_diff_f64_backward(d, 1, 0, N, g_mf, g_mb, rows_at(2, 0), N, N) ==
              HD_ERR_NULL, "NULL y");
    CHECK(hd_offline_diff_f64_backward(d, 1, g_y, N, 0, g_mb, rows_at(2, 0), N, N) ==
              HD_ERR_NULL, "NULL mf");
    CHECK(hd_offline_diff_f64_backward(d, 1, g_y, N, g_mf, g_mb, 0, N, N) == HD_ERR_NULL,
          "NULL fwd");
    g_rows[1] = 0;
    CHECK(hd_offline_diff_f64_backward(d, 1, g_y, N, g_mf, g_mb, g_rows, N, N) ==
              HD_ERR_NULL, "NULL output row");
    CHECK(hd_offline_diff_f64_backward(d, 1, g_y, N, g_mf, g_mb, rows_at(2, 0), N, 0) ==
              HD_OK && same_diff(&d[0], &keep[0]), "n = 0: nothing");
    CHECK(hd_offline_diff_f64_backward(0, 0, 0, 0, 0, 0, 0, 0, 5) == HD_OK, "no channel");
    CHECK(hd_cascade_f64_init(&cs[0], &p, 1) == HD_OK && hd_cascade_f64_init(&cs[1], &p, 1) ==
              HD_OK, "cascade init");
    cs[1].n_stages = 2;
    cs[1].stage[1] = cs[1].stage[0];
    CHECK(hd_offline_cascade_f64_backward(cs, 2, g_y, STRIDE, g_mf, g_mb, rows_at(3, 0),
                                          STRIDE, N) == HD_ERR_STAGES, "cascade lengths");
    CHECK(hd_offline_cascade_f64_backward(0, 1, g_y, N, g_mf, g_mb, rows_at(2, 0), N, N) ==
              HD_ERR_NULL, "NULL cascade");
    nd[0] = family_state(HD_SCHEME_TAYLOR, 2);
    nd[1] = family_state(HD_SCHEME_TAYLOR, 3);
    CHECK(hd_offline_ndiff_f64_backward(nd, 2, g_y, STRIDE, g_mf, g_mb, rows_at(4, 0), STRIDE,
                                        N) == HD_ERR_ORDER, "family orders");
    CHECK(hd_offline_ndiff_f64_backward(0, 1, g_y, N, g_mf, g_mb, rows_at(3, 0), N, N) ==
              HD_ERR_NULL, "NULL family");
}

int main(void)
{
    size_t m;
    unsigned s;
    for (m = 0; m < HD_METHOD_COUNT; ++m) {
        check_diff(hd_all_methods[m], -1);
        check_diff(hd_all_methods[m], 500);
    }
    check_diff(HD_METHOD_SIHD2, N - 1); /* the backward pass's first sample */
    for (s = 1; s <= HD_CASCADE_MAX_STAGES; ++s)
        check_cascade(s);
    for (s = 0; s < HD_SCHEME_COUNT; ++s) {
        check_family((hd_scheme)s, 2, -1);
        check_family((hd_scheme)s, 3, 321);
    }
    check_family(HD_SCHEME_TAYLOR, 1, -1);
    check_family(HD_SCHEME_TAYLOR, HD_MAX_ORDER, -1);
    check_f32();
    check_errors();
    return hd_test_done("test_offline");
}
