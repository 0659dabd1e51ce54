/* The reference vectors of tests/vectors/reference.txt (format:
 * tests/vectors/FORMAT.md; written by tests/vectors/generate.py from the
 * plain-Python transcription tests/reference_impl.py). Every case is run
 * from a fresh init with process (timestamps 0) or process_dt (timestamps 1),
 * a single differentiator for 1 stage, a cascade otherwise.
 *   double: every output to TOL_F64 (scale max(1, |ref|));
 *   float:  the first F32_HORIZON samples of every case whose values stay in
 *           float range, to TOL_F32 (scale max(1, |ref|)) plus the rounding
 *           of the float input carried through j differences of period h
 *           for the j-th derivative, F32_AMP * FLT_EPSILON * max|y| (2/h)^j
 *           (e.g. the acceleration of a cascade at h = 0.2 ms divides the
 *           input's float rounding by h^2). Over longer horizons the chattering
 *           methods legitimately diverge from the double trajectory (a
 *           float-rounded error crosses a sign or SD threshold at another
 *           step), so float is held to the short horizon only.
 * Path: argv[1], else the environment variable HOMODIFF_VECTORS. */
#include <float.h>
#include <stdlib.h>

#include "hd_test.h"

#define TOL_F64 1e-12
#define TOL_F32 2e-3
#define F32_HORIZON 30
#define F32_AMP 4.0
#define MAX_SAMPLES 100000
#define LINE 4096

static double *g_dt, *g_y, *g_ref[HD_CASCADE_MAX_STAGES + 1];
static double *g_out[HD_CASCADE_MAX_STAGES + 1];
static float *g_dtf, *g_yf, *g_outf[HD_CASCADE_MAX_STAGES + 1];

static int read_line(FILE *fp, char *buf)
{
    while (fgets(buf, LINE, fp)) {
        if (buf[0] != '#' && buf[0] != '\n')
            return 1;
    }
    return 0;
}

static int parse_stage(const char *line, hd_params_f64 *p)
{
    char name[32];
    hd_method m;
    if (sscanf(line, "stage %31s %lf %lf %lf %lf %lf %lf", name, &p->h, &p->lambda1, &p->lambda2,
               &p->mu, &p->alpha, &p->theta) != 7)
        return 0;
    if (hd_method_from_name(name, &m) != HD_OK)
        return 0;
    p->method = m;
    return 1;
}

/* Parses n numbers of a line with strtod (reads nan, inf, -inf). */
static int parse_numbers(char *line, double *v, int n)
{
    int i;
    char *s = line, *end;
    for (i = 0; i < n; ++i) {
        v[i] = strtod(s, &end);
        if (end == s)
            return 0;
        s = end;
    }
    return 1;
}

static void run_case(const char *name, const hd_params_f64 *st, unsigned k, long n, int ts,
                     long *values, long *values32, int *f32_cases)
{
    unsigned j;
    long i, bad = 0, bad32 = 0;
    double worst = 0;
    long wi = 0;
    unsigned wj = 0;
    hd_status s;
    int in_float = 1;
    for (j = 0; j <= k; ++j)
        for (i = 0; i < n; ++i)
            g_out[j][i] = 12345.0;
    if (k == 1) {
        hd_diff_f64 d;
        s = hd_diff_f64_init(&d, &st[0]);
        CHECK(s == HD_OK, "%s: init: %s", name, hd_strerror(s));
        if (ts)
            hd_diff_f64_process_dt(&d, g_y, g_dt, g_out[0], g_out[1], (size_t)n);
        else
            hd_diff_f64_process(&d, g_y, g_out[0], g_out[1], (size_t)n);
        CHECK(d.diag.saturated == 0, "%s: saturated (the transcription does not saturate)", name);
    } else {
        hd_cascade_f64 c;
        s = hd_cascade_f64_init(&c, st, k);
        CHECK(s == HD_OK, "%s: cascade init: %s", name, hd_strerror(s));
        if (ts)
            hd_cascade_f64_process_dt(&c, g_y, g_dt, g_out, (size_t)n);
        else
            hd_cascade_f64_process(&c, g_y, g_out, (size_t)n);
    }
    for (j = 0; j <= k; ++j) {
        for (i = 0; i < n; ++i) {
            double a = g_out[j][i], r = g_ref[j][i];
            ++*values;
            if (!hd_close(a, r, TOL_F64)) {
                if (++bad <= 3)
                    CHECK(0, "%s: sample %ld out_%u: %.17g vs reference %.17g", name, i, j, a, r);
            } else if (isfinite(r)) {
                double e = fabs(a - r) / (fabs(r) > 1 ? fabs(r) : 1);
                if (e > worst) {
                    worst = e;
                    wi = i;
                    wj = j;
                }
            }
            if (isfinite(r) && fabs(r) > 1e30)
                in_float = 0;
        }
    }
    CHECK(bad == 0, "%s: %ld values differ", name, bad);

    /* float flavour, short horizon */
    if (in_float) {
        long m = n < F32_HORIZON ? n : F32_HORIZON;
        double ymax = 0;
        hd_params_f32 q[HD_CASCADE_MAX_STAGES];
        ++*f32_cases;
        for (j = 0; j < k; ++j)
            q[j] = hd_p32(&st[j]);
        for (i = 0; i < m; ++i) {
            g_yf[i] = (float)g_y[i];
            g_dtf[i] = (float)g_dt[i];
        }
        if (k == 1) {
            hd_diff_f32 f;
            hd_diff_f32_init(&f, &q[0]);
            if (ts)
                hd_diff_f32_process_dt(&f, g_yf, g_dtf, g_outf[0], g_outf[1], (size_t)m);
            else
                hd_diff_f32_process(&f, g_yf, g_outf[0], g_outf[1], (size_t)m);
        } else {
            hd_cascade_f32 c;
            hd_cascade_f32_init(&c, q, k);
            if (ts)
                hd_cascade_f32_process_dt(&c, g_yf, g_dtf, g_outf, (size_t)m);
            else
                hd_cascade_f32_process(&c, g_yf, g_outf, (size_t)m);
        }
        for (i = 0; i < m; ++i)
            if (isfinite(g_y[i]) && fabs(g_y[i]) > ymax)
                ymax = fabs(g_y[i]);
        for (j = 0; j <= k; ++j) {
            double amp = F32_AMP * FLT_EPSILON * ymax * pow(2.0 / st[0].h, (double)j);
            for (i = 0; i < m; ++i) {
                double a = (double)g_outf[j][i], r = g_ref[j][i];
                double tol = TOL_F32 * (fabs(r) > 1 ? fabs(r) : 1) + amp;
                ++*values32;
                if (!(isnan(r) ? isnan(a) : fabs(a - r) <= tol) && ++bad32 <= 3)
                    CHECK(0, "%s f32: sample %ld out_%u: %.9g vs reference %.17g (tol %.3g)", name,
                          i, j, a, r, tol);
            }
        }
        CHECK(bad32 == 0, "%s f32: %ld values differ", name, bad32);
    }
    if (worst > 1e-14)
        printf("  %-32s worst relative difference %.2e (sample %ld, out_%u: %.17g)\n", name,
               worst, wi, wj, g_ref[wj][wi]);
}

