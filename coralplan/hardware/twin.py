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
  controller's only feedback, the pose-dependent occlusion of the marker tree
  and the random dropouts included) with the twin's mocap rate, noise and
  random-dropout figures; the exported mocap take is that stream (occluded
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

`emulate_pair` runs one pair in three steps: `fly` (the control loop on the
perturbed plant), `TwinSensors` (every mocap, clock and annotation error, drawn
from the pair's noise stream in a fixed order) and `log_recording` (what the
log writer `bag.write_recording` writes as a folder or a bag).
"""

from __future__ import annotations

import zlib
from collections import deque
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pandas as pd

from coralplan.hardware import logformat
from coralplan.hardware.bag import read_recording, write_recording
from coralplan.hardware.merge import MergeSettings, start_camera_in_target_frame
from coralplan.hardware.projection import world_to_mocap
from coralplan.hardware.targets import log_folder, pair_manifest, planner_spec, uses_real_logs
from coralplan.io import atomic_path, read_parquet, write_parquet
from coralplan.planner.api import load_planner
from coralplan.planner.targets import inference_options
from coralplan.runtime import pin_threads
from coralplan.scoring.geometry import mat_to_quat, quat_to_mat
from coralplan.sim import episode as sim_episode
from coralplan.sim import scene
from coralplan.sim.mapper import Pose, Trajectory
from coralplan.sim.navigation import MocapNavigation, dropouts, noisy_poses
from coralplan.sim.plans import run_planner
from coralplan.world import corals

SYNC_STROBES_S = (0.1, 1.1, 2.1)  # sim times of the strobe flashes seen on both clocks
SYNC_STAMP_SD_S = 0.0003  # timestamp noise of one strobe on either clock
# MuJoCo cameras look along -z with y up; the calibration file uses OpenCV axes.
MUJOCO_TO_OPENCV_CAMERA = np.diag([1.0, -1.0, -1.0])


def pair_row(config: Mapping[str, Any], pair_id: str) -> dict[str, Any]:
    manifest = pair_manifest(config)
    matches = manifest[manifest["pair_id"] == pair_id]
    if len(matches) != 1:
        raise KeyError(f"pair '{pair_id}' is not in the pair manifest")
    return matches.iloc[0].to_dict()


def episode_row(config: Mapping[str, Any], pair: Mapping[str, Any], episode_id: str) -> dict:
    """The sim-episode manifest row of one side of a pair (clear water, pool lighting)."""
    hardware = config["hardware"]
    seed = pair.get("seed")
    if seed is None or seed != seed:  # real logs carry no seed: derive one from the pair id
        seed = zlib.crc32(str(pair["pair_id"]).encode())
    return {
        "episode_id": episode_id,
        "target": pair["target"],
        "turbidity": hardware["turbidity"],
        "lighting": hardware["lighting"],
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
    manifest = pair_manifest(config)
    pairs = manifest["pair_id"]
    episodes = list(zip(pairs, manifest["sim_episode_id"], strict=True))
    if not uses_real_logs(config):
        episodes += list(zip(pairs, manifest["hw_episode_id"], strict=True))
    return episodes


def counterpart_pool(
    config: Mapping[str, Any],
    pair: Mapping[str, Any],
    pool: sim_episode.PoolSim | None = None,
) -> sim_episode.PoolSim:
    """The simulator's pool for a pair's simulated side: `pool` when given (one
    compiled pool and renderer serve every pair, as in a simulator batch: each
    episode starts from `PoolSim.reset` and its own lighting), else a new one.

    For a real recording the start pose is the recording's measured
    target-relative start (the same initial layout, whatever the pool's mocap
    frame); for the twin both sides use the pair's seeded start pose.
    """
    pool = pool or sim_episode.PoolSim(config["sim"])
    if uses_real_logs(config):
        settings = MergeSettings.from_config(config)
        recording = read_recording(log_folder(config, pair["hw_episode_id"]), settings.bag)
        start_in_target = start_camera_in_target_frame(recording, settings)
        target_pose = pool.targets[pair["target"]].pose
        pool.start_camera = lambda target, seed: target_pose.to_world(start_in_target)  # noqa: ARG005
    return pool


def write_frames(config: Mapping[str, Any], out_dir: Path) -> pd.DataFrame:
    """Initial on-board frame of every planned episode (PNG) and their task texts."""
    rows = []
    shared = sim_episode.PoolSim(config["sim"])  # every pair's simulated side
    try:
        for pair_id, episode_id in planned_episodes(config):
            pair = pair_row(config, pair_id)
            row = episode_row(config, pair, episode_id)
            if episode_id == pair["sim_episode_id"]:
                image = sim_episode.initial_frame(counterpart_pool(config, pair, shared), row)
            else:
                image = twin_initial_frame(config, pair_id)
            with atomic_path(Path(out_dir) / f"{episode_id}.png", suffix=".png") as tmp:
                if not cv2.imwrite(str(tmp), image[..., ::-1]):
                    raise OSError(f"could not write the initial frame of {episode_id}")
            rows.append(
                {"episode_id": episode_id, "pair_id": pair_id, "task_text": row["task_text"]}
            )
    finally:
        shared.close()
    table = pd.DataFrame(rows)
    write_parquet(Path(out_dir) / "frames.parquet", table)
    return table


def plan_all(
    config: Mapping[str, Any],
    frames_dir: Path,
    out: Path,
    base_dir: Path,
    adapters_dir: Path,
    threads: int = 1,
) -> pd.DataFrame:
    """One batched planner run over every initial frame (the simulator's own helper)."""
    spec = planner_spec(config)
    planner = load_planner(spec, base_dir, adapters_dir, **inference_options(config))
    pin_threads(threads)  # torch may be imported now
    plans = run_planner(planner, read_parquet(Path(frames_dir) / "frames.parquet"), frames_dir)
    write_parquet(out, plans, metadata={"planner": spec})
    return plans


def plan_of(plans_path: Path, episode_id: str) -> dict[str, Any]:
    plans = read_parquet(plans_path)
    matches = plans[plans["episode_id"] == episode_id]
    if len(matches) != 1:
        raise KeyError(f"no plan for episode '{episode_id}' in {plans_path}")
    return sim_episode.plain(matches.iloc[0].to_dict())


# ----------------------------------------------------------------- counterpart


def simulate_counterpart(
    config: Mapping[str, Any],
    pair_id: str,
    out: Path,
    plans_path: Path,
    pool: sim_episode.PoolSim | None = None,
) -> None:
    """The simulated side of a pair: the simulator's own episode runner, unchanged.
    A batch passes one `pool` for all its pairs (`counterpart_pool`); without one
    the pair gets its own, closed after the run."""
    pair = pair_row(config, pair_id)
    row = episode_row(config, pair, pair["sim_episode_id"])
    plan = plan_of(plans_path, row["episode_id"])
    own = pool is None
    pool = counterpart_pool(config, pair, pool)
    try:
        frame_log, meta = sim_episode.run_episode(pool, row, plan, planner_spec(config)["name"])
    finally:
        if own:
            pool.close()
    # The pair's layout: the sim layout plus this repetition's start pose.
    meta.update(layout_id=pair["layout_id"], pair_id=pair_id, repetition=int(pair["repetition"]))
    write_parquet(out, sim_episode.log_table(frame_log), metadata={"episode": meta})


# ------------------------------------------------------------------------ twin


def draw_perturbation(twin: Mapping[str, Any], seed: int) -> dict[str, Any]:
    """One pair's plant and sensor errors (independent of the simulated side)."""
    rng = np.random.default_rng([seed, 0x7717])
    current_direction = rng.uniform(0, 2 * np.pi)
    current_speed = rng.uniform(0, twin["current_mps"])
    k1 = rng.uniform(*twin["distortion_k1"])
    return {
        "mass_factor": float(1 + twin["mass_rel_sd"] * rng.standard_normal()),
        "drag_factor": float(max(0.2, 1 + twin["drag_rel_sd"] * rng.standard_normal())),
        "thruster_gain": (1 + twin["thruster_gain_sd"] * rng.standard_normal(8)).tolist(),
        "latency_s": float(rng.uniform(*twin["latency_s"])),
        "current_mps": [
            float(current_speed * np.cos(current_direction)),
            float(current_speed * np.sin(current_direction)),
            0.0,
        ],
        "clock_offset_s": float(rng.uniform(*twin["clock_offset_s"])),
        "take_start_s": float(rng.uniform(1.0, 3.0)),
        "dist_true": [k1, -k1 / 4, 0.0, 0.0, 0.0],
        "calib_error": (twin["calib_rel_sd"] * rng.standard_normal(3)).tolist(),
        "noise_seed": int(rng.integers(2**31)),
    }


def _distortion_maps(
    camera_matrix: np.ndarray, dist_coeffs: np.ndarray, shape: tuple[int, int]
) -> tuple[np.ndarray, np.ndarray]:
    """remap() maps from the pinhole render to the distorted image of the same K."""
    height, width = shape
    u, v = np.meshgrid(np.arange(width, dtype=np.float64), np.arange(height, dtype=np.float64))
    pixels = np.stack([u.ravel(), v.ravel()], 1).reshape(-1, 1, 2)
    undistorted = cv2.undistortPoints(pixels, camera_matrix, dist_coeffs, P=camera_matrix)
    undistorted = undistorted.reshape(height, width, 2)
    return undistorted[..., 0].astype(np.float32), undistorted[..., 1].astype(np.float32)


def _noisy_mask(mask: np.ndarray, rng: np.random.Generator, flip: float) -> np.ndarray:
    """Annotation noise of a verified mask: each edge pixel flips with probability `flip`.

    Edge pixels are those whose 4-neighbourhood holds the other value. At the
    camera's low resolution a whole-pixel erosion or dilation would wipe out or
    double a thin branch, far more than an annotator at full resolution errs.
    """
    mask = mask.astype(bool)
    padded = np.pad(mask, 1, mode="edge")
    edge = np.zeros_like(mask)
    for dy, dx in ((0, 1), (2, 1), (1, 0), (1, 2)):
        edge |= padded[dy : dy + mask.shape[0], dx : dx + mask.shape[1]] != mask
    flips = edge & (rng.random(mask.shape) < flip)
    return mask ^ flips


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


class TwinPool:
    """One pair's perturbed pool and distorting camera (its first frame and its run).

    `nominal_sim` is what the controller and the mission runner read; the pool is
    the perturbed plant, so the controller's model is off, as on hardware.
    """

    def __init__(self, config: Mapping[str, Any], pair_id: str):
        self.nominal_sim = config["sim"]
        self.twin = config["hardware"]["twin"]
        self.pair = pair_row(config, pair_id)
        self.row = episode_row(config, self.pair, self.pair["hw_episode_id"])
        self.target = self.row["target"]
        self.perturbation = draw_perturbation(
            self.twin, int(self.pair["seed"]) + int(pair_id.lstrip("P"))
        )
        # The plant carries the mass and drag errors; the controller keeps the nominal model.
        vehicle = self.nominal_sim["vehicle"]
        mass_kg = vehicle["mass_kg"] * self.perturbation["mass_factor"]
        plant = {**self.nominal_sim, "vehicle": {**vehicle, "mass_kg": mass_kg}}
        self.pool = sim_episode.PoolSim(plant)
        self.pool.vehicle.damping_scale = self.perturbation["drag_factor"]
        self.dist_true = np.asarray(self.perturbation["dist_true"], float)
        self.map_x, self.map_y = _distortion_maps(self.pool.k, self.dist_true, self.pool.shape)

    def close(self) -> None:
        self.pool.close()

    def distort_image(self, rgb: np.ndarray) -> np.ndarray:
        return cv2.remap(rgb, self.map_x, self.map_y, cv2.INTER_LINEAR)

    def distort_mask(self, mask: np.ndarray) -> np.ndarray:
        distorted = cv2.remap(mask.astype(np.uint8), self.map_x, self.map_y, cv2.INTER_NEAREST)
        return distorted.astype(bool)

    def start(self) -> np.ndarray:
        """Light the pool and place the vehicle at the pair's start pose (camera position)."""
        scene.apply_lighting(self.pool.model, self.row["lighting"])
        camera_start = self.pool.start_camera(self.target, int(self.row["seed"]))
        self.pool.reset(self.target, camera_start)
        return camera_start

    def initial_frame(self) -> np.ndarray:
        return self.distort_image(self.pool.render_rgb(self.row["turbidity"]))


def twin_initial_frame(config: Mapping[str, Any], pair_id: str) -> np.ndarray:
    """The twin's own on-board frame at the start pose (distorted, as its camera sees)."""
    twin_pool = TwinPool(config, pair_id)
    try:
        twin_pool.start()
        return twin_pool.initial_frame()
    finally:
        twin_pool.close()


def emulate_pair(config: Mapping[str, Any], pair_id: str, out: Path, plans_path: Path) -> None:
    """Run the twin for one pair and write its log folder (or bag) `out` atomically."""
    twin_pool = TwinPool(config, pair_id)
    sensors = TwinSensors(twin_pool.twin, twin_pool.perturbation["noise_seed"])
    try:
        plan = plan_of(plans_path, twin_pool.row["episode_id"])
        flight = fly(twin_pool, plan, sensors)
    finally:
        twin_pool.close()
    recording = log_recording(twin_pool, plan, flight, sensors, planner_spec(config)["name"])
    write_recording(out, recording, config["hardware"])  # hardware.twin.format: folder or bag


# ------------------------------------------------------------------ sensors


class TwinSensors:
    """The pair's mocap, camera-clock and annotation errors.

    Every draw but the controller's navigation stream comes from one generator
    seeded by the pair's `noise_seed`, so the emulated log depends on the order
    of the calls: the mapper's target and start poses, then the exported mocap
    take, the frame stamps, the corrupt frames, the strobes and the masks.
    """

    def __init__(self, twin: Mapping[str, Any], noise_seed: int):
        self.twin = twin
        self.noise_seed = noise_seed
        self.rng = np.random.default_rng(noise_seed)

    def navigation(self, sim: Mapping[str, Any]) -> MocapNavigation:
        """The controller's mocap stream, on a generator of its own."""
        rng = np.random.default_rng([self.noise_seed, 1])
        return MocapNavigation(twin_navigation(sim, self.twin), rng, scene.colony_spheres(sim))

    def _mocap_poses(self, pos: np.ndarray, rot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        twin = self.twin
        return noisy_poses(pos, rot, twin["mocap_pos_sd_m"], twin["mocap_rot_sd_deg"], self.rng)

    def measured_pose(self, pose: Pose) -> Pose:
        """One mocap measurement of a rigid body (the mapper's view of the target)."""
        pos, rot = self._mocap_poses(pose.pos[None], pose.rot[None])
        return Pose(pos[0], mat_to_quat(rot[0]))

    def measured_position(self, pos: np.ndarray) -> np.ndarray:
        return pos + self.twin["mocap_pos_sd_m"] * self.rng.standard_normal(3)

    def mocap_take(
        self,
        navigation: MocapNavigation,
        target: str,
        target_pos: np.ndarray,
        target_rot: np.ndarray,
    ) -> tuple[np.ndarray, dict[str, tuple[np.ndarray, np.ndarray]]]:
        """The exported take: sample times (sim clock) and each body's mocap-frame track.

        The vehicle's track is the stream the controller used (occluded samples
        blank); the target gets its own noise and occlusions on the same times.
        """
        samples = navigation.samples
        times = np.array([sample[0] for sample in samples])
        vehicle_pos = np.array([sample[1] for sample in samples])
        vehicle_rot = np.array([sample[2] for sample in samples])
        received = np.array([sample[3] for sample in samples])
        n = len(times)
        target_pos_m, target_rot_m = self._mocap_poses(
            np.repeat(target_pos[None], n, 0), np.repeat(target_rot[None], n, 0)
        )
        twin = self.twin
        target_occluded = dropouts(
            n, float(twin["mocap_rate_hz"]), twin["mocap_dropout_per_s"], twin["mocap_dropout_s"],
            self.rng,
        )  # fmt: skip
        bodies = {}
        for body, pos, rot, occluded in (
            ("ROV", vehicle_pos, vehicle_rot, ~received),
            (target, target_pos_m, target_rot_m, target_occluded),
        ):
            pos_mocap, quat_mocap = world_to_mocap(pos, rot)
            pos_mocap[occluded], quat_mocap[occluded] = np.nan, np.nan
            bodies[body] = (quat_mocap, pos_mocap)
        return times, bodies

    def camera_frames(self, frame_times: np.ndarray, boot: float) -> pd.DataFrame:
        """frames.csv: vehicle-clock stamps with jitter, and which frames are corrupt."""
        n = len(frame_times)
        stamps = frame_times + boot + self.twin["frame_jitter_s"] * self.rng.standard_normal(n)
        status = np.where(self.rng.random(n) < self.twin["corrupt_frame_rate"], "corrupt", "ok")
        return pd.DataFrame({"frame": np.arange(n), "t_vehicle_s": stamps, "status": status})

    def strobe_sync(self, boot: float, take: float) -> pd.DataFrame:
        """The strobe flashes as stamped on the vehicle and the mocap clocks."""
        strobes = np.asarray(SYNC_STROBES_S)
        n = len(strobes)
        vehicle_stamps = strobes + boot + SYNC_STAMP_SD_S * self.rng.standard_normal(n)
        mocap_stamps = strobes + take + SYNC_STAMP_SD_S * self.rng.standard_normal(n)
        return pd.DataFrame({"t_vehicle_s": vehicle_stamps, "t_mocap_s": mocap_stamps})

    def annotated_masks(
        self, masks: list[np.ndarray], frames: pd.DataFrame
    ) -> dict[int, np.ndarray]:
        """Verified masks of the frames that are not corrupt, with annotation noise."""
        ok = np.flatnonzero(frames["status"].to_numpy() == "ok")
        flip = self.twin["mask_edge_flip"]
        return {int(i): _noisy_mask(masks[i], self.rng, flip) for i in ok}


# ------------------------------------------------------------- control loop


@dataclass
class Flight:
    """What one run of the twin leaves for its log."""

    mission: sim_episode.Mission
    trajectory: Trajectory
    executed: str | None  # the primitive flown; None holds the start pose
    target_measured: Pose  # the mocap pose the mapper planned from
    navigation: MocapNavigation  # its samples are the exported take
    frame_times: np.ndarray  # sim clock
    masks: list[np.ndarray]  # observed (distorted) target masks per frame
    first_image: np.ndarray
    target_body_pos: np.ndarray  # the target rigid body's pivot, world frame
    camera_mount_pos: np.ndarray  # camera in the vehicle frame
    camera_mount_rot: np.ndarray  # OpenCV camera axes in the vehicle frame


def delayed_thrusters(
    sim: Mapping[str, Any], perturbation: Mapping[str, Any]
) -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """The mission runner's actuation hook: latency in whole control ticks, gain errors."""
    control_dt = sim_episode.control_substeps(sim) * sim["timestep_s"]
    gains = np.asarray(perturbation["thruster_gain"])
    ticks = int(round(perturbation["latency_s"] / control_dt))
    in_flight = deque([np.zeros(len(gains))] * ticks)

    def actuate(command: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        in_flight.append(command)
        return in_flight.popleft(), gains

    return actuate


def fly(twin_pool: TwinPool, plan: Mapping[str, Any], sensors: TwinSensors) -> Flight:
    """Step the twin vehicle through the plan with the simulator's mission runner.

    As on hardware, the mapper instantiates the primitive from the mocap-measured
    target and start, and the controller sees only the mocap stream.
    """
    sim, pool, target = twin_pool.nominal_sim, twin_pool.pool, twin_pool.target
    target_info = pool.targets[target]
    camera_start = twin_pool.start()
    first_image = twin_pool.initial_frame()

    target_measured = sensors.measured_pose(target_info.pose)
    start_measured = sensors.measured_position(camera_start)
    executed = plan["primitive"] if plan["executable"] else None
    if executed is not None:
        trajectory = pool.mapper(target).plan(executed, target_measured, start_measured)
    else:
        trajectory = sim_episode.hold_trajectory(
            start_measured, target_measured.pos, sim["episode"]["idle_s"]
        )

    navigation = sensors.navigation(sim)
    # Its own current fluctuation (seeded by the pair's noise seed), mean from the draw.
    perturbation = twin_pool.perturbation
    _, current, tether = sim_episode.disturbances(
        sim, perturbation["noise_seed"], perturbation["current_mps"]
    )
    pool.vehicle.tether = tether

    frame_times, masks = [], []

    def on_frame(t, cmd, est, segment):  # noqa: ARG001
        frame_times.append(t)
        masks.append(twin_pool.distort_mask(pool.observed_mask(target)))

    hooks = sim_episode.Hooks(on_frame, delayed_thrusters(sim, perturbation))
    mission = sim_episode.run_mission(pool, trajectory, executed, navigation, current, hooks, sim)
    camera = pool.cam_id
    return Flight(
        mission=mission,
        trajectory=trajectory,
        executed=executed,
        target_measured=target_measured,
        navigation=navigation,
        frame_times=np.asarray(frame_times),
        masks=masks,
        first_image=first_image,
        target_body_pos=np.array(pool.data.xpos[target_info.body]),
        camera_mount_pos=np.array(pool.model.cam_pos[camera]),
        camera_mount_rot=quat_to_mat(np.array(pool.model.cam_quat[camera]))
        @ MUJOCO_TO_OPENCV_CAMERA,
    )


# --------------------------------------------------------------- log writer


def log_recording(
    twin_pool: TwinPool,
    plan: Mapping[str, Any],
    flight: Flight,
    sensors: TwinSensors,
    planner_name: str,
) -> logformat.Recording:
    """The flight as the pool's instruments log it, ready for a folder or bag writer."""
    perturbation = twin_pool.perturbation
    take = perturbation["take_start_s"]
    boot = take - perturbation["clock_offset_s"]  # t_vehicle = t_sim + boot, t_mocap = t_sim + take
    target_rot = twin_pool.pool.targets[twin_pool.target].pose.rot
    # The target's rigid-body pivot is its body origin (geometry is in that frame).
    mocap_times, bodies = sensors.mocap_take(
        flight.navigation, twin_pool.target, flight.target_body_pos, target_rot
    )
    frames = sensors.camera_frames(flight.frame_times, boot)
    sync = sensors.strobe_sync(boot, take)
    masks = sensors.annotated_masks(flight.masks, frames)
    return logformat.Recording(
        manifest=twin_manifest(twin_pool.pair),
        episode=twin_episode(twin_pool, flight, planner_name, boot),
        raw_text=plan["raw_text"],
        calibration=twin_calibration(twin_pool, flight),
        geometry=target_geometry(twin_pool.target),
        sync=sync,
        mocap_rate_hz=float(twin_pool.twin["mocap_rate_hz"]),
        mocap_t=mocap_times + take,
        bodies=bodies,
        frames=frames,
        masks=masks,
        images={0: flight.first_image},
    )


def twin_calibration(twin_pool: TwinPool, flight: Flight) -> logformat.Calibration:
    """The calibration file: the true lens and intrinsics with the pair's calibration error."""
    fx_error, fy_error, k1_error = twin_pool.perturbation["calib_error"]
    camera_matrix = twin_pool.pool.k.copy()
    camera_matrix[0, 0] *= 1 + fx_error
    camera_matrix[1, 1] *= 1 + fy_error
    dist_coeffs = twin_pool.dist_true.copy()
    dist_coeffs[0] *= 1 + k1_error
    dist_coeffs[1] = -dist_coeffs[0] / 4
    height, width = twin_pool.pool.shape
    return logformat.Calibration(
        width, height, camera_matrix, dist_coeffs,
        flight.camera_mount_pos, mat_to_quat(flight.camera_mount_rot),
    )  # fmt: skip


def target_geometry(target: str) -> logformat.TargetGeometry:
    colony = corals.POOL_TARGETS[target]
    return logformat.TargetGeometry(target, colony.reference_point(), colony.vertices, colony.faces)


def twin_manifest(pair: Mapping[str, Any]) -> dict[str, Any]:
    return {
        "episode_id": pair["hw_episode_id"],
        "pair_id": pair["pair_id"],
        "target": pair["target"],
        "repetition": int(pair["repetition"]),
        "requested_primitive": pair["reference_primitive"],
        "task_text": pair["task_text"],
        "layout_id": pair["layout_id"],
    }


def survey_axis_in_mocap(flight: Flight) -> list[float] | None:
    """The flown survey axis in the mocap frame, as measured (the mapper's target pose)."""
    axis = flight.trajectory.survey_axis
    if flight.executed != "survey" or axis is None:
        return None
    world = flight.target_measured.rot @ np.asarray(axis, float)
    return np.round(world_to_mocap(world[None], np.eye(3)[None])[0][0], 9).tolist()


def twin_episode(
    twin_pool: TwinPool, flight: Flight, planner_name: str, boot: float
) -> dict[str, Any]:
    """episode.json: what the vehicle logged, the perturbation drawn and the mission outcome."""
    pair, row, perturbation = twin_pool.pair, twin_pool.row, twin_pool.perturbation
    primitive_start = flight.mission.t_primitive_start_s
    if primitive_start is None:
        primitive_start = flight.mission.t_end_s
    return {
        "platform": "hardware_emulated",
        "planner": planner_name,
        "vehicle_rigid_body": "ROV",
        "target_rigid_body": twin_pool.target,
        "mocap_up_axis": "y",
        "execution_start_vehicle_s": round(boot, 6),
        # When the approach was accepted; an approach that timed out never started the
        # primitive, so its start is the end of the log and no frame is scored.
        "primitive_start_vehicle_s": round(boot + float(primitive_start), 6),
        "clock_offset_s": None,
        "executed_primitive": flight.executed,
        "survey_axis": survey_axis_in_mocap(flight),
        "water": row["turbidity"],
        "lighting": row["lighting"],
        "source_status": "success",
        "seed": int(pair["seed"]),
        "notes": "emulated hardware (pool twin); perturbation: "
        + ", ".join(f"{k}={v}" for k, v in sorted(perturbation.items()) if k != "noise_seed"),
        "twin_perturbation": perturbation,
        **sim_episode.mission_meta(flight.mission, flight.trajectory, twin_pool.nominal_sim),
    }
