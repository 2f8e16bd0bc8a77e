"""What a config change reruns on a finished run, and how long it takes (prints figures;
not a test).

Target (issue #13): on the default config, a new threshold setting in
`scoring.settings` reruns only its rescoring, Table III, the margins and the report
jobs that read settings, in <= 20 s on 2 cores.

The finished tree (default: this checkout, after `snakemake --cores 2`) is never
touched: it is copied with hard links (outputs are replaced by rename, never written
in place, so the original files keep their bytes) and the change runs in the copy.

Usage: `.venv/bin/python benchmarks/rerun_scope.py [--tree .] [--configfile ...]
[--change threshold|seed|twin|dpi] [--cores 2] [--dry-run]`.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

CHANGES = {
    "threshold": (
        "scoring:\n  settings:\n    Loose:\n"
        "      {patch_min_fraction: 0.75, patch_tolerance_m: 0.06, survey_min_span_m: 3.4}\n"
    ),
    "seed": "planner:\n  seeds: [42, 43, 44, 45]\n",
    "twin": "hardware:\n  twin:\n    current_mps: 0.02\n",
    "dpi": "report:\n  dpi: 120\n",
}


def linked_copy(tree: Path, dest: Path) -> None:
    """Hard-link results/ (big; jobs replace outputs by rename, never in place); copy
    the rest, and the logs and benchmark tables, which are written in place."""
    shutil.copytree(
        tree,
        dest,
        symlinks=True,
        ignore=shutil.ignore_patterns(".git", ".venv", "results", "__pycache__"),
    )
    shutil.copytree(
        tree / "results",
        dest / "results",
        copy_function=os.link,
        ignore=shutil.ignore_patterns("logs", "benchmarks"),
    )
    for written_in_place in ("logs", "benchmarks"):
        if (tree / "results" / written_in_place).is_dir():
            shutil.copytree(
                tree / "results" / written_in_place, dest / "results" / written_in_place
            )


def job_counts(output: str) -> dict[str, int]:
    counts = {}
    for line in output.splitlines():
        fields = line.split()
        if len(fields) == 2 and fields[1].isdigit() and fields[0] not in ("total", "all"):
            counts[fields[0]] = int(fields[1])
    return counts


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tree", type=Path, default=Path.cwd())
    parser.add_argument("--configfile", nargs="*", default=[])
    parser.add_argument("--change", choices=sorted(CHANGES), default="threshold")
    parser.add_argument("--cores", type=int, default=2)
    parser.add_argument("--dry-run", action="store_true")
    args = parser.parse_args()
    tree = args.tree.resolve()
    snakemake = [sys.executable, "-m", "snakemake"]
    with tempfile.TemporaryDirectory(prefix="rerun-scope-") as tmp:
        copy = Path(tmp) / "tree"
        linked_copy(tree, copy)
        extra = Path(tmp) / "change.yaml"
        extra.write_text(CHANGES[args.change])
        configs = ["--configfile", *args.configfile, str(extra)]
        dry = subprocess.run(
            [*snakemake, "-n", "--quiet", "rules", *configs],
            cwd=copy,
            capture_output=True,
            text=True,
            check=True,
        )
        counts = job_counts(dry.stdout + dry.stderr)
        print(f"change: {args.change}: {sum(counts.values())} jobs")
        for rule, n in sorted(counts.items()):
            print(f"  {rule:40s} {n}")
        if args.dry_run:
            return
        start = time.perf_counter()
        subprocess.run(
            [*snakemake, "--cores", str(args.cores), "--quiet", "all", *configs],
            cwd=copy,
            check=True,
        )
        print(f"wall: {time.perf_counter() - start:.1f} s on {args.cores} cores")


if __name__ == "__main__":
    main()
