/* The offline mode's backward pass fused with the combination of the two
 * passes (homodiff/offline.h), double and float flavours: one template
 * (offline_impl.h) compiled twice. */
#include "homodiff/offline.h"

#if defined(__GNUC__) || defined(__clang__)
#define HD_OFF_INLINE static inline __attribute__((always_inline))
#else
#define HD_OFF_INLINE static inline
#endif

#define HD_REAL 64
#include "hd_real.h"
#include "offline_impl.h"

#undef HD_REAL
#define HD_REAL 32
#include "hd_real.h"
#include "offline_impl.h"
