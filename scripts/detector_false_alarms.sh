#!/usr/bin/env bash
# The false-alarm sweep behind docs/cli.md's `--detect-changes` numbers: `heft simulate --frame
# sensor` logs of one payload each (every workshop tool, Fourier and stop-and-go motion, nadeau-low,
# -moderate and -high, seeds 1 and 2, 120 s: 240 logs, 8 h of motion, noisy s and dw as the presets
# give them), each through `heft estimate --detect-changes` with every --detector-cutoff given (the
# default first). Any change it lists is a false alarm. Prints one line per log and cutoff, then per
# cutoff the logs with an alarm and the largest CUSUM statistic against the threshold. About 15
# minutes on 2 cores for two cutoffs.
#   scripts/detector_false_alarms.sh                 the default and none
#   scripts/detector_false_alarms.sh 5 10 none       those cutoffs (Hz or none)
# Environment: HEFT_BIN=path runs that heft instead of build/heft (built if missing);
# HEFT_SWEEP_DURATION=S and HEFT_SWEEP_TOOLS="hammer ruler" shorten the sweep.
set -euo pipefail
cd "$(dirname "$0")/.."
heft=${HEFT_BIN:-}
if [ -z "$heft" ]; then
  [ -x build/heft ] || scripts/build.sh
  heft=build/heft
fi
cutoffs=("$@")
[ ${#cutoffs[@]} -gt 0 ] || cutoffs=(default none)
duration=${HEFT_SWEEP_DURATION:-120}
tools=${HEFT_SWEEP_TOOLS:-"adjustable-wrench allen-key bent-jaw-pliers box-wrench c-clamp clamp electronic-caliper
  file hacksaw hammer machinist-hammer measuring-tape nut-screwdriver pliers rubber-mallet ruler screwdriver
  socket-wrench vise-clamp vise-grip"}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
results="$work/results.txt"
for tool in $tools; do
  for trajectory in fourier stop-and-go; do
    for noise in low moderate high; do
      for seed in 1 2; do
        log="$work/log.csv"
        "$heft" simulate --robot ur5e --payload "$tool" --grasp 0,0,0.15 --frame sensor --sensor "nadeau-$noise" \
          --trajectory "$trajectory" --duration "$duration" --seed "$seed" -q -o "$log"
        for cutoff in "${cutoffs[@]}"; do
          option=()
          [ "$cutoff" = default ] || option=(--detector-cutoff "$cutoff")
          "$heft" estimate "$log" --detect-changes "${option[@]}" -q -o "$work/e.json"
          line=$(python3 -c '
import json, sys
c = json.load(open(sys.argv[1]))["change_detection"]
print(sys.argv[2], c["changes_detected"], "%.2f" % c["max_statistic"], "%.2f" % c["threshold"])
' "$work/e.json" "$tool $trajectory $noise $seed $cutoff")
          echo "$line" | tee -a "$results"
        done
      done
    done
  done
done
echo
echo "cutoff  logs  with an alarm  largest statistic / threshold"
for cutoff in "${cutoffs[@]}"; do
  awk -v c="$cutoff" '$5 == c { n++; if ($6 > 0) a++; if ($7 > m) m = $7; h = $8 }
    END { printf "%-7s %4d  %13d  %.2f / %.2f\n", c, n, a, m, h }' "$results"
done
