"""Benchmark of the hardware stage (prints figures; not a test).

Target on 2 cores with the default config: the 36 emulated pool-twin logs plus
their merge in <= 4 min (two jobs at a time, as the workflow runs them).

Measured here, per pair: the twin episode (plant + sensors + log writing), the
merge (read, time sync, projection of the reference masks, Parquet), frames
and mocap samples; then the projected stage time (the frames and batched plans
jobs, then one batched twin job and one batched merge job over every pair:
2 start-ups + (mean twin + mean merge) x pairs; the counterparts' job runs on the
other core)
and the paired scoring of what was written.
The planner is the configured one unless `--planner keyword` (no trained
adapter needed). Timings under CPU contention are meaningless: run it on an
idle machine.

Usage: `.venv/bin/python benchmarks/hardware.py [--configfile config/ci.yaml]
[--pairs N] [--planner keyword]`.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
from coralplan.workflow import load_config, validate_config  # noqa: E402

os.environ.setdefault("MUJOCO_GL", "egl")


def startup_s() -> float:
    """Start-up of one `python -m coralplan.hardware` process (imports only)."""
    t0 = time.perf_counter()
    cmd = [sys.executable, "-c", "import coralplan.hardware.twin, coralplan.hardware.merge, "
           "coralplan.sim.episode, mujoco, cv2"]  # fmt: skip
    subprocess.run(cmd, check=True, cwd=REPO)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--configfile", default=None)
    ap.add_argument("--pairs", type=int, default=None, help="first N pairs only")
    ap.add_argument("--planner", choices=["configured", "keyword"], default="configured")
    args = ap.parse_args()
    config = load_config(args.configfile)
    if args.planner == "keyword":
        config["sim"]["planners"] = [{"name": "keyword", "kind": "keyword"}]
        config["hardware"]["planner"] = None
        validate_config(config)
    os.environ["OMP_NUM_THREADS"] = str(config["threads_per_job"])

    from coralplan import layout
    from coralplan.hardware import targets, twin
    from coralplan.hardware.merge import MergeSettings, merge_folder
    from coralplan.hardware.paired import score_pairs
    from coralplan.planner import targets as planner_targets
    from coralplan.scoring.metrics import Criteria

    manifest = targets.pair_manifest(config)
    pair_ids = manifest["pair_id"].tolist()[: args.pairs]
    settings = MergeSettings.from_config(config)
    t_twin, t_merge, frames, samples = [], [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        hw_paths, sim_paths = [], []
        t0 = time.perf_counter()
        frame_index = twin.write_frames(config, tmp / "frames")
        t_frames = time.perf_counter() - t0
        plans = tmp / "plans.parquet"
        base, adapters = Path(planner_targets.base_dir(config)), Path(layout.ADAPTERS_DIR)
        twin.plan_all(config, tmp / "frames", plans, base, adapters, config["threads_per_job"])
        t_plans = time.perf_counter() - t0 - t_frames
        print(f"{len(frame_index)} initial frames {t_frames:.2f} s, batched plans {t_plans:.2f} s")
        for pid in pair_ids:
            folder = tmp / "logs" / f"hw-{pid}"
            t0 = time.perf_counter()
            twin.emulate_pair(config, pid, folder, plans)
            t1 = time.perf_counter()
            out = tmp / "episodes" / f"hw-{pid}.parquet"
            report = merge_folder(folder, out, tmp / "merge" / f"{pid}.json", settings)
            t2 = time.perf_counter()
            sim_out = tmp / "sim" / f"simhw-{pid}.parquet"
            twin.simulate_counterpart(config, pid, sim_out, plans)
            t_twin.append(t1 - t0)
            t_merge.append(t2 - t1)
            frames.append(report["n_frames"])
            n_mocap = sum(1 for _ in open(folder / "mocap.csv", encoding="utf-8")) - 7
            samples.append(n_mocap)
            hw_paths.append(out)
            sim_paths.append(sim_out)
            print(f"{pid}: twin {t1 - t0:6.2f} s  merge {t2 - t1:5.2f} s  frames "
                  f"{report['n_frames']:4d} (valid {report['n_valid']})  mocap samples {n_mocap}")  # fmt: skip
        sub = manifest[manifest["pair_id"].isin(pair_ids)]
        t0 = time.perf_counter()
        score_pairs(sub, hw_paths, sim_paths, Criteria.from_config(config["scoring"]))
        t_score = time.perf_counter() - t0
    start = startup_s()
    n_all = len(manifest)
    per = float(np.mean(t_twin)) + float(np.mean(t_merge))
    fixed = start + t_frames + start + t_plans  # one frames job (all pairs), one plans job
    print(f"pairs measured {len(pair_ids)} of {n_all}; mean frames {np.mean(frames):.0f}, "
          f"mean mocap samples {np.mean(samples):.0f}")  # fmt: skip
    print(f"mean twin {np.mean(t_twin):.2f} s, mean merge {np.mean(t_merge):.2f} s, "
          f"process start-up {start:.2f} s")  # fmt: skip
    projected = fixed + 2 * start + per * n_all  # hardware_emulate, then hardware_merge
    print(f"projected: {n_all} twin logs + merges in 2 batched jobs: {projected / 60:.2f} min "
          f"(target <= 4 min) {'OK' if projected <= 240 else 'OVER'}")  # fmt: skip
    print(f"paired scoring of {len(pair_ids)} pairs: {t_score:.2f} s")


if __name__ == "__main__":
    main()
