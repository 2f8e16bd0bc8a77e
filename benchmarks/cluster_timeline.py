"""Where the wall time of the SLURM check's run goes (the figures docs/cluster.md quotes).

    bash scripts/slurm/ci_cluster_test.sh --keep      # keeps its work folder
    python benchmarks/cluster_timeline.py WORKDIR [--ctld-log /tmp/coralplan-slurm/log/slurmctld.log]

Reads three records of one finished run of scripts/slurm/ci_cluster_test.sh:
slurmctld's log (when SLURM received, started and ended each job; start.sh
keeps it under the state folder until the next start), the submitting
Snakemake's log `WORKDIR/slurm.log` (when it submitted each SLURM job and when
its status poll saw the job finished), and the jobs' benchmark files under
`WORKDIR/slurm/results/benchmarks` (the command time of each heavy rule).
Prints one row per SLURM job and then the split of the run's wall time into:
time with a SLURM job running on the node, time with a job queued but not yet
started, and time with nothing in SLURM (the submitting Snakemake waiting for
its next status poll, building the next group job, or running local rules).
Prints figures; not a test.
"""

from __future__ import annotations

import argparse
import csv
import re
import sys
from dataclasses import dataclass
from datetime import datetime
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from cluster_jobs import read_benchmarks  # noqa: E402

CTLD_EVENT = re.compile(
    r"^\[(?P<ts>[\d\-T:.]+)\] (?:(?P<submit>_slurm_rpc_submit_batch_job: JobId=(?P<s>\d+))"
    # The main scheduler logs the CPUs it gave; the backfill scheduler only the start.
    r"|(?P<alloc>sched: Allocate JobId=(?P<a>\d+) .*#CPUs=(?P<cpus>\d+)"
    r"|sched/backfill: _start_job: Started JobId=(?P<b>\d+) )"
    r"|(?P<done>_job_complete: JobId=(?P<d>\d+) done))"
)
SUBMITTED = re.compile(r"submitted with SLURM jobid (\d+) \(log: (.+?)\)\.?$")
STAMP = re.compile(r"^\[(\w{3} \w{3} +\d+ [\d:]+ \d{4})\]$")
FINISHED = re.compile(r"^Finished jobid: \d+ \(Rule: (\w+)\)")
RULE_LINE = re.compile(r"^(?:local)?rule (\w+):$")
BENCHMARK_LINE = re.compile(r"^\s+benchmark: (\S+)$")


@dataclass
class SlurmJob:
    id: int
    group: str = ""
    rules: frozenset[str] = frozenset()
    benchmarks: frozenset[str] = frozenset()  # its jobs' benchmark files
    cpus: int = 0
    submit: float = 0.0
    start: float = 0.0
    end: float = 0.0
    seen_done: float | None = None  # the first status poll that reported it


def read_ctld(path: Path) -> dict[int, SlurmJob]:
    jobs: dict[int, SlurmJob] = {}
    for line in path.read_text(encoding="utf-8", errors="replace").splitlines():
        m = CTLD_EVENT.match(line)
        if not m:
            continue
        t = datetime.fromisoformat(m["ts"]).timestamp()
        if m["submit"]:
            jobs.setdefault(int(m["s"]), SlurmJob(int(m["s"]))).submit = t
        elif m["alloc"]:
            i = int(m["a"] or m["b"])
            job = jobs.setdefault(i, SlurmJob(i))
            job.start, job.cpus = t, int(m["cpus"] or 0)
        else:
            jobs.setdefault(int(m["d"]), SlurmJob(int(m["d"]))).end = t
    return jobs


def read_job_log(slurm_log: Path) -> tuple[frozenset[str], frozenset[str]]:
    """The rules a SLURM job's inner Snakemake ran and their benchmark files (its SLURM log)."""
    if not slurm_log.is_file():
        return frozenset(), frozenset()
    lines = slurm_log.read_text(encoding="utf-8", errors="replace").splitlines()
    rules = frozenset(m[1] for m in map(RULE_LINE.match, lines) if m)
    return rules, frozenset(m[1] for m in map(BENCHMARK_LINE.match, lines) if m)


