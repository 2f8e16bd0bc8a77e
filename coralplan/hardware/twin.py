"""The emulated pool twin, and the simulated counterparts of the pairs.

The twin stands in for the physical ROV when no real logs are configured. It is
the same MuJoCo pool and vehicle as the simulator (`coralplan.sim.episode`),
driven by the same mapper and controller and by the planner on its own camera
image, but with an independently perturbed plant and sensors, drawn per pair
from `hardware.twin`:

- plant: the simulator's BlueROV2 Heavy (`config.sim.vehicle`, the same
  published parameters) perturbed around that nominal: a vehicle mass error
  (buoyancy, i.e. displaced volume, unchanged; the controller keeps its nominal
  model), a hull damping error (linear and quadratic damping scaled), per-thruster
  gain errors, actuation latency (commands delayed by whole control ticks), a
  horizontal mean current of random direction (the Gauss-Markov fluctuation and
  the tether as in the simulator);
- sensors: the simulator's navigation model (`coralplan.sim.navigation`, the
  controller's only feedback, dropouts included) with the twin's mocap rate,
  noise and occlusion figures; the exported mocap take is that stream (occluded
  samples are blank cells); a camera-mocap clock offset (recovered
  by the merge from strobe sync events), camera timestamp jitter and corrupt
  frames, radial lens distortion applied to the image and the masks (the
  calibration file carries a small calibration error), and edge-pixel flips
  on the verified masks (annotation noise);
- the mapper instantiates the primitive from the *measured* (mocap) target and
  start poses, as on hardware.

It writes exactly the documented log format (resources/hardware/README.md); the
merge then reads it like a real log. Its results are labelled "emulated
hardware (pool twin)" everywhere. The mission runner (acceptance, time
budgets, progress-driven references) is the simulator's `run_mission`.
"""

from __future__ import annotations

import zlib
from collections import deque
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pandas as pd

from coralplan.hardware import logformat as lf
from coralplan.hardware import targets as hwt
from coralplan.hardware.bag import BagSettings, read_recording, write_recording
from coralplan.hardware.merge import MergeSettings, start_camera_in_target_frame
from coralplan.hardware.projection import world_to_mocap
from coralplan.io import atomic_path, read_parquet, write_parquet
from coralplan.planner.api import load_planner
from coralplan.planner.targets import inference_options
from coralplan.runtime import pin_threads
from coralplan.scoring.geometry import mat_to_quat, quat_to_mat
from coralplan.sim import episode as sim_episode
from coralplan.sim import scene
from coralplan.sim.episode import plain
from coralplan.sim.mapper import Pose
from coralplan.sim.navigation import MocapNavigation, dropouts, noisy_poses
from coralplan.sim.plans import run_planner
from coralplan.world import corals

SYNC_STROBES_S = (0.1, 1.1, 2.1)  # sim times of the strobe flashes seen on both clocks
SYNC_STAMP_SD_S = 0.0003  # timestamp noise of one strobe on either clock


def transient_s(config: Mapping[str, Any]) -> float:
    """The simulator's frame-selection transient (the same rule on both platforms)."""
    return float(config["sim"]["episode"]["transient_s"])


def merge_settings(config: Mapping[str, Any]):
    """Merge settings from the config: sync tolerances and the simulator's frame rules."""
    sync = config["hardware"]["sync"]
    return MergeSettings(
        sync_tolerance_s=sync["tolerance_s"],
        transient_s=transient_s(config),
        max_sync_spread_s=sync["max_spread_s"],
        ref_supersample=int(config["sim"]["camera"].get("ref_supersample", 1)),
        bag=BagSettings.from_config(config["hardware"]),
    )


def pair_row(config: Mapping[str, Any], pair_id: str) -> dict[str, Any]:
    manifest = hwt.pair_manifest(config)
    sel = manifest[manifest["pair_id"] == pair_id]
    if len(sel) != 1:
        raise KeyError(f"pair '{pair_id}' is not in the pair manifest")
    return sel.iloc[0].to_dict()


def episode_row(config: Mapping[str, Any], pair: Mapping[str, Any], episode_id: str) -> dict:
    """The sim-episode manifest row of one side of a pair (clear water, pool lighting)."""
    hw = config["hardware"]
    seed = pair.get("seed")
    if seed is None or seed != seed:  # real logs carry no seed: derive one from the pair id
        seed = zlib.crc32(str(pair["pair_id"]).encode())
    return {
        "episode_id": episode_id,
        "target": pair["target"],
        "turbidity": hw["turbidity"],
        "lighting": hw["lighting"],
        "reference_primitive": pair["reference_primitive"],
        "task_text": pair["task_text"],
        "labelled": True,
        "seed": int(seed),
    }


