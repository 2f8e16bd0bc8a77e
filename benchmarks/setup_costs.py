"""Costs the batched sim, hardware and data jobs repeat per frame, per recording or per
file, each beside the way it was done before (prints figures; not a test).

    python benchmarks/setup_costs.py [--pools 6] [--frames 200] [--files 2000] [--clock cpu]

- reference-mask majority vote (`world.camera._majority`, every logged frame of
  every episode and merge) against the block sum over two strided axes it replaced,
  on a real supersampled mask; checks both give the same mask;
- the observed mask (every logged frame): the segmentation render's (H, W, 2) id
  image and `np.isin` against a lookup table per segment
  (`SharedContextRenderer.instance_mask`); checks both give the same mask;
- one pool and its first rendered frame per recording (the hardware twin compiles
  a perturbed pool per pair): a new `mujoco.Renderer` (its own OpenGL context)
  against `sim.episode.shared_context_renderer` (one context per process), and
  the scene text (`sim.scene.build_mjcf`) with the coral assets formatted afresh
  against kept per colony; checks the frames are the same bytes;
- `io.atomic_path` in a folder already holding N files (the data stage writes
  2,674 images into one): a scan for stale partials per file against one per
  folder (`io.remove_folder_partials`);
- `hardware.logformat.write_motive_csv` of one 30 s take at 100 Hz.

`--clock cpu` uses process CPU time (steadier on a shared machine; the software
rasteriser's threads count too). Figures from a loaded machine are relative only.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("LP_NUM_THREADS", "1")
CLOCK = time.perf_counter


def per_call(fn, n: int) -> float:
    fn()
    t0 = CLOCK()
    for _ in range(n):
        fn()
    return (CLOCK() - t0) / n


def majority(sim: dict, frames: int) -> None:
    from coralplan.sim.episode import PoolSim
    from coralplan.world import camera

    pool = PoolSim(sim)
    try:
        target = next(iter(pool.targets))
        pool.reset(target, pool.start_camera(target, 1))
        pos, xmat = pool.camera_pose()
        f = int(sim["camera"]["ref_supersample"])
        kk = np.array(pool.k, float)  # as camera.project_camera_triangles scales it
        kk[0, 0] *= f
        kk[1, 1] *= f
        kk[:2, 2] = (kk[:2, 2] + 0.5) * f - 0.5
        tri = camera.world_to_camera(pool.targets[target].triangles_world, pos, xmat)
        big = camera._fill(tri, kk, (pool.shape[0] * f, pool.shape[1] * f))
    finally:
        pool.close()
    h, w = pool.shape

    def block_sum():
        return big.reshape(h, f, w, f).sum(axis=(1, 3), dtype=np.uint16) * 2 >= f * f

    assert np.array_equal(block_sum(), camera._majority(big, f)), "the votes differ"
    old, new = per_call(block_sum, frames), per_call(lambda: camera._majority(big, f), frames)
    print(f"majority vote {w * f}x{h * f} -> {w}x{h}: block sum {old * 1e3:.2f} ms, "
          f"two passes {new * 1e3:.2f} ms per frame (same mask)")  # fmt: skip


def observed(sim: dict, frames: int) -> None:
    from coralplan.sim.episode import PoolSim, segmentation_mask

    pool = PoolSim(sim)
    try:
        target = next(iter(pool.targets))
        pool.reset(target, pool.start_camera(target, 1))
        r, ids = pool.renderer, pool.targets[target].geom_ids

        def id_image():
            r.enable_segmentation_rendering()
            r.update_scene(pool.data, camera=pool.cam_id)
            seg = r.render()
            r.disable_segmentation_rendering()
            return segmentation_mask(seg, ids)

        assert np.array_equal(id_image(), pool.observed_mask(target)), "the masks differ"
        old = per_call(id_image, frames)
        new = per_call(lambda: pool.observed_mask(target), frames)
    finally:
        pool.close()
    print(f"observed mask: id image + np.isin {old * 1e3:.2f} ms, segment lookup table "
          f"{new * 1e3:.2f} ms per frame (same mask)")  # fmt: skip


def pools(sim: dict, n: int) -> None:
    import mujoco

    from coralplan.sim import episode, scene
    from coralplan.world import corals

    def frame(renderer_of) -> tuple[float, bytes]:
        t0 = CLOCK()
        pool = episode.PoolSim(sim)
        pool._renderer = renderer_of(pool)
        target = next(iter(pool.targets))
        pool.reset(target, pool.start_camera(target, 1))
        rgb = pool.render_rgb(sim["turbidity"][0]).tobytes()
        pool.close()
        return CLOCK() - t0, rgb

    fresh = [frame(lambda p: mujoco.Renderer(p.model, *p.shape)) for _ in range(n)]
    shared = [frame(lambda p: episode.shared_context_renderer(p.model, *p.shape)) for _ in range(n)]
    assert len({rgb for _, rgb in fresh + shared}) == 1, "the frames differ"
    print(f"pool + first frame, {n} pools: own OpenGL context "
          f"{np.mean([t for t, _ in fresh]):.3f} s, shared context "
          f"{np.mean([t for t, _ in shared[1:]]):.3f} s per pool (same frame bytes)")  # fmt: skip

    colonies = [c for c, _, _ in scene.target_bodies(sim).values()]

    def uncached():
        for c in colonies:
            for key in [k for k in c._cache if isinstance(k, tuple)]:
                del c._cache[key]
        return scene.build_mjcf(sim)

    text = scene.build_mjcf(sim)
    assert uncached() == text
    old, new = per_call(uncached, 5), per_call(lambda: scene.build_mjcf(sim), 5)
    print(f"build_mjcf: assets formatted {old:.3f} s, kept per colony {new:.3f} s per pool "
          f"({len(corals.POOL_TARGETS)} colonies)")  # fmt: skip


def partials(n: int) -> None:
    from coralplan.io import atomic_path, remove_folder_partials

    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for i in range(n):
            (folder / f"{i:06d}.png").write_bytes(b"x")
        dest = folder / "new.png"

        def write(clean: bool):
            with atomic_path(dest, ".png", clean=clean) as path:
                path.write_bytes(b"y")

        each = per_call(lambda: write(True), 200)
        once = per_call(lambda: write(False), 200) + per_call(
            lambda: remove_folder_partials(folder), 5) / n  # fmt: skip
    print(f"atomic_path in a folder of {n} files: scanning for partials per file "
          f"{each * 1e3:.2f} ms, once per folder {once * 1e3:.2f} ms a file")  # fmt: skip


def motive_csv() -> None:
    from coralplan.hardware.logformat import write_motive_csv

    rng = np.random.default_rng(0)
    t = np.arange(3000) / 100.0
    bodies = {name: (rng.normal(size=(3000, 4)), rng.normal(size=(3000, 3)))
              for name in ("rov", "target")}  # fmt: skip
    bodies["rov"][1][::50] = np.nan
    with tempfile.TemporaryDirectory() as tmp:
        sec = per_call(lambda: write_motive_csv(Path(tmp) / "m.csv", "take", 100.0, t, bodies), 3)
    print(f"write_motive_csv, 3000 samples x 2 bodies: {sec:.3f} s a recording")


def main() -> None:
    global CLOCK
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--configfile", nargs="*", default=[])
    parser.add_argument("--pools", type=int, default=6)
    parser.add_argument("--frames", type=int, default=200)
    parser.add_argument("--files", type=int, default=2000)
    parser.add_argument("--clock", choices=("wall", "cpu"), default="wall")
    args = parser.parse_args()
    if args.clock == "cpu":
        CLOCK = time.process_time
    from coralplan.runtime import pin_threads
    from coralplan.workflow import load_config

    pin_threads(1)
    sim = load_config(*args.configfile)["sim"]
    majority(sim, args.frames)
    observed(sim, args.frames)
    pools(sim, args.pools)
    partials(args.files)
    motive_csv()


if __name__ == "__main__":
    main()
