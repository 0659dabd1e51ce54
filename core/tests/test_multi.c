/* The multi-channel kernels (hd_diff_*_process_multi, _multi_dt): for every
 * method and several parameter sets, both flavours, NC channels with
 * different gains, NaN / inf / overflowing samples, bad periods, a
 * set_state start: planar, interleaved, mixed, negative strides, in place,
 * NULL outputs and chunks all give bitwise the outputs, states, counters and
 * status of one process call (and of one step call) per channel; bad calls
 * change nothing. */
#include <stddef.h>

#include "hd_test.h"

/* more channels than one group of the kernel (HD_GROUP = 8) */
#define NC 11
#define N 240

#define MT double
#define MS f64
#define MSAME hd_same64
#include "multi_impl.h"
#undef MT
#undef MS
#undef MSAME

#define MT float
#define MS f32
#define MSAME hd_same32
#include "multi_impl.h"
#undef MT
#undef MS
#undef MSAME

int main(void)
{
    /* alpha 0.5 and 1 take the closed forms, 0.75 the general power; theta
     * > 0 for the projector methods; the seeds' CRAFT set (large gains). */
    static const double sets[][6] = {
        /* h, lambda1, lambda2, mu, alpha, theta */
        {1e-2, 3.0, 2.0, 1.0, 0.75, 0.0},
        {1e-2, 3.0, 2.0, 1.0, 0.5, 0.5},
        {1e-2, 3.0, 2.0, 1.0, 1.0, 0.3},
        {1e-3, 2e4, 1e4, 1.0, 0.81, 0.9},
    };
    size_t m, i;
    int dt;
    for (m = 0; m < HD_METHOD_COUNT; ++m)
        for (i = 0; i < sizeof sets / sizeof sets[0]; ++i)
            for (dt = 0; dt < 2; ++dt) {
                const double *s = sets[i];
                hd_params_f64 p = hd_p64(hd_all_methods[m], s[0], s[1], s[2], s[3], s[4], s[5]);
                check_case_f64(&p, dt);
                check_case_f32(&p, dt);
            }
    return hd_test_done("test_multi");
}
