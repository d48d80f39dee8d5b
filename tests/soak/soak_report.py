#!/usr/bin/env python3
"""The soak report: reads heft live's JSON lines, writes one CSV row per line (wall time, memory,
per-sample cost, latency, lag, counters) and a short text summary with the least-squares slopes of
memory and per-sample cost over wall time and a pass/fail against the stated thresholds. Used by
scripts/soak.sh; exit status 0 = pass, 1 = fail, 2 = unusable input.

The run's first --warmup-fraction (at most --warmup-max-s) is left out of the judgement: the
allocator, the page cache and the estimator's start (rate measurement, first checkpoint buffers) settle
there. The rest is split into quarters; growth and drift compare the last quarter with the first.
"""
import argparse
import csv
import json
import math
import statistics
import sys

COLUMNS = ["wall_s", "t", "rss_kib", "cpu_per_sample_us", "push_us_p50", "push_us_p99", "push_us_max", "behind_s", "lag_s",
           "input_backlog_bytes", "rows_read", "rows_skipped", "samples_pushed", "changes_detected",
           "checkpoints_written", "checkpoints_skipped", "output_lines_dropped", "line_bytes", "mass"]


def slope(xs, ys):
    """Least-squares slope of ys over xs."""
    mx, my = statistics.fmean(xs), statistics.fmean(ys)
    sxx = sum((x - mx) ** 2 for x in xs)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx if sxx > 0 else 0.0


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("lines", help="heft live's JSON lines (-o)")
    ap.add_argument("--csv", required=True)
    ap.add_argument("--summary", required=True)
    ap.add_argument("--stream-t0", type=float, default=0.0, help="stream time of the first sample")
    ap.add_argument("--speed", type=float, default=1.0, help="the feeder's stream seconds per wall second")
    ap.add_argument("--boundaries", help="the feeder's payload-change times (one per line)")
    ap.add_argument("--warmup-fraction", type=float, default=0.2)
    ap.add_argument("--warmup-max-s", type=float, default=120.0)
    ap.add_argument("--max-mem-growth-kib", type=float, default=1024.0)
    ap.add_argument("--max-mem-slope-kib-per-h", type=float, default=4096.0)
    ap.add_argument("--max-cost-drift", type=float, default=0.30)
    ap.add_argument("--max-lag-growth-s", type=float, default=1.0)
    a = ap.parse_args()

    rows, final = [], None
    with open(a.lines) as f:
        for n, line in enumerate(f, start=1):
            line = line.strip()
            if not line:
                continue
            try:
                j = json.loads(line)
            except json.JSONDecodeError as e:
                print(f"soak_report.py: {a.lines}:{n}: not JSON ({e})", file=sys.stderr)
                return 2
            if j.get("type") not in ("estimate", "final"):
                continue
            live = j["live"]
            cd = j.get("change_detection") or {}
            mass = j.get("mass")
            rows.append({
                "wall_s": live["lag_s"] + j["t"] - a.stream_t0, "t": j["t"], "rss_kib": live["rss_kib"],
                "cpu_per_sample_us": live["cpu_per_sample_us"], "push_us_p50": live.get("push_us_p50", float("nan")),
                "push_us_p99": live.get("push_us_p99", float("nan")), "push_us_max": live.get("push_us_max", float("nan")),
                "lag_s": live["lag_s"], "input_backlog_bytes": live["input_backlog_bytes"], "rows_read": live["rows_read"],
                "rows_skipped": live["rows_skipped"], "samples_pushed": live["samples_pushed"],
                "changes_detected": cd.get("changes_detected", 0), "checkpoints_written": live.get("checkpoints_written", 0),
                "checkpoints_skipped": live.get("checkpoints_skipped", 0),
                "output_lines_dropped": live["output_lines_dropped"], "line_bytes": len(line),
                "mass": mass if isinstance(mass, (int, float)) else float("nan")})
            if j["type"] == "final":
                final = j
    if len(rows) < 20:
        print(f"soak_report.py: {a.lines}: only {len(rows)} estimate lines; too short to judge", file=sys.stderr)
        return 2
    previous = 0
    for r in rows:
        # Wall time since the first sample minus the feeder's schedule: flat while heft keeps up.
        r["behind_s"] = r["wall_s"] - (r["t"] - a.stream_t0) / a.speed
        r["samples"] = r["samples_pushed"] - previous  # samples in this line's interval
        previous = r["samples_pushed"]
    with open(a.csv, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)

    duration = rows[-1]["wall_s"]
    warmup = min(a.warmup_fraction * duration, a.warmup_max_s)
    body = [r for r in rows[:-1] if r["wall_s"] >= warmup]  # the final line's interval is partial
    q = max(1, len(body) // 4)
    first, last = body[:q], body[-q:]

    def med(rs, key):
        return statistics.median(r[key] for r in rs)

    # RSS jumps by several MiB while a checkpoint's buffers are held (the serialised state and the
    # encoded file, on the checkpoint thread) and drops when they are freed: a line written during a
    # checkpoint sees the high value. What heft keeps is the baseline between checkpoints, the minimum
    # over a window of lines (a leak raises it); the peak is reported beside it. (scripts/soak.sh fixes
    # glibc's mmap threshold so that those buffers are returned when freed rather than kept at the
    # allocator's discretion, which would make the baseline jump between two levels.)
    wall = [r["wall_s"] for r in body]
    win = max(10, len(body) // 40)
    windows = [body[i:i + win] for i in range(0, len(body) - win + 1, win)]
    window_t = [statistics.fmean(r["wall_s"] for r in w) for w in windows]
    baseline = [min(r["rss_kib"] for r in w) for w in windows]
    mem_growth = min(r["rss_kib"] for r in last) - min(r["rss_kib"] for r in first)
    peak_growth = max(r["rss_kib"] for r in last) - max(r["rss_kib"] for r in first)
    mem_slope_h = slope(window_t, baseline) * 3600.0 if len(windows) >= 2 else 0.0
    def cost(rs):
        # CPU per sample over the quarter: weighted by the samples of each line, so that the lines whose
        # interval held a checkpoint (serialisation and the writer thread's CPU) count in proportion.
        n = sum(r["samples"] for r in rs)
        return sum(r["cpu_per_sample_us"] * r["samples"] for r in rs) / n if n > 0 else float("nan")

    cost_first, cost_last = cost(first), cost(last)
    # The drift is judged on the quarter's floor of that cost: the least, over windows of `win`
    # consecutive lines (each window holds about one checkpoint, whose cost stays in), of the window's
    # sample-weighted CPU per sample. Process CPU counts the reading and writing threads too, and those
    # follow the machine (the feeder's bursts, a neighbour, the VM): a CI run's last 6 s cost 13-24 us a
    # sample against 9 us before, with Push's wall time flat, and failed the quarter's mean (+31 %).
    # Work that grows inside heft raises every window, the floor with them.
    def cost_floor(rs):
        ws = [rs[i:i + win] for i in range(0, len(rs) - win + 1, win)] or [rs]
        return min(cost(w) for w in ws)

    cost_floor_first, cost_floor_last = cost_floor(first), cost_floor(last)
    cost_drift = cost_floor_last / cost_floor_first - 1.0 if cost_floor_first > 0 else float("inf")
    cost_slope_h = slope(wall, [r["cpu_per_sample_us"] for r in body]) * 3600.0
    p50_first, p50_last = med(first, "push_us_p50"), med(last, "push_us_p50")
    p99_first, p99_last = med(first, "push_us_p99"), med(last, "push_us_p99")
    # The drift of Push's wall time is judged on its floor: the 10th percentile, over a quarter's lines,
    # of each line's p50. A neighbour on a shared machine (or a core at a lower clock) can only add wall
    # time, and on a 2-core VM the lines' p50 moves between levels ~25 % apart within a minute with
    # nothing in heft changing (measured: 45-line medians 5.00-6.25 us on an idle machine; a CI run's
    # quarter medians 5.00 -> 6.50 us, +30 %, with memory flat). Work that grows inside heft raises the
    # floor as much as the median; the median is reported beside it.
    def floor(rs, key):
        v = sorted(r[key] for r in rs)
        return v[int(0.1 * (len(v) - 1))]

    p50_floor_first, p50_floor_last = floor(first, "push_us_p50"), floor(last, "push_us_p50")
    p50_drift = p50_floor_last / p50_floor_first - 1.0 if p50_floor_first > 0 else float("nan")
    p50_slope_h = slope(wall, [r["push_us_p50"] for r in body]) * 3600.0
    lag_growth = med(last, "behind_s") - med(first, "behind_s")
    dropped = rows[-1]["output_lines_dropped"]
    nonfinite = sum(1 for r in body if not math.isfinite(r["mass"]))
    boundary_times = []
    if a.boundaries:
        with open(a.boundaries) as f:
            boundary_times = [float(line) for line in f if line.strip()]
    boundaries = len(boundary_times)
    change_times = [c["t"] for c in (final or {}).get("changes") or [] if isinstance(c.get("t"), (int, float))]
    # A boundary counts as found when a listed change lies within 0.1 s of it.
    found = sum(1 for b in boundary_times if any(abs(t - b) <= 0.1 for t in change_times))
    if change_times and len(change_times) < rows[-1]["changes_detected"]:
        found_note = f" (of the {len(change_times)} listed)"
    else:
        found_note = ""
    changes = rows[-1]["changes_detected"]
    samples = rows[-1]["samples_pushed"]

    checks = [
        (f"memory growth (baseline RSS, last quarter - first quarter after warm-up) {mem_growth:+.0f} KiB "
         f"<= {a.max_mem_growth_kib:.0f} KiB", mem_growth <= a.max_mem_growth_kib),
        (f"memory slope (baseline RSS over windows of {win} lines) {mem_slope_h:+.0f} KiB/h "
         f"<= {a.max_mem_slope_kib_per_h:.0f} KiB/h",
         mem_slope_h <= a.max_mem_slope_kib_per_h),
        (f"per-sample CPU cost drift (its floor, the least over a quarter's windows of {win} lines, last / "
         f"first quarter - 1) {100 * cost_drift:+.1f} % <= {100 * a.max_cost_drift:.0f} %",
         cost_drift <= a.max_cost_drift),
        (f"Push wall-time p50 drift (its floor, the 10th percentile over a quarter's lines, last / first "
         f"quarter - 1) {100 * p50_drift:+.1f} % "
         f"<= {100 * a.max_cost_drift:.0f} %",
         not (p50_drift > a.max_cost_drift)),
        (f"time behind the stream's schedule grew {lag_growth:+.3f} s <= {a.max_lag_growth_s:.1f} s (keeps up)",
         lag_growth <= a.max_lag_growth_s),
        (f"output lines dropped {dropped} == 0", dropped == 0),
        (f"estimate lines with a non-finite mass {nonfinite} == 0", nonfinite == 0),
        (f"every payload change fed was alarmed within 0.1 s: {found} of {boundaries}"
         + (" (not judged: the list of changes is capped)" if found_note else "")
         + (" (not judged: no --boundaries)" if not a.boundaries else ""),
         found == boundaries or bool(found_note)),
        ("a final line", final is not None),
    ]
    ok = all(c for _, c in checks)
    text = [
        f"heft live soak: {duration / 60:.1f} min of wall time, {rows[-1]['t']:.0f} s of stream, {samples} samples, "
        f"{len(rows)} lines; judged after a {warmup:.0f} s warm-up, quarters of {q} lines",
        f"  RSS: {rows[0]['rss_kib']} KiB at the first line; baseline {min(r['rss_kib'] for r in first)} -> "
        f"{min(r['rss_kib'] for r in last)} KiB (first -> last quarter), slope {mem_slope_h:+.0f} KiB/h; peak "
        f"{max(r['rss_kib'] for r in first)} -> {max(r['rss_kib'] for r in last)} KiB ({peak_growth:+.0f})",
        f"  CPU per sample (reports and checkpoints included): {cost_first:.2f} -> {cost_last:.2f} us (mean over "
        f"the quarter; floor {cost_floor_first:.2f} -> {cost_floor_last:.2f} us), slope {cost_slope_h:+.3f} us/h",
        f"  Push wall time: p50 {p50_first:.2f} -> {p50_last:.2f} us (median over lines; floor "
        f"{p50_floor_first:.2f} -> {p50_floor_last:.2f} us; slope {p50_slope_h:+.3f} us/h), "
        f"p99 {p99_first:.2f} -> {p99_last:.2f} us, max over the run {max(r['push_us_max'] for r in rows):.0f} us",
        f"  behind the feeder's schedule {med(first, 'behind_s'):.3f} -> {med(last, 'behind_s'):.3f} s, max input backlog "
        f"{max(r['input_backlog_bytes'] for r in body)} bytes, checkpoints written {rows[-1]['checkpoints_written']} "
        f"(skipped {rows[-1]['checkpoints_skipped']})",
        f"  payload changes: {boundaries} fed, {changes} alarms, {found} of the fed ones within 0.1 s of an alarm"
        f"{found_note}; line size {body[0]['line_bytes']} -> {rows[-2]['line_bytes']} bytes (periodic lines carry the latest 8 changes)",
    ]
    text += [("  PASS  " if c else "  FAIL  ") + d for d, c in checks]
    text.append("soak: PASS" if ok else "soak: FAIL")
    with open(a.summary, "w") as f:
        f.write("\n".join(text) + "\n")
    print("\n".join(text))
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
