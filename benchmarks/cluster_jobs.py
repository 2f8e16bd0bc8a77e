"""Per-rule job wall times from a Snakemake log (the README's per-job table).

    python benchmarks/cluster_jobs.py .snakemake/log/<run>.snakemake.log [--markdown]

Reads the `[timestamp]` + `rule X:`/`localrule X:` + `jobid: N` blocks and the
`Finished jobid: N (Rule: X)` lines Snakemake writes for every job and prints,
per rule, the number of jobs and the median and maximum wall time in seconds
(start of the job to Snakemake noticing it finished). Under SLURM these are
group/submission times, so run it on a local run (`--cores 1` for times free of
contention between jobs). Prints figures; not a test.
"""

from __future__ import annotations

import argparse
import re
import statistics
import sys
from datetime import datetime
from pathlib import Path

STAMP = re.compile(r"^\s*\[(\w{3} \w{3} +\d+ \d\d:\d\d:\d\d \d{4})\]")
START = re.compile(r"^\s*(?:local)?rule (\w+):")
JOBID = re.compile(r"^\s*jobid: (\d+)")
FINISH = re.compile(r"^\s*Finished jobid: (\d+) \(Rule: (\w+)\)")


def job_times(lines: list[str]) -> dict[str, list[float]]:
    """Rule -> wall seconds of each of its jobs in the log."""
    stamp: datetime | None = None
    pending_rule: str | None = None
    started: dict[str, tuple[str, datetime]] = {}
    times: dict[str, list[float]] = {}
    for line in lines:
        if m := STAMP.match(line):
            stamp = datetime.strptime(" ".join(m.group(1).split()), "%a %b %d %H:%M:%S %Y")
            continue
        if m := START.match(line):
            pending_rule = m.group(1)
            continue
        if (m := JOBID.match(line)) and pending_rule and stamp:
            started[m.group(1)] = (pending_rule, stamp)
            pending_rule = None
            continue
        if (m := FINISH.match(line)) and stamp:
            rule, t0 = started.pop(m.group(1), (m.group(2), None))
            if t0 is not None:
                times.setdefault(rule, []).append((stamp - t0).total_seconds())
    return times


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("log", type=Path)
    ap.add_argument("--markdown", action="store_true", help="print a Markdown table")
    args = ap.parse_args(argv)
    times = job_times(args.log.read_text(encoding="utf-8", errors="replace").splitlines())
    if not times:
        print(f"no finished jobs found in {args.log}", file=sys.stderr)
        return 1
    rows = [
        (rule, len(ts), statistics.median(ts), max(ts), sum(ts))
        for rule, ts in sorted(times.items())
    ]
    if args.markdown:
        print("| rule | jobs | median s/job | max s/job | total s |")
        print("|---|---:|---:|---:|---:|")
        for rule, n, med, mx, tot in rows:
            print(f"| `{rule}` | {n} | {med:.0f} | {mx:.0f} | {tot:.0f} |")
    else:
        print(f"{'rule':40s} {'jobs':>5s} {'median_s':>9s} {'max_s':>7s} {'total_s':>8s}")
        for rule, n, med, mx, tot in rows:
            print(f"{rule:40s} {n:5d} {med:9.1f} {mx:7.1f} {tot:8.1f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
