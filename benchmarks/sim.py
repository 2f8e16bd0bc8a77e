"""Benchmark of the sim stage (prints figures; not a test).

Targets on 2 cores with the default config (160x120 camera at 5 Hz):
- the whole factorial suite of one planner (144 + unlabelled episodes in
  batched jobs, one per target x reference primitive, two jobs at a time) in
  <= 5 min;
- one episode within 1.5x of its floor, floor = frames x (per-frame sensing:
  segmentation render + reference projection + RLE) + physics (steps x one
  step with the plant's damping/buoyancy/tether forces, no controller, no
  navigation, no mission logic);
- rescoring every frozen episode under every named setting in <= 2 s.

Measured here: per episode (one of each reference primitive by default,
executing the reference primitive) wall time, simulated time, frames, the floor
and the wall/floor ratio; the start-up of one `python -m coralplan.sim
episode` process (imports, scene compile, renderer); the projected suite time
((start-up x jobs + mean episode x episodes) / 2 parallel jobs, per planner and
for every planner of `sim.planners`); and rescoring time of
the logs written (extrapolated to the full suite). Timings under CPU contention
are unreliable: run it on an idle machine; `--clock cpu` measures process CPU
time instead of wall time (steadier when other jobs share the cores).

With `--tether-sweep 0,0.5,1,2` it instead runs one episode per reference
primitive for each tether pull (N; `sim.tether.pull_n` is an assumption) and
prints orbit sweep, patch hold fraction at each setting's tolerance, survey span,
termination and thruster saturation per pull: the assumption's effect.

Usage: `.venv/bin/python benchmarks/sim.py [--configfile config/ci.yaml]
[--per-primitive 1] [--logs-dir results/sim/<planner>/episodes]
[--tether-sweep 0,0.5,1,2]`.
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

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
from coralplan.workflow import load_config  # noqa: E402

os.environ.setdefault("MUJOCO_GL", "egl")
CLOCK = time.perf_counter  # --clock cpu: time.process_time


def _plan(primitive: str) -> dict:
    return dict(raw_text="", primitive=primitive, view=None, priority=None, task_type=None,
                accepted=True, n_fields=3, executable=True)  # fmt: skip


def sensing_time(pool, target: str, n: int = 30) -> float:
    """Mean seconds of one logged frame's sensing (segmentation + projection + RLE)."""
    from coralplan.scoring.masks import rle_encode

    t0 = CLOCK()
    for _ in range(n):
        rle_encode(pool.observed_mask(target))
        rle_encode(pool.reference_mask(target))
    return (CLOCK() - t0) / n


def physics_step_time(pool, n: int = 2000) -> float:
    t0 = CLOCK()
    for _ in range(n):
        pool.vehicle.apply_forces(pool.data)
        pool.mj.mj_step(pool.model, pool.data)
    return (CLOCK() - t0) / n


def _coverage_figures(df, meta, config) -> str:
    from coralplan.scoring import metrics

    ev = df[df["post_transient"] & df["valid"]]
    prim = meta["executed_primitive"]
    if prim == "orbit":
        return f"sweep {metrics.orbit_span_deg(ev['azimuth_deg']):6.1f} deg"
    if prim == "survey":
        return f"span {metrics.survey_span_m(ev['survey_s_m']):5.2f} m"
    sc = config["scoring"]
    holds = [
        metrics.patch_hold_fraction(
            ev["distance_m"], sc["patch_standoff_m"], s["patch_tolerance_m"]
        )
        for s in sc["settings"].values()
    ]
    return "hold " + "/".join(f"{h:.2f}" for h in holds) + " (" + "/".join(sc["settings"]) + ")"


def tether_sweep(config: dict, rows: list[dict], pulls: list[float]) -> None:
    """Effect of the assumed tether pull on each primitive's coverage measure."""
    from coralplan.sim.episode import PoolSim, run_episode

    for pull in pulls:
        sim = {**config["sim"], "tether": {**config["sim"]["tether"], "pull_n": pull}}
        pool = PoolSim(sim)
        try:
            for row in rows:
                df, meta = run_episode(pool, row, _plan(row["reference_primitive"]), "bench")
                sat = meta["thruster_saturation"]["fraction"]
                print(f"pull {pull:4.1f} N  {row['episode_id']:34s} {meta['termination']:9s} "
                      f"t_end {meta['t_end_s']:5.1f} s  sat {sat:5.3f}  "
                      f"{_coverage_figures(df, meta, config)}")  # fmt: skip
        finally:
            pool.close()


