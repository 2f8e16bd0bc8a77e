"""One simulated episode end to end: log schema, masks, determinism, non-executable plans."""

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from coralplan import io
from coralplan.scoring import masks, metrics
from coralplan.sim import manifest
from coralplan.sim.episode import (
    LOG_COLUMNS,
    META_KEYS,
    PoolSim,
    initial_frame,
    log_table,
    run_episode,
)
from coralplan.sim.plans import run_planner
from coralplan.world import camera

from .simcfg import config

CONTRACT = {
    "frame": "int32", "t": "double", "valid": "bool", "invalid_reason": "string",
    "post_transient": "bool", "distance_m": "double", "azimuth_deg": "double",
    "survey_s_m": "double", "mask_h": "int32", "mask_w": "int32",
    "obs_rle": "list<element: int32>", "ref_rle": "list<element: int32>",
    **{c: "double" for c in ("cam_x", "cam_y", "cam_z", "cam_qw", "cam_qx", "cam_qy", "cam_qz",
                             "tgt_x", "tgt_y", "tgt_z", "tgt_qw", "tgt_qx", "tgt_qy", "tgt_qz")},
}  # fmt: skip


def _plan(primitive, executable=True):
    return dict(raw_text=f'{{"primitive": "{primitive}"}}', primitive=primitive, view=None,
                priority=None, task_type=None, accepted=True, n_fields=3, executable=executable)  # fmt: skip


@pytest.fixture(scope="module")
def sim_setup():
    cfg = config(ci=True)
    pool = PoolSim(cfg["sim"])
    rows = manifest.build_manifest(cfg["sim"]).set_index("episode_id", drop=False)
    yield cfg, pool, rows
    pool.close()


def test_log_schema_and_metadata(sim_setup, tmp_path):
    cfg, pool, rows = sim_setup
    row = rows.loc["T1-clear-ambient-survey"].to_dict()
    df, meta = run_episode(pool, row, _plan("survey"), "fake")
    path = tmp_path / "ep.parquet"
    io.write_parquet(path, log_table(df), metadata={"episode": meta})
    schema = pq.read_schema(path)
    assert schema.names == LOG_COLUMNS
    for col, typ in CONTRACT.items():
        assert str(schema.field(col).type) == typ, col
    back = io.read_parquet_metadata(path)["episode"]
    assert set(META_KEYS) <= set(back)
    assert back["executed_primitive"] == "survey" and back["survey_axis"] == [1.0, 0.0, 0.0]
    frames = io.read_parquet(path)
    assert np.isfinite(frames["survey_s_m"]).all() and frames["valid"].all()
    assert not frames["post_transient"].iloc[0] and frames["post_transient"].iloc[-1]
    # Azimuth per frame (the orbit figure reads it) within (-180, 180].
    assert ((frames["azimuth_deg"] > -180) & (frames["azimuth_deg"] <= 180)).all()
    h, w = cfg["sim"]["camera"]["height"], cfg["sim"]["camera"]["width"]
    assert (frames["mask_h"] == h).all() and (frames["mask_w"] == w).all()
    assert masks.rle_decode(frames["ref_rle"].iloc[5], (h, w)).shape == (h, w)


def test_reference_projection_agrees_with_segmentation(sim_setup):
    """Unoccluded target in clear view: projected reference and segmentation agree."""
    cfg, pool, rows = sim_setup
    big = config(ci=True, camera={"width": 160, "height": 120})["sim"]
    pool2 = PoolSim(big)
    try:
        initial_frame(pool2, rows.loc["T1-clear-ambient-orbit"].to_dict())
        obs, ref = pool2.observed_mask("T1"), pool2.reference_mask("T1")
        assert obs.sum() > 200
        assert masks.iou(obs, ref) > 0.95
        # Thin branches: supersampled filling matches pixel-centre rendering better.
        initial_frame(pool2, rows.loc["T1-clear-ambient-orbit"].to_dict() | {"target": "T2"})
        obs = pool2.observed_mask("T2")
        pos, xmat = pool2.camera_pose()
        tri = pool2.targets["T2"].triangles_world
        plain_fill = camera.project_mask(tri, pos, xmat, pool2.k, pool2.shape, 1)
        assert masks.iou(obs, pool2.reference_mask("T2")) > masks.iou(obs, plain_fill) + 0.05
    finally:
        pool2.close()


