#!/usr/bin/env bash
# Soak test of `heft live`: a long stream with payload changes through a pipe,
# memory and per-sample cost recorded from heft live's JSON lines, a report with their slopes and a
# pass/fail. docs/hardening.md ("Soak") explains it and gives measured numbers.
#
#   scripts/soak.sh                     10 minutes of wall time (the default)
#   scripts/soak.sh --minutes 240       by hand, for hours
#   scripts/soak.sh --minutes 1.5       the short version CTest runs (heft_soak_short)
#
# Options: --minutes M (10), --speed S (stream seconds per wall second, 5: a 1 kHz stream at 5 kHz),
# --segment-seconds N (30: the payload changes every N s of stream), --heft PATH (build/heft),
# --out DIR (build/soak), --no-detect-changes (to separate the change detector's share), and thresholds passed to tests/soak/soak_report.py: --max-mem-growth-kib,
# --max-mem-slope-kib-per-h, --max-cost-drift, --max-lag-growth-s.
#
# The stream: `heft simulate --frame sensor` logs (UR5e, sensor noise nadeau-low, motion derivatives
# included, so --detect-changes runs) of four workshop tools, 30 s each, fed one after another over and
# over by tests/soak/soak_feed.py with the time shifted so the clock runs on; every boundary is a swap.
# heft live runs --method rls --bias --detect-changes with a checkpoint every 10 s of stream and a line
# every second of stream. Output in DIR: live.jsonl (heft's lines), soak.csv (one row per line),
# summary.txt (the report), final.json, live.err. Exit status: 0 pass, 1 fail, 2 usage or set-up error.
# heft runs with glibc's mmap threshold fixed at 128 KiB (MALLOC_MMAP_THRESHOLD_): the checkpoint's
# megabyte buffers are then returned to the system when freed, so RSS between checkpoints measures what
# heft holds rather than what the allocator chose to keep.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
minutes=10
speed=5
segment=30
heft="$here/build/heft"
out="$here/build/soak"
report_args=()
detect=(--detect-changes)
while [ $# -gt 0 ]; do
  case "$1" in
    --minutes) minutes="$2"; shift 2 ;;
    --speed) speed="$2"; shift 2 ;;
    --segment-seconds) segment="$2"; shift 2 ;;
    --heft) heft="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --no-detect-changes) detect=(); shift ;;
    --max-mem-growth-kib|--max-mem-slope-kib-per-h|--max-cost-drift|--max-lag-growth-s)
      report_args+=("$1" "$2"); shift 2 ;;
    -h|--help) sed -n '2,22p' "$0"; exit 0 ;;
    *) echo "soak.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
boundaries=()  # with the detector on, the report checks that every change fed was found
[ ${#detect[@]} -gt 0 ] && boundaries=(--boundaries "$out/boundaries.txt")
[ -x "$heft" ] || { echo "soak.sh: no heft binary at $heft (build it, or give --heft PATH)" >&2; exit 2; }
command -v python3 > /dev/null || { echo "soak.sh: python3 is needed for the feeder and the report" >&2; exit 2; }
seconds=$(python3 -c "print(float('$minutes') * 60)")

mkdir -p "$out/segments"
tools=(hammer adjustable-wrench rubber-mallet c-clamp)
segs=()
for i in "${!tools[@]}"; do
  seg="$out/segments/${tools[$i]}_${segment}s.csv"
  if [ ! -s "$seg" ]; then
    "$heft" simulate --robot ur5e --payload "${tools[$i]}" --grasp 0,0,0.1 --frame sensor --sensor nadeau-low \
      --duration "$segment" --seed $((i + 1)) -q -o "$seg.part"
    mv "$seg.part" "$seg"
  fi
  segs+=("$seg")
done

rm -f "$out/live.jsonl" "$out/soak.ckpt" "$out/final.json" "$out/boundaries.txt"
echo "soak.sh: ${minutes} min, stream at ${speed}x real time, a payload change every ${segment} s of stream: ${tools[*]}"
set +e
python3 "$here/tests/soak/soak_feed.py" --seconds "$seconds" --speed "$speed" --boundaries "$out/boundaries.txt" \
    "${segs[@]}" 2> "$out/feed.err" |
  env MALLOC_MMAP_THRESHOLD_=131072 "$heft" live --method rls --bias "${detect[@]}" --report-every 1 --checkpoint "$out/soak.ckpt" \
    --checkpoint-every 10 --final "$out/final.json" -o "$out/live.jsonl" 2> "$out/live.err"
status=("${PIPESTATUS[@]}")
set -e
cat "$out/feed.err" >&2
if [ "${status[0]}" != 0 ] || [ "${status[1]}" != 0 ]; then
  echo "soak.sh: the feeder exited ${status[0]}, heft live ${status[1]}:" >&2
  cat "$out/live.err" >&2
  exit 1
fi
python3 "$here/tests/soak/soak_report.py" "$out/live.jsonl" --csv "$out/soak.csv" --summary "$out/summary.txt" \
  "${boundaries[@]}" --speed "$speed" "${report_args[@]}"
