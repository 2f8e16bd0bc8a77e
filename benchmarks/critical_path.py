"""The measured critical path of a finished run, and what bounds its wall time.

    python benchmarks/critical_path.py [RUN_DIR] [--cores N] [--top K]

RUN_DIR (default: the current folder) is a workflow folder after a finished
`snakemake` run: it reads Snakemake's job metadata (`.snakemake/metadata/`,
one record per output file with the job's rule, inputs and start/end times)
and the `benchmark:` files (`results/benchmarks/**.tsv`, the commands' own wall
and CPU seconds). Jobs are the records grouped by `job_hash`; job B depends on
job A when an input of B is an output of A. Prints:

- the makespan (first job start to last job end) and the sum of job wall times;
- the longest dependency chain by job wall time, job by job;
- each stage's share of the job seconds (the stage is the rule's prefix);
- the packing efficiency on N cores: job core-seconds / (N x makespan), where a
  job's core-seconds are its benchmark CPU seconds when it has a benchmark, and
  its wall seconds otherwise (a single-threaded job keeps one core busy);
- the floor: max(longest chain, job core-seconds / N), the wall time no
  scheduler could beat on N cores with these jobs.

Outputs removed by `temp()` take their metadata with them; such jobs are
missing from the chain (the hardware initial frames), and the script says how
many records it read. Prints figures; not a test.
"""

from __future__ import annotations

import argparse
import base64
import csv
import json
import sys
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

BENCHMARK_ROOT = Path("results/benchmarks")


@dataclass
class Job:
    rule: str
    start: float
    end: float
    outputs: set[str] = field(default_factory=set)
    inputs: set[str] = field(default_factory=set)
    cpu_s: float | None = None

    @property
    def wall_s(self) -> float:
        return self.end - self.start

    @property
    def core_s(self) -> float:
        return self.cpu_s if self.cpu_s is not None else self.wall_s

    @property
    def stage(self) -> str:
        return self.rule.split("_", 1)[0]


def read_jobs(run_dir: Path) -> dict[int, Job]:
    """job_hash -> Job, from .snakemake/metadata (one JSON record per output)."""
    jobs: dict[int, Job] = {}
    meta = run_dir / ".snakemake" / "metadata"
    for record_file in sorted(meta.iterdir()):
        record = json.loads(record_file.read_text(encoding="utf-8"))
        if record.get("incomplete") or record.get("starttime") is None:
            continue
        output = base64.b64decode(record_file.name).decode("utf-8")
        job = jobs.setdefault(
            record["job_hash"],
            Job(record["rule"], record["starttime"], record["endtime"]),
        )
        job.outputs.add(output)
        job.inputs.update(record.get("input", []))
    return jobs


def attach_benchmarks(jobs: dict[int, Job], run_dir: Path) -> int:
    """Set cpu_s from the benchmark TSVs (matched by the job's log-free rule name and
    the wildcards part of the path); returns how many jobs got one."""
    root = run_dir / BENCHMARK_ROOT
    by_rule: dict[str, list[Job]] = defaultdict(list)
    for job in jobs.values():
        by_rule[job.rule].append(job)
    matched = 0
    for tsv in sorted(root.rglob("*.tsv")) if root.is_dir() else []:
        parts = tsv.relative_to(root).with_suffix("").parts
        rule = f"{parts[0]}_{parts[1]}"
        key = "/".join(parts[2:])
        with open(tsv, encoding="utf-8", newline="") as fh:
            rows = list(csv.DictReader(fh, delimiter="\t"))
        if not rows:
            continue
        cpu = float(rows[-1]["cpu_time"]) if rows[-1].get("cpu_time") not in (None, "NA") else None
        candidates = [j for j in by_rule.get(rule, []) if j.cpu_s is None]
        # A wildcard job's outputs carry its wildcard values in their paths.
        if key:
            candidates = [j for j in candidates if any(key in o for o in j.outputs)]
        if len(candidates) == 1 and cpu is not None:
            candidates[0].cpu_s = cpu
            matched += 1
    return matched


def longest_chain(jobs: dict[int, Job]) -> list[Job]:
    """The dependency chain with the largest summed wall time."""
    producer = {out: h for h, job in jobs.items() for out in job.outputs}
    parents = {
        h: {producer[i] for i in job.inputs if i in producer and producer[i] != h}
        for h, job in jobs.items()
    }
    best: dict[int, tuple[float, int | None]] = {}
    # Jobs in start order are topologically ordered: a job starts after its inputs exist.
    for h in sorted(jobs, key=lambda k: (jobs[k].start, k)):
        prior = max(((best[p][0], p) for p in parents[h] if p in best), default=(0.0, None))
        best[h] = (prior[0] + jobs[h].wall_s, prior[1])
    if not best:
        return []
    h: int | None = max(best, key=lambda k: best[k][0])
    chain = []
    while h is not None:
        chain.append(jobs[h])
        h = best[h][1]
    return chain[::-1]


def summary(jobs: dict[int, Job], cores: int) -> dict[str, float]:
    makespan = max(j.end for j in jobs.values()) - min(j.start for j in jobs.values())
    core_s = sum(j.core_s for j in jobs.values())
    chain_s = sum(j.wall_s for j in longest_chain(jobs))
    return {
        "makespan_s": makespan,
        "job_wall_s": sum(j.wall_s for j in jobs.values()),
        "job_core_s": core_s,
        "chain_s": chain_s,
        "packing": core_s / (cores * makespan) if makespan > 0 else float("nan"),
        "floor_s": max(chain_s, core_s / cores),
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir", type=Path, nargs="?", default=Path("."))
    ap.add_argument("--cores", type=int, default=2)
    ap.add_argument("--top", type=int, default=12, help="stages listed")
    args = ap.parse_args(argv)
    if not (args.run_dir / ".snakemake" / "metadata").is_dir():
        print(
            f"no .snakemake/metadata under {args.run_dir}: run snakemake there first",
            file=sys.stderr,
        )
        return 1
    jobs = read_jobs(args.run_dir)
    if not jobs:
        print("no finished job records", file=sys.stderr)
        return 1
    matched = attach_benchmarks(jobs, args.run_dir)
    s = summary(jobs, args.cores)
    print(f"jobs: {len(jobs)} ({matched} with a benchmark file's CPU time)")
    print(
        f"makespan: {s['makespan_s']:.0f} s; job wall sum {s['job_wall_s']:.0f} s; job core-seconds {s['job_core_s']:.0f}"
    )
    print(
        f"on {args.cores} cores: packing efficiency {s['packing']:.0%}; floor {s['floor_s']:.0f} s "
        f"(longest chain {s['chain_s']:.0f} s, core-seconds / cores {s['job_core_s'] / args.cores:.0f} s)"
    )
    print("\nlongest dependency chain (job wall s):")
    for job in longest_chain(jobs):
        print(f"  {job.wall_s:7.1f}  {job.rule}  {sorted(job.outputs)[0]}")
    by_stage: dict[str, list[Job]] = defaultdict(list)
    for job in jobs.values():
        by_stage[job.stage].append(job)
    print("\nstage        jobs  core-s  share")
    ranked = sorted(by_stage.items(), key=lambda kv: -sum(j.core_s for j in kv[1]))
    for stage, members in ranked[: args.top]:
        core = sum(j.core_s for j in members)
        print(f"  {stage:10s} {len(members):5d} {core:7.0f} {core / s['job_core_s']:6.1%}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
