/* The arbitrary-order family (family.c): the shared vectors of
 * tests/vectors/family.txt (format: tests/vectors/FORMAT.md, "Family
 * cases"; written by tests/vectors/generate.py from the plain-Python
 * transcription tests/reference_family.py), the page's facts, the n = 1
 * members against the seeds' methods bitwise, chunked = one pass,
 * step = block, multi = process, the float flavour, and the errors.
 * Path of the vectors: argv[1], else HOMODIFF_FAMILY_VECTORS. */
#include <float.h>
#include <stdlib.h>

#include "hd_test.h"

/* The core against the transcription (literal powers, bisected roots, exact
 * rational weights): a few ulps per step; output z_i relative to
 * |ref| + Y tau^-i (the input's rounding divided by tau i times). */
#define TOL_F64 1e-10
/* float against the double reference over the first F32_HORIZON samples
 * (longer horizons diverge legitimately, as for the seeds' methods):
 * relative to |ref| + Y tau^-i, with float's epsilon (1.2e-7) amplified by
 * the few steps. */
#define TOL_F32 2e-4
#define F32_HORIZON 20
#define MAXN 1000
#define LINE 8192

typedef struct fcase {
    char name[128];
    unsigned order;
    int ts;
    size_t n;
    hd_nparams_f64 p;
    double dt[MAXN], y[MAXN], ref[HD_MAX_STATES][MAXN];
} fcase;

static fcase g_c;
static double g_out[HD_MAX_STATES][MAXN];

static int read_line(FILE *fp, char *buf)
{
    while (fgets(buf, LINE, fp))
        if (buf[0] != '#' && buf[0] != '\n')
            return 1;
    return 0;
}

static int scheme_of(const char *s, hd_scheme *out) { return hd_scheme_from_name(s, out) == HD_OK; }

/* Reads the next case into g_c; 0 at the end of the file, -1 on a format error. */
static int read_case(FILE *fp)
{
    char buf[LINE], nm[128], sc[32];
    unsigned long ns;
    int ts, used;
    unsigned i;
    size_t k;
    hd_scheme s;
    if (!read_line(fp, buf))
        return 0;
    if (sscanf(buf, "case %127s order %u samples %lu timestamps %d", nm, &g_c.order, &ns, &ts) != 4 ||
        ns > MAXN || g_c.order < 1 || g_c.order > HD_MAX_ORDER)
        return -1;
    strcpy(g_c.name, nm);
    g_c.n = ns;
    g_c.ts = ts;
    if (!read_line(fp, buf))
        return -1;
    {
        char *q = buf;
        unsigned ng;
        int flags, nf;
        double h, al, th, r;
        memset(&g_c.p, 0, sizeof g_c.p);
        if (sscanf(q, "scheme %31s %lf %lf %lf %d %d %lf %u%n", sc, &h, &al, &th, &flags, &nf, &r,
                   &ng, &used) != 8 || !scheme_of(sc, &s) || ng > HD_MAX_STATES)
            return -1;
        q += used;
        g_c.p.scheme = s;
        g_c.p.order = g_c.order;
        g_c.p.n_filter = (unsigned)nf;
        g_c.p.h = h;
        g_c.p.alpha = al;
        g_c.p.theta = th;
        g_c.p.flags = flags;
        g_c.p.r = r;
        for (i = 0; i < ng; ++i) {
            double v;
            if (sscanf(q, "%lf%n", &v, &used) != 1)
                return -1;
            q += used;
            g_c.p.gains[i] = v;
        }
    }
    for (k = 0; k < g_c.n; ++k) {
        char *q = buf;
        if (!read_line(fp, buf))
            return -1;
        if (sscanf(q, "%lf %lf%n", &g_c.dt[k], &g_c.y[k], &used) != 2)
            return -1;
        q += used;
        for (i = 0; i <= g_c.order; ++i) {
            if (sscanf(q, "%lf%n", &g_c.ref[i][k], &used) != 1)
                return -1;
            q += used;
        }
    }
    if (!read_line(fp, buf) || strncmp(buf, "end", 3) != 0)
        return -1;
    return 1;
}

