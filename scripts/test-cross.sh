#!/usr/bin/env bash
# The core on other targets (issue 14):
#   1. every C test for 32-bit ARM Linux (gcc-arm-linux-gnueabihf), run under
#      QEMU user mode (qemu-arm): the float flavour on another architecture;
#   2. the Cortex-M4F example (gcc-arm-none-eabi, -mcpu=cortex-m4
#      -mfpu=fpv4-sp-d16 -mfloat-abi=hard), once per method: no malloc, no
#      printf in the image; prints the code size per method (docs/embedded.md),
#      linked against the full library (the method chosen at run time) and
#      against one built with that method alone (HOMODIFF_METHODS /
#      HOMODIFF_SCHEMES, core/src/hd_select.h).
# Fails loudly when a tool is missing. HOMODIFF_CROSS_OUT: where to write the
# size table (default: stdout only).
set -euo pipefail
cd "$(dirname "$0")/.."
for tool in arm-linux-gnueabihf-gcc qemu-arm arm-none-eabi-gcc arm-none-eabi-size arm-none-eabi-nm; do
  command -v "$tool" >/dev/null || {
    echo "FAIL: $tool is missing (apt-get install gcc-arm-linux-gnueabihf qemu-user gcc-arm-none-eabi libnewlib-arm-none-eabi)" >&2
    exit 1; }
done
ROOT="$(mktemp -d "${TMPDIR:-/tmp}/homodiff-cross.XXXXXX")"
trap 'rm -rf "$ROOT"' EXIT
GEN=()
if command -v ninja >/dev/null 2>&1; then GEN=(-G Ninja); fi
JOBS="$(nproc 2>/dev/null || echo 2)"

echo "== cross: C tests for arm-linux-gnueabihf under qemu-arm"
cmake -S core -B "$ROOT/armhf" "${GEN[@]}" -DCMAKE_TOOLCHAIN_FILE="$PWD/cmake/arm-linux-gnueabihf.cmake" \
  -DCMAKE_BUILD_TYPE=Release -DHOMODIFF_WERROR=ON -DHOMODIFF_SHARED=OFF -DHOMODIFF_BUILD_TESTS=ON >/dev/null
cmake --build "$ROOT/armhf" -j "$JOBS" >/dev/null
(cd "$ROOT/armhf" && ctest --output-on-failure -j "$JOBS")

echo "== cross: Cortex-M4F example (float flavour), code size per method"
cmake -S core -B "$ROOT/m4" "${GEN[@]}" -DCMAKE_TOOLCHAIN_FILE="$PWD/cmake/arm-none-eabi-cortex-m4.cmake" \
  -DCMAKE_BUILD_TYPE=MinSizeRel -DHOMODIFF_WERROR=ON -DHOMODIFF_BUILD_TESTS=OFF -DHOMODIFF_INSTALL=OFF >/dev/null
cmake --build "$ROOT/m4" -j "$JOBS" >/dev/null
FLAGS=(-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard -ffunction-sections -fdata-sections
       -Os -std=c99 -Wall -Wextra -Werror -Icore/include)
names=("sihd2" "e2d" "implicit" "taylor order 2" "sihd order 2" "implicit order 3")
# the library built with the example's method alone (HOMODIFF_METHODS, HOMODIFF_SCHEMES)
only=("sihd2 all" "e2d all" "implicit all" "all taylor" "all sihd" "all implicit")
table="| example | method | text, full library (bytes) | text, that method alone (bytes) | data + bss (bytes) |\n|---|---|---|---|---|\n"
# the baseline: the same program without the differentiator's calls
echo 'volatile float g_velocity; int main(void) { g_velocity = 1.0f; return 0; }' > "$ROOT/base.c"
arm-none-eabi-gcc "${FLAGS[@]}" "$ROOT/base.c" -Wl,--gc-sections --specs=nosys.specs -o "$ROOT/base.elf"
read -r btext bdata bbss _ < <(arm-none-eabi-size "$ROOT/base.elf" | tail -1)
for i in 1 2 3 4 5 6; do
  read -r meth sch <<< "${only[$((i-1))]}"
  cmake -S core -B "$ROOT/m4-$i" "${GEN[@]}" -DCMAKE_TOOLCHAIN_FILE="$PWD/cmake/arm-none-eabi-cortex-m4.cmake" \
    -DCMAKE_BUILD_TYPE=MinSizeRel -DHOMODIFF_WERROR=ON -DHOMODIFF_BUILD_TESTS=OFF -DHOMODIFF_INSTALL=OFF \
    "-DHOMODIFF_METHODS=$meth" "-DHOMODIFF_SCHEMES=$sch" >/dev/null
  cmake --build "$ROOT/m4-$i" -j "$JOBS" >/dev/null
  sizes=()
  for lib in "$ROOT/m4/libhomodiff.a" "$ROOT/m4-$i/libhomodiff.a"; do
    elf="$ROOT/example$i.elf"
    arm-none-eabi-gcc "${FLAGS[@]}" -DHD_EXAMPLE=$i examples/cortex-m4/main.c "$lib" \
      -Wl,--gc-sections --specs=nosys.specs -lm -o "$elf"
    if arm-none-eabi-nm "$elf" | grep -E ' (T|U) (malloc|free|calloc|realloc|printf|puts|fprintf|_malloc_r)$'; then
      echo "FAIL: example $i (${names[$((i-1))]}) links malloc or stdio" >&2; exit 1
    fi
    read -r text data bss _ < <(arm-none-eabi-size "$elf" | tail -1)
    sizes+=("$((text - btext))")
  done
  if [ "${sizes[1]}" -ge "${sizes[0]}" ]; then
    echo "FAIL: example $i: the library with ${names[$((i-1))]} alone is not smaller (${sizes[1]} >= ${sizes[0]})" >&2; exit 1
  fi
  table+="| $i | ${names[$((i-1))]} | ${sizes[0]} | ${sizes[1]} | $((data + bss - bdata - bbss)) |\n"
done
printf "%b" "$table"
if [ -n "${HOMODIFF_CROSS_OUT:-}" ]; then printf "%b" "$table" > "$HOMODIFF_CROSS_OUT"; fi
echo "== cross: passed"