def test_episode_is_deterministic(sim_setup, tmp_path):
    cfg, pool, rows = sim_setup
    row = rows.loc["T1-clear-ambient-orbit"].to_dict()
    paths = []
    for i in range(2):
        df, meta = run_episode(pool, row, _plan("orbit"), "fake")
        paths.append(tmp_path / f"{i}.parquet")
        io.write_parquet(paths[-1], log_table(df), metadata={"episode": meta})
    assert paths[0].read_bytes() == paths[1].read_bytes()


def test_mismatched_prediction_is_executed_and_unsupported_is_not(sim_setup):
    cfg, pool, rows = sim_setup
    row = rows.loc["T1-clear-ambient-orbit"].to_dict()
    df, meta = run_episode(pool, row, _plan("patch"), "fake")
    assert meta["executed_primitive"] == "patch" and meta["reference_primitive"] == "orbit"
    # Accepted at the hover waypoint: within the acceptance radius of it.
    tol = cfg["sim"]["mission"]["acceptance_radius_m"]
    assert meta["termination"] == "completed"
    assert df["distance_m"].iloc[-1] == pytest.approx(0.30, abs=tol)
    df, meta = run_episode(pool, row, _plan("top_view", executable=False), "fake")
    assert meta["executed_primitive"] is None and not meta["executable"]
    assert (df["phase"] == "idle").all()
    score = metrics.score_episode(df, meta, metrics.Criteria())
    assert score["O"] == 0 and score["S"] == 0


class FakePlanner:
    """Stands in for coralplan.planner.api planners: answers by task text (orbit for
    any orbit phrasing, nothing parseable otherwise)."""

    def __init__(self, orbit_texts):
        self.orbit_texts = set(orbit_texts)
        self.seen = []

    def predict(self, images, texts):
        self.seen.append([im.shape for im in images])
        return ['{"primitive": "orbit", "view": "oblique", "priority": "high"}'
                if t in self.orbit_texts else "no idea" for t in texts]  # fmt: skip


def test_planner_loop_parses_plans(sim_setup, tmp_path):
    import cv2

    cfg, pool, rows = sim_setup
    man = rows.reset_index(drop=True)
    for r in man.to_dict("records"):
        cv2.imwrite(str(tmp_path / f"{r['episode_id']}.png"), initial_frame(pool, r)[..., ::-1])
    fake = FakePlanner(manifest.task_texts(cfg["sim"])["orbit"])
    plans = run_planner(fake, man, tmp_path)
    h, w = cfg["sim"]["camera"]["height"], cfg["sim"]["camera"]["width"]
    assert fake.seen == [[(h, w, 3)] * len(man)]
    orbit = plans.set_index("episode_id").loc["T1-clear-ambient-orbit"]
    assert orbit["primitive"] == "orbit" and orbit["executable"] and orbit["accepted"]
    other = plans.set_index("episode_id").loc["T1-clear-ambient-patch"]
    assert pd.isna(other["primitive"]) and not other["executable"]


def test_renderers_sharing_one_context_give_a_fresh_renderers_frames(sim_setup):
    import mujoco

    from coralplan.sim.episode import shared_context_renderer

    cfg, _, rows = sim_setup
    row = rows.iloc[0].to_dict()
    frames = []
    for make in (mujoco.Renderer, shared_context_renderer, shared_context_renderer):
        pool = PoolSim(cfg["sim"])
        pool._renderer = make(pool.model, *pool.shape)
        try:
            frames.append((initial_frame(pool, row), pool.observed_mask(row["target"])))
        finally:
            pool.close()  # a shared context outlives the pool's renderer
    for rgb, mask in frames[1:]:
        assert np.array_equal(rgb, frames[0][0]) and np.array_equal(mask, frames[0][1])


def test_instance_mask_is_the_segmentation_renders_mask(sim_setup):
    from coralplan.sim.episode import segmentation_mask

    cfg, _, rows = sim_setup
    pool = PoolSim(cfg["sim"])
    try:
        r = pool.renderer
        assert hasattr(r, "instance_mask")
        seen = 0
        for _, row in rows.head(6).iterrows():
            initial_frame(pool, row.to_dict())
            for target, info in pool.targets.items():  # the episode's target and the others
                r.enable_segmentation_rendering()
                r.update_scene(pool.data, camera=pool.cam_id)
                seg = r.render()
                r.disable_segmentation_rendering()
                fast = pool.observed_mask(target)
                assert fast.dtype == bool and fast.flags.c_contiguous
                assert np.array_equal(fast, segmentation_mask(seg, info.geom_ids))
                seen += int(fast.sum())
        assert seen > 0
    finally:
        pool.close()
