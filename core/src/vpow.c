/* The power of a group of channels (hd_vpow.h): the vectorised loop. */
#include "hd_vpow.h"

/* On x86-64 with GCC (ELF, ifunc), a copy for AVX-512 and one for AVX2 (8
 * or 4 doubles per vector instead of SSE2's 2), chosen at load time for the
 * CPU: same operations (no FMA contraction in ISO C mode), so the same bits.
 * Not with Clang (before version 16 a call from another file does not reach
 * its clones) nor elsewhere: the baseline copy only. Define
 * HD_VPOW_NO_CLONES to build the baseline copy only. */
#if defined(__x86_64__) && defined(__ELF__) && !defined(HD_VPOW_NO_CLONES) && \
    defined(__GNUC__) && !defined(__clang__) && __GNUC__ >= 6
#define HD_VP_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define HD_VP_CLONES
#endif

HD_VP_CLONES
void hd_vpow_n(const double *restrict ax, const double *restrict alpha, double *restrict ia)
{
    int i;
    for (i = 0; i < HD_VPOW_N; ++i)
        ia[i] = hd_vpow1(ax[i], alpha[i]);
}

