/* Test-only: compares every step of the core (double) with the transcription
 * of ref_impl.h started from the core's own state, so that the comparison
 * measures one step's accuracy and not the divergence of chattering
 * trajectories. */
#ifndef HD_STEP_COMPARE_H
#define HD_STEP_COMPARE_H

#include "hd_test.h"
#include "ref_impl.h"

/* Relative agreement required between the core and the transcription for
 * one step: both are a few roundings from the exact value (the root solves
 * converge to a few ulps), 1e-12 leaves room for the 1/h and gain factors. */
#define TOL_STEP 1e-12

/* Runs y (n samples, period h each, or dt[i] if dt) and checks every step;
 * returns the number of steps compared. */
static inline long compare_run(const hd_params_f64 *p, const double *y, const double *dt, size_t n,
                        const char *what)
{
    hd_diff_f64 d;
    size_t i;
    long bad = 0;
    unsigned long long in1 = 0, in12 = 0;
    hd_status st = hd_diff_f64_init(&d, p);
    CHECK(st == HD_OK, "%s: init %s", what, hd_strerror(st));
    if (st != HD_OK)
        return 0;
    for (i = 0; i < n; ++i) {
        ref_state r, r0;
        double z1, z2, h = dt ? dt[i] : p->h;
        if (d.started) {
            r.z1 = d.z1;
            r.z2 = d.z2;
            r.eps = d.eps;
        } else {
            r.z1 = y[i];
            r.z2 = r.eps = 0;
            h = p->h;
        }
        r0 = r;
        r = ref_step(p, r, y[i], h);
        in1 += (unsigned long long)(r.in1 != 0);
        in12 += (unsigned long long)(r.in1 && r.in2);
        st = dt ? hd_diff_f64_step_dt(&d, y[i], dt[i], &z1, &z2) : hd_diff_f64_step(&d, y[i], &z1, &z2);
        if (st != HD_OK || !hd_close(z1, r.z1, TOL_STEP) || !hd_close(z2, r.z2, TOL_STEP) ||
            !hd_close(d.eps, r.eps, TOL_STEP)) {
            if (++bad <= 3)
                CHECK(0, "%s (%s a=%.17g th=%.17g l1=%.17g l2=%.17g mu=%.17g h=%.17g) step %zu "
                         "from z1=%.17g z2=%.17g eps=%.17g y=%.17g h_k=%.17g: "
                         "z1 %.17g vs %.17g, z2 %.17g vs %.17g, eps %.17g vs %.17g",
                      what, hd_method_name(p->method), p->alpha, p->theta, p->lambda1,
                      p->lambda2, p->mu, p->h, i, r0.z1, r0.z2, r0.eps, y[i], h, z1, r.z1, z2,
                      r.z2, d.eps, r.eps);
        }
    }
    CHECK(bad == 0, "%s: %ld of %zu steps differ from the transcription", what, bad, n);
    CHECK(d.diag.saturated == 0, "%s: unexpected saturation", what);
    CHECK(d.diag.steps == n && d.diag.rejected == 0, "%s: steps %llu", what,
          (unsigned long long)d.diag.steps);
    /* the counters follow the transcription's inside_1 / inside_2 (1 step of
     * slack each: a borderline test may round the other way) */
    if (hd_method_has_projector(p->method)) {
        CHECK(d.diag.inside_sd + 1 >= in1 && d.diag.inside_sd <= in1 + 1,
              "%s: inside_sd %llu vs %llu", what, (unsigned long long)d.diag.inside_sd, in1);
        CHECK(d.diag.inside_sd2 + 1 >= in12 && d.diag.inside_sd2 <= in12 + 1,
              "%s: inside_sd2 %llu vs %llu", what, (unsigned long long)d.diag.inside_sd2, in12);
    } else {
        CHECK(d.diag.inside_sd == 0 && d.diag.inside_sd2 == 0, "%s: counters of a method "
              "without projector", what);
    }
    return (long)n;
}

/* Test signals: noisy sine, ramp with steps, random walk. */
static inline void make_signal(int kind, double h, double *y, size_t n)
{
    size_t i;
    double w = 0;
    for (i = 0; i < n; ++i) {
        double t = (double)i * h;
        switch (kind % 3) {
        case 0: y[i] = sin(3.0 * t) + 1e-3 * (hd_uniform() - 0.5); break;
        case 1: y[i] = 0.5 * t + (i % 37 == 0 ? 0.2 : 0.0); break;
        default: w += hd_uniform() - 0.5; y[i] = w; break;
        }
    }
}

/* Log-uniform in [lo, hi]. */
static inline double log_uniform(double lo, double hi) { return lo * pow(hi / lo, hd_uniform()); }

/* Random valid parameters for method m; alpha sometimes exactly 0.5 or 1. */
static inline hd_params_f64 random_params(hd_method m)
{
    double u = hd_uniform();
    double alpha = u < 0.2 ? 0.5 : (u < 0.35 ? 1.0 : 0.5 + 0.5 * hd_uniform());
    double theta = hd_uniform() < 0.3 ? 0.0 : 0.99 * hd_uniform();
    /* one draw per statement: the order of evaluation of arguments is
     * unspecified, and the cases must not depend on the compiler */
    double h = log_uniform(1e-4, 0.1);
    double l1 = log_uniform(0.1, 1e3);
    double l2 = log_uniform(0.1, 1e4);
    double mu = log_uniform(0.5, 2.0);
    return hd_p64(m, h, l1, l2, mu, alpha, theta);
}

#endif
