/*
 * homodiff: discretized homogeneous differentiators, C99 core.
 *
 * Seeds (../shared/seeds, written out in ../shared/methods.md):
 *   [S]  Michel, Aoustin, Barbot et al., "Experimental validation of two
 *        semi-implicit homogeneous discretized differentiators on a
 *        cable-driven parallel robot" (slides, SIHD-1 / SIHD-2 on CRAFT).
 *   [M]  Mechanics & Industry 2024, SIHD-2 cascaded on CRAFT, comparison with
 *        the polynomial interpolation of Diop et al.
 *   [P]  Michel, Selvarajan, Ghanes, Plestan, Aoustin, Barbot, "An
 *        experimental investigation of discretized homogeneous
 *        differentiators: pneumatic actuator case" (E2D, SIDES, SIDL, SIDP,
 *        SIDMP; Tables I and II).
 *
 * Continuous differentiator ([S] eq. 7):
 *     z1' = z2 + k1 |e|^a sign(e),   z2' = k2 |e|^(2a-1) sign(e),
 *     e = y - z1,  k1 = lambda1 * mu,  k2 = lambda2 * mu^2.
 *
 * Conventions (CMSIS-DSP style):
 *   - the caller owns every state struct; nothing is allocated, no stdio, no
 *     exit, no global state;
 *   - `*_init` validates the parameters and either sets the whole struct or
 *     leaves it untouched and returns a negative hd_status;
 *   - `*_step` consumes one sample, `*_process` a block (outputs may alias
 *     the input: in-place processing is allowed);
 *   - `*_step_dt` / `*_process_dt` take the period of each sample, for
 *     irregular timestamps (h_k = t_k - t_{k-1}).
 *
 * Time convention (methods.md): a step consumes y_k and the state left by the
 * previous step and returns the new state (z1+, z2+), the estimate available
 * at t_k. Default start: the first accepted sample sets z1 = y_0, z2 = 0 (and
 * the SIDL error memory eps = 0) and is then processed as an ordinary step
 * (a no-op, since e = 0), unless a state was given with *_set_state.
 *
 * Bad samples: a NaN or infinite sample, or (in *_step_dt) a non-positive or
 * non-finite period, is rejected: the estimate (z1, z2, eps) is left
 * untouched, the outputs are the state's prediction (z1 + gap*z2, z2), the
 * rejected counter goes up and a positive status is returned. The time of a
 * rejected sample with a valid period is remembered in `gap` and added to the
 * period of the next accepted sample, so a dropped sample does not bias the
 * next derivative. Before the first accepted sample there is no estimate: a
 * rejected sample then outputs NaN and gap stays 0.
 *
 * Both a double (`_f64`) and a float (`_f32`) flavour exist, with the same
 * names but for the suffix; they are declared from one template,
 * homodiff_flavour.h.
 */
#ifndef HOMODIFF_H
#define HOMODIFF_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define HOMODIFF_VERSION_MAJOR 0
#define HOMODIFF_VERSION_MINOR 1
#define HOMODIFF_VERSION_PATCH 0

/* Status codes: 0 success, > 0 a sample was rejected (state untouched),
 * < 0 an error (nothing changed). */
typedef enum hd_status {
    HD_OK = 0,
    HD_REJECTED_SAMPLE = 1,   /* y is NaN or infinite                         */
    HD_REJECTED_PERIOD = 2,   /* h_k <= 0 or not finite in a *_step_dt call   */
    HD_ERR_NULL = -1,         /* a required pointer is NULL                   */
    HD_ERR_METHOD = -2,       /* unknown hd_method value                      */
    HD_ERR_H = -3,            /* h not in (0, inf)                            */
    HD_ERR_LAMBDA1 = -4,      /* lambda1 not in (0, inf)                      */
    HD_ERR_LAMBDA2 = -5,      /* lambda2 not in (0, inf)                      */
    HD_ERR_MU = -6,           /* mu not in (0, inf)                           */
    HD_ERR_ALPHA = -7,        /* alpha not in [0.5, 1]                        */
    HD_ERR_THETA = -8,        /* theta not in [0, 1)                          */
    HD_ERR_STAGES = -9,       /* cascade: n_stages not in [1, HD_CASCADE_MAX_STAGES],
                                 or the stages' h differ                     */
    HD_ERR_STATE = -10        /* *_set_state: a non-finite state value        */
} hd_status;

/* A static, human-readable description of a status code (never NULL). */
const char *hd_strerror(hd_status status);

/* The methods of the seeds (methods.md, "Each method"). */
typedef enum hd_method {
    HD_METHOD_BD = 0,       /* backward difference                           */
    HD_METHOD_E2D = 1,      /* explicit Euler            [P] eq. 3, [M] eq. 17 */
    HD_METHOD_IMPLICIT = 2, /* implicit Euler            [S] eq. 9, [M] eq. 19 */
    HD_METHOD_SIDES = 3,    /* semi-implicit, explicit sign       [P] eq. 4-9  */
    HD_METHOD_SIDL = 4,     /* semi-implicit pseudo-linearisation [P] eq. 10-12 */
    HD_METHOD_SIDP = 5,     /* one projector, no flag             [P] eq. 13   */
    HD_METHOD_SIDMP = 6,    /* SIDP with theta (same recursion)   [P] eq. 13   */
    HD_METHOD_SIHD1 = 7,    /* one projector + flag       [S] eq. 10-11, 14    */
    HD_METHOD_SIHD2 = 8     /* two projectors + flag [S] eq. 12-13, 15; [M] 23-27 */
} hd_method;
#define HD_METHOD_COUNT 9

/* "bd", "e2d", "implicit", "sides", "sidl", "sidp", "sidmp", "sihd1",
 * "sihd2"; NULL for an unknown value. */
const char *hd_method_name(hd_method method);
/* Parses one of the names above; HD_ERR_METHOD if unknown. */
hd_status hd_method_from_name(const char *name, hd_method *method);
/* Which parameters a method reads (the others are ignored, not validated). */
int hd_method_uses_gains(hd_method method); /* lambda1, lambda2, mu, alpha */
int hd_method_uses_theta(hd_method method); /* theta                      */
int hd_method_has_projector(hd_method method); /* diagnostics inside SD/SD' */

/* Diagnostics kept in every state. */
typedef struct hd_diag {
    uint64_t steps;      /* accepted samples processed                         */
    uint64_t inside_sd;  /* projector methods: steps with e in SD  (inside_1)  */
    uint64_t inside_sd2; /* projector methods: steps with e in SD and SD'      */
    uint64_t rejected;   /* rejected samples or periods                        */
    uint64_t saturated;  /* steps where a value overflowed and was clamped to
                            the largest finite number (e.g. a diverging E2D)   */
} hd_diag;

/* Longest cascade (velocity, acceleration, jerk, snap). */
#define HD_CASCADE_MAX_STAGES 4

/* ---- double flavour ---- */
#define HD_T double
#define HD_S f64
#include "homodiff_flavour.h"
#undef HD_T
#undef HD_S

/* ---- float flavour ---- */
#define HD_T float
#define HD_S f32
#include "homodiff_flavour.h"
#undef HD_T
#undef HD_S

#ifdef __cplusplus
}
#endif

#endif /* HOMODIFF_H */