static double ymax(void)
{
    double m = 0;
    size_t k;
    for (k = 0; k < g_c.n; ++k)
        if (isfinite(g_c.y[k]) && fabs(g_c.y[k]) > m)
            m = fabs(g_c.y[k]);
    return m;
}

static double tau_min(void)
{
    double m = g_c.p.h;
    size_t k;
    if (g_c.ts)
        for (k = 1; k < g_c.n; ++k)
            if (g_c.dt[k] < m)
                m = g_c.dt[k];
    return m;
}

static int near(double got, double ref, double tol, double Y, double tau, unsigned i)
{
    if (isnan(got) || isnan(ref))
        return isnan(got) && isnan(ref);
    return fabs(got - ref) <= tol * (fabs(ref) + Y * pow(tau, -(double)i));
}

static void run_case_f64(void)
{
    hd_ndiff_f64 d;
    double *out[HD_MAX_STATES];
    unsigned i;
    size_t k;
    const double Y = ymax(), tau = tau_min();
    int bad = 0;
    CHECK(hd_ndiff_f64_init(&d, &g_c.p) == HD_OK, "%s: init", g_c.name);
    for (i = 0; i < HD_MAX_STATES; ++i)
        out[i] = g_out[i];
    if (g_c.ts)
        hd_ndiff_f64_process_dt(&d, g_c.y, g_c.dt, out, g_c.n);
    else
        hd_ndiff_f64_process(&d, g_c.y, out, g_c.n);
    for (k = 0; k < g_c.n && !bad; ++k)
        for (i = 0; i <= g_c.order; ++i)
            if (!near(g_out[i][k], g_c.ref[i][k], TOL_F64, Y, tau, i)) {
                CHECK(0, "%s: sample %lu z_%u = %.17g, reference %.17g", g_c.name,
                      (unsigned long)k, i, g_out[i][k], g_c.ref[i][k]);
                bad = 1;
                break;
            }
    CHECK(!bad, "%s: double", g_c.name);
}

static void run_case_f32(void)
{
    hd_nparams_f32 p;
    hd_ndiff_f32 d;
    float v[HD_MAX_STATES];
    unsigned i;
    size_t k;
    const double Y = ymax(), tau = tau_min();
    p.scheme = g_c.p.scheme;
    p.order = g_c.p.order;
    p.n_filter = g_c.p.n_filter;
    p.h = (float)g_c.p.h;
    p.alpha = (float)g_c.p.alpha;
    /* float alpha rounds: keep Levant's alpha Levant's in float too */
    if (g_c.p.alpha == (double)g_c.order / (double)(g_c.order + 1))
        p.alpha = (float)g_c.order / (float)(g_c.order + 1);
    if (p.alpha < (float)g_c.order / (float)(g_c.order + 1))
        p.alpha = (float)g_c.order / (float)(g_c.order + 1);
    p.theta = (float)g_c.p.theta;
    p.flags = g_c.p.flags;
    p.r = (float)g_c.p.r;
    for (i = 0; i < HD_MAX_STATES; ++i)
        p.gains[i] = (float)g_c.p.gains[i];
    CHECK(hd_ndiff_f32_init(&d, &p) == HD_OK, "%s: f32 init", g_c.name);
    for (k = 0; k < g_c.n && k < F32_HORIZON; ++k) {
        if (g_c.ts)
            hd_ndiff_f32_step_dt(&d, (float)g_c.y[k], (float)g_c.dt[k], v);
        else
            hd_ndiff_f32_step(&d, (float)g_c.y[k], v);
        for (i = 0; i <= g_c.order; ++i)
            if (!near((double)v[i], g_c.ref[i][k], TOL_F32, Y, tau, i)) {
                CHECK(0, "%s: float sample %lu z_%u = %.9g, reference %.17g", g_c.name,
                      (unsigned long)k, i, (double)v[i], g_c.ref[i][k]);
                return;
            }
    }
}

