#!/usr/bin/env bash
# The sanitizer job: builds the whole library, CLI and test suite with g++ under
# AddressSanitizer + UndefinedBehaviorSanitizer + libstdc++ assertions into ./build-asan and runs
# every test with CTest. Any sanitizer report aborts the test that hit it (-fno-sanitize-recover=all),
# so a green run means no finding. Too slow for the 30-minute CI on 2 cores (the build alone is longer
# than a normal -O3 build): run it by hand or nightly (docs/hardening.md).
#   usage: scripts/sanitize.sh [-jN] [extra ctest args...]     (default -j$(nproc))
# Not run here: the soak (label soak) and the fuzz smoke (label fuzz). The soak judges memory and
# keeping up with a 5 kHz stream, which ASan's quarantine (freed memory held back: RSS grew 160 MiB in
# 1.5 min) and its 5-10x slowdown make meaningless; the fuzz targets are ASan+UBSan builds already.
# Not built here: the Python module (CPython is not instrumented; the ASan runtime would have to be
# preloaded into the interpreter) and the benchmarks (no tests). Not run: heft_package_consumer, which
# links an installed (instrumented) libheft.a into consumers built with plain flags.
set -euo pipefail
cd "$(dirname "$0")/.."
jobs="-j$(nproc)"
if [[ "${1:-}" == -j* ]]; then jobs="$1"; shift; fi
flags="-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -D_GLIBCXX_ASSERTIONS -O1 -g"
# A build type with no flags of its own ("Sanitize"): the project adds -O3 only for Release and
# RelWithDebInfo, so the -O1 above stays in force.
cmake -S . -B build-asan -DCMAKE_CXX_COMPILER=g++ -DCMAKE_BUILD_TYPE=Sanitize \
  -DCMAKE_CXX_FLAGS="$flags" -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DCMAKE_SHARED_LINKER_FLAGS="-fsanitize=address,undefined" \
  -DHEFT_BUILD_PYTHON=OFF -DHEFT_BUILD_BENCHMARKS=OFF > /dev/null
start=$(date +%s)
cmake --build build-asan "$jobs"
echo "sanitize.sh: build took $(( $(date +%s) - start )) s"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:strict_string_checks=1:detect_stack_use_after_return=1${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
start=$(date +%s)
status=0
ctest --test-dir build-asan --output-on-failure "$jobs" -LE "package|soak|fuzz" --timeout 1800 "$@" || status=$?
echo "sanitize.sh: ctest took $(( $(date +%s) - start )) s, status $status"
exit "$status"
