#!/usr/bin/env bash
# The consumer example (examples/consumer) built against ecompass every way a
# firmware project would, for the host and for Cortex-M4F: from a clean
# `cmake --install` prefix (find_package and pkg-config), by add_subdirectory
# and by FetchContent. The host builds run; the subproject builds must not
# build the project's tests. usage: scripts/consumer_check.sh [BUILD_DIR]
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
out=$(realpath -m "${1:-build/consumer}")
version=$(head -1 "$root/VERSION")
rm -rf "$out"
for plat in host m4f; do
  tc=()
  [ "$plat" = m4f ] && tc=(-DCMAKE_TOOLCHAIN_FILE="$root/cmake/arm-none-eabi.cmake")
  b=$out/$plat
  # 1. installed package, from a clean prefix, configured as docs/target.md
  # shows it: no build type, so the project's default (MinSizeRel on
  # Cortex-M4F, where Release's -O3 would override the toolchain's -Os)
  cmake -S "$root" -B "$b/lib" "${tc[@]}" -DECOMPASS_TESTS=OFF \
    -DCMAKE_INSTALL_PREFIX="$b/prefix" -DCMAKE_EXPORT_COMPILE_COMMANDS=ON >/dev/null
  if [ "$plat" = m4f ] && grep -q -e ' -O[1-3] ' "$b/lib/compile_commands.json"; then
    echo "consumer (m4f): the default build type overrides the toolchain's -Os:"
    grep -o -e ' -O[0-3s] .* -O[1-3] ' "$b/lib/compile_commands.json" | head -1; exit 1
  fi
  cmake --build "$b/lib" -j2 >/dev/null
  cmake --install "$b/lib" >/dev/null
  cmake -S "$root/examples/consumer" -B "$b/installed" "${tc[@]}" -DCMAKE_PREFIX_PATH="$b/prefix" > "$b/installed.log"
  grep -q "ecompass $version" "$b/installed.log" || { echo "consumer: find_package gave no version $version"; exit 1; }
  cmake --build "$b/installed" >/dev/null
  # 2. add_subdirectory and 3. FetchContent: no tests or benchmarks built
  for mode in subdir fetch; do
    fc=OFF; [ "$mode" = fetch ] && fc=ON
    cmake -S "$root/examples/consumer" -B "$b/$mode" "${tc[@]}" -DECOMPASS_SOURCE_DIR="$root" \
      -DECOMPASS_FETCHCONTENT=$fc >/dev/null
    cmake --build "$b/$mode" -j2 >/dev/null
    if find "$b/$mode" -name 'test_*' -type f -perm -u+x | grep -q . || \
       [ -d "$b/$mode/ecompass/tests" ] || [ -d "$b/$mode/_deps/ecompass-build/tests" ]; then
      echo "consumer ($plat, $mode): the project's tests were built in a subproject"; exit 1
    fi
  done
  if [ "$plat" = host ]; then
    for mode in installed subdir fetch; do "$b/$mode/consumer"; done
    # pkg-config from the same prefix
    flags=$(PKG_CONFIG_PATH="$b/prefix/lib/pkgconfig" pkg-config --cflags --libs ecompass)
    cc -std=c99 -Wall -Werror "$root/examples/consumer/main.c" $flags -o "$b/pkgconfig-consumer"
    "$b/pkgconfig-consumer"
  else
    for mode in installed subdir fetch; do
      arm-none-eabi-size "$b/$mode/consumer.elf" | tail -1 | awk -v m="$mode" '{print "consumer (m4f, " m "): text " $1 " B, bss " $3 " B"}'
    done
  fi
done
echo "consumer: installed package, pkg-config, add_subdirectory and FetchContent: ok (host and Cortex-M4F)"