static void test_vectors(const char *path)
{
    FILE *fp = fopen(path, "r");
    int st, count = 0;
    CHECK(fp != 0, "cannot open %s", path);
    if (!fp)
        return;
    while ((st = read_case(fp)) == 1) {
        run_case_f64();
        run_case_f32();
        ++count;
    }
    CHECK(st == 0, "format error after %d cases", count);
    CHECK(count >= 60, "only %d cases", count);
    fclose(fp);
}

/* ---- facts ---- */

static void test_levant_and_weights(void)
{
    static const double table5[6] = {7, 23.72, 32.24, 20.26, 6.75, 1.1};
    static const double bdf5[6] = {1, 137.0 / 60, 15.0 / 4, 17.0 / 4, 3, 1};
    double k[HD_MAX_STATES], c[HD_MAX_STATES];
    unsigned i;
    CHECK(hd_levant_gains(5, k) == HD_OK, "levant");
    for (i = 0; i <= 5; ++i)
        CHECK(fabs(k[i] - table5[i]) < 0.006, "kappa_%u = %g", i, k[i]);
    CHECK(hd_sihd_weights(5, 0.0, c) == HD_OK, "weights");
    for (i = 0; i <= 5; ++i)
        CHECK(fabs(c[i] - bdf5[i]) < 1e-13, "c_%u = %.17g", i, c[i]);
    CHECK(hd_sihd_weights(1, 0.0, c) == HD_OK && c[0] == 1.0 && c[1] == 1.0, "n = 1 exact");
    CHECK(hd_levant_gains(0, k) == HD_ERR_ORDER, "order 0");
    CHECK(hd_levant_gains(HD_MAX_ORDER + 1, k) == HD_ERR_ORDER, "order too large");
    CHECK(hd_sihd_weights(2, 1.0, c) == HD_ERR_THETA, "theta 1");
    CHECK(hd_pole_gains(2, 0.5, 0) == HD_ERR_NULL, "null");
}

/* The n = 1 members are the seeds' E2D, implicit and SIHD-2 (theta = 0)
 * bit for bit, with rejections and irregular periods. */
static void test_n1_bitwise(void)
{
    static const hd_method seed[3] = {HD_METHOD_E2D, HD_METHOD_IMPLICIT, HD_METHOD_SIHD2};
    static const hd_scheme fam[3] = {HD_SCHEME_EULER, HD_SCHEME_IMPLICIT, HD_SCHEME_SIHD};
    static const double alphas[5] = {0.5, 0.55, 0.75, 0.93, 1.0};
    int m, a, k;
    for (m = 0; m < 3; ++m)
        for (a = 0; a < 5; ++a) {
            hd_params_f64 p = hd_p64(seed[m], 1e-2, 30.0, 300.0, 1.0, alphas[a], 0.0);
            hd_nparams_f64 q;
            hd_diff_f64 d;
            hd_ndiff_f64 f;
            int diff = 0;
            memset(&q, 0, sizeof q);
            q.scheme = fam[m];
            q.order = 1;
            q.h = 1e-2;
            q.alpha = alphas[a];
            q.gains[0] = 30.0;
            q.gains[1] = 300.0;
            q.flags = 1;
            CHECK(hd_diff_f64_init(&d, &p) == HD_OK && hd_ndiff_f64_init(&f, &q) == HD_OK,
                  "init");
            for (k = 0; k < 5000; ++k) {
                double y = sin(1e-2 * k) + 1e-3 * (hd_uniform() - 0.5), z1, z2, o[HD_MAX_STATES];
                double hk = k % 3 ? 1e-2 : 1.7e-2;
                if (k % 701 == 3)
                    y = NAN;
                if (k % 997 == 5)
                    hk = -1.0;
                hd_diff_f64_step_dt(&d, y, hk, &z1, &z2);
                hd_ndiff_f64_step_dt(&f, y, hk, o);
                diff += !hd_same64(z1, o[0]) || !hd_same64(z2, o[1]);
            }
            CHECK(diff == 0, "method %d alpha %g: %d samples differ", m, alphas[a], diff);
            CHECK(d.diag.steps == f.diag.steps && d.diag.rejected == f.diag.rejected &&
                      d.diag.inside_sd == f.diag.inside[0] &&
                      d.diag.inside_sd2 == f.diag.inside[1],
                  "method %d: counters", m);
        }
}

