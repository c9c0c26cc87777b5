#!/usr/bin/env bash
# Install what a fresh Debian machine lacks for `make demo` (a C compiler and
# Python's venv) or `make test` (also cmake, the Cortex-M4F toolchain and
# newlib, valgrind, Debian's chromium, clang with libFuzzer, mingw-w64).
# Idempotent: installs only missing packages; needs root or sudo for apt-get
# when something is missing.
set -euo pipefail
need=${1:-test}

pkgs=()
command -v cc >/dev/null 2>&1 || pkgs+=(gcc libc6-dev)
command -v make >/dev/null 2>&1 || pkgs+=(make)
python3 -c 'import venv, ensurepip' >/dev/null 2>&1 || pkgs+=(python3-venv)
if [ "$need" = test ]; then
  command -v cmake >/dev/null 2>&1 || pkgs+=(cmake)
  command -v arm-none-eabi-gcc >/dev/null 2>&1 || pkgs+=(gcc-arm-none-eabi)
  [ -e /usr/lib/arm-none-eabi/newlib/thumb/v7e-m+fp/hard/libc_nano.a ] \
    || [ -d /usr/lib/arm-none-eabi/newlib ] || pkgs+=(libnewlib-arm-none-eabi)
  command -v valgrind >/dev/null 2>&1 || pkgs+=(valgrind)        # the online engine's bound
  command -v qemu-system-arm >/dev/null 2>&1 || pkgs+=(qemu-system-arm) # the Cortex-M4F runs
  command -v pkg-config >/dev/null 2>&1 || pkgs+=(pkg-config)    # the consumer example
  command -v arduino-builder >/dev/null 2>&1 || pkgs+=(arduino-builder) # make test-arduino
  command -v chromium >/dev/null 2>&1 || pkgs+=(chromium)        # the HTML report and view pages
  command -v x86_64-w64-mingw32-gcc >/dev/null 2>&1 \
    || pkgs+=(gcc-mingw-w64-x86-64-win32)                        # the core for Windows
  # make test-fuzz: clang with libFuzzer and the sanitizer runtimes, which
  # Debian 12 ships in libclang-rt-14-dev (not pulled in by clang itself).
  # Checked by linking a trivial target, the way the fuzz targets are linked.
  fuzz_links() {
    command -v clang >/dev/null 2>&1 || return 1
    local t rc
    t=$(mktemp -d)
    printf '#include <stddef.h>\n#include <stdint.h>\nint LLVMFuzzerTestOneInput(const uint8_t *d, size_t n) { (void)d; (void)n; return 0; }\n' > "$t/f.c"
    clang -fsanitize=fuzzer,address,undefined,float-cast-overflow "$t/f.c" -o "$t/f" >/dev/null 2>&1
    rc=$?
    rm -rf "$t"
    return $rc
  }
  fuzz_links || pkgs+=(clang libclang-rt-14-dev)
fi
[ ${#pkgs[@]} -eq 0 ] && exit 0

echo "bootstrap: installing ${pkgs[*]}" >&2
if [ "$(id -u)" -eq 0 ]; then sudo=""; elif command -v sudo >/dev/null; then sudo="sudo"; else
  echo "bootstrap: need root or sudo to install: ${pkgs[*]}" >&2; exit 2; fi
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -qq
$sudo apt-get install -y -qq --no-install-recommends "${pkgs[@]}" >/dev/null
