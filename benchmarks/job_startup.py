"""Fixed cost of a job: interpreter start and imports, per stage command (prints
figures; not a test).

    python benchmarks/job_startup.py [--repeat N] [--tree DIR] [--stage STAGE ...]

For each command of each `python -m coralplan.<stage>` entry point, a fresh
interpreter imports what the command imports before its work starts: the stage's
`__main__` (which imports `coralplan`, pinning the CPU numerics, and builds the
command line) and the heavy libraries the command's own code imports on first use
(`LAZY` below). The wall time of that whole process, from exec to exit, is the
fixed cost every job of the command pays; the median of N runs is printed, with
the heavy libraries the bare `__main__` import loads (what a command that does
not use them pays for nothing). Commands with the same import path are measured
once. `--tree` measures another checkout (put first on PYTHONPATH), e.g. main's,
for a before/after. Timings on a loaded machine are upper bounds: run it idle.
"""

from __future__ import annotations

import argparse
import fnmatch
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

STAGES = ("data", "planner", "scoring", "sim", "hardware", "report")
# Libraries worth naming when a bare `__main__` import loads them.
HEAVY = (
    "torch", "transformers", "peft", "safetensors", "mujoco", "matplotlib", "pandas",
    "pyarrow", "scipy", "sklearn", "cv2", "PIL", "jsonschema",
)  # fmt: skip
# Heavy libraries a command's own code imports on first use (not at module import):
# part of its fixed cost. `stage command` patterns (fnmatch).
QWEN = "transformers.models.qwen2_5_vl.modeling_qwen2_5_vl"  # the planner's model classes
LAZY = {
    "report fig-*": ("matplotlib.pyplot",),
    "data records": ("mujoco",),
    "planner pretrain-data": ("mujoco",),
    "planner pretrain": ("torch", QWEN),
    "planner train": ("torch", QWEN, "peft"),
    "planner predict": ("torch", QWEN, "peft"),
    "planner diagnostics": ("torch", QWEN, "peft", "sklearn.linear_model"),
    "planner score": ("sklearn.metrics",),
    "sim plans": ("torch", QWEN, "peft"),  # an adapter planner's (the reference needs none)
    "hardware plans": ("torch", QWEN, "peft"),
    "sim scene": ("mujoco",),
    "sim frames": ("mujoco",),
    "sim episode*": ("mujoco",),
    "hardware frames": ("mujoco",),
    "hardware emulate": ("mujoco",),
    "hardware simulate": ("mujoco",),
}

PROBE = """
import importlib, json, sys
import coralplan.{stage}.__main__
bare = [m for m in {heavy!r} if m in sys.modules]
for name in {lazy!r}:
    importlib.import_module(name)
print(json.dumps(bare))
"""

LIST = """
import json, coralplan.{stage}.__main__ as m
print(json.dumps(list(m.COMMANDS._sub.choices)))
"""


def lazy_of(stage: str, command: str) -> tuple[str, ...]:
    found: list[str] = []
    for pattern, names in LAZY.items():
        if fnmatch.fnmatchcase(f"{stage} {command}", pattern):
            found.extend(n for n in names if n not in found)
    return tuple(found)


def run(code: str, env: dict[str, str], tree: Path) -> tuple[float, str]:
    start = time.perf_counter()
    # In the tree, as a job runs (`python -c` puts the working folder first on sys.path).
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, cwd=tree, capture_output=True, text=True,
        check=True,
    )  # fmt: skip
    return time.perf_counter() - start, out.stdout.strip()


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=5, help="runs per import path (median)")
    ap.add_argument("--tree", type=Path, default=Path(__file__).resolve().parents[1])
    ap.add_argument("--stage", nargs="+", default=list(STAGES), choices=STAGES)
    args = ap.parse_args(argv)
    tree = args.tree.resolve()
    env = {
        **os.environ,
        "PYTHONPATH": str(tree),
        "OMP_NUM_THREADS": "1",
        "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl"),
    }

    def median(code: str) -> tuple[float, str]:
        runs = [run(code, env, tree) for _ in range(args.repeat)]
        return statistics.median(t for t, _ in runs), runs[-1][1]

    print(f"tree: {tree}  python: {sys.executable}  repeat: {args.repeat}")
    print(f"load average: {os.getloadavg()[0]:.1f}")
    for label, code in (("interpreter", "pass"), ("import coralplan", "import coralplan")):
        print(f"{label:32s} {median(code)[0]:6.2f} s")
    print()
    print(f"{'command':32s} {'fixed s':>7s}  bare __main__ import loads / command adds")
    measured: dict[tuple[str, tuple[str, ...]], tuple[float, str]] = {}
    for stage in args.stage:
        commands = json.loads(run(LIST.format(stage=stage), env, tree)[1])
        for command in commands:
            lazy = lazy_of(stage, command)
            key = (stage, lazy)
            if key not in measured:
                measured[key] = median(PROBE.format(stage=stage, heavy=HEAVY, lazy=lazy))
            seconds, bare = measured[key]
            adds = f" / +{','.join(lazy)}" if lazy else ""
            print(f"{stage + ' ' + command:32s} {seconds:7.2f}  {','.join(json.loads(bare))}{adds}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
