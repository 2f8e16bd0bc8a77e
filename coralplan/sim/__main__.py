"""Entry points of the sim stage: `python -m coralplan.sim <command> ...`.

Every command but `plans` takes the config values its job reads as JSON
(`--config-json`, built by coralplan.sim.targets), so a job never re-reads
config files; `plans` reads only its planner's spec and inference options.

  scene      write the MJCF pool scene
  manifest   write the episode manifest (+ the list of unlabelled recordings)
  frames     render the initial on-board frame of every episode (PNG)
  plans      run one planner on all initial frames + task texts, parse the plans
             (kind reference: the manifest's reference primitives, coralplan.sim.plans)
  episode    execute one episode and write its frozen log
  episodes   execute a batch of episodes in one process, one frozen log each

The frozen logs are scored by the scoring stage (`python -m coralplan.scoring`).
"""

from __future__ import annotations

import logging
import sys
import time
from pathlib import Path

import cv2

from coralplan.commands import Commands, json_object, threads
from coralplan.io import atomic_path, read_parquet, write_parquet, write_text
from coralplan.planner.api import load_planner
from coralplan.runtime import pin_threads
from coralplan.sim import plans as plan_mod
from coralplan.sim.episode import PoolSim, initial_frame, log_table, plain, run_episode
from coralplan.sim.manifest import build_manifest
from coralplan.sim.scene import build_mjcf

log = logging.getLogger("coralplan.sim")


def cmd_scene(args) -> None:
    write_text(args.out, build_mjcf(args.config["sim"]))


def cmd_manifest(args) -> None:
    df = build_manifest(args.config["sim"])
    write_parquet(args.out, df, metadata={"manifest": {"n": len(df)}})
    log.info("%d episodes (%d labelled)", len(df), int(df["labelled"].sum()))


def cmd_frames(args) -> None:
    config = args.config
    man = read_parquet(args.manifest)
    pool = PoolSim(config["sim"], Path(args.scene).read_text(encoding="utf-8"))
    out = Path(args.out_dir)
    try:
        for row in man.to_dict("records"):
            img = initial_frame(pool, row)
            with atomic_path(out / f"{row['episode_id']}.png", suffix=".png") as tmp:
                if not cv2.imwrite(str(tmp), img[..., ::-1]):
                    raise OSError(f"could not write frame of episode {row['episode_id']}")
    finally:
        pool.close()
    log.info("%d initial frames in %s", len(man), out)


def cmd_plans(args) -> None:
    spec = args.spec_json
    if spec["kind"] == plan_mod.KIND:  # executor-only cohort: no model, no frames
        plans = plan_mod.reference_plans(read_parquet(args.manifest))
        write_parquet(args.out, plans, metadata={"planner": spec})
        log.info("%s: %d reference plans, %d executable", spec["name"], len(plans),
                 int(plans.executable.sum()))  # fmt: skip
        return
    infer = args.infer_json
    planner = load_planner(
        spec,
        args.base_dir,
        args.adapters_dir,
        **infer,
    )

    pin_threads(threads(args))  # torch may be imported now
    plans = plan_mod.run_planner(planner, read_parquet(args.manifest), args.frames_dir)
    write_parquet(args.out, plans, metadata={"planner": spec})
    log.info("%s: %d plans, %d executable", spec["name"], len(plans), int(plans.executable.sum()))


def run_episodes(config: dict, args, episode_ids: list[str], outs: list[str]) -> None:
    """Execute episodes one after another in one compiled pool, one frozen log each.

    Every episode starts from `PoolSim.reset` and its own lighting, so a log does
    not depend on which episodes ran before it in the same process (tested);
    batching only saves the process start-up and the scene compile.
    """
    man = read_parquet(args.manifest).set_index("episode_id", drop=False)
    plans = read_parquet(args.plans).set_index("episode_id", drop=False)
    for eid in episode_ids:
        if eid not in man.index:
            raise KeyError(f"episode {eid!r} not in {args.manifest}")
        if eid not in plans.index:
            raise KeyError(f"no plan for episode {eid!r} in {args.plans}")
    pool = PoolSim(config["sim"], Path(args.scene).read_text(encoding="utf-8"))
    try:
        for eid, out in zip(episode_ids, outs, strict=True):
            t0 = time.perf_counter()
            df, meta = run_episode(
                pool, plain(man.loc[eid].to_dict()), plain(plans.loc[eid].to_dict()), args.planner
            )
            write_parquet(out, log_table(df), metadata={"episode": meta})
            log.info(
                "%s: executed %s, %d frames, %.1f s simulated in %.2f s",
                eid, meta["executed_primitive"], len(df), meta["sim_time_s"],
                time.perf_counter() - t0,
            )  # fmt: skip
    finally:
        pool.close()


def cmd_episode(args) -> None:
    config = args.config
    run_episodes(config, args, [args.episode], [args.out])


def cmd_episodes(args) -> None:
    """A batch of episodes (one planner, one target, one reference primitive)."""
    config = args.config
    ids = list(args.episodes)
    if len(set(ids)) != len(ids):
        raise ValueError(f"--episodes repeats an episode: {ids}")
    run_episodes(config, args, ids, [str(Path(args.out_dir) / f"{e}.parquet") for e in ids])


COMMANDS = Commands("sim")
COMMANDS.add("scene", cmd_scene, config=True, required=("out",))
COMMANDS.add("manifest", cmd_manifest, config=True, required=("out",))
COMMANDS.add("frames", cmd_frames, config=True, required=("manifest", "scene", "out-dir"))
command = COMMANDS.add(
    "plans",
    cmd_plans,
    required=("manifest", "frames-dir", "base-dir", "adapters-dir", "out"),
)
command.add_argument("--spec-json", type=json_object, required=True)
command.add_argument("--infer-json", type=json_object, required=True)
COMMANDS.add(
    "episode",
    cmd_episode,
    config=True,
    required=("manifest", "scene", "plans", "episode", "planner", "out"),
)
COMMANDS.add(
    "episodes",
    cmd_episodes,
    config=True,
    required=("manifest", "scene", "plans", "planner", "out-dir"),
    many=("episodes",),
)
main = COMMANDS.main

if __name__ == "__main__":
    sys.exit(main())
