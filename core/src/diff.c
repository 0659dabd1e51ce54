/* The single differentiator, double and float flavours: one template
 * (diff_impl.h and the family templates it includes) compiled twice. */
#include "homodiff/homodiff.h"

#define HD_REAL 64
#include "hd_real.h"
#include "diff_impl.h"

#undef HD_REAL
#define HD_REAL 32
#include "hd_real.h"
#include "diff_impl.h"