def planned_episodes(config: Mapping[str, Any]) -> list[tuple[str, str]]:
    """(pair id, episode id) of every episode whose plan the hardware stage predicts.

    The simulated counterparts always; the twin's episodes when it runs (a real
    recording brings its own logged planner output).
    """
    m = hwt.pair_manifest(config)
    out = [(p, e) for p, e in zip(m["pair_id"], m["sim_episode_id"], strict=True)]
    if not hwt.uses_real_logs(config):
        out += [(p, e) for p, e in zip(m["pair_id"], m["hw_episode_id"], strict=True)]
    return out


def counterpart_pool(config: Mapping[str, Any], pair: Mapping[str, Any]):
    """The simulator's pool for a pair's simulated side.

    For a real recording the start pose is the recording's measured
    target-relative start (the same initial layout, whatever the pool's mocap
    frame); for the twin both sides use the pair's seeded start pose.
    """
    pool = sim_episode.PoolSim(config["sim"])
    if hwt.uses_real_logs(config):
        settings = merge_settings(config)
        folder = hwt.log_folder(config, pair["hw_episode_id"])
        rel = start_camera_in_target_frame(read_recording(folder, settings.bag), settings)
        pose = pool.targets[pair["target"]].pose
        pool.start_camera = lambda target, seed: pose.to_world(rel)  # noqa: ARG005
    return pool


def write_frames(config: Mapping[str, Any], out_dir: Path) -> pd.DataFrame:
    """Initial on-board frame of every planned episode (PNG) and their task texts."""
    rows = []
    for pair_id, eid in planned_episodes(config):
        pair = pair_row(config, pair_id)
        row = episode_row(config, pair, eid)
        if eid == pair["sim_episode_id"]:
            pool = counterpart_pool(config, pair)
            try:
                img = sim_episode.initial_frame(pool, row)
            finally:
                pool.close()
        else:
            img = twin_initial_frame(config, pair_id)
        with atomic_path(Path(out_dir) / f"{eid}.png", suffix=".png") as tmp:
            if not cv2.imwrite(str(tmp), img[..., ::-1]):
                raise OSError(f"could not write the initial frame of {eid}")
        rows.append({"episode_id": eid, "pair_id": pair_id, "task_text": row["task_text"]})
    table = pd.DataFrame(rows)
    write_parquet(Path(out_dir) / "frames.parquet", table)
    return table


def plan_all(
    config: Mapping[str, Any], frames_dir: Path, out: Path, base_dir: Path, adapters_dir: Path
) -> pd.DataFrame:
    """One batched planner run over every initial frame (the simulator's own helper)."""
    spec = hwt.planner_spec(config)
    planner = load_planner(spec, base_dir, adapters_dir, **inference_options(config))
    pin_threads(int(config["threads_per_job"]))  # torch may be imported now
    plans = run_planner(planner, read_parquet(Path(frames_dir) / "frames.parquet"), frames_dir)
    write_parquet(out, plans, metadata={"planner": spec})
    return plans


def plan_of(plans_path: Path, episode_id: str) -> dict[str, Any]:
    plans = read_parquet(plans_path)
    sel = plans[plans["episode_id"] == episode_id]
    if len(sel) != 1:
        raise KeyError(f"no plan for episode '{episode_id}' in {plans_path}")
    return plain(sel.iloc[0].to_dict())


# ----------------------------------------------------------------- counterpart


def simulate_counterpart(
    config: Mapping[str, Any], pair_id: str, out: Path, plans_path: Path
) -> None:
    """The simulated side of a pair: the simulator's own episode runner, unchanged."""
    pair = pair_row(config, pair_id)
    row = episode_row(config, pair, pair["sim_episode_id"])
    plan = plan_of(plans_path, row["episode_id"])
    pool = counterpart_pool(config, pair)
    try:
        df, meta = sim_episode.run_episode(pool, row, plan, hwt.planner_spec(config)["name"])
    finally:
        pool.close()
    # The pair's layout: the sim layout plus this repetition's start pose.
    meta.update(layout_id=pair["layout_id"], pair_id=pair_id, repetition=int(pair["repetition"]))
    write_parquet(out, sim_episode.log_table(df), metadata={"episode": meta})


