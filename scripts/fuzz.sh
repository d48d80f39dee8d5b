#!/usr/bin/env bash
# heft's fuzz targets (docs/hardening.md): builds the libFuzzer targets of
# fuzz/ with clang++-14 (ASan + UBSan) into ./build-fuzz (make: only what changed is rebuilt), then
#   --smoke          replays fuzz/regressions/<target>/ and fuzzes each target for ${HEFT_FUZZ_SMOKE_S:-10} s
#                    from fuzz/corpus/<target>/ (what CI runs through CTest: heft_fuzz_smoke);
#   --long SECONDS   the same for SECONDS per target (long runs by hand);
#   --build          only builds.
# Exits non-zero on any finding (crash, sanitizer report, leak, timeout, out-of-memory, an escaped
# exception); the input that triggered it is in build-fuzz/artifacts/<target>/. Exits 77 (CTest:
# skipped) when clang++-14 or libFuzzer (libclang-rt-14-dev) is missing.
#   usage: scripts/fuzz.sh (--smoke | --long SECONDS | --build) [TARGET...]
# Environment: HEFT_FUZZ_JOBS (make -j, and the targets fuzzed at a time; default nproc),
# HEFT_FUZZ_SMOKE_S (default 10).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$(pwd)
out="$root/build-fuzz"
mode="" seconds=""
case "${1:-}" in
  --smoke) mode=smoke; seconds="${HEFT_FUZZ_SMOKE_S:-10}"; shift ;;
  --long) mode=long; seconds="${2:?--long needs SECONDS}"; shift 2 ;;
  --build) mode=build; shift ;;
  *) sed -n '2,14p' "$0" >&2; exit 2 ;;
esac
all_targets=(csv_log live_lines robot_yaml robot_urdf payload_json rdt checkpoint join output mcap shape)
if [[ $# -gt 0 ]]; then targets=("$@"); else targets=("${all_targets[@]}"); fi

if ! command -v clang++-14 >/dev/null; then
  echo "fuzz.sh: clang++-14 not found (apt-get install clang-14 libclang-rt-14-dev; scripts/install_deps.sh)" >&2
  exit 77
fi
if ! compgen -G "/usr/lib/llvm-14/lib/clang/*/lib/linux/libclang_rt.fuzzer-x86_64.a" >/dev/null; then
  echo "fuzz.sh: libFuzzer not found (apt-get install libclang-rt-14-dev)" >&2
  exit 77
fi

start=$(date +%s)
mkdir -p "$out"
make -C fuzz --no-print-directory OUT="$out" -j"${HEFT_FUZZ_JOBS:-$(nproc)}" \
  $(printf "$out/fuzz_%s " "${targets[@]}") > "$out/make.log" 2>&1 || { cat "$out/make.log"; echo "fuzz.sh: build failed" >&2; exit 1; }
echo "fuzz.sh: targets built in $(( $(date +%s) - start )) s"
[[ "$mode" == build ]] && exit 0

# Largest input per target (bytes): checkpoints carry a whole session state; the text formats stay small.
max_len() {
  case "$1" in
    checkpoint|mcap) echo 65536 ;;
    live_lines) echo 60000 ;;
    payload_json) echo 16384 ;;
    rdt) echo 512 ;;
    *) echo 8192 ;;
  esac
}

export ASAN_OPTIONS="detect_leaks=1:allocator_may_return_null=0${ASAN_OPTIONS:+:$ASAN_OPTIONS}"
export LSAN_OPTIONS="suppressions=$root/fuzz/lsan.supp${LSAN_OPTIONS:+:$LSAN_OPTIONS}"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1${UBSAN_OPTIONS:+:$UBSAN_OPTIONS}"
# One target: its regressions, then fuzzing; what it prints goes to $out/report_<target>, and it
# exits non-zero on a finding.
run_target() {
  local t="$1" bin="$out/fuzz_$1" art="$out/artifacts/$1/" work="$out/corpus/$1" log="$out/fuzz_$1.log"
  mkdir -p "$art" "$work"  # the fuzzer's new inputs go to $work, not into the repository's corpus
  local common=(-timeout=10 -rss_limit_mb=2048 -malloc_limit_mb=1024 -max_len="$(max_len "$t")" -artifact_prefix="$art")
  # 1. every regression input once (each was a crash or hang once, fixed since).
  if compgen -G "fuzz/regressions/$t/*" >/dev/null; then
    if ! "$bin" "${common[@]}" -runs=1 fuzz/regressions/"$t"/* >"$log.regressions" 2>&1; then
      tail -40 "$log.regressions"; echo "fuzz.sh: $t: a regression input fails again"; return 1
    fi
  fi
  # 2. fuzzing from the corpus. -close_fd_mask=1: the targets' own stdout is noise.
  if "$bin" "${common[@]}" -max_total_time="$seconds" -print_final_stats=1 -close_fd_mask=1 \
       "$work" "fuzz/corpus/$t" >"$log" 2>&1; then
    local stats cov
    stats=$(grep -aE "stat::number_of_executed_units|stat::peak_rss_mb" "$log" | awk '{print $2}' | paste -sd' ')
    cov=$(grep -aoE "cov: [0-9]+" "$log" | tail -1)
    echo "fuzz.sh: $t: ok (${seconds} s; runs, peak RSS MB: $stats; $cov)"
  else
    tail -60 "$log"
    echo "fuzz.sh: $t: FINDING (log $log; input in $art)"
    return 1
  fi
}

# The targets run HEFT_FUZZ_JOBS (default nproc) at a time, each for its own $seconds; their reports
# are printed in the targets' order.
jobs_max="${HEFT_FUZZ_JOBS:-$(nproc)}"
declare -A pid_of=()
for t in "${targets[@]}"; do
  while [[ $(jobs -rp | wc -l) -ge $jobs_max ]]; do wait -n || true; done
  run_target "$t" > "$out/report_$t" 2>&1 &
  pid_of[$t]=$!
done
failed=()
for t in "${targets[@]}"; do
  if ! wait "${pid_of[$t]}"; then failed+=("$t"); fi
  cat "$out/report_$t"
done
echo "fuzz.sh: $mode run of ${#targets[@]} targets took $(( $(date +%s) - start )) s"
if [[ ${#failed[@]} -gt 0 ]]; then
  echo "fuzz.sh: findings in: ${failed[*]}" >&2
  exit 1
fi
