"""Wall time of the report stage's work at paper scale, on synthetic frames.

    python benchmarks/report.py [--episodes 144] [--repeats 3]

Builds per-episode scores for a factorial cohort of `--episodes` episodes under
four settings and a 36-pair paired table, then times the comparison with the
paper (every published number and claim) and each figure (PNG + PDF). The
inputs are made up (random verdicts); only the times mean anything, and only on
an otherwise idle machine. Prints figures; not a test.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from coralplan.layout import REPO_ROOT
from coralplan.report import compare, figures
from coralplan.workflow import validate_config

PRIMS = ("orbit", "patch", "survey")


def factorial(n: int, rng: np.random.Generator) -> pd.DataFrame:
    ref = np.array(PRIMS)[np.arange(n) % 3]
    s = rng.random(n) < 0.8
    o = rng.random(n) < 0.85
    keep = rng.random(n) < 0.95
    return pd.DataFrame(
        {
            "episode_id": [f"e{i:04d}" for i in range(n)],
            "reference_primitive": ref,
            "predicted_primitive": np.where(s, ref, "survey"),
            "executed_primitive": np.where(s, ref, "survey"),
            "executable": True,
            "target": [f"T{i % 4 + 1}" for i in range(n)],
            "turbidity": [("clear", "low", "medium", "high")[i % 4] for i in range(n)],
            "lighting": [("ambient", "headlight", "lamps")[i % 3] for i in range(n)],
            "K": rng.uniform(0.7, 1.0, n),
            "keeping_pass": keep,
            "coverage_measure": rng.uniform(100, 200, n),
            "coverage_pass": o,
            "S": s.astype(int),
            "O": (o & keep).astype(int),
            "J": (s & o & keep).astype(int),
        }
    )


def paired(rng: np.random.Generator) -> pd.DataFrame:
    sim, hw = factorial(36, rng), factorial(36, rng)
    shared = sim[["target", "reference_primitive"]].assign(pair_id=[f"P{i:03d}" for i in range(36)])
    return pd.concat([shared, sim.add_prefix("sim_"), hw.add_prefix("hw_")], axis=1)


def timed(fn, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--episodes", type=int, default=144)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    with open(REPO_ROOT / "config" / "config.yaml", encoding="utf-8") as fh:
        config = validate_config(yaml.safe_load(fh))
    rng = np.random.default_rng(0)
    inputs = compare.Inputs(config=config)
    for setting in config["scoring"]["settings"]:
        inputs.scores[("factorial", setting)] = factorial(args.episodes, rng)
    for cohort, frame in compare.split_paired(paired(rng)).items():
        inputs.scores[(cohort, config["scoring"]["main_setting"])] = frame
    main_scores = inputs.scores[("factorial", "Main")]
    by_setting = {s: inputs.scores[("factorial", s)] for s in config["scoring"]["settings"]}
    t = np.arange(300) * 0.2
    frames = pd.DataFrame(
        {"t": t, "azimuth_deg": (t * 5 + 180) % 360 - 180, "valid": True, "post_transient": True}
    )
    with tempfile.TemporaryDirectory() as tmp:
        out = [Path(tmp) / "f.png", Path(tmp) / "f.pdf"]
        jobs = {
            "compare (numbers + claims)": lambda: (
                compare.compare_numbers(compare.load_published(), inputs),
                compare.check_claims(compare.load_published(), inputs),
            ),
            "fig orbit_sweep": lambda: figures.save_figure(
                figures.orbit_sweep(frames, {"episode_id": "e0000"}), out
            ),
            "fig kc_panel": lambda: figures.save_figure(
                figures.kc_panel(
                    inputs.scores[("paired_sim", "Main")],
                    inputs.scores[("paired_hardware", "Main")],
                    "emulated hardware (pool twin)",
                ),
                out,
            ),
            "fig sensitivity": lambda: figures.save_figure(
                figures.sensitivity(by_setting, config["scoring"]["settings"]), out
            ),
            "fig completion_by_condition": lambda: figures.save_figure(
                figures.completion_by_condition(main_scores), out
            ),
        }
        print(f"episodes per setting: {args.episodes}; median of {args.repeats} runs")
        for name, fn in jobs.items():
            print(f"{name:32s} {timed(fn, args.repeats):8.3f} s")
    sys.stdout.flush()


if __name__ == "__main__":
    main()