# ------------------------------------------------------------------------ twin


def draw_perturbation(twin: Mapping[str, Any], seed: int) -> dict[str, Any]:
    """One pair's plant and sensor errors (independent of the simulated side)."""
    rng = np.random.default_rng([seed, 0x7717])
    ang = rng.uniform(0, 2 * np.pi)
    speed = rng.uniform(0, twin["current_mps"])
    k1 = rng.uniform(*twin["distortion_k1"])
    return {
        "mass_factor": float(1 + twin["mass_rel_sd"] * rng.standard_normal()),
        "drag_factor": float(max(0.2, 1 + twin["drag_rel_sd"] * rng.standard_normal())),
        "thruster_gain": (1 + twin["thruster_gain_sd"] * rng.standard_normal(8)).tolist(),
        "latency_s": float(rng.uniform(*twin["latency_s"])),
        "current_mps": [float(speed * np.cos(ang)), float(speed * np.sin(ang)), 0.0],
        "clock_offset_s": float(rng.uniform(*twin["clock_offset_s"])),
        "take_start_s": float(rng.uniform(1.0, 3.0)),
        "dist_true": [k1, -k1 / 4, 0.0, 0.0, 0.0],
        "calib_error": (twin["calib_rel_sd"] * rng.standard_normal(3)).tolist(),
        "noise_seed": int(rng.integers(2**31)),
    }


def _distortion_maps(k: np.ndarray, dist: np.ndarray, shape: tuple[int, int]):
    """remap() maps from the pinhole render to the distorted image of the same K."""
    h, w = shape
    u, v = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
    pts = np.stack([u.ravel(), v.ravel()], 1).reshape(-1, 1, 2)
    und = cv2.undistortPoints(pts, k, dist, P=k).reshape(h, w, 2)
    return und[..., 0].astype(np.float32), und[..., 1].astype(np.float32)


def _noisy_mask(mask: np.ndarray, rng: np.random.Generator, flip: float) -> np.ndarray:
    """Annotation noise of a verified mask: each edge pixel flips with probability `flip`.

    Edge pixels are those whose 4-neighbourhood holds the other value. At the
    camera's low resolution a whole-pixel erosion or dilation would wipe out or
    double a thin branch, far more than an annotator at full resolution errs.
    """
    m = mask.astype(bool)
    pad = np.pad(m, 1, mode="edge")
    edge = np.zeros_like(m)
    for dy, dx in ((0, 1), (2, 1), (1, 0), (1, 2)):
        edge |= pad[dy : dy + m.shape[0], dx : dx + m.shape[1]] != m
    flips = edge & (rng.random(m.shape) < flip)
    return m ^ flips


def twin_navigation(sim: Mapping[str, Any], twin: Mapping[str, Any]) -> dict[str, Any]:
    """The simulator's navigation parameters with the twin's mocap figures."""
    return {
        **sim["navigation"],
        "rate_hz": twin["mocap_rate_hz"],
        "pos_sd_m": twin["mocap_pos_sd_m"],
        "rot_sd_deg": twin["mocap_rot_sd_deg"],
        "dropout_per_s": twin["mocap_dropout_per_s"],
        "dropout_s": twin["mocap_dropout_s"],
    }


def _noisy(pos, rot, twin, rng):
    return noisy_poses(pos, rot, twin["mocap_pos_sd_m"], twin["mocap_rot_sd_deg"], rng)


class _Twin:
    """One pair's perturbed pool, nominal vehicle and distorting camera."""

    def __init__(self, config: Mapping[str, Any], pair_id: str):
        sim = config["sim"]
        self.twin = config["hardware"]["twin"]
        self.pair = pair_row(config, pair_id)
        self.row = episode_row(config, self.pair, self.pair["hw_episode_id"])
        self.pert = draw_perturbation(self.twin, int(self.pair["seed"]) + int(pair_id.lstrip("P")))
        # Plant: the nominal vehicle perturbed; the controller keeps sim's nominal model.
        self.sim = sim
        plant = {**sim, "vehicle": {**sim["vehicle"]}}
        plant["vehicle"]["mass_kg"] = sim["vehicle"]["mass_kg"] * self.pert["mass_factor"]
        self.pool = sim_episode.PoolSim(plant)
        self.pool.vehicle.damping_scale = self.pert["drag_factor"]
        self.dist_true = np.asarray(self.pert["dist_true"], float)
        self.map_x, self.map_y = _distortion_maps(self.pool.k, self.dist_true, self.pool.shape)

    def rgb(self, rgb: np.ndarray) -> np.ndarray:
        return cv2.remap(rgb, self.map_x, self.map_y, cv2.INTER_LINEAR)

    def mask(self, m: np.ndarray) -> np.ndarray:
        out = cv2.remap(m.astype(np.uint8), self.map_x, self.map_y, cv2.INTER_NEAREST)
        return out.astype(bool)

    def start(self) -> np.ndarray:
        scene.apply_lighting(self.pool.model, self.row["lighting"])
        cam_start = self.pool.start_camera(self.row["target"], int(self.row["seed"]))
        self.pool.reset(self.row["target"], cam_start)
        return cam_start

    def initial_frame(self) -> np.ndarray:
        return self.rgb(self.pool.render_rgb(self.row["turbidity"]))


