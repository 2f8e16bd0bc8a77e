"""Benchmark of the tank's effect on orbits: completion against a target's wall distance.

Prints figures; not a test. First the default layout's clearances (each target's
distance to the nearest wall and to the nearest other colony, centre to
centre), then a sweep: one target (`--target`, default T1) is moved
perpendicular to its nearest wall so its centre lies `d` m from it, the other
colonies stay where the layout puts them (`--alone` removes them, isolating the
wall), and `--seeds` orbit episodes per distance execute orbit (the reference
primitive, as the executor-only cohort does) in clear water under ambient light.
Per distance: the mapper's commanded arc (after cutting it at walls/colonies),
the scored sweep (deg) min / median / max over the seeds, and how many pass the
main orbit criterion (>= scoring.orbit_min_span_deg, 150 deg by default) and
target keeping.

Usage: `.venv/bin/python benchmarks/wall_distance.py [--configfile config/ci.yaml]
[--target T1] [--distances 0.8 1.0 ...] [--seeds 3] [--alone]`.
"""

from __future__ import annotations

import argparse
import copy
import os
import re
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
from coralplan.workflow import load_config  # noqa: E402

os.environ.setdefault("MUJOCO_GL", "egl")

DEFAULT_DISTANCES = (0.8, 1.0, 1.2, 1.4, 1.6, 1.8, 2.0, 2.4, 2.8)


def wall_distances(sim: dict, x: float, y: float) -> dict[str, float]:
    hl, hw = sim["pool"]["length_m"] / 2, sim["pool"]["width_m"] / 2
    return {"x-": x + hl, "x+": hl - x, "y-": y + hw, "y+": hw - y}


def moved(sim: dict, target: str, wall: str, d: float) -> list[float]:
    """The target's [x, y, yaw] with its centre `d` m from `wall`, the other coordinate kept."""
    x, y, yaw = sim["layout"]["targets"][target]
    hl, hw = sim["pool"]["length_m"] / 2, sim["pool"]["width_m"] / 2
    pos = {"x-": (-hl + d, y), "x+": (hl - d, y), "y-": (x, -hw + d), "y+": (x, hw - d)}[wall]
    return [float(pos[0]), float(pos[1]), float(yaw)]


def print_layout(sim: dict) -> None:
    from coralplan.world import corals

    targets = sim["layout"]["targets"]
    print(f"layout {sim['layout']['id']}: {sim['layout'].get('rationale', '')}")
    print(f"{'target':6s} {'form':11s} {'height m':>8s} {'radius m':>8s} {'x':>6s} {'y':>6s} "
          f"{'wall':>4s} {'to wall m':>9s} {'nearest colony':>14s} {'m':>5s}")  # fmt: skip
    for tid, (x, y, _) in targets.items():
        walls = wall_distances(sim, x, y)
        wall = min(walls, key=walls.get)
        others = {o: np.hypot(x - ox, y - oy) for o, (ox, oy, _) in targets.items() if o != tid}
        near = min(others, key=others.get) if others else "-"
        colony = corals.POOL_TARGETS[tid]
        print(f"{tid:6s} {colony.growth_form:11s} {colony.height:8.3f} "
              f"{colony.footprint_radius:8.3f} {x:6.2f} {y:6.2f} {wall:>4s} {walls[wall]:9.2f} "
              f"{near:>14s} {others.get(near, float('nan')):5.2f}")  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--configfile", default=None, help="override file, e.g. config/ci.yaml")
    ap.add_argument("--target", default="T1")
    ap.add_argument("--distances", type=float, nargs="+", default=list(DEFAULT_DISTANCES))
    ap.add_argument("--seeds", type=int, default=3, help="orbit episodes (start jitters) per d")
    ap.add_argument("--alone", action="store_true", help="remove the other colonies")
    args = ap.parse_args()
    from coralplan.runtime import pin_threads

    pin_threads(1)
    from coralplan.scoring import metrics
    from coralplan.sim import manifest
    from coralplan.sim.episode import PoolSim, run_episode
    from coralplan.sim.plans import reference_plans

    config = load_config(args.configfile)
    base = config["sim"]
    print_layout(base)
    if args.target not in base["layout"]["targets"]:
        raise SystemExit(f"--target {args.target}: not in sim.layout.targets")
    x, y, _ = base["layout"]["targets"][args.target]
    walls = wall_distances(base, x, y)
    wall = min(walls, key=walls.get)
    crit = metrics.Criteria.from_config(config["scoring"])
    others = "removed" if args.alone else "kept"
    print(f"\nsweep: {args.target} moved perpendicular to wall {wall} (layout: "
          f"{walls[wall]:.2f} m), other colonies {others}; {args.seeds} orbit episodes per "
          f"distance, clear water, ambient light; pass = sweep >= "
          f"{crit.orbit_min_span_deg:g} deg and K >= {crit.keeping_threshold:g}")  # fmt: skip
    print(f"{'wall d m':>8s} {'arc cmd deg':>11s} {'sweep min':>9s} {'median':>7s} "
          f"{'max':>7s} {'K min':>6s} {'pass':>6s} {'wall s':>7s}")  # fmt: skip

    for d in args.distances:
        sim = copy.deepcopy(base)
        sim["layout"]["targets"][args.target] = moved(base, args.target, wall, d)
        if args.alone:
            sim["layout"]["targets"] = {args.target: sim["layout"]["targets"][args.target]}
        sim["targets"], sim["turbidity"], sim["lighting"] = [args.target], ["clear"], ["ambient"]
        sim["primitives"], sim["unlabelled"] = ["orbit"], {"count": 0}
        row = manifest.build_manifest(sim).iloc[0].to_dict()
        plan = reference_plans(manifest.build_manifest(sim)).iloc[0].to_dict()
        pool = PoolSim(sim)
        sweeps, ks, arcs, passed = [], [], [], 0
        t0 = time.perf_counter()
        try:
            for seed in range(args.seeds):
                # Distinct start jitters, the same for every distance.
                row_s = {**row, "seed": int(np.random.default_rng([base["seed"], 9, seed])
                                             .integers(2**31))}  # fmt: skip
                frames, meta = run_episode(pool, row_s, plan, "wall_distance")
                score = metrics.score_episode(frames, meta, crit)
                sweeps.append(score["coverage_measure"])
                ks.append(score["K"])
                passed += int(score["O"])
                cut = [re.search(r"cut to (\d+) deg", n) for n in meta["mapper_notes"]]
                cut = [float(c.group(1)) for c in cut if c]
                arcs.append(cut[0] if cut else float(sim["mapper"]["orbit"]["arc_deg"]))
        finally:
            pool.close()
        wall_s = time.perf_counter() - t0
        print(f"{d:8.2f} {np.median(arcs):11.0f} {min(sweeps):9.1f} {np.median(sweeps):7.1f} "
              f"{max(sweeps):7.1f} {min(ks):6.3f} {passed:>3d}/{args.seeds:<2d} {wall_s:7.1f}")  # fmt: skip


if __name__ == "__main__":
    main()
