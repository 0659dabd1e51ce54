/* Test template: the properties of test_properties.c for one flavour.
 * Included with PT (type), PD (diff type), PP (params type), PF(op) (function
 * name) and PSAME (bitwise equality) defined. */

#define PN 300

static int PF(same_state)(const PD *a, const PD *b)
{
    return PSAME(a->z1, b->z1) && PSAME(a->z2, b->z2) && PSAME(a->eps, b->eps) &&
           PSAME(a->gap, b->gap) && a->started == b->started &&
           a->diag.steps == b->diag.steps && a->diag.inside_sd == b->diag.inside_sd &&
           a->diag.inside_sd2 == b->diag.inside_sd2 && a->diag.rejected == b->diag.rejected &&
           a->diag.saturated == b->diag.saturated;
}

static void PF(properties)(const PP *p, const PT *y, const char *what)
{
    static PT z1a[PN], z2a[PN], z1b[PN], z2b[PN], buf[PN], hh[PN];
    PD a, b, fresh;
    size_t i, cut;
    int ok;
    const char *mn = hd_method_name(p->method);

    /* one pass */
    PF(init)(&a, p);
    PF(process)(&a, y, z1a, z2a, PN);

    /* chunked, with random cuts: bitwise equal */
    PF(init)(&b, p);
    for (i = 0; i < PN; i += cut) {
        cut = 1 + (size_t)(hd_uniform() * 40);
        if (i + cut > PN)
            cut = PN - i;
        PF(process)(&b, y + i, z1b + i, z2b + i, cut);
    }
    ok = PF(same_state)(&a, &b);
    for (i = 0; i < PN; ++i)
        ok &= PSAME(z1a[i], z1b[i]) && PSAME(z2a[i], z2b[i]);
    CHECK(ok, "%s %s: chunked process != one pass", what, mn);

    /* step loop == process */
    PF(init)(&b, p);
    ok = 1;
    for (i = 0; i < PN; ++i) {
        PT o1, o2;
        PF(step)(&b, y[i], &o1, &o2);
        ok &= PSAME(o1, z1a[i]) && PSAME(o2, z2a[i]);
    }
    CHECK(ok && PF(same_state)(&a, &b), "%s %s: step loop != process", what, mn);

    /* process_dt with a constant period == process */
    for (i = 0; i < PN; ++i)
        hh[i] = p->h;
    PF(init)(&b, p);
    PF(process_dt)(&b, y, hh, z1b, z2b, PN);
    ok = PF(same_state)(&a, &b);
    for (i = 0; i < PN; ++i)
        ok &= PSAME(z1a[i], z1b[i]) && PSAME(z2a[i], z2b[i]);
    CHECK(ok, "%s %s: process_dt(h) != process", what, mn);

    /* in place: z1 into y's buffer, then z2 into y's buffer */
    memcpy(buf, y, sizeof buf);
    PF(init)(&b, p);
    PF(process)(&b, buf, buf, z2b, PN);
    ok = 1;
    for (i = 0; i < PN; ++i)
        ok &= PSAME(buf[i], z1a[i]) && PSAME(z2b[i], z2a[i]);
    memcpy(buf, y, sizeof buf);
    PF(init)(&b, p);
    PF(process)(&b, buf, z1b, buf, PN);
    for (i = 0; i < PN; ++i)
        ok &= PSAME(z1b[i], z1a[i]) && PSAME(buf[i], z2a[i]);
    CHECK(ok, "%s %s: in place != out of place", what, mn);

    /* reset == fresh init; the run after a reset is the same */
    PF(init)(&fresh, p);
    b = a;
    PF(reset)(&b);
    CHECK(PF(same_state)(&b, &fresh) && memcmp(&b.p, &fresh.p, sizeof b.p) == 0 &&
              PSAME(b.k1, fresh.k1) && PSAME(b.k2, fresh.k2),
          "%s %s: reset != init", what, mn);
    PF(process)(&b, y, z1b, z2b, PN);
    CHECK(PF(same_state)(&a, &b), "%s %s: run after reset differs", what, mn);

    /* counters */
    CHECK(a.diag.steps == PN && a.diag.rejected == 0 && a.diag.inside_sd2 <= a.diag.inside_sd &&
              a.diag.inside_sd <= a.diag.steps,
          "%s %s: counters", what, mn);
    CHECK(hd_method_has_projector(p->method) || a.diag.inside_sd == 0, "%s %s: inside_sd", what, mn);

    /* constant input stays put: z1 = y, z2 = 0 exactly */
    PF(init)(&b, p);
    ok = 1;
    for (i = 0; i < PN; ++i) {
        PT o1, o2;
        PF(step)(&b, y[7], &o1, &o2);
        ok &= o1 == y[7] && o2 == 0;
    }
    CHECK(ok, "%s %s: constant input moved", what, mn);
}
