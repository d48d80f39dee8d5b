#!/usr/bin/env bash
# The installed package, used as a user would: installs the build tree into a
# temporary prefix, then builds and runs
#   1. tests/package/consumer through find_package(heft) (CMAKE_PREFIX_PATH=prefix),
#   2. examples/ (heft_control_loop) the same way,
#   3. the consumer's main.cpp with plain g++ and pkg-config (PKG_CONFIG_PATH=prefix/lib*/pkgconfig),
# and runs the installed CLI. Each consumer checks its own estimate and exits non-zero if it is off.
#   usage: package_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$(cd "${1:?usage: package_test.sh BUILD_DIR SOURCE_DIR}" && pwd)
src=$(cd "${2:?usage: package_test.sh BUILD_DIR SOURCE_DIR}" && pwd)
tmp=$(mktemp -d "${TMPDIR:-/tmp}/heft_package_test.XXXXXX")
trap 'rm -rf "$tmp"' EXIT
prefix="$tmp/prefix"
step() { echo "== $*"; }
fail() { echo "package_test: FAILED: $*" >&2; exit 1; }

step "cmake --install $build --prefix $prefix"
cmake --install "$build" --prefix "$prefix" >"$tmp/install.log" || { cat "$tmp/install.log"; fail "install"; }
for f in bin/heft include/heft/core/types.hpp; do [[ -e "$prefix/$f" ]] || fail "$f not installed"; done
lib=$(find "$prefix" -name libheft.a -o -name 'libheft.so' | head -1)
[[ -n "$lib" ]] || fail "libheft not installed"
config=$(find "$prefix" -path '*/cmake/heft/heftConfig.cmake' | head -1)
[[ -n "$config" ]] || fail "heftConfig.cmake not installed"
pc=$(find "$prefix" -path '*/pkgconfig/heft.pc' | head -1)
[[ -n "$pc" ]] || fail "heft.pc not installed"

# A RelWithDebInfo libheft.a is mostly debug information (~700 MB); linking three consumers against
# it takes a minute. Drop the debug sections from the temporary copy (the code is unchanged).
if [[ $(stat -c %s "$lib") -gt 100000000 && "$lib" == *.a ]]; then
  step "strip -g $(basename "$lib") (temporary copy, $(( $(stat -c %s "$lib") / 1000000 )) MB)"
  strip -g "$lib"
fi

step "installed CLI"
"$prefix/bin/heft" --help >"$tmp/help.txt" || fail "installed heft --help"
grep -q estimate "$tmp/help.txt" || fail "installed heft --help lists no estimate command"

# Quick builds: no optimisation (the consumers are tiny; the library is already optimised).
step "find_package: tests/package/consumer"
cmake -S "$src/tests/package/consumer" -B "$tmp/consumer" -DCMAKE_PREFIX_PATH="$prefix" \
  -DCMAKE_BUILD_TYPE= >"$tmp/consumer.log" 2>&1 || { cat "$tmp/consumer.log"; fail "configure consumer"; }
found=$(sed -n 's/^heft_DIR:PATH=//p' "$tmp/consumer/CMakeCache.txt")
[[ "$found" == "$prefix"/* ]] || fail "find_package found heft at '$found', not in $prefix"
cmake --build "$tmp/consumer" >>"$tmp/consumer.log" 2>&1 || { cat "$tmp/consumer.log"; fail "build consumer"; }
"$tmp/consumer/heft_consumer" || fail "consumer (find_package) run"

step "find_package: examples/ (heft_control_loop)"
cmake -S "$src/examples" -B "$tmp/examples" -DCMAKE_PREFIX_PATH="$prefix" \
  -DCMAKE_BUILD_TYPE= >"$tmp/examples.log" 2>&1 || { cat "$tmp/examples.log"; fail "configure examples"; }
cmake --build "$tmp/examples" >>"$tmp/examples.log" 2>&1 || { cat "$tmp/examples.log"; fail "build examples"; }
"$tmp/examples/heft_control_loop" >"$tmp/control_loop.txt" || { cat "$tmp/control_loop.txt"; fail "control loop run"; }
tail -1 "$tmp/control_loop.txt"

step "pkg-config: plain g++"
export PKG_CONFIG_PATH="$(dirname "$pc")"
pc_prefix=$(cd "$(pkg-config --variable=prefix heft)" && pwd)
[[ "$pc_prefix" == "$prefix" ]] || fail "pkg-config's heft prefix is $pc_prefix, not $prefix"
flags=$(pkg-config --cflags --libs --static heft) || fail "pkg-config --cflags --libs --static heft"
echo "g++ -std=c++20 main.cpp $flags"
# shellcheck disable=SC2086
g++ -std=c++20 "$src/tests/package/consumer/main.cpp" $flags -o "$tmp/pc_consumer" || fail "g++ with pkg-config flags"
"$tmp/pc_consumer" || fail "consumer (pkg-config) run"
echo "package_test: ok"
