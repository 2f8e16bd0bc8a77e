"""Per-rule job wall times and memory from Snakemake's benchmark files (the README's per-job table).

    python benchmarks/cluster_jobs.py [results/benchmarks] [--markdown]

Every heavy rule `<stage>_<name>` has a `benchmark:` directive writing
`results/benchmarks/<stage>/<name>[/<wildcards>].tsv` (tests/cluster checks the
layout), so a file's first two path parts name its rule. Snakemake writes one
row per run of the job: `s` (wall seconds of the job's command), `max_rss`
(MB), ... Prints, per rule, the number of jobs, the median, maximum and total
of `s` and the largest `max_rss`. The times are the command's own, so they
read the same for a local run and for jobs inside SLURM group jobs; run with
`--cores 1` for times free of contention between jobs. Prints figures; not a test.
"""

from __future__ import annotations

import argparse
import csv
import statistics
import sys
from dataclasses import dataclass, field
from pathlib import Path


@dataclass
class RuleRuns:
    seconds: list[float] = field(default_factory=list)
    # Snakemake writes NA where a job ended before its first memory sample.
    max_rss_mb: list[float] = field(default_factory=list)


def rule_of(tsv: Path, root: Path) -> str:
    """The rule whose benchmark file this is: <root>/<stage>/<name>[/...].tsv."""
    stage, name = tsv.relative_to(root).parts[:2]
    return f"{stage}_{name.removesuffix('.tsv')}"


def read_benchmarks(root: Path) -> dict[str, RuleRuns]:
    """Rule -> the `s` and `max_rss` of every run in its benchmark files under root."""
    runs: dict[str, RuleRuns] = {}
    for tsv in sorted(root.rglob("*.tsv")):
        with open(tsv, encoding="utf-8", newline="") as fh:
            rows = list(csv.DictReader(fh, delimiter="\t"))
        rule = runs.setdefault(rule_of(tsv, root), RuleRuns())
        for row in rows:
            rule.seconds.append(float(row["s"]))
            if row["max_rss"] != "NA":
                rule.max_rss_mb.append(float(row["max_rss"]))
    return runs


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("root", type=Path, nargs="?", default=Path("results/benchmarks"))
    ap.add_argument("--markdown", action="store_true", help="print a Markdown table")
    args = ap.parse_args(argv)
    runs = read_benchmarks(args.root)
    if not any(r.seconds for r in runs.values()):
        print(f"no benchmark files under {args.root}", file=sys.stderr)
        return 1
    rows = [
        (
            rule,
            len(r.seconds),
            statistics.median(r.seconds),
            max(r.seconds),
            sum(r.seconds),
            f"{max(r.max_rss_mb):.0f}" if r.max_rss_mb else "NA",
        )
        for rule, r in sorted(runs.items())
        if r.seconds
    ]
    if args.markdown:
        print("| rule | jobs | median s/job | max s/job | total s | max RSS MB |")
        print("|---|---:|---:|---:|---:|---:|")
        for rule, n, med, mx, tot, rss in rows:
            print(f"| `{rule}` | {n} | {med:.0f} | {mx:.0f} | {tot:.0f} | {rss} |")
    else:
        print(
            f"{'rule':40s} {'jobs':>5s} {'median_s':>9s} {'max_s':>7s} {'total_s':>8s} {'max_rss_mb':>10s}"
        )
        for rule, n, med, mx, tot, rss in rows:
            print(f"{rule:40s} {n:5d} {med:9.1f} {mx:7.1f} {tot:8.1f} {rss:>10s}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