def command_seconds(tsv: Path) -> float:
    """Wall seconds of the command behind one benchmark file (its last run)."""
    with open(tsv, encoding="utf-8", newline="") as fh:
        rows = list(csv.DictReader(fh, delimiter="\t"))
    return float(rows[-1]["s"]) if rows else 0.0


def read_outer(log: Path, jobs: dict[int, SlurmJob]) -> None:
    """Group name and rules of each SLURM job, and when the submitting Snakemake saw it end."""
    finished: list[tuple[float, str]] = []
    stamp = None
    for line in log.read_text(encoding="utf-8", errors="replace").splitlines():
        if m := STAMP.match(line):
            stamp = datetime.strptime(m[1], "%a %b %d %H:%M:%S %Y").timestamp()
        elif (m := FINISHED.match(line)) and stamp is not None:
            finished.append((stamp, m[1]))
        elif m := SUBMITTED.search(line):
            job = jobs.setdefault(int(m[1]), SlurmJob(int(m[1])))
            path = Path(m[2])
            job.group = path.parent.name.removeprefix("group_")
            job.rules, job.benchmarks = read_job_log(path)
    for job in jobs.values():
        # The outer log stamps whole seconds: a poll within the second of the end counts.
        seen = [t for t, rule in finished if rule in job.rules and t >= int(job.end)]
        job.seen_done = min(seen) if seen else None


def union_length(intervals: list[tuple[float, float]]) -> float:
    total, reach = 0.0, float("-inf")
    for a, b in sorted(intervals):
        if b > reach:
            total += b - max(a, reach)
            reach = b
    return total


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("workdir", type=Path, help="a kept CORALPLAN_CLUSTER_WORKDIR")
    ap.add_argument("--ctld-log", type=Path, default=Path("/tmp/coralplan-slurm/log/slurmctld.log"))
    args = ap.parse_args(argv)
    jobs = read_ctld(args.ctld_log)
    read_outer(args.workdir / "slurm.log", jobs)
    jobs = {i: j for i, j in jobs.items() if j.submit and j.start and j.end}
    if not jobs:
        print(f"no finished SLURM job in {args.ctld_log}", file=sys.stderr)
        return 1
    tree = args.workdir / "slurm"
    bench = read_benchmarks(tree / "results" / "benchmarks")
    print(
        f"{'id':>3s} {'group':60.60s} {'cpus':>4s} {'queued_s':>8s} {'run_s':>6s} "
        f"{'bench_s':>7s} {'poll_lag_s':>10s}"
    )
    for job in sorted(jobs.values(), key=lambda j: j.id):
        commands = sum(command_seconds(tree / b) for b in job.benchmarks if (tree / b).is_file())
        lag = f"{job.seen_done - job.end:10.0f}" if job.seen_done is not None else f"{'?':>10s}"
        print(
            f"{job.id:3d} {job.group:60.60s} {job.cpus:4d} {job.start - job.submit:8.1f} "
            f"{job.end - job.start:6.1f} {commands:7.1f} {lag}"
        )
    t0 = min(j.submit for j in jobs.values())
    t1 = max(j.end for j in jobs.values())
    running = union_length([(j.start, j.end) for j in jobs.values()])
    in_slurm = union_length([(j.submit, j.end) for j in jobs.values()])
    run_total = sum(j.end - j.start for j in jobs.values())
    commands = sum(sum(r.seconds) for r in bench.values())
    lags = [j.seen_done - j.end for j in jobs.values() if j.seen_done is not None]
    print(f"\nfirst submission to last SLURM job end: {t1 - t0:.0f} s")
    print(f"  a SLURM job running on the node:       {running:.0f} s")
    print(f"  a job queued, none running:            {in_slurm - running:.0f} s")
    print(f"  nothing in SLURM:                      {t1 - t0 - in_slurm:.0f} s")
    print(f"SLURM job run time, summed:              {run_total:.0f} s")
    print(f"benchmarked command time, summed:        {commands:.0f} s")
    if lags:
        print(
            f"status poll lag (job end -> seen done): {sum(lags):.0f} s summed over "
            f"{len(lags)} jobs, max {max(lags):.0f} s"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
