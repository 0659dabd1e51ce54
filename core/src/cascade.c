/* Cascades of second-order stages, double and float flavours: one template
 * (cascade_impl.h) compiled twice. */
#include "homodiff/homodiff.h"

#define HD_REAL 64
#include "hd_real.h"
#include "cascade_impl.h"

#undef HD_REAL
#define HD_REAL 32
#include "hd_real.h"
#include "cascade_impl.h"
