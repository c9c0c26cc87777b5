#!/usr/bin/env bash
# The assembled Arduino library (scripts/arduino.py) built for Cortex-M4F
# with the project's toolchain, as an Arduino core would: the library's
# src/*.c as C (gnu11, Arduino's dialect) with only src/ on the include
# path, the example sketch as C++ (-x c++, the stand-in Arduino.h of
# tests/arduino/stub included first), every public header from C++, all
# with warnings as errors, then linked (newlib-nano, nosys) into one ELF.
# No Arduino core or IDE is involved: docs/arduino.md says what this checks.
#   scripts/arduino_check.sh [BUILD_DIR]   (default build/arduino-check)
set -euo pipefail
build=${1:-build/arduino-check}
python3 scripts/arduino.py "$build/out" >/dev/null
lib="$build/out/ecompass"
obj="$build/obj"
rm -rf "$obj" && mkdir -p "$obj"

m4f=(-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -Os -ffunction-sections -fdata-sections)
# the core's own warnings (CMakeLists.txt), here in Arduino's C dialect
cwarn=(-Wall -Wextra -Wpedantic -Wconversion -Wdouble-promotion -Wundef -Werror)
cxx=(-fno-exceptions -fno-rtti -fno-threadsafe-statics -Wall -Wextra -Werror)
inc=(-I "$lib/src" -I tests/arduino/stub)

objs=()
for c in "$lib"/src/*.c; do
  o="$obj/$(basename "$c" .c).o"
  arm-none-eabi-gcc -std=gnu11 "${m4f[@]}" "${cwarn[@]}" -I "$lib/src" -c "$c" -o "$o"
  objs+=("$o")
done
n_c=${#objs[@]}
for std in gnu++11 gnu++17; do
  arm-none-eabi-g++ -std=$std "${m4f[@]}" "${cxx[@]}" -Wpedantic "${inc[@]}" \
    -c tests/arduino/headers.cpp -o "$obj/headers-$std.o"
done
objs+=("$obj/headers-gnu++17.o")
for ino in "$lib"/examples/*/*.ino; do
  name=$(basename "$ino" .ino)
  arm-none-eabi-g++ -std=gnu++17 "${m4f[@]}" "${cxx[@]}" "${inc[@]}" -x c++ -include Arduino.h \
    -c "$ino" -o "$obj/$name.o"
  arm-none-eabi-g++ -std=gnu++17 "${m4f[@]}" "${cxx[@]}" "${inc[@]}" \
    -c tests/arduino/stub/Arduino.cpp -o "$obj/Arduino.o"
  elf="$build/$name.elf"
  # linked by gcc: the sketch needs no C++ runtime (Debian ships no
  # libstdc++ for arm-none-eabi without libstdc++-arm-none-eabi-newlib)
  arm-none-eabi-gcc "${m4f[@]}" "$obj/$name.o" "$obj/Arduino.o" "${objs[@]}" \
    -Wl,-u,headers_cpp_probe --specs=nano.specs --specs=nosys.specs -Wl,--gc-sections -lm -o "$elf"
  echo "$name for Cortex-M4F ($n_c library sources, $(arm-none-eabi-gcc --version | head -1)):"
  arm-none-eabi-size "$elf"
done
echo "arduino check: the library and its example compile and link for Cortex-M4F: ok"
