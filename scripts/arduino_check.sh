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
# The same through Arduino's own builder where it is installed (Debian's
# arduino-builder; scripts/bootstrap.sh adds it): it finds the library by
# src/ecompass.h, compiles its src/ and the sketch (with its .ino
# preprocessing) for the stand-in platform of tests/arduino/platform, and links.
if command -v arduino-builder >/dev/null 2>&1; then
  ab="$build/builder"
  rm -rf "$ab" && mkdir -p "$ab/hardware/ecstub/m4f/cores/stub" "$ab/libraries" "$ab/build"
  cp tests/arduino/platform/platform.txt tests/arduino/platform/boards.txt "$ab/hardware/ecstub/m4f/"
  cp tests/arduino/stub/Arduino.h tests/arduino/stub/Arduino.cpp "$ab/hardware/ecstub/m4f/cores/stub/"
  cp -r "$lib" "$ab/libraries/"
  for ex in "$lib"/examples/*/; do
    name=$(basename "$ex")
    cp -r "$ex" "$ab/$name"
    timeout 300 arduino-builder -compile -hardware "$ab/hardware" -tools /usr/bin \
      -libraries "$ab/libraries" -fqbn ecstub:m4f:m4f -build-path "$(pwd)/$ab/build" \
      -warnings all "$ab/$name/$name.ino" > "$ab/$name.log" 2>&1 \
      || { tail -n 20 "$ab/$name.log"; echo "FAIL: arduino-builder: $name"; exit 1; }
    n_lib=$(find "$ab/build/libraries/ecompass" -name '*.o' | wc -l)
    [ "$n_lib" -eq "$n_c" ] || { echo "FAIL: arduino-builder compiled $n_lib of $n_c library sources"; exit 1; }
    echo "$name by arduino-builder $(arduino-builder -version 2>/dev/null | awk '/Builder/ {print $NF}'): $n_lib library sources, linked"
    arm-none-eabi-size "$ab/build/$name.ino.elf"
  done
else
  echo "arduino-builder not installed: the check through Arduino's builder skipped"
fi
echo "arduino check: the library and its example compile and link for Cortex-M4F: ok"
