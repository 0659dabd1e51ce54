/* The group loop's plain steps (group.h), double and float flavours: one
 * template (group_impl.h) compiled twice. On x86-64 with GCC (ELF, ifunc),
 * each function also comes as an AVX-512 and an AVX2 copy chosen at load
 * time (HD_VP_CLONES, hd_vpow.h): the same operations in the same order
 * (ISO C: no contraction into FMA), hence the same bits as the one-channel
 * step. */
#include "group.h"

#define HD_REAL 64
#include "hd_real.h"
#include "group_impl.h"

#undef HD_REAL
#define HD_REAL 32
#include "hd_real.h"
#include "group_impl.h"
