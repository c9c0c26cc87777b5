# The two commands of the README's quick start:
#   make demo  - set up and run the main job (ecompass validate, with an HTML report)
#   make test  - set up and run every test (C host, clang, mingw-w64, sanitizers,
#                Cortex-M4F, the consumer, Arduino, bounded libFuzzer runs, and
#                Python against the wheels in venvs without a C compiler)
# Everything is installed into .venv and build/; nothing system-wide but the
# apt packages scripts/bootstrap.sh adds when they are missing.

PYTHON ?= python3
VENV := .venv
VPY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
SOURCES := $(wildcard c/src/*.c c/src/*.h c/include/ecompass/*.h src/ecompass/*.c src/ecompass/*.py) pyproject.toml setup.py

.PHONY: demo test test-c test-asan test-arm test-python test-fuzz fuzz fuzz-build bench clean \
        bootstrap-demo bootstrap-test
.PHONY: test-m4f test-consumer docs test-stress test-compilers dist test-wheels
.PHONY: arduino test-arduino lint test-format

demo: bootstrap-demo $(STAMP)
	$(VENV)/bin/ecompass validate --report validation-report.html
	@echo "report: validation-report.html"

test: bootstrap-test test-format test-c test-compilers test-asan test-arm test-m4f test-consumer \
      test-arduino test-fuzz test-wheels

bootstrap-demo:
	@scripts/bootstrap.sh demo

bootstrap-test:
	@scripts/bootstrap.sh test

$(STAMP): $(SOURCES)
	test -x $(VPY) || $(PYTHON) -m venv $(VENV)
	$(VPY) -m pip install -q --disable-pip-version-check --upgrade pip
	$(VPY) -m pip install -q --disable-pip-version-check ".[test]"
	touch $@

test-c:
	cmake -S . -B build/host -DCMAKE_BUILD_TYPE=Release -DECOMPASS_WERROR=ON >/dev/null
	cmake --build build/host -j2
	cd build/host && ctest --output-on-failure

# The core (library only) built by the other compilers a consumer may use,
# with the same warnings as errors: clang (the LLVM-based firmware toolchains
# and macOS share its diagnostics) and mingw-w64 for Windows (LLP64: a 32-bit
# long).
test-compilers:
	cmake -S . -B build/clang -DCMAKE_C_COMPILER=clang -DCMAKE_BUILD_TYPE=Release \
	  -DECOMPASS_TESTS=OFF -DECOMPASS_WERROR=ON >/dev/null
	cmake --build build/clang -j2
	cmake -S . -B build/mingw -DCMAKE_SYSTEM_NAME=Windows -DCMAKE_C_COMPILER=x86_64-w64-mingw32-gcc \
	  -DCMAKE_BUILD_TYPE=Release -DECOMPASS_TESTS=OFF -DECOMPASS_WERROR=ON >/dev/null
	cmake --build build/mingw -j2
	@# a consumer's default build: the same warnings, none of them an error
	cmake -S . -B build/clang-default -DCMAKE_C_COMPILER=clang -DECOMPASS_TESTS=OFF \
	  -DCMAKE_EXPORT_COMPILE_COMMANDS=ON >/dev/null
	grep -q -e '-Wconversion' build/clang-default/compile_commands.json
	! grep -q -e '-Werror' build/clang-default/compile_commands.json

test-asan:
	cmake -S . -B build/asan -DCMAKE_BUILD_TYPE=Debug -DECOMPASS_SANITIZE=ON -DECOMPASS_WERROR=ON >/dev/null
	cmake --build build/asan -j2
	cd build/asan && ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 ctest --output-on-failure

test-arm:
	scripts/arm_check.sh build/arm

# The C tests and the harness on an emulated Cortex-M4F (QEMU
# mps2-an386, semihosting); each run bounded by ECOMPASS_QEMU_TIMEOUT.
test-m4f: $(STAMP)
	cmake -S . -B build/m4f -DCMAKE_TOOLCHAIN_FILE=cmake/arm-none-eabi.cmake \
	  -DCMAKE_BUILD_TYPE=MinSizeRel -DECOMPASS_TESTS=OFF -DECOMPASS_M4F_TESTS=ON -DECOMPASS_WERROR=ON \
	  -DECOMPASS_PYTHON=$(abspath $(VPY)) >/dev/null
	cmake --build build/m4f -j2
	cd build/m4f && ctest -j2 --output-on-failure
	$(VPY) -m pip install -q --disable-pip-version-check "unicorn>=2.0"  # the counter's test (bench extra)
	$(VPY) -m pytest -q tests/python/test_m4f_cost.py

# The Arduino library (1.5 format and PlatformIO's library.json) in
# build/arduino/ecompass/ and build/arduino/ecompass-arduino-VERSION.zip
# (docs/arduino.md).
arduino:
	$(PYTHON) scripts/arduino.py build/arduino

# That library and its example sketch compiled for Cortex-M4F against the
# stand-in Arduino core of tests/arduino/stub, warnings as errors, and linked.
test-arduino:
	scripts/arduino_check.sh build/arduino-check

# examples/consumer against the installed package (CMake and
# pkg-config), add_subdirectory and FetchContent, host and Cortex-M4F.
test-consumer:
	scripts/consumer_check.sh build/consumer

test-python: $(STAMP) test-c
	ECOMPASS_C_BUILD=build/host $(VPY) -m pytest -q

# make test's Python run: the wheels of `make dist`, each installed into a
# fresh venv with no C compiler (scripts/wheels.py; docs/packaging.md); the
# whole suite on $(PYTHON), the smoke set on pyenv's other 3.10-3.13. The
# tests that run a compiler (marker needs_cc) skip there and run here, in .venv.
test-wheels: dist test-c
	ECOMPASS_C_BUILD=build/host PYTHON=$(PYTHON) $(VPY) scripts/wheels.py test --dist dist
	ECOMPASS_C_BUILD=build/host $(VPY) -m pytest -q -m needs_cc

# The linters (docs/testing.md), pinned by the lint extra: ruff's rules and
# layout on the Python of the tree, mypy --strict on src/ecompass (with its
# stubs of the C extension), clang-format on the C lines changed since BASE
# (scripts/check_format.sh; default the merge base with main).
BASE ?=
lint: $(STAMP)
	$(VPY) -m pip install -q --disable-pip-version-check ".[lint]"
	$(VENV)/bin/ruff check .
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/mypy
	scripts/check_format.sh $(BASE)

# The part of lint the tree already passes, run by make test so that it
# stays so: the Python layout (ruff format, the lint extra's pin).
test-format: $(STAMP)
	$(VPY) -m pip install -q --disable-pip-version-check ".[lint]"
	$(VENV)/bin/ruff format --check .

# Regenerate every example of README.md and docs/*.md from a real run (cog
# blocks, scripts/docgen.py); tests/python/test_docs.py checks in test-python
# that the committed text is what this writes. docs/view.png is the page of
# ecompass view in headless chromium (scripts/view_screenshot.py).
DOCS := README.md $(wildcard docs/*.md)
docs: $(STAMP)
	$(VPY) -m cogapp -r -I scripts -p "import docgen" $(DOCS)
	$(VPY) scripts/view_screenshot.py docs/view.png

# The pytest suite STRESS_ROUNDS times in a row with two CPU hogs beside it
# (scripts/stress.sh; docs/testing.md); STRESS_ARGS narrows it, e.g.
# STRESS_ARGS="tests/python/test_live.py".
STRESS_ROUNDS ?= 20
STRESS_ARGS ?=
test-stress: $(STAMP) test-c
	VPY=$(VPY) scripts/stress.sh $(STRESS_ROUNDS) $(STRESS_ARGS)

# libFuzzer targets (clang; docs/fuzzing.md). The core is compiled once with
# the sanitizers and linked into each target. New inputs go to
# build/fuzz/corpus/<target>; fuzz/corpus/<target> holds the committed seeds.
FUZZ_CC ?= clang
FUZZ_TARGETS := compass hal sim compat magcal aided online_restore online_update accelcal
FUZZ_SAN := -fsanitize=address,undefined,float-cast-overflow -fno-sanitize-recover=all
FUZZ_CFLAGS := -std=c99 -Wall -Wextra -g -O1 -fno-omit-frame-pointer $(FUZZ_SAN) \
               -fno-math-errno -fno-trapping-math -ffp-contract=off -Ic/include -Ic/src
FUZZ_OBJS := $(patsubst c/src/%.c,build/fuzz/obj/%.o,$(wildcard c/src/*.c))
FUZZ_BINS := $(addprefix build/fuzz/fuzz_,$(FUZZ_TARGETS))
FUZZ_TEST_SECONDS ?= 4
FUZZ_SECONDS ?= 300
FUZZ_SEED ?= 1

build/fuzz/obj/%.o: c/src/%.c $(wildcard c/src/*.h c/include/ecompass/*.h)
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS) -fsanitize=fuzzer-no-link -c $< -o $@

build/fuzz/fuzz_%: fuzz/fuzz_%.c fuzz/fuzz.h $(FUZZ_OBJS)
	$(FUZZ_CC) $(FUZZ_CFLAGS) -fsanitize=fuzzer $< $(FUZZ_OBJS) -lm -o $@

.SECONDARY: $(FUZZ_OBJS)

fuzz-build: $(FUZZ_BINS)

# Each target for a bounded time from the seeds (FUZZ_TEST_SECONDS each, a
# fixed seed); all targets run, then any failure fails the recipe.
FUZZ_RUN = failed=""; for t in $(FUZZ_TARGETS); do \
	  mkdir -p build/fuzz/corpus/$$t; \
	  if build/fuzz/fuzz_$$t -max_total_time=$(1) $(2) -timeout=10 -print_final_stats=1 \
	       -artifact_prefix=build/fuzz/crash-$$t- build/fuzz/corpus/$$t fuzz/corpus/$$t \
	       > build/fuzz/$$t.log 2>&1; then \
	    echo "fuzz_$$t: $$(awk '/number_of_executed_units/ {print $$2}' build/fuzz/$$t.log) runs, ok"; \
	  else \
	    grep -E 'contract broken|runtime error|ERROR|SUMMARY' build/fuzz/$$t.log | head -n 5; \
	    echo "fuzz_$$t: FAILED, see build/fuzz/$$t.log and build/fuzz/crash-$$t-*"; failed="$$failed $$t"; \
	  fi; \
	done; test -z "$$failed" || { echo "fuzz targets failed:$$failed"; exit 1; }

test-fuzz: fuzz-build
	@$(call FUZZ_RUN,$(FUZZ_TEST_SECONDS),-seed=$(FUZZ_SEED))

# The same, longer: FUZZ_SECONDS per target (default 300), a fresh seed each run.
fuzz: fuzz-build
	@$(call FUZZ_RUN,$(FUZZ_SECONDS),)

bench: $(STAMP) test-c
	$(VPY) -m pip install -q --disable-pip-version-check ".[bench]"
	scripts/arm_check.sh build/arm >/dev/null
	$(VPY) bench/bench_simulate.py --c-bench build/host/bench/c/bench_sim
	$(VPY) bench/bench_compass.py --build build/host --arm-build build/arm
	$(VPY) bench/bench_calibrate.py
	$(VPY) bench/bench_forced_model.py
	$(VPY) bench/bench_online.py --build build/host
	$(VPY) bench/bench_online_latency.py --build build/host
	$(VPY) bench/bench_m4f.py
	$(VPY) bench/bench_stream.py

# The sdist into dist/ with PyPA's build, then from it the wheels
# (scripts/wheels.py): cp310 by CPython 3.10 and cp311-abi3 by 3.11 or later,
# $(PYTHON) and pyenv's 3.10-3.13 where present, each repaired by auditwheel
# to its manylinux tag (docs/packaging.md). An existing src/ecompass.egg-info
# is removed first: setuptools would add every file its SOURCES.txt lists to
# the sdist, whatever MANIFEST.in says.
dist: $(STAMP)
	$(VPY) -m pip install -q --disable-pip-version-check "build>=1.2" \
	  "auditwheel>=6.1; sys_platform == 'linux'" "patchelf>=0.17; sys_platform == 'linux'"
	rm -rf dist src/ecompass.egg-info
	$(VPY) -m build --sdist --outdir dist .
	PYTHON=$(PYTHON) $(VPY) scripts/wheels.py build --dist dist
	@ls -l dist

clean:
	rm -rf build $(VENV) src/*.egg-info dist
