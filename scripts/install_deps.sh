#!/usr/bin/env bash
# Installs what heft needs on Debian 12, from Debian's archive. Safe to run repeatedly. Needs root
# (or sudo) and Debian's package archive.
#   scripts/install_deps.sh          everything: build, tests, benchmarks, Python module, fuzzing
#   scripts/install_deps.sh --core   only what the library and the heft CLI need to build and run
#                                    (scripts/demo.sh; on a fresh Debian 12, debootstrap --variant=minbase
#                                    bookworm with 88 packages, it installs 102 packages with their
#                                    dependencies, against 766 for the whole set; README.md)
set -euo pipefail

# The library and the CLI (scripts/build.sh --core).
CORE_PACKAGES=(
  build-essential cmake
  ninja-build              # the build tool scripts/build.sh configures (layers compile side by side)
  libeigen3-dev            # linear algebra (header-only), 3.4
  libcli11-dev             # command-line parsing
  nlohmann-json3-dev       # JSON result files
  libyaml-cpp-dev          # robot models in YAML
  liburdfdom-dev           # robot models from URDF
  libnlopt-dev             # NLopt: the optimiser of excitation design (heft excite)
  pkg-config libzstd-dev liblz4-dev  # zstd and lz4 chunks of ROS 2 bags (MCAP), found through pkg-config
  libbz2-dev               # bz2 chunks of ROS 1 bags
)
# Tests, benchmarks, the Python module and the fuzz targets (scripts/build.sh, scripts/test.sh).
TEST_PACKAGES=(
  git                      # the examples
  libgtest-dev libgmock-dev  # unit tests
  libbenchmark-dev         # Google Benchmark
  libmujoco-dev libqhull-dev # MuJoCo 2.2 as an independent oracle in tests
  liborocos-kdl-dev        # Orocos KDL as an independent oracle in tests
  pybind11-dev python3-dev python3-numpy python3-pytest  # the Python module and its tests
  python3-venv python3-setuptools python3-wheel  # pip install of the source tree (tests/package/pip_install_test.sh)
  chromium                 # headless rendering test of heft report's HTML
  clang-14 libclang-rt-14-dev  # libFuzzer targets (scripts/fuzz.sh)
  nodejs npm               # the MCAP oracle test: bags written by @mcap/core from npm (tests/oracle/mcap)
  python3-rosbag python3-roslz4 python3-geometry-msgs python3-sensor-msgs  # the ROS 1 bag oracle test
)

case "${1:-}" in
  --core) PACKAGES=("${CORE_PACKAGES[@]}") ;;
  "") PACKAGES=("${CORE_PACKAGES[@]}" "${TEST_PACKAGES[@]}") ;;
  *) sed -n '2,8p' "$0" >&2; exit 2 ;;
esac

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi

missing=()
for p in "${PACKAGES[@]}"; do
  # A nodejs from elsewhere (NodeSource's) bundles npm and conflicts with Debian's npm package.
  if [ "$p" = npm ] && command -v npm >/dev/null; then continue; fi
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done

if [ "${#missing[@]}" -gt 0 ]; then
  echo "heft: installing ${missing[*]}"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
else
  echo "heft: all Debian packages already installed"
fi
