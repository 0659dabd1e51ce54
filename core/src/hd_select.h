/*
 * Compile-time selection of the methods and schemes built into the core
 * (docs/embedded.md, "Per-method code size"). HD_METHODS is a bit mask of
 * hd_method values (bit m = method m; homodiff.h), HD_SCHEMES one of
 * hd_scheme values; both default to every method. A method left out is
 * refused by its init (HD_ERR_METHOD, HD_ERR_SCHEME) and its kernel is
 * never referenced, so the compiler leaves it out and an image links only
 * the selected recursions. CMake: -DHOMODIFF_METHODS="sihd2;e2d",
 * -DHOMODIFF_SCHEMES="taylor" (core/CMakeLists.txt).
 */
#ifndef HD_SELECT_H
#define HD_SELECT_H

#ifndef HD_METHODS
#define HD_METHODS 0x1FFu /* all nine: bd ... sihd2 */
#endif
#ifndef HD_SCHEMES
#define HD_SCHEMES 0x3Fu /* all six: euler ... equivalent */
#endif
#if ((HD_METHODS) & ~0x1FFu) || ((HD_SCHEMES) & ~0x3Fu)
#error "HD_METHODS / HD_SCHEMES: bits beyond the methods / schemes of homodiff.h"
#endif

#define HD_HAS_METHOD(m) ((((unsigned)(HD_METHODS)) >> (unsigned)(m)) & 1u)
#define HD_HAS_SCHEME(s) ((((unsigned)(HD_SCHEMES)) >> (unsigned)(s)) & 1u)
/* sidp, sidmp, sihd1 share the projector kernel (sihd2 has its own) */
#define HD_ANY_PROJECTOR (((unsigned)(HD_METHODS) & 0x0E0u) != 0)

#endif /* HD_SELECT_H */
