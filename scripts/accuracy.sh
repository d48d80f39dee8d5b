#!/usr/bin/env bash
# Regenerates the tables of docs/accuracy.md: builds heft_accuracy if needed (scripts/build.sh,
# ./build), runs it (all 20 workshop tools x 3 noise levels x {optimised Fourier, stop-and-go} x
# {sensor-frame, joint-space logs} x every method, and on sensor-frame logs every method behind the
# zero-phase low-pass at 2, 5 and 10 Hz and at --cutoff auto; about 18 minutes on 2 cores) and replaces the text between
# the GENERATED markers of docs/accuracy.md with its output. The per-run numbers go to
# build/accuracy_runs.csv.
#   scripts/accuracy.sh            the full benchmark, docs/accuracy.md updated
#   scripts/accuracy.sh --quick    3 tools, low noise only: printed, docs/accuracy.md left alone
# Other arguments go to heft_accuracy (--duration S, --frames sensor,joint, --work DIR,
# --methods batch,rtls+lp5,..., --motions fourier,stop-and-go,stop-and-go-short, --noises low,high);
# with any of --frames, --methods, --motions or --noises the run is a subset and is printed only.
# Environment: HEFT_ACCURACY_BIN=path runs that binary instead of building build/bench/heft_accuracy
# (e.g. one built outside ./build); HEFT_ACCURACY_CSV=path writes the per-run CSV there instead.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${HEFT_ACCURACY_BIN:-}
if [ -z "$bin" ]; then
  if [ ! -x build/bench/heft_accuracy ]; then
    scripts/build.sh
  fi
  cmake --build build --target heft_accuracy -j1 > /dev/null
  bin=build/bench/heft_accuracy
fi
[ -x "$bin" ] || { echo "$bin: not an executable" >&2; exit 1; }
csv=${HEFT_ACCURACY_CSV:-build/accuracy_runs.csv}
quick=0
for a in "$@"; do
  case "$a" in --quick | --frames | --methods | --motions | --noises) quick=1 ;; esac
done
tables=$(mktemp)
trap 'rm -f "$tables"' EXIT
"$bin" "$@" --out "$tables" --csv "$csv" > /dev/null
if [ "$quick" = 1 ]; then
  cat "$tables"
  exit 0
fi
doc=docs/accuracy.md
grep -q '^<!-- BEGIN GENERATED' "$doc" && grep -q '^<!-- END GENERATED' "$doc" ||
  { echo "$doc: the GENERATED markers are missing" >&2; exit 1; }
awk -v tables="$tables" '
  /^<!-- BEGIN GENERATED/ { print; while ((getline line < tables) > 0) print line; skip = 1; next }
  /^<!-- END GENERATED/ { skip = 0 }
  !skip { print }
' "$doc" > "$doc.tmp"
mv "$doc.tmp" "$doc"
echo "updated $doc (per-run numbers: $csv)"