def twin_initial_frame(config: Mapping[str, Any], pair_id: str) -> np.ndarray:
    """The twin's own on-board frame at the start pose (distorted, as its camera sees)."""
    tw = _Twin(config, pair_id)
    try:
        tw.start()
        return tw.initial_frame()
    finally:
        tw.pool.close()


def emulate_pair(config: Mapping[str, Any], pair_id: str, out: Path, plans_path: Path) -> None:
    """Run the twin for one pair and write its log folder `out` atomically."""
    sim = config["sim"]
    tw = _Twin(config, pair_id)
    twin, pair, row, pert = tw.twin, tw.pair, tw.row, tw.pert
    pool = tw.pool
    rng = np.random.default_rng(pert["noise_seed"])
    name = hwt.planner_spec(config)["name"]
    plan = plan_of(plans_path, row["episode_id"])
    tid = row["target"]
    info = pool.targets[tid]
    shape = pool.shape
    k_true = pool.k
    dist_true = tw.dist_true

    try:
        cam_start = tw.start()
        image0 = tw.initial_frame()

        # The mapper sees the target and the start pose through mocap noise.
        tpos, trot = _noisy(info.pose.pos[None], info.pose.rot[None], twin, rng)
        target_meas = Pose(tpos[0], mat_to_quat(trot[0]))
        start_meas = cam_start + twin["mocap_pos_sd_m"] * rng.standard_normal(3)
        executed = plan["primitive"] if plan["executable"] else None
        if executed is not None:
            traj = pool.mapper(tid).plan(executed, target_meas, start_meas)
        else:
            traj = sim_episode.hold_trajectory(
                start_meas, target_meas.pos, sim["episode"]["idle_s"]
            )

        nav = MocapNavigation(
            twin_navigation(sim, twin), np.random.default_rng([pert["noise_seed"], 1])
        )
        # Its own current fluctuation (seeded by the pair's noise seed), mean from the draw.
        _, current, tether = sim_episode.disturbances(sim, pert["noise_seed"], pert["current_mps"])
        pool.vehicle.tether = tether
        dt_ctrl = (
            max(1, int(round(1.0 / (sim["control_hz"] * sim["timestep_s"])))) * sim["timestep_s"]
        )
        gains = np.asarray(pert["thruster_gain"])
        delay = deque([np.zeros(len(gains))] * int(round(pert["latency_s"] / dt_ctrl)))

        def actuate(u):
            delay.append(u)
            return delay.popleft(), gains

        frames, masks = [], []

        def on_frame(t, cmd, est, segment):  # noqa: ARG001
            frames.append(t)
            masks.append(tw.mask(pool.observed_mask(tid)))

        mission = sim_episode.run_mission(
            pool, traj, executed, nav, current, sim_episode.Hooks(on_frame, actuate), sim
        )
        m, d = pool.model, pool.data
        tgt_body_pos = np.array(d.xpos[info.body])
        cam_pos_b = np.array(m.cam_pos[pool.cam_id])
        cam_rot_b = quat_to_mat(np.array(m.cam_quat[pool.cam_id])) @ np.diag([1.0, -1.0, -1.0])
    finally:
        pool.close()

    primitive_start = mission.t_primitive_start_s
    if primitive_start is None:
        primitive_start = mission.t_end_s

    # ---- sensors and clocks -------------------------------------------------
    offset, take = pert["clock_offset_s"], pert["take_start_s"]
    boot = take - offset  # t_vehicle = t_sim + boot, t_mocap = t_sim + take
    # The exported take is the stream the controller used (occluded samples blank).
    mocap_hz = float(twin["mocap_rate_hz"])
    mt = np.array([s[0] for s in nav.samples])
    n = len(mt)
    vpos = np.array([s[1] for s in nav.samples])
    vrot = np.array([s[2] for s in nav.samples])
    received = np.array([s[3] for s in nav.samples])
    # The target's rigid-body pivot is its body origin (geometry is in that frame).
    gpos, grot = _noisy(
        np.repeat(tgt_body_pos[None], n, 0), np.repeat(info.pose.rot[None], n, 0), twin, rng
    )
    occ_target = dropouts(n, mocap_hz, twin["mocap_dropout_per_s"], twin["mocap_dropout_s"], rng)
    bodies = {}
    for body, (p, r, occ) in (("ROV", (vpos, vrot, ~received)), (tid, (gpos, grot, occ_target))):
        p_m, q_m = world_to_mocap(p, r)
        p_m[occ], q_m[occ] = np.nan, np.nan
        bodies[body] = (q_m, p_m)

    ft = np.asarray(frames)
    t_frames_v = ft + boot + twin["frame_jitter_s"] * rng.standard_normal(len(ft))
    status = np.where(rng.random(len(ft)) < twin["corrupt_frame_rate"], "corrupt", "ok")
    strobes = np.asarray(SYNC_STROBES_S)
    sync = pd.DataFrame(
        {
            "t_vehicle_s": strobes + boot + SYNC_STAMP_SD_S * rng.standard_normal(len(strobes)),
            "t_mocap_s": strobes + take + SYNC_STAMP_SD_S * rng.standard_normal(len(strobes)),
        }
    )
    fx_e, fy_e, k1_e = pert["calib_error"]
    k_cal = k_true.copy()
    k_cal[0, 0] *= 1 + fx_e
    k_cal[1, 1] *= 1 + fy_e
    dist_cal = dist_true.copy()
    dist_cal[0] *= 1 + k1_e
    dist_cal[1] = -dist_cal[0] / 4
    calib = lf.Calibration(shape[1], shape[0], k_cal, dist_cal, cam_pos_b, mat_to_quat(cam_rot_b))
    colony = _colony(tid)
    geometry = lf.TargetGeometry(tid, colony.reference_point(), colony.vertices, colony.faces)
    survey_axis = None
    if executed == "survey" and traj.survey_axis is not None:
        world = target_meas.rot @ np.asarray(traj.survey_axis, float)
        survey_axis = np.round(world_to_mocap(world[None], np.eye(3)[None])[0][0], 9).tolist()
    manifest = {
        "episode_id": pair["hw_episode_id"],
        "pair_id": pair_id,
        "target": tid,
        "repetition": int(pair["repetition"]),
        "requested_primitive": pair["reference_primitive"],
        "task_text": pair["task_text"],
        "layout_id": pair["layout_id"],
    }
    episode = {
        "platform": "hardware_emulated",
        "planner": name,
        "vehicle_rigid_body": "ROV",
        "target_rigid_body": tid,
        "mocap_up_axis": "y",
        "execution_start_vehicle_s": round(boot, 6),
        # When the approach was accepted; an approach that timed out never started the
        # primitive, so its start is the end of the log and no frame is scored.
        "primitive_start_vehicle_s": round(boot + float(primitive_start), 6),
        "clock_offset_s": None,
        "executed_primitive": executed,
        "survey_axis": survey_axis,
        "water": row["turbidity"],
        "lighting": row["lighting"],
        "source_status": "success",
        "seed": int(pair["seed"]),
        "notes": "emulated hardware (pool twin); perturbation: "
        + ", ".join(f"{k}={v}" for k, v in sorted(pert.items()) if k != "noise_seed"),
        "twin_perturbation": pert,
        **sim_episode.mission_meta(mission, traj, sim),
    }
    ok = np.flatnonzero(status == "ok")
    recording = lf.Recording(
        manifest, episode, plan["raw_text"], calib, geometry, sync, mocap_hz, mt + take, bodies,
        pd.DataFrame({"frame": np.arange(len(ft)), "t_vehicle_s": t_frames_v, "status": status}),
        masks={int(i): _noisy_mask(masks[i], rng, twin["mask_edge_flip"]) for i in ok},
        images={0: image0},
    )  # fmt: skip

    write_recording(out, recording, config["hardware"])  # hardware.twin.format: folder or bag


def _colony(tid: str):
    return corals.POOL_TARGETS[tid]