static hd_nparams_f64 levant_params(hd_scheme s, unsigned n, double h, double L)
{
    hd_nparams_f64 q;
    double kap[HD_MAX_STATES];
    unsigned i, N;
    memset(&q, 0, sizeof q);
    q.scheme = s;
    q.order = n;
    q.n_filter = s == HD_SCHEME_FILTERING && n < HD_MAX_ORDER ? 1 : 0;
    N = n + q.n_filter;
    q.h = h;
    q.alpha = s == HD_SCHEME_EQUIVALENT ? 0.95 : (double)n / (n + 1);
    hd_levant_gains(N, kap);
    for (i = 0; i <= N; ++i)
        q.gains[i] = kap[i] * pow(L, (i + 1.0) / (N + 1));
    q.theta = 0.3;
    q.flags = 0;
    q.r = 20.0;
    return q;
}

/* chunked = one pass, step = block, multi = process, reset = fresh. */
static void test_properties(void)
{
    enum { N = 400, C = 3 };
    static double y[C][N], one[C][HD_MAX_STATES][N], got[HD_MAX_STATES][C * N];
    int s;
    unsigned n, i;
    size_t k, c;
    for (c = 0; c < C; ++c)
        for (k = 0; k < N; ++k)
            y[c][k] = (k == 50 + c) ? NAN : (c + 1.0) * sin(0.02 * k) + 1e-4 * hd_uniform();
    for (s = 0; s < HD_SCHEME_COUNT; ++s)
        for (n = 1; n <= 5; ++n) {
            hd_nparams_f64 q = levant_params((hd_scheme)s, n, 1e-2, 30.0);
            hd_ndiff_f64 st[C], a;
            double *ptr[HD_MAX_STATES];
            int same = 1;
            for (c = 0; c < C; ++c) {
                double *o[HD_MAX_STATES];
                CHECK(hd_ndiff_f64_init(&st[c], &q) == HD_OK, "init %d %u", s, n);
                for (i = 0; i < HD_MAX_STATES; ++i)
                    o[i] = i <= n ? one[c][i] : 0;
                hd_ndiff_f64_process(&st[c], y[c], o, N);
            }
            /* chunked (with a chunk of 0 and of 1) and per-sample steps */
            hd_ndiff_f64_init(&a, &q);
            for (k = 0; k < N;) {
                size_t len = k == 0 ? 0 : (k < 10 ? 1 : 37);
                double *o[HD_MAX_STATES];
                if (k + len > N)
                    len = N - k;
                for (i = 0; i < HD_MAX_STATES; ++i)
                    o[i] = i <= n ? got[i] + k : 0;
                hd_ndiff_f64_process(&a, y[0] + k, o, len);
                k += len;
                if (len == 0) {
                    double v[HD_MAX_STATES];
                    hd_ndiff_f64_step(&a, y[0][k], v);
                    for (i = 0; i <= n; ++i)
                        got[i][k] = v[i];
                    ++k;
                }
            }
            for (k = 0; k < N; ++k)
                for (i = 0; i <= n; ++i)
                    same &= hd_same64(got[i][k], one[0][i][k]);
            CHECK(same, "scheme %d n %u: chunked/steps != one pass", s, n);
            CHECK(a.diag.steps == st[0].diag.steps && a.diag.rejected == 1, "counters");
            /* multi, planar */
            for (c = 0; c < C; ++c)
                hd_ndiff_f64_init(&st[c], &q);
            for (i = 0; i < HD_MAX_STATES; ++i)
                ptr[i] = i <= n ? got[i] : 0;
            hd_ndiff_f64_process_multi(st, C, &y[0][0], N, 1, ptr, N, 1, N);
            same = 1;
            for (c = 0; c < C; ++c)
                for (k = 0; k < N; ++k)
                    for (i = 0; i <= n; ++i)
                        same &= hd_same64(got[i][c * N + k], one[c][i][k]);
            CHECK(same, "scheme %d n %u: multi != process", s, n);
            /* reset = fresh */
            hd_ndiff_f64_reset(&st[0]);
            {
                double *o[HD_MAX_STATES];
                for (i = 0; i < HD_MAX_STATES; ++i)
                    o[i] = i <= n ? got[i] : 0;
                hd_ndiff_f64_process(&st[0], y[0], o, N);
                same = 1;
                for (k = 0; k < N; ++k)
                    for (i = 0; i <= n; ++i)
                        same &= hd_same64(got[i][k], one[0][i][k]);
                CHECK(same, "scheme %d n %u: reset != fresh", s, n);
            }
        }
}

