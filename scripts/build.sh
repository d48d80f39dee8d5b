#!/usr/bin/env bash
# Configures and builds heft in ./build: optimised (the library at -O3, the rest at -O2), without debug
# information, which would triple the link time and the binaries' size. For a debuggable build pass
# -DCMAKE_BUILD_TYPE=RelWithDebInfo.
#   scripts/build.sh [cmake args]          everything: library, CLI, tests, benchmarks, Python module
#   scripts/build.sh --core [cmake args]   only the library and the heft CLI (scripts/demo.sh)
#   scripts/build.sh --tests [cmake args]  what the test suite runs (scripts/test.sh): everything but the
#                                          benchmarks, which no test runs
# All use ./build, so a later full build reuses the earlier builds' objects. A new ./build is
# configured for Ninja (Debian's ninja-build), which compiles a layer's units while the layers below it
# are still compiling; an existing one keeps the generator it was made with.
set -euo pipefail
cd "$(dirname "$0")/.."
if [[ "${1:-}" == "--core" ]]; then
  shift
  parts=(-DHEFT_BUILD_TESTS=OFF -DHEFT_BUILD_BENCHMARKS=OFF -DHEFT_BUILD_PYTHON=OFF -DHEFT_BUILD_CLI=ON)
  targets=(--target heft_cli)
elif [[ "${1:-}" == "--tests" ]]; then
  shift
  parts=(-DHEFT_BUILD_TESTS=ON -DHEFT_BUILD_BENCHMARKS=OFF -DHEFT_BUILD_PYTHON=ON -DHEFT_BUILD_CLI=ON)
  targets=()
else
  parts=(-DHEFT_BUILD_TESTS=ON -DHEFT_BUILD_BENCHMARKS=ON -DHEFT_BUILD_PYTHON=ON -DHEFT_BUILD_CLI=ON)
  targets=()
fi
generator=()
if [[ ! -f build/CMakeCache.txt ]] && command -v ninja >/dev/null; then generator=(-G Ninja); fi
cmake -S . -B build "${generator[@]}" -DCMAKE_BUILD_TYPE=Release -DCMAKE_CXX_FLAGS_RELEASE="-O2 -DNDEBUG" "${parts[@]}" "$@" > /dev/null
cmake --build build -j"$(nproc)" "${targets[@]}"
