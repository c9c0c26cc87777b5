#!/usr/bin/env bash
# Cross-build the C core for Cortex-M4F and hold it to the firmware rules:
# .data + .bss == 0 (no globals), no heap (malloc/free/calloc/realloc) and no
# soft-double (__aeabi_d*) symbol, defined or referenced. Prints the sizes.
set -euo pipefail
build=${1:-build/arm}
cmake -S . -B "$build" -DCMAKE_TOOLCHAIN_FILE=cmake/arm-none-eabi.cmake \
  -DCMAKE_BUILD_TYPE=MinSizeRel -DECOMPASS_TESTS=OFF -DECOMPASS_WERROR=ON >/dev/null
cmake --build "$build" >/dev/null
lib="$build/libecompass.a"
echo "Cortex-M4F (-mcpu=cortex-m4 -mfpu=fpv4-sp-d16 -mfloat-abi=hard -Os), $(arm-none-eabi-gcc --version | head -1)"
arm-none-eabi-size -t "$lib"
read -r text data bss _ < <(arm-none-eabi-size -t "$lib" | awk '/TOTALS/ {print $1, $2, $3}')
fail=0
if [ "$((data + bss))" -ne 0 ]; then echo "FAIL: .data + .bss = $((data + bss)) bytes (must be 0)"; fail=1; fi
bad=$(arm-none-eabi-nm "$lib" | grep -E ' (U|T|t) (malloc|calloc|realloc|free|__aeabi_d[a-z0-9_]*)$' || true)
if [ -n "$bad" ]; then echo "FAIL: forbidden symbols:"; echo "$bad"; fail=1; fi
echo "undefined symbols: $(arm-none-eabi-nm "$lib" | awk '$1 == "U" {print $2}' | grep -v '^ec_\|^EC_' | sort -u | tr '\n' ' ')"
# The firmware example, linked for Cortex-M4F (only compiled, not run): code
# size and the RAM of its static engine + storage for 256 samples.
elf="$build/online_demo.elf"
arm-none-eabi-gcc -std=c99 -mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -Os \
  -ffunction-sections -fdata-sections -fno-math-errno -fno-trapping-math -ffp-contract=off \
  -Wall -Wextra -Werror -DEC_EXAMPLE_QUIET -Ic/include examples/c/online_demo.c "$lib" \
  --specs=nano.specs --specs=nosys.specs -Wl,--gc-sections -lm -o "$elf"
echo "examples/c/online_demo.c for Cortex-M4F (capacity 256; .bss = engine + storage):"
arm-none-eabi-size "$elf"
[ "$fail" -eq 0 ] && echo "arm check: .text $text B, .data+.bss 0 B, no heap, no soft-double: ok"
exit "$fail"
