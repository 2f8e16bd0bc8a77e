"""Benchmark: the whole data stage (records, splits, dHash) on a config (prints figures).

Target on 2 cores: <= 2 min for the embedded default. Runs the same commands
as the rules, in a temporary folder. Usage:
`.venv/bin/python benchmarks/data_stage.py [--configfile config/ci.yaml]`.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from coralplan.workflow import load_config


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--configfile", action="append", default=[])
    args = parser.parse_args()
    data_cfg = json.dumps(load_config(*args.configfile)["data"])
    env = dict(os.environ, MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        steps = {
            "records": ["records", "--config-json", data_cfg, "--out-dir", str(out)],
            "splits": [
                "splits",
                "--records",
                str(out / "records.parquet"),
                "--config-json",
                data_cfg,
                "--out-dir",
                str(out),
            ],
            "dhash": [
                "dhash",
                "--data-root",
                str(out),
                "--splits-dir",
                str(out / "splits"),
                "--config-json",
                data_cfg,
                "--out-dir",
                str(out),
            ],
        }
        total = 0.0
        for name, argv in steps.items():
            start = time.perf_counter()
            subprocess.run(
                [sys.executable, "-m", "coralplan.data", *argv],
                check=True,
                env=env,
                capture_output=True,
            )
            elapsed = time.perf_counter() - start
            total += elapsed
            print(f"{name:8s} {elapsed:7.1f} s")
        n_images = len(list((out / "images").glob("*.png")))
        print(f"images   {n_images}")
        print(f"total    {total:7.1f} s (target <= 120 s on 2 cores for the default config)")


if __name__ == "__main__":
    main()