int main(int argc, char **argv)
{
    const char *path = argc > 1 ? argv[1] : getenv("HOMODIFF_VECTORS");
    static char line[LINE];
    FILE *fp;
    long values = 0, values32 = 0;
    int cases = 0, f32_cases = 0;
    unsigned j;
    if (path == NULL) {
        fprintf(stderr, "test_vectors: give the path of reference.txt (argv[1] or HOMODIFF_VECTORS)\n");
        return 2;
    }
    fp = fopen(path, "r");
    if (fp == NULL) {
        fprintf(stderr, "test_vectors: cannot open %s (run tests/vectors/generate.py)\n", path);
        return 2;
    }
    g_dt = malloc(sizeof(double) * MAX_SAMPLES);
    g_y = malloc(sizeof(double) * MAX_SAMPLES);
    g_dtf = malloc(sizeof(float) * MAX_SAMPLES);
    g_yf = malloc(sizeof(float) * MAX_SAMPLES);
    for (j = 0; j <= HD_CASCADE_MAX_STAGES; ++j) {
        g_ref[j] = malloc(sizeof(double) * MAX_SAMPLES);
        g_out[j] = malloc(sizeof(double) * MAX_SAMPLES);
        g_outf[j] = malloc(sizeof(float) * MAX_SAMPLES);
    }
    while (read_line(fp, line)) {
        char name[256];
        unsigned k;
        long n, i;
        int ts, ok = 1;
        hd_params_f64 st[HD_CASCADE_MAX_STAGES];
        double v[HD_CASCADE_MAX_STAGES + 3];
        if (sscanf(line, "case %255s stages %u samples %ld timestamps %d", name, &k, &n, &ts) != 4 ||
            k < 1 || k > HD_CASCADE_MAX_STAGES || n < 1 || n > MAX_SAMPLES) {
            CHECK(0, "bad case header: %s", line);
            break;
        }
        for (j = 0; j < k && ok; ++j)
            ok = read_line(fp, line) && parse_stage(line, &st[j]);
        for (i = 0; i < n && ok; ++i) {
            ok = read_line(fp, line) && parse_numbers(line, v, (int)k + 3);
            if (ok) {
                g_dt[i] = v[0];
                g_y[i] = v[1];
                for (j = 0; j <= k; ++j)
                    g_ref[j][i] = v[2 + j];
            }
        }
        ok = ok && read_line(fp, line) && strncmp(line, "end", 3) == 0;
        CHECK(ok, "%s: malformed case", name);
        if (!ok)
            break;
        run_case(name, st, k, n, ts, &values, &values32, &f32_cases);
        ++cases;
    }
    fclose(fp);
    printf("test_vectors: %d cases, %ld double values (tol %g), %d float cases / %ld values "
           "(first %d samples, tol %g)\n",
           cases, values, TOL_F64, f32_cases, values32, F32_HORIZON, TOL_F32);
    CHECK(cases > 0, "no case in %s", path);
    return hd_test_done("test_vectors");
}