def startup_time(config: dict, tmp: Path, row: dict) -> float:
    """Wall time of one episode process minus its in-process episode time."""
    from coralplan import io
    from coralplan.sim import manifest, scene

    io.write_text(tmp / "scene.xml", scene.build_mjcf(config["sim"]))
    man = manifest.build_manifest(config["sim"])
    io.write_parquet(tmp / "manifest.parquet", man)
    import pandas as pd

    plans = pd.DataFrame([{"episode_id": row["episode_id"], **_plan(row["reference_primitive"])}])
    io.write_parquet(tmp / "plans.parquet", plans)
    cfg = json.dumps({"threads_per_job": 1, "sim": config["sim"]})
    cmd = [sys.executable, "-m", "coralplan.sim", "episode", "--config-json", cfg,
           "--manifest", str(tmp / "manifest.parquet"), "--scene", str(tmp / "scene.xml"),
           "--plans", str(tmp / "plans.parquet"), "--episode", row["episode_id"],
           "--planner", "bench", "--out", str(tmp / "proc.parquet")]  # fmt: skip
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True, cwd=REPO)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--configfile", default=None, help="override file, e.g. config/ci.yaml")
    ap.add_argument("--per-primitive", type=int, default=1, help="episodes per reference primitive")
    ap.add_argument("--logs-dir", default=None, help="rescore these frozen logs instead")
    ap.add_argument("--tether-sweep", default=None, help="comma-separated tether pulls (N)")
    ap.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                    help="time episodes and their floor in wall or process CPU time")  # fmt: skip
    args = ap.parse_args()
    global CLOCK
    CLOCK = time.process_time if args.clock == "cpu" else time.perf_counter
    from coralplan.runtime import pin_threads

    pin_threads(1)
    from coralplan import io
    from coralplan.scoring import rescore
    from coralplan.scoring.metrics import Criteria
    from coralplan.sim import manifest
    from coralplan.sim.episode import PoolSim, initial_frame, log_table, run_episode

    config = load_config(args.configfile)
    sim = config["sim"]
    man = manifest.build_manifest(sim)
    n_suite = len(man)
    lab = man[man["labelled"]]
    rows = [
        r
        for prim in sim["primitives"]
        for r in lab[lab["reference_primitive"] == prim].head(args.per_primitive).to_dict("records")
    ]
    if args.tether_sweep:
        tether_sweep(config, rows, [float(v) for v in args.tether_sweep.split(",")])
        return
    c = sim["camera"]
    print(f"camera {c['width']}x{c['height']} @ {c['rate_hz']} Hz; suite {n_suite} episodes")

    tmp = Path(tempfile.mkdtemp(prefix="sim_bench_"))
    pool = PoolSim(sim)
    initial_frame(pool, rows[0])
    sense = sensing_time(pool, rows[0]["target"])
    step = physics_step_time(pool)
    print(f"per-frame sensing {sense * 1e3:.2f} ms; physics step {step * 1e6:.1f} us")

    walls, logs = [], []
    print(f"{'episode':34s} {'sim s':>6s} {'frames':>6s} {'wall s':>7s} {'floor s':>7s} "
          f"{'wall/floor':>10s} {'sim/wall':>8s}")  # fmt: skip
    for row in rows:
        t0 = CLOCK()
        df, meta = run_episode(pool, row, _plan(row["reference_primitive"]), "bench")
        wall = CLOCK() - t0
        floor = len(df) * sense + meta["physics_steps"] * step
        walls.append(wall)
        path = tmp / f"{row['episode_id']}.parquet"
        io.write_parquet(path, log_table(df), metadata={"episode": meta})
        logs.append(path)
        print(f"{row['episode_id']:34s} {meta['sim_time_s']:6.1f} {len(df):6d} {wall:7.2f} "
              f"{floor:7.2f} {wall / floor:10.2f} {meta['sim_time_s'] / wall:8.1f}")  # fmt: skip
    pool.close()

    start = max(startup_time(config, tmp, rows[0]) - float(np.mean(walls[:1])), 0.0)
    # Jobs of rules sim_episode_batch (planner x target x reference primitive) and
    # sim_episode (unlabelled recordings), per planner.
    n_jobs = len(sim["targets"]) * len(sim["primitives"]) + int((~man["labelled"]).sum())
    per_planner = (start * n_jobs + float(np.mean(walls)) * n_suite) / 2
    one_each = (start + float(np.mean(walls))) * n_suite / 2
    n_planners = len(sim["planners"])
    print(f"episode process start-up ~{start:.2f} s; projected suite per planner (2 jobs at a "
          f"time): {per_planner:.0f} s in {n_jobs} batched jobs (target <= 300 s; "
          f"{one_each:.0f} s with one job per episode); {n_planners} planners: "
          f"{per_planner * n_planners:.0f} s")  # fmt: skip

    log_paths = sorted(Path(args.logs_dir).glob("*.parquet")) if args.logs_dir else logs
    t0 = time.perf_counter()
    eps, _ = rescore.split_labelled(rescore.load_episode(p) for p in log_paths)
    for setting in config["scoring"]["settings"]:
        rescore.score_all(eps, Criteria.from_config(config["scoring"], setting))
    t_rescore = time.perf_counter() - t0
    scale = 1.0 if args.logs_dir else n_suite / len(log_paths)
    print(f"rescoring {len(log_paths)} logs x {len(config['scoring']['settings'])} settings: "
          f"{t_rescore:.3f} s -> {t_rescore * scale:.2f} s for the suite (target <= 2 s)")  # fmt: skip


if __name__ == "__main__":
    main()
