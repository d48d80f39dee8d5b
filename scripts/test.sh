#!/usr/bin/env bash
# Fresh machine -> whole test suite: installs dependencies, builds what the tests use (not the
# benchmarks: scripts/build.sh builds them), runs every test with CTest.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install_deps.sh
scripts/build.sh --tests
ctest --test-dir build --output-on-failure -j"$(nproc)"