static void test_errors(void)
{
    hd_nparams_f64 q = levant_params(HD_SCHEME_TAYLOR, 2, 1e-2, 10.0), b;
    hd_ndiff_f64 d, keep;
    double z[HD_MAX_STATES] = {1, 2, 3};
    CHECK(hd_ndiff_f64_init(0, &q) == HD_ERR_NULL, "null state");
    CHECK(hd_ndiff_f64_init(&d, 0) == HD_ERR_NULL, "null params");
    b = q; b.scheme = (hd_scheme)HD_SCHEME_COUNT;
    CHECK(hd_ndiff_f64_init(&d, &b) == HD_ERR_SCHEME, "scheme");
    b = q; b.order = 0;
    CHECK(hd_ndiff_f64_init(&d, &b) == HD_ERR_ORDER, "order 0");
    b = q; b.order = HD_MAX_ORDER + 1;
    CHECK(hd_ndiff_f64_init(&d, &b) == HD_ERR_ORDER, "order");
    b = levant_params(HD_SCHEME_FILTERING, 5, 1e-2, 10.0); b.n_filter = 3;
    CHECK(hd_ndiff_f64_init(&d, &b) == HD_ERR_ORDER, "n_filter");
    b = q; b.h = 0;
    CHECK(hd_ndiff_f64_init(&d, &b) == HD_ERR_H, "h");
    b = q; b.alpha = 0.6;
    CHECK(hd_ndiff_f64_init(&d, &b) == HD_ERR_ALPHA, "alpha below n/(n+1)");
    b = q; b.gains[2] = NAN;
    CHECK(hd_ndiff_f64_init(&d, &b) == HD_ERR_GAINS, "gains");
    b = q; b.scheme = HD_SCHEME_SIHD; b.theta = 1.0;
    CHECK(hd_ndiff_f64_init(&d, &b) == HD_ERR_THETA, "theta");
    b = q; b.scheme = HD_SCHEME_SIHD; b.theta = 0; b.flags = 2;
    CHECK(hd_ndiff_f64_init(&d, &b) == HD_ERR_FLAGS, "flags");
    b = q; b.scheme = HD_SCHEME_EQUIVALENT; b.r = -1;
    CHECK(hd_ndiff_f64_init(&d, &b) == HD_ERR_RATE, "r");
    CHECK(hd_ndiff_f64_init(&d, &q) == HD_OK, "init");
    keep = d;
    z[1] = INFINITY;
    CHECK(hd_ndiff_f64_set_state(&d, z, 0) == HD_ERR_STATE, "set_state inf");
    CHECK(memcmp(&keep, &d, sizeof d) == 0, "state untouched");
    z[1] = 2;
    CHECK(hd_ndiff_f64_set_state(&d, z, 0) == HD_OK && d.started && d.z[2] == 3, "set_state");
    {
        double o[HD_MAX_STATES];
        hd_ndiff_f64_reset(&d);
        CHECK(hd_ndiff_f64_step(&d, NAN, o) == HD_REJECTED_SAMPLE && isnan(o[0]), "NaN first");
        CHECK(hd_ndiff_f64_step(&d, 1.0, o) == HD_OK && o[0] == 1.0 && o[1] == 0.0, "start");
        CHECK(hd_ndiff_f64_step_dt(&d, 1.0, -1.0, o) == HD_REJECTED_PERIOD, "bad period");
        CHECK(d.diag.rejected == 2 && d.diag.steps == 1, "counters");
    }
    CHECK(strstr(hd_strerror(HD_ERR_ORDER), "order") != 0, "strerror");
    CHECK(hd_scheme_name(HD_SCHEME_SIHD) != 0 && strcmp(hd_scheme_name(HD_SCHEME_SIHD), "sihd") == 0,
          "name");
}

