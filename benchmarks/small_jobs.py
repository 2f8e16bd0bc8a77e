"""A/B of the small jobs' commands: the same shell commands of a finished run under two
code trees, interleaved, with every output compared byte for byte to the run's own.

    python benchmarks/small_jobs.py --log RUN.err --run RUN_DIR --scratch DIR \\
        --old /path/to/old/tree --new /path/to/new/tree [--all] [--reverse] RULE...

RUN.err is the Snakemake log of a finished run (its `Shell command:` lines, as
`printshellcmds: true` of profiles/default writes them); RUN_DIR the run's folder (read
only). DIR gets two copies of RUN_DIR/results (old/, new/), plus resources/ and config/
of the new tree; each command runs there with PYTHONPATH set to the old or the new tree
(the copies hold no `coralplan/`, so PYTHONPATH decides which code runs). Each job's
outputs are deleted first, then compared with RUN_DIR's. Prints per command the wall and
CPU seconds (user + sys of the command's processes) and the outputs that differ; the
totals per side last. Prints figures; not a test. Timing on a shared machine: compare
the CPU seconds, and run it twice, once with --reverse.
"""

from __future__ import annotations

import argparse
import filecmp
import os
import re
import resource
import shutil
import subprocess
import sys
import time
from pathlib import Path

JOB_RE = re.compile(r"\n(?:local)?rule (\w+):\n(.*?)\nShell command: (.*?)\n", re.S)


def run_jobs(log_text: str) -> dict[str, list[tuple[str, list[str]]]]:
    """rule -> [(shell command, outputs)] in the log's order."""
    jobs: dict[str, list[tuple[str, list[str]]]] = {}
    for rule, body, cmd in JOB_RE.findall(log_text):
        outs = re.search(r"output: (.*)", body)
        jobs.setdefault(rule, []).append((cmd, outs.group(1).split(", ") if outs else []))
    return jobs


def files(path: Path) -> list[Path]:
    if path.is_dir():
        return sorted(p for p in path.rglob("*") if p.is_file())
    return [path] if path.exists() else []


def prepare(scratch: Path, run: Path, new_tree: Path) -> None:
    for side in ("old", "new"):
        dest = scratch / side
        if (dest / "results").exists():
            continue
        dest.mkdir(parents=True, exist_ok=True)
        shutil.copytree(run / "results", dest / "results", symlinks=True)
        for name in ("resources", "config"):
            shutil.copytree(new_tree / name, dest / name, symlinks=True, dirs_exist_ok=True)


def run_one(
    cmd: str, outs: list[str], cwd: Path, tree: Path, run: Path
) -> tuple[float, float, list]:
    for out in outs:
        for f in files(cwd / out):
            f.unlink()
    env = dict(os.environ, PYTHONPATH=str(tree), OMP_NUM_THREADS="1")
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env['PATH']}"
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    rc = subprocess.run(["bash", "-c", "set -euo pipefail; " + cmd], cwd=cwd, env=env).returncode
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = after.ru_utime + after.ru_stime - before.ru_utime - before.ru_stime
    differ = [f"exit {rc}"] if rc else []
    for out in outs:
        got = files(cwd / out)
        if not got:
            differ.append(f"missing {out}")
        for f in got:
            ref = run / f.relative_to(cwd)
            if not ref.is_file() or not filecmp.cmp(f, ref, shallow=False):
                differ.append(str(f.relative_to(cwd)))
    return wall, cpu, differ


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("rules", nargs="+")
    ap.add_argument("--log", required=True, type=Path, help="the run's Snakemake log")
    ap.add_argument("--run", required=True, type=Path, help="the run's folder (read only)")
    ap.add_argument("--scratch", required=True, type=Path)
    ap.add_argument("--old", required=True, type=Path, help="code tree A (PYTHONPATH)")
    ap.add_argument("--new", required=True, type=Path, help="code tree B (PYTHONPATH)")
    ap.add_argument("--all", action="store_true", help="every job of a rule, not the first")
    ap.add_argument("--reverse", action="store_true", help="new before old")
    args = ap.parse_args()
    jobs = run_jobs(args.log.read_text(encoding="utf-8"))
    prepare(args.scratch, args.run, args.new)
    sides = ["new", "old"] if args.reverse else ["old", "new"]
    trees = {"old": args.old, "new": args.new}
    totals = {side: [0.0, 0.0] for side in sides}
    bad = 0
    for rule in args.rules:
        for cmd, outs in jobs[rule] if args.all else jobs[rule][:1]:
            for side in sides:
                wall, cpu, differ = run_one(cmd, outs, args.scratch / side, trees[side], args.run)
                totals[side][0] += wall
                totals[side][1] += cpu
                bad += bool(differ)
                print(f"{rule:36s} {side} wall {wall:6.2f} s cpu {cpu:6.2f} s differ {differ}")
    for side, (wall, cpu) in totals.items():
        print(f"total {side}: wall {wall:.1f} s, cpu {cpu:.1f} s")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
