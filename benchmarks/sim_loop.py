"""Benchmark of the simulator's physics/control loop alone (prints figures; not a test).

`run_mission` with a no-op frame hook (no rendering, masks or logging): process
CPU seconds per physics step (plant forces, MuJoCo step, navigation samples and,
every control tick, controller, thrusters and current), for the first
`--per-primitive` labelled episodes of each reference primitive, each flying its
reference primitive. Every episode batch and the twin's jobs pay this per step;
compare two versions of the code by running it under each one's PYTHONPATH,
interleaved (`PYTHONPATH=/other/tree .venv/bin/python benchmarks/sim_loop.py`).

Usage: `.venv/bin/python benchmarks/sim_loop.py [--configfile config/ci.yaml]
[--per-primitive 2]`.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
if str(REPO) not in sys.path and not os.environ.get("PYTHONPATH"):
    sys.path.insert(0, str(REPO))
from coralplan.workflow import load_config  # noqa: E402

os.environ.setdefault("MUJOCO_GL", "egl")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--configfile", default=None, help="override file, e.g. config/ci.yaml")
    ap.add_argument("--per-primitive", type=int, default=2, help="episodes per reference primitive")
    args = ap.parse_args()
    from coralplan.runtime import pin_threads

    pin_threads(1)
    from coralplan.sim import manifest
    from coralplan.sim.episode import Hooks, PoolSim, disturbances, plain, run_mission

    sim = load_config(args.configfile)["sim"]
    man = manifest.build_manifest(sim)
    lab = man[man["labelled"]]
    pool = PoolSim(sim)
    total_s = total_steps = 0
    for prim in sim["primitives"]:
        rows = lab[lab["reference_primitive"] == prim].head(args.per_primitive)
        cpu = steps = 0
        for row in rows.to_dict("records"):
            row = plain(row)
            tid, seed = row["target"], int(row["seed"])
            cam_start = pool.start_camera(tid, seed)
            pool.reset(tid, cam_start)
            traj = pool.mapper(tid).plan(prim, pool.targets[tid].pose, cam_start)
            nav, current, tether = disturbances(sim, seed)
            pool.vehicle.tether = tether
            t0 = time.process_time()
            mission = run_mission(pool, traj, prim, nav, current, Hooks(frame=lambda *a: None))
            cpu += time.process_time() - t0
            steps += mission.steps
        total_s, total_steps = total_s + cpu, total_steps + steps
        print(f"{prim:7s} {len(rows)} episodes, {steps} steps: {cpu:.2f} s CPU, "
              f"{1e6 * cpu / max(1, steps):.1f} us/step")  # fmt: skip
    print(f"all     {total_steps} steps: {1e6 * total_s / max(1, total_steps):.1f} us/step")
    pool.close()


if __name__ == "__main__":
    main()