/* Diverging explicit Euler (tau k_0 >> 1): the saturating redo keeps the
 * state finite and counts it. */
static void test_saturation(void)
{
    hd_nparams_f64 q = levant_params(HD_SCHEME_EULER, 3, 1.0, 1e12);
    q.alpha = 1.0; /* linear: tau k_0 e overflows */
    hd_ndiff_f64 d;
    double o[HD_MAX_STATES];
    int k, finite = 1;
    hd_ndiff_f64_init(&d, &q);
    for (k = 0; k < 400; ++k) {
        hd_ndiff_f64_step(&d, (k % 2) ? 1e300 : -1e300, o);
        finite &= isfinite(o[0]) && isfinite(o[1]) && isfinite(o[2]) && isfinite(o[3]);
    }
    CHECK(finite, "saturated state finite");
    CHECK(d.diag.saturated > 0, "saturated counted");
}


/* The hot path (family_impl.h, hd_fhot: process and step of euler, taylor,
 * sihd and filtering with a constant order) against the full rule
 * (process_dt with a constant period, which never takes it): the same bits
 * for every output, filtering state and counter, for every scheme, order
 * 1 ... HD_MAX_ORDER, both flavours, alpha at Levant's value, in between and
 * at 1, sihd with and without flags and at theta = 0, filtering with n_f =
 * 0 ... 3 (up to HD_MAX_ORDER - n), on a signal with NaN samples (gaps), an
 * infinite one, a jump that saturates explicit Euler, set_state midway, and
 * NULL outputs. */
