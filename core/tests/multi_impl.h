/* Template of test_multi.c, included once per flavour with MT (double or
 * float), MS (f64 or f32) and MSAME (the bitwise comparison) defined. */
#define MCAT_(a, b) a##_##b
#define MCAT(a, b) MCAT_(a, b)
#define MN(name) MCAT(name, MS)
#define MDIFF MCAT(MCAT(hd, diff), MS)
#define MPAR MCAT(MCAT(hd, params), MS)
#define MFN(op) MCAT(MDIFF, op)

/* Same state: estimate, gap, start flag and every counter, bitwise. */
static int MN(same_state)(const MDIFF *a, const MDIFF *b)
{
    return MSAME(a->z1, b->z1) && MSAME(a->z2, b->z2) && MSAME(a->eps, b->eps) &&
           MSAME(a->gap, b->gap) && a->started == b->started &&
           a->diag.steps == b->diag.steps && a->diag.inside_sd == b->diag.inside_sd &&
           a->diag.inside_sd2 == b->diag.inside_sd2 && a->diag.rejected == b->diag.rejected &&
           a->diag.saturated == b->diag.saturated;
}

/* The NC states of one case: channel c gets gains scaled by (1 + c/4), so
 * that the channels differ in everything but the method; channels 1 and 3
 * start from set_state, channel 1 far from its first sample (the first step
 * overflows and saturates). */
static void MN(make)(MDIFF *st, const hd_params_f64 *p)
{
    size_t c;
    for (c = 0; c < NC; ++c) {
        MPAR q;
        hd_status s;
        q.method = p->method;
        q.h = (MT)p->h;
        q.lambda1 = (MT)(p->lambda1 * (1.0 + 0.25 * (double)c));
        q.lambda2 = (MT)(p->lambda2 * (1.0 + 0.25 * (double)c));
        q.mu = (MT)p->mu;
        q.alpha = (MT)p->alpha;
        q.theta = (MT)p->theta;
        s = MFN(init)(&st[c], &q);
        CHECK(s == HD_OK, "init %s: %s", hd_method_name(p->method), hd_strerror(s));
        if (c == 1)
            (void)MFN(set_state)(&st[c], (MT)(-0.9 * (sizeof(MT) == sizeof(double) ? DBL_MAX
                                                                                   : FLT_MAX)),
                                 0, 0);
        if (c == 3)
            (void)MFN(set_state)(&st[c], (MT)0.5, (MT)-1.0, (MT)0.25);
    }
}

/* y[c*N + k] (planar): a chirp per channel, with NaN, inf, huge values (to
 * overflow and saturate) at channel-dependent places. */
static void MN(make_signal)(MT *y)
{
    size_t c, k;
    for (c = 0; c < NC; ++c)
        for (k = 0; k < N; ++k) {
            double v = sin(0.05 * (double)k * (1.0 + 0.1 * (double)c)) + 0.01 * hd_uniform();
            if (k % (17 + c) == 3)
                v = (double)NAN;
            else if (k == 40 + 7 * c)
                v = HUGE_VAL;
            else if (k == 90 + 5 * c || k == 91 + 5 * c)
                /* +-0.9 of the largest value, then its opposite: y - z1 overflows */
                v = (c % 2 ? -0.9 : 0.9) * (k % 2 ? -1.0 : 1.0) *
                    (sizeof(MT) == sizeof(double) ? DBL_MAX : FLT_MAX);
            y[c * N + k] = (MT)v;
        }
    /* channel 0 starts with a run of bad samples (no estimate yet) */
    y[0] = (MT)NAN;
    y[1] = (MT)NAN;
    /* channel 1: 0.9 of the largest value, against its set_state z1 */
    y[N] = (MT)(0.9 * (sizeof(MT) == sizeof(double) ? DBL_MAX : FLT_MAX));
}

/* Periods shared by the channels: irregular, with bad ones. */
static void MN(make_periods)(MT *h, double h0)
{
    size_t k;
    for (k = 0; k < N; ++k) {
        double v = h0 * (0.5 + hd_uniform());
        if (k % 29 == 7)
            v = 0.0;
        else if (k % 31 == 11)
            v = -h0;
        else if (k == 55)
            v = (double)NAN;
        h[k] = (MT)v;
    }
}

