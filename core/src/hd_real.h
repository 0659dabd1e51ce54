/*
 * Internal: the floating-point flavour of a template (*_impl.h). Define
 * HD_REAL as 64 (double) or 32 (float), then include this file; it may be
 * included again with the other value. Provides:
 *   HD_T, HD_S       type and suffix (as in homodiff.h)
 *   HD_UT            the unsigned integer type of HD_T's width (bit selects)
 *   HD_L(name)       a flavour-local name: name_f64 / name_f32
 *   HD_POW, HD_SQRT, HD_FABS   the libm functions of the type
 *   HD_VPOW1                   |x|^(alpha-1) of hd_vpow.h: our exp/log in
 *                              double, libm's powf in float
 *   HD_VPOW_LIBM               1 when HD_VPOW1 calls libm (float): a loop of
 *                              it stays scalar, so skipping a lane pays
 *   HD_TMAX          largest finite value (the saturation bound)
 *   HD_TMIN          smallest positive normal value
 *   HD_TEPS          machine epsilon
 *   HD_C(x)          a literal of the type
 */
#include <float.h>
#include <math.h>
#include <stdint.h>

#undef HD_T
#undef HD_UT
#undef HD_S
#undef HD_POW
#undef HD_VPOW1
#undef HD_VPOW_LIBM
#undef HD_SQRT
#undef HD_FABS
#undef HD_TMAX
#undef HD_TMIN
#undef HD_TEPS
#undef HD_C

#if HD_REAL == 64
#define HD_T double
#define HD_UT uint64_t
#define HD_S f64
#define HD_POW pow
#define HD_VPOW1 hd_vpow1
#define HD_VPOW_LIBM 0
#define HD_SQRT sqrt
#define HD_FABS fabs
#define HD_TMAX DBL_MAX
#define HD_TMIN DBL_MIN
#define HD_TEPS DBL_EPSILON
#define HD_C(x) (x)
#elif HD_REAL == 32
#define HD_T float
#define HD_UT uint32_t
#define HD_S f32
#define HD_POW powf
#define HD_VPOW1 hd_lpowf1
#define HD_VPOW_LIBM 1
#define HD_SQRT sqrtf
#define HD_FABS fabsf
#define HD_TMAX FLT_MAX
#define HD_TMIN FLT_MIN
#define HD_TEPS FLT_EPSILON
#define HD_C(x) (x##f)
#else
#error "HD_REAL must be 64 or 32"
#endif

#ifndef HD_L
#define HD_L_(name, s) name##_##s
#define HD_L2_(name, s) HD_L_(name, s)
#define HD_L(name) HD_L2_(name, HD_S)
#endif
