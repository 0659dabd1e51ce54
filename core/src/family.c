/* The arbitrary-order family, double and float flavours: one template
 * (family_impl.h and the scheme templates it includes) compiled twice. */
#include <string.h>

#include "homodiff/homodiff.h"
#include "family.h"

/* the hot path's copies keep the power inline (kernel_common_impl.h, hd_ipow) */
#define HD_IPOW_ALWAYS_INLINE 1

#define HD_REAL 64
#include "hd_real.h"
#include "family_impl.h"

#undef HD_REAL
#define HD_REAL 32
#include "hd_real.h"
#include "family_impl.h"