static void MN(check_case)(const hd_params_f64 *p, int dt)
{
    static MT y[NC * N], yi[NC * N], hk[N];
    static MT rz1[NC * N], rz2[NC * N], z1[NC * N], z2[NC * N], buf[NC * N];
    MDIFF ref[NC], st[NC], st2[NC];
    hd_status want = HD_OK, got;
    size_t c, k;
    const char *name = hd_method_name(p->method);
    long bad;

    MN(make_signal)(y);
    MN(make_periods)(hk, p->h);
    for (c = 0; c < NC; ++c)
        for (k = 0; k < N; ++k)
            yi[k * NC + c] = y[c * N + k];

    /* reference 1: one process call per channel */
    MN(make)(ref, p);
    for (c = 0; c < NC; ++c) {
        if (dt)
            (void)MFN(process_dt)(&ref[c], y + c * N, hk, rz1 + c * N, rz2 + c * N, N);
        else
            (void)MFN(process)(&ref[c], y + c * N, rz1 + c * N, rz2 + c * N, N);
    }
    /* reference 2: one step call per sample, time then channel; gives the
     * expected status (the last rejection in that order) */
    MN(make)(st, p);
    bad = 0;
    for (k = 0; k < N; ++k)
        for (c = 0; c < NC; ++c) {
            MT v1, v2;
            hd_status s = dt ? MFN(step_dt)(&st[c], y[c * N + k], hk[k], &v1, &v2)
                             : MFN(step)(&st[c], y[c * N + k], &v1, &v2);
            if (s != HD_OK)
                want = s;
            bad += !MSAME(v1, rz1[c * N + k]) || !MSAME(v2, rz2[c * N + k]);
        }
    CHECK(bad == 0, "%s dt=%d: step differs from process at %ld values", name, dt, bad);
    for (c = 0; c < NC; ++c)
        CHECK(MN(same_state)(&st[c], &ref[c]), "%s dt=%d: step state ch %zu", name, dt, c);
    CHECK(want != HD_OK, "%s dt=%d: the test data must contain rejections", name, dt);
    CHECK(ref[1].diag.saturated > 0, "%s a=%g dt=%d: the test data must saturate", name,
          p->alpha, dt);

#define RUN(ST, YP, YCS, YTS, Z1, Z2, OCS, OTS)                                              \
    (dt ? MFN(process_multi_dt)(ST, NC, YP, YCS, YTS, hk, Z1, Z2, OCS, OTS, N)              \
        : MFN(process_multi)(ST, NC, YP, YCS, YTS, Z1, Z2, OCS, OTS, N))
#define COMPARE(WHAT, Z1, Z2, IDX)                                                         \
    do {                                                                                 \
        bad = 0;                                                                         \
        for (c = 0; c < NC; ++c) {                                                       \
            for (k = 0; k < N; ++k) {                                                    \
                const size_t i_ = (IDX);                                                 \
                bad += (Z1 != 0 && !MSAME(((const MT *)Z1)[i_], rz1[c * N + k])) ||      \
                       (Z2 != 0 && !MSAME(((const MT *)Z2)[i_], rz2[c * N + k]));        \
            }                                                                            \
            CHECK(MN(same_state)(&st[c], &ref[c]), "%s dt=%d %s: state of channel %zu",  \
                  name, dt, WHAT, c);                                                    \
        }                                                                                \
        CHECK(bad == 0, "%s dt=%d %s: %ld outputs differ from process", name, dt, WHAT,  \
              bad);                                                                      \
    } while (0)

    /* planar */
    MN(make)(st, p);
    got = RUN(st, y, N, 1, z1, z2, N, 1);
    CHECK(got == want, "%s dt=%d planar: status %d, want %d", name, dt, (int)got, (int)want);
    COMPARE("planar", z1, z2, c * N + k);
    /* interleaved */
    MN(make)(st, p);
    got = RUN(st, yi, 1, NC, z1, z2, 1, NC);
    CHECK(got == want, "%s dt=%d interleaved: status %d", name, dt, (int)got);
    COMPARE("interleaved", z1, z2, k * NC + c);
    /* planar in, interleaved out */
    MN(make)(st, p);
    (void)RUN(st, y, N, 1, z1, z2, 1, NC);
    COMPARE("planar to interleaved", z1, z2, k * NC + c);
    /* negative channel stride: channel c at y[(NC-1-c)*N + k] */
    for (c = 0; c < NC; ++c)
        memcpy(buf + (NC - 1 - c) * N, y + c * N, sizeof(MT) * N);
    MN(make)(st, p);
    (void)RUN(st, buf + (NC - 1) * N, -(ptrdiff_t)N, 1, z1 + (NC - 1) * N, z2 + (NC - 1) * N,
              -(ptrdiff_t)N, 1);
    COMPARE("negative stride", z1, z2, (NC - 1 - c) * N + k);
    /* in place: z1 over y, then z2 over y (interleaved) */
    memcpy(buf, yi, sizeof buf);
    MN(make)(st, p);
    (void)RUN(st, buf, 1, NC, buf, z2, 1, NC);
    COMPARE("in place z1", buf, z2, k * NC + c);
    memcpy(buf, yi, sizeof buf);
    MN(make)(st, p);
    (void)RUN(st, buf, 1, NC, z1, buf, 1, NC);
    COMPARE("in place z2", z1, buf, k * NC + c);
    /* NULL outputs: only the states */
    MN(make)(st, p);
    (void)RUN(st, y, N, 1, (MT *)0, (MT *)0, N, 1);
    COMPARE("NULL outputs", (MT *)0, (MT *)0, 0);
    /* two chunks equal one pass */
    MN(make)(st, p);
    if (dt) {
        (void)MFN(process_multi_dt)(st, NC, y, N, 1, hk, z1, z2, N, 1, N / 3);
        (void)MFN(process_multi_dt)(st, NC, y + N / 3, N, 1, hk + N / 3, z1 + N / 3, z2 + N / 3,
                                    N, 1, N - N / 3);
    } else {
        (void)MFN(process_multi)(st, NC, y, N, 1, z1, z2, N, 1, N / 3);
        (void)MFN(process_multi)(st, NC, y + N / 3, N, 1, z1 + N / 3, z2 + N / 3, N, 1,
                                 N - N / 3);
    }
    COMPARE("two chunks", z1, z2, c * N + k);
    /* one channel equals process */
    MN(make)(st, p);
    (void)(dt ? MFN(process_multi_dt)(st, 1, y, 0, 1, hk, z1, z2, 0, 1, N)
              : MFN(process_multi)(st, 1, y, 0, 1, z1, z2, 0, 1, N));
    bad = 0;
    for (k = 0; k < N; ++k)
        bad += !MSAME(z1[k], rz1[k]) || !MSAME(z2[k], rz2[k]);
    CHECK(bad == 0 && MN(same_state)(&st[0], &ref[0]), "%s dt=%d one channel", name, dt);

    /* errors change nothing */
    MN(make)(st, p);
    memcpy(st2, st, sizeof st);
    st[NC - 1].p.method = p->method == HD_METHOD_BD ? HD_METHOD_E2D : HD_METHOD_BD;
    st2[NC - 1].p.method = st[NC - 1].p.method;
    got = RUN(st, y, N, 1, z1, z2, N, 1);
    CHECK(got == HD_ERR_METHOD && memcmp(st, st2, sizeof st) == 0,
          "%s dt=%d: mixed methods give %d", name, dt, (int)got);
    MN(make)(st, p);
    memcpy(st2, st, sizeof st);
    CHECK(RUN((MDIFF *)0, y, N, 1, z1, z2, N, 1) == HD_ERR_NULL, "%s: NULL states", name);
    CHECK(RUN(st, (const MT *)0, N, 1, z1, z2, N, 1) == HD_ERR_NULL &&
              memcmp(st, st2, sizeof st) == 0, "%s: NULL y", name);
    if (dt)
        CHECK(MFN(process_multi_dt)(st, NC, y, N, 1, (const MT *)0, z1, z2, N, 1, N) ==
                  HD_ERR_NULL && memcmp(st, st2, sizeof st) == 0, "%s: NULL h", name);
    CHECK(MFN(process_multi)(st, 0, y, N, 1, z1, z2, N, 1, N) == HD_OK &&
              MFN(process_multi)((MDIFF *)0, 0, y, N, 1, z1, z2, N, 1, N) == HD_OK &&
              MFN(process_multi)(st, NC, (const MT *)0, N, 1, z1, z2, N, 1, 0) == HD_OK &&
              memcmp(st, st2, sizeof st) == 0, "%s: empty calls", name);
#undef RUN
#undef COMPARE
}

#undef MN
#undef MDIFF
#undef MPAR
#undef MFN
#undef MCAT
#undef MCAT_