#define HOT_N 600
static double hot_y(int k)
{
    double v = 3.0 * sin(0.013 * k) + 0.4 * sin(0.11 * k) + 1e-3 * (hd_uniform() - 0.5);
    if (k % 97 == 13)
        v = NAN;
    if (k == 211)
        v = HUGE_VAL;
    if (k >= 400 && k < 405)
        v = (k % 2) ? 1e300 : -1e300;
    return v;
}
static void test_hot_path(void)
{
    static double y[HOT_N], h[HOT_N], a[HD_MAX_STATES][HOT_N], b[HD_MAX_STATES][HOT_N];
    static double c[HD_MAX_STATES][HOT_N];
    static float yf[HOT_N], hf[HOT_N], af[HD_MAX_STATES][HOT_N], bf[HD_MAX_STATES][HOT_N];
    static float cf[HD_MAX_STATES][HOT_N];
    double *pa[HD_MAX_STATES], *pb[HD_MAX_STATES];
    float *pfa[HD_MAX_STATES], *pfb[HD_MAX_STATES];
    const hd_scheme sc[4] = {HD_SCHEME_EULER, HD_SCHEME_TAYLOR, HD_SCHEME_SIHD,
                             HD_SCHEME_FILTERING};
    int k, si, va;
    unsigned n, i;
    for (k = 0; k < HOT_N; ++k) {
        y[k] = hot_y(k);
        yf[k] = (float)y[k];
        h[k] = 1e-2;
        hf[k] = 1e-2f;
    }
    for (i = 0; i < HD_MAX_STATES; ++i) {
        pa[i] = a[i];
        pb[i] = b[i];
        pfa[i] = af[i];
        pfb[i] = bf[i];
    }
    for (si = 0; si < 4; ++si)
        for (n = 1; n <= HD_MAX_ORDER; ++n)
            for (va = 0; va < 4; ++va) {
                hd_nparams_f64 q = levant_params(sc[si], n, 1e-2, va == 3 ? 1e12 : 5.0);
                hd_nparams_f32 qf;
                hd_ndiff_f64 d1, d2, d3;
                hd_ndiff_f32 f1, f2, f3;
                size_t bad = 0, badf = 0;
                double zs[HD_MAX_STATES], ws[HD_MAX_STATES];
                float zsf[HD_MAX_STATES], wsf[HD_MAX_STATES];
                if (sc[si] == HD_SCHEME_FILTERING) { /* n_f = va, at most 7 - n */
                    double kap[HD_MAX_STATES];
                    const double L = va == 3 ? 1e12 : 5.0;
                    unsigned N;
                    q.n_filter = (unsigned)va < HD_MAX_ORDER - n ? (unsigned)va : HD_MAX_ORDER - n;
                    N = n + q.n_filter;
                    hd_levant_gains(N, kap);
                    for (i = 0; i <= N; ++i)
                        q.gains[i] = kap[i] * pow(L, (i + 1.0) / (N + 1));
                }
                if (va == 1)
                    q.alpha = 0.5 * (q.alpha + 1.0);
                if (va >= 2)
                    q.alpha = 1.0; /* va = 3: linear with huge gains, overflowing */
                q.flags = va % 2;
                q.theta = va == 0 ? 0.0 : 0.6;
                memset(&qf, 0, sizeof qf);
                qf.scheme = q.scheme;
                qf.order = q.order;
                qf.n_filter = q.n_filter;
                qf.h = (float)q.h;
                qf.alpha = (float)q.alpha;
                for (i = 0; i < HD_MAX_STATES; ++i)
                    qf.gains[i] = (float)q.gains[i];
                qf.theta = (float)q.theta;
                qf.flags = q.flags;
                qf.r = (float)q.r;
                CHECK(hd_ndiff_f64_init(&d1, &q) == HD_OK && hd_ndiff_f64_init(&d2, &q) == HD_OK &&
                          hd_ndiff_f64_init(&d3, &q) == HD_OK,
                      "init %d %u", si, n);
                CHECK(hd_ndiff_f32_init(&f1, &qf) == HD_OK && hd_ndiff_f32_init(&f2, &qf) == HD_OK &&
                          hd_ndiff_f32_init(&f3, &qf) == HD_OK,
                      "init f32 %d %u", si, n);
                /* first half; NULL outputs for a while; set_state; second half */
                hd_ndiff_f64_process(&d1, y, pa, 300);
                hd_ndiff_f64_process_dt(&d2, y, h, pb, 300);
                hd_ndiff_f32_process(&f1, yf, pfa, 300);
                hd_ndiff_f32_process_dt(&f2, yf, hf, pfb, 300);
                for (k = 0; k < 300; ++k) {
                    double v[HD_MAX_STATES];
                    float vf[HD_MAX_STATES];
                    hd_ndiff_f64_step(&d3, y[k], k % 50 == 7 ? 0 : v);
                    hd_ndiff_f32_step(&f3, yf[k], k % 50 == 7 ? 0 : vf);
                    for (i = 0; i <= n; ++i) {
                        c[i][k] = k % 50 == 7 ? a[i][k] : v[i];
                        cf[i][k] = k % 50 == 7 ? af[i][k] : vf[i];
                    }
                }
                for (i = 0; i < HD_MAX_STATES; ++i) {
                    zs[i] = 0.1 * i;
                    zsf[i] = 0.1f * (float)i;
                    ws[i] = -0.01 * i;
                    wsf[i] = -0.01f * (float)i;
                }
                CHECK(hd_ndiff_f64_set_state(&d1, zs, ws) == HD_OK &&
                          hd_ndiff_f64_set_state(&d2, zs, ws) == HD_OK &&
                          hd_ndiff_f64_set_state(&d3, zs, ws) == HD_OK &&
                          hd_ndiff_f32_set_state(&f1, zsf, wsf) == HD_OK &&
                          hd_ndiff_f32_set_state(&f2, zsf, wsf) == HD_OK &&
                          hd_ndiff_f32_set_state(&f3, zsf, wsf) == HD_OK,
                      "set_state %d %u", si, n);
                hd_ndiff_f64_process(&d1, y + 300, 0, 20);
                hd_ndiff_f64_process_dt(&d2, y + 300, h, 0, 20);
                hd_ndiff_f32_process(&f1, yf + 300, 0, 20);
                hd_ndiff_f32_process_dt(&f2, yf + 300, hf, 0, 20);
                for (k = 300; k < 320; ++k) {
                    hd_ndiff_f64_step(&d3, y[k], 0);
                    hd_ndiff_f32_step(&f3, yf[k], 0);
                }
                {
                    double *qa[HD_MAX_STATES], *qb[HD_MAX_STATES];
                    float *qfa[HD_MAX_STATES], *qfb[HD_MAX_STATES];
                    for (i = 0; i < HD_MAX_STATES; ++i) {
                        qa[i] = a[i] + 320;
                        qb[i] = b[i] + 320;
                        qfa[i] = af[i] + 320;
                        qfb[i] = bf[i] + 320;
                    }
                    qa[0] = 0; /* one output not wanted */
                    qfa[0] = 0;
                    hd_ndiff_f64_process(&d1, y + 320, qa, HOT_N - 320);
                    hd_ndiff_f64_process_dt(&d2, y + 320, h, qb, HOT_N - 320);
                    hd_ndiff_f32_process(&f1, yf + 320, qfa, HOT_N - 320);
                    hd_ndiff_f32_process_dt(&f2, yf + 320, hf, qfb, HOT_N - 320);
                }
                for (k = 320; k < HOT_N; ++k) {
                    double v[HD_MAX_STATES];
                    float vf[HD_MAX_STATES];
                    hd_ndiff_f64_step(&d3, y[k], v);
                    hd_ndiff_f32_step(&f3, yf[k], vf);
                    for (i = 0; i <= n; ++i) {
                        c[i][k] = v[i];
                        cf[i][k] = vf[i];
                    }
                }
                for (i = 0; i <= n; ++i)
                    for (k = 0; k < HOT_N; ++k) {
                        const int skip0 = i == 0 && k >= 320; /* not written by d1 */
                        if (k >= 300 && k < 320)
                            continue;
                        bad += (!skip0 && !hd_same64(a[i][k], b[i][k])) + !hd_same64(c[i][k], b[i][k]);
                        badf += (!skip0 && !hd_same32(af[i][k], bf[i][k])) + !hd_same32(cf[i][k], bf[i][k]);
                    }
                for (i = 0; i <= n; ++i) {
                    bad += !hd_same64(d1.z[i], d2.z[i]) + !hd_same64(d3.z[i], d2.z[i]);
                    badf += !hd_same32(f1.z[i], f2.z[i]) + !hd_same32(f3.z[i], f2.z[i]);
                }
                for (i = 0; i < q.n_filter; ++i) {
                    bad += !hd_same64(d1.w[i], d2.w[i]) + !hd_same64(d3.w[i], d2.w[i]);
                    badf += !hd_same32(f1.w[i], f2.w[i]) + !hd_same32(f3.w[i], f2.w[i]);
                }
                CHECK(bad == 0, "hot path f64 %s n=%u variant %d: %zu values differ",
                      hd_scheme_name(sc[si]), n, va, bad);
                CHECK(badf == 0, "hot path f32 %s n=%u variant %d: %zu values differ",
                      hd_scheme_name(sc[si]), n, va, badf);
                CHECK(memcmp(&d1.diag, &d2.diag, sizeof d1.diag) == 0 &&
                          memcmp(&d3.diag, &d2.diag, sizeof d1.diag) == 0 &&
                          memcmp(&f1.diag, &f2.diag, sizeof f1.diag) == 0 &&
                          memcmp(&f3.diag, &f2.diag, sizeof f1.diag) == 0,
                      "hot path %s n=%u variant %d: counters", hd_scheme_name(sc[si]), n, va);
                CHECK(d1.diag.rejected > 0 && (va != 3 || sc[si] != HD_SCHEME_EULER ||
                                               d1.diag.saturated > 0),
                      "hot path %s n=%u variant %d: the test reaches rejections and saturation",
                      hd_scheme_name(sc[si]), n, va);
            }
}

int main(int argc, char **argv)
{
    const char *path = argc > 1 ? argv[1] : getenv("HOMODIFF_FAMILY_VECTORS");
    test_levant_and_weights();
    test_n1_bitwise();
    test_properties();
    test_errors();
    test_saturation();
    test_hot_path();
    CHECK(path != 0, "no vectors path (argv[1] or HOMODIFF_FAMILY_VECTORS)");
    if (path)
        test_vectors(path);
    return hd_test_done("test_family");
}
