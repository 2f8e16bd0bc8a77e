"""The procedural CoralVLM generator: rendered images plus image-instruction-plan
records, deterministic from `data.generator.seed`.

`generate(data_cfg, out_dir)` writes `out_dir/images/<record_id>.png` and
returns the records (the columns of `coralplan.data.records.RECORD_COLUMNS`);
the caller validates and writes `records.parquet`.

Records
    synthetic        `synthetic_counts[health]` per health class; within each
                     class the primitives follow `primitive_mix` exactly
                     (largest-remainder allocation), then all synthetic records
                     are shuffled and numbered syn-00001, ...
    wild             `wild_complete_counts[health]` complete records with
                     `wild_primitive_mix`, plus `wild_indeterminate` records with
                     complete = False and null health and plan (wild-0001, ...).
                     Rendered with a visibly different look: greener, more
                     turbid water, a colour cast, blur, sensor noise, vignetting,
                     marine snow, fish and denser rubble; indeterminate images
                     are degraded further (the colony is hard to make out).
    physical_target  each pool target T1..T4 (`coralplan.world.corals.POOL_TARGETS`)
                     photographed `physical_views_per_target` times in the tiled
                     pool (clear water, lamps), primitives by `primitive_mix`;
                     health is the target's own (phys-t1-001, ...).

Scenes: how the image relates to the primitive
    Each record's scene kind is drawn given its primitive from
    `SCENE_GIVEN_PRIMITIVE` (0.6 the kind an annotator would pick that
    primitive for, the rest spread over the others), so the image carries real
    but imperfect information about the primitive:
        lone_colony     one colony, oblique standoff view, few neighbours   -> orbit
        close_patch     close view aimed at one patch (a white lesion on a
                        bleached colony)                                     -> patch
        reef_transect   many colonies on reef rubble, a view along the reef -> survey
        table_above     a flat colony (mostly table) seen from nearly above -> top-view
    In the pool the same kinds apply to the photographed target (reef_transect
    there is a side view along the row of the four targets); half the pool photos
    are instead taken from the simulator's start pose (kind `start_view`, any
    primitive), at every turbidity and lighting level (`pool_conditions`).
    Backgrounds: sand or reef rubble (seabed), tiles (pool). Health drives the
    colony colours (`coralplan.world.corals.health_patches`); water colour,
    turbidity, light and camera effects vary per record. The `scene` column
    holds "<kind>-<background>".

Instructions and the other plan slots: `coralplan.data.grammar`.
"""

from __future__ import annotations

import logging
import time
from pathlib import Path

import cv2
import numpy as np
import pandas as pd

from coralplan import vocab
from coralplan.data import grammar
from coralplan.data.render import FOVY_DEG, POOL_LAYOUT, Placement, Scene, World
from coralplan.io import atomic_path, remove_folder_partials
from coralplan.world import optics
from coralplan.world.corals import GROWTH_FORMS, POOL_TARGETS, health_patches

log = logging.getLogger("coralplan.data.generator")

DEFAULTS = {
    "seed": 2025,
    "image_size": 112,
    "synthetic_counts": {
        "healthy": 460,
        "partial_bleaching": 928,
        "severe_bleaching": 494,
        "dead": 596,
    },
    "wild_complete_counts": {
        "healthy": 40,
        "partial_bleaching": 36,
        "severe_bleaching": 2,
        "dead": 9,
    },
    "wild_indeterminate": 13,
    "physical_views_per_target": 24,
    "primitive_mix": {"orbit": 0.26, "patch": 0.17, "survey": 0.31, "top_view": 0.26},
    "wild_primitive_mix": {"orbit": 0.06, "patch": 0.05, "survey": 0.84, "top_view": 0.05},
}

SCENE_KINDS = ("lone_colony", "close_patch", "reef_transect", "table_above")
SCENE_GIVEN_PRIMITIVE = {
    "orbit": {"lone_colony": 0.60, "close_patch": 0.10, "reef_transect": 0.15, "table_above": 0.15},
    "patch": {"lone_colony": 0.20, "close_patch": 0.60, "reef_transect": 0.05, "table_above": 0.15},
    "survey": {
        "lone_colony": 0.20,
        "close_patch": 0.05,
        "reef_transect": 0.60,
        "table_above": 0.15,
    },
    "top_view": {
        "lone_colony": 0.20,
        "close_patch": 0.10,
        "reef_transect": 0.10,
        "table_above": 0.60,
    },
}
# Growth form of the main colony per scene kind (close_patch: uniform).
_FORM_GIVEN_KIND = {
    "lone_colony": {
        "branching": 0.3,
        "massive": 0.25,
        "columnar": 0.25,
        "table": 0.1,
        "encrusting": 0.1,
    },
    "close_patch": {f: 1.0 for f in GROWTH_FORMS},
    "reef_transect": {
        "branching": 0.3,
        "massive": 0.3,
        "columnar": 0.15,
        "table": 0.1,
        "encrusting": 0.15,
    },
    "table_above": {"table": 0.6, "encrusting": 0.2, "massive": 0.2},
}
# The pool's start pose, as the simulator sets it (sim.episode.start_standoff_m,
# sim.camera.tilt_deg, sim.episode.start_jitter_m defaults; a test keeps them equal):
# in the pool every trial starts there, whatever the primitive, so a share of the
# physical-target photos is taken from it, with every primitive (docs/vehicle_model.md).
POOL_START_STANDOFF_M = 1.0
POOL_START_TILT_DEG = 20.0
POOL_START_JITTER_M = 0.05
POOL_START_VIEW_SHARE = 0.5
POOL_CAMERA_EFFECTS_SHARE = 0.5
_SOURCE_CODE = {"synthetic": 1, "wild": 2, "physical_target": 3}
_TAN = np.tan(np.deg2rad(FOVY_DEG) / 2)


# ---------------------------------------------------------------- planning
def allocate(n: int, mix: dict[str, float], context: str = "primitive mix") -> list[str]:
    """`n` primitives in the proportions of `mix` (largest remainder; ties in
    vocabulary order), in vocabulary order."""
    unknown = sorted(set(mix) - set(vocab.PRIMITIVES))
    if unknown:
        raise ValueError(f"{context}: unknown primitive(s) {unknown}")
    p = np.array([float(mix.get(k, 0.0)) for k in vocab.PRIMITIVES])
    if np.any(p < 0) or p.sum() <= 0:
        raise ValueError(f"{context}: shares must be >= 0 with a positive sum, got {mix}")
    exact = n * p / p.sum()
    counts = np.floor(exact).astype(int)
    order = sorted(range(len(p)), key=lambda i: (-(exact[i] - counts[i]), i))
    for i in order[: n - counts.sum()]:
        counts[i] += 1
    return [k for k, c in zip(vocab.PRIMITIVES, counts, strict=True) for _ in range(c)]


def _counts(cfg: dict, key: str) -> dict[str, int]:
    counts = cfg[key]
    bad = sorted(set(counts) - set(vocab.HEALTH))
    if bad:
        raise ValueError(f"data.generator.{key}: unknown health class(es) {bad}")
    for h, n in counts.items():
        if int(n) != n or n < 0:
            raise ValueError(f"data.generator.{key}.{h}: must be an integer >= 0, got {n!r}")
    return {h: int(counts.get(h, 0)) for h in vocab.HEALTH}


def plan_records(cfg: dict) -> list[dict]:
    """Every record's identity, labels and scene kind, before any rendering."""
    seed = int(cfg["seed"])
    out: list[dict] = []

    def labelled(source: str, counts: dict[str, int], mix: dict, key: str) -> list[dict]:
        recs = []
        for health in vocab.HEALTH:
            prims = allocate(counts[health], mix, f"data.generator.{key}")
            for prim in prims:
                recs.append({"source": source, "health": health, "primitive": prim})
        return recs

    syn = labelled(
        "synthetic", _counts(cfg, "synthetic_counts"), cfg["primitive_mix"], "primitive_mix"
    )
    order = np.random.default_rng([seed, 11]).permutation(len(syn))
    for i, j in enumerate(order, 1):
        out.append({**syn[j], "record_id": f"syn-{i:05d}", "complete": True})

    wild = labelled(
        "wild",
        _counts(cfg, "wild_complete_counts"),
        cfg["wild_primitive_mix"],
        "wild_primitive_mix",
    )
    n_ind = int(cfg["wild_indeterminate"])
    wild += [{"source": "wild", "health": None, "primitive": None}] * n_ind
    order = np.random.default_rng([seed, 12]).permutation(len(wild))
    width = max(4, len(str(len(wild))))
    for i, j in enumerate(order, 1):
        rec = dict(wild[j])
        rec["complete"] = rec["health"] is not None
        out.append({**rec, "record_id": f"wild-{i:0{width}d}"})

    n_views = int(cfg["physical_views_per_target"])
    for ti, (name, colony) in enumerate(POOL_TARGETS.items()):
        prims = allocate(n_views, cfg["primitive_mix"], "data.generator.primitive_mix")
        order = np.random.default_rng([seed, 13, ti]).permutation(len(prims))
        for i, j in enumerate(order, 1):
            out.append(
                {
                    "record_id": f"phys-{name.lower()}-{i:03d}",
                    "source": "physical_target",
                    "health": colony.health,
                    "primitive": prims[j],
                    "complete": True,
                    "target": name,
                }
            )
    return out


# ------------------------------------------------------------------ scenes
class _Layout:
    """Non-overlapping footprints on the seabed."""

    def __init__(self) -> None:
        # Centres and radii in arrays (grown as needed, the first `n` rows used): one
        # vectorised overlap test per try, the same float64 hypot and sum per item as
        # a loop over the items.
        self.n = 0
        self._xyr = np.empty((3, 32))

    def free(self, x: float, y: float, r: float) -> bool:
        a, b, c = self._xyr[:, : self.n]
        return bool((np.hypot(x - a, y - b) > r + c).all())

    def add(self, x: float, y: float, r: float) -> None:
        if self.n == self._xyr.shape[1]:
            self._xyr = np.concatenate([self._xyr, np.empty_like(self._xyr)], axis=1)
        self._xyr[:, self.n] = (x, y, r)
        self.n += 1

    def place(self, rng, r, sampler, tries: int = 25):
        for _ in range(tries):
            x, y = sampler()
            if self.free(x, y, r):
                self.add(x, y, r)
                return x, y
        return None


def pool_conditions(rng: np.random.Generator) -> tuple[str, str]:
    """(turbidity, lighting) of one pool photo: every level of the trial matrix, uniformly,
    since the planner sees each of them in the pool (a quarter of the suite is "high")."""
    level = optics.TURBIDITY_LEVELS[int(rng.integers(len(optics.TURBIDITY_LEVELS)))]
    return level, optics.LIGHTING_LEVELS[int(rng.integers(len(optics.LIGHTING_LEVELS)))]


def _style(rng: np.random.Generator, domain: str) -> dict:
    """Water, light and camera effects of one record."""
    if domain == "synthetic":
        colour = grammar.draw(
            rng, {"ocean_blue": 0.35, "reef_turquoise": 0.4, "coastal_green": 0.25}
        )
        # No "clear" on the open seabed: with pool-clear water the seabed would end
        # in a sharp horizon instead of fading into the veiling light.
        level = grammar.draw(rng, {"low": 0.6, "medium": 0.32, "high": 0.08})
        gains = rng.uniform(0.95, 1.05, 3)
        post = {
            "gains": gains,
            "blur": rng.uniform(0.3, 0.7) if rng.random() < 0.5 else 0.0,
            "noise": rng.uniform(1.0, 3.0),
            "vignette": rng.uniform(0.0, 0.3),
            "snow": int(rng.integers(0, 12)) if rng.random() < 0.3 else 0,
        }
        sun = rng.uniform(0.45, 0.95)
        head = (rng.uniform(0.1, 0.3), rng.uniform(0.1, 0.4))
    elif domain in ("wild", "wild_indeterminate"):
        colour = grammar.draw(rng, {"coastal_green": 0.4, "murky_green": 0.35, "ocean_blue": 0.25})
        level = grammar.draw(rng, {"low": 0.45, "medium": 0.45, "high": 0.10})
        cast = rng.uniform([0.8, 0.9, 0.75], [1.25, 1.15, 1.2])
        post = {
            "gains": cast,
            "blur": rng.uniform(0.5, 1.1),
            "noise": rng.uniform(2.5, 6.0),
            "vignette": rng.uniform(0.25, 0.55),
            "snow": int(rng.integers(10, 50)),
        }
        if domain == "wild_indeterminate":
            level = "high"
            post["blur"] = rng.uniform(1.5, 3.0)
            post["noise"] = rng.uniform(6.0, 12.0)
        sun = rng.uniform(0.6, 1.1)
        head = (rng.uniform(0.15, 0.35), rng.uniform(0.15, 0.45))  # diver's strobe
    else:  # physical_target: the pool
        colour = "pool"
        level, lighting = pool_conditions(rng)
        # Half the photos keep the simulator's clean frame (water model only), half get
        # the camera effects a real pool camera adds.
        if rng.random() < POOL_CAMERA_EFFECTS_SHARE:
            post = {
                "gains": rng.uniform(0.97, 1.03, 3),
                "blur": rng.uniform(0.2, 0.6),
                "noise": rng.uniform(1.0, 3.0),
                "vignette": rng.uniform(0.1, 0.35),
            }
        else:
            post = {}
        preset = optics.LIGHTING[lighting]
        sun = preset.lamp_diffuse
        head = (preset.headlight_ambient, preset.headlight_diffuse)
    water = optics.turbidity_water(level, colour, rng)
    if domain == "wild_indeterminate":
        water = water.scaled(rng.uniform(1.1, 1.6))
    bright = rng.uniform(0.75, 1.15)
    water = optics.WaterParams(
        water.beta_d, water.beta_b, tuple(float(min(c * bright, 1.0)) for c in water.b_inf)
    )
    tint = np.array([0.85, 1.0, 1.0]) if domain != "physical_target" else np.ones(3)
    return {
        "water": water,
        "sun_dir": (rng.uniform(-0.5, 0.5), rng.uniform(-0.5, 0.5), -1.0),
        "sun_diffuse": tuple(float(x) for x in sun * tint),
        "headlight_ambient": float(head[0]),
        "headlight_diffuse": float(head[1]),
        "veil_gradient": float(rng.uniform(0.1, 0.4)),
        "post": post,
    }


def _sub_rng(rng: np.random.Generator) -> np.random.Generator:
    """An independent stream for colours, so that the rest of a scene does not
    depend on how many draws a health state's colours take."""
    return np.random.default_rng(int(rng.integers(2**62)))


def _neighbour_health(rng: np.random.Generator, health: str | None) -> str:
    if health is not None and rng.random() < 0.5:
        return health
    return vocab.HEALTH[int(rng.integers(len(vocab.HEALTH)))]


def _pick_slot(rng: np.random.Generator, world: World, form: str, exclude=()) -> str:
    keys = [k for k in world.forms[form] if k not in exclude]
    return keys[int(rng.integers(len(keys)))]


def _camera_outside(lookat, dist, az, el, colony, pos, yaw):
    """Back the camera off until it is outside the colony's footprint cylinder."""
    for _ in range(20):
        fwd = np.array(
            [
                np.cos(np.deg2rad(el)) * np.cos(np.deg2rad(az)),
                np.cos(np.deg2rad(el)) * np.sin(np.deg2rad(az)),
                np.sin(np.deg2rad(el)),
            ]
        )
        cam = np.asarray(lookat) - dist * fwd
        inside = (
            np.hypot(cam[0] - pos[0], cam[1] - pos[1]) < colony.footprint_radius * 1.05
            and cam[2] < colony.height * 1.1
        )
        if not inside:
            return dist
        dist *= 1.15
    return dist


def sample_scene(
    rng: np.random.Generator,
    world: World,
    rec: dict,
    kind: str,
    domain: str,
    start_view: bool = False,
) -> tuple[Scene, str, str]:
    """A scene for one record; returns (scene, growth form of the main colony, background).
    `start_view` (pool only): the camera takes the pool's start pose instead of the kind's."""
    health = rec["health"]
    style = _style(rng, domain)
    placements: list[Placement] = []
    layout = _Layout()
    if domain == "physical_target":
        region = "pool"
        background = "pool"
        colony = POOL_TARGETS[rec["target"]]
        tx, ty = POOL_LAYOUT[rec["target"]]
        yaw = 0.0
        form = colony.growth_form
        ground = (0.8, 0.85, 0.85)
    else:
        region = "seabed"
        if kind == "reef_transect":
            background = "reef" if rng.random() < 0.85 else "sand"
        else:
            background = (
                "reef" if rng.random() < (0.6 if domain != "synthetic" else 0.45) else "sand"
            )
        form = grammar.draw(rng, _FORM_GIVEN_KIND[kind])
        key = _pick_slot(rng, world, form)
        colony = world.slots[key].colony
        tx, ty, yaw = 0.0, 0.0, float(rng.uniform(0, 2 * np.pi))
        rgba, tissue = health_patches(health or _neighbour_health(rng, None), _sub_rng(rng))
        placements.append(Placement(key, tx, ty, yaw, rgba=rgba, tissue=tissue))
        layout.add(tx, ty, colony.footprint_radius)
        if background == "sand":
            ground = tuple(np.array([0.78, 0.72, 0.56]) * rng.uniform(0.85, 1.1))
        else:
            ground = tuple(np.array([0.46, 0.43, 0.35]) * rng.uniform(0.8, 1.15))
        used = {key}
        # Neighbours: many along a band for a reef transect, a few far ones otherwise.
        if kind == "reef_transect":
            n_col, n_rock = int(rng.integers(14, 23)), int(rng.integers(4, 11))

            def sampler():  # a band ahead of the camera, which looks along +x
                return rng.uniform(-0.5, 5.0), rng.uniform(-1.5, 1.5)

        else:
            reef = background == "reef"
            n_col = int(rng.integers(2, 6)) if reef else int(rng.integers(0, 3))
            n_rock = int(rng.integers(8, 21)) if reef else int(rng.integers(0, 5))
            if domain != "synthetic":
                n_rock += 6

            def sampler():
                a, r = rng.uniform(0, 2 * np.pi), rng.uniform(1.1, 4.0)
                return r * np.cos(a), r * np.sin(a)

        for _ in range(n_col):
            forms = [f for f in GROWTH_FORMS if set(world.forms[f]) - used]
            nform = forms[int(rng.integers(len(forms)))]
            nkey = _pick_slot(rng, world, nform, exclude=used)
            ncol = world.slots[nkey].colony
            xy = layout.place(rng, ncol.footprint_radius, sampler)
            if xy is None:
                continue
            used.add(nkey)
            nrgba, ntissue = health_patches(_neighbour_health(rng, health), _sub_rng(rng))
            yaw_n = float(rng.uniform(0, 2 * np.pi))
            placements.append(Placement(nkey, *xy, yaw_n, rgba=nrgba, tissue=ntissue))
        for i in range(min(n_rock, len(world.rock_sizes))):
            size = world.rock_sizes[i]
            xy = layout.place(
                rng, float(size[0]), sampler if kind == "reef_transect" else _ring(rng, 0.5)
            )
            if xy is None:
                continue
            grey = rng.uniform(0.35, 0.6)
            rgb = np.array([grey, grey * rng.uniform(0.92, 1.0), grey * rng.uniform(0.75, 0.92)])
            if rng.random() < 0.5:  # algal turf on rubble
                rgb = 0.5 * rgb + 0.5 * np.array([0.33, 0.36, 0.2])
            placements.append(
                Placement(
                    f"rock{i}", *xy, float(rng.uniform(0, 2 * np.pi)), rgba=np.append(rgb, 1.0)
                )
            )

    ref = np.array([tx, ty, colony.height / 2])
    rb = colony.bounding_radius
    if domain == "physical_target" and start_view:
        # The pool's start pose (coralplan.sim.episode.PoolSim.start_camera): the camera
        # at the start standoff from the target, its optical axis tilted down by the
        # camera tilt, with the start perturbation; azimuth free (it depends on where the
        # target stands in the pool).
        lookat = ref
        dist = POOL_START_STANDOFF_M + rng.normal(0, POOL_START_JITTER_M)
        el = -POOL_START_TILT_DEG + np.degrees(rng.normal(0, POOL_START_JITTER_M) / dist)
        az = rng.uniform(0, 360)
    elif kind == "lone_colony":
        dist = rb / _TAN * rng.uniform(1.4, 2.4)
        el, az = rng.uniform(-45, -12), rng.uniform(0, 360)
        lookat = ref + rng.normal(0, [0.3 * rb, 0.3 * rb, 0.1 * rb])
    elif kind == "close_patch":
        cents = colony.patch_centroids()
        if domain != "physical_target":
            rgba = placements[0].rgba
        else:
            rgba = colony.rgba()
        white = rgba[:, :3].min(axis=1)
        if health in ("partial_bleaching", "severe_bleaching") and rng.random() < 0.8:
            patch = (
                int(np.argmax(white)) if health == "partial_bleaching" else int(np.argmin(white))
            )
        else:
            patch = int(rng.integers(len(cents)))
        c, s = np.cos(yaw), np.sin(yaw)
        p = cents[patch]
        lookat = np.array([tx + c * p[0] - s * p[1], ty + s * p[0] + c * p[1], p[2]])
        theta = np.degrees(np.arctan2(lookat[1] - ty, lookat[0] - tx))
        az = theta + 180 + rng.uniform(-25, 25)
        el = rng.uniform(-65, -25)
        dist = rng.uniform(0.16, 0.32) + 0.3 * rb
        dist = _camera_outside(lookat, dist, az, el, colony, (tx, ty), yaw)
    elif kind == "reef_transect":
        if domain == "physical_target":
            lookat = np.array([rng.uniform(-0.6, 0.6), rng.uniform(-0.2, 0.2), 0.15])
            az = (90 if rng.random() < 0.5 else -90) + rng.uniform(-20, 20)
            dist = rng.uniform(1.6, 2.5)
            el = rng.uniform(-35, -15)
        else:
            lookat = np.array([rng.uniform(0.3, 1.5), rng.uniform(-0.3, 0.3), rng.uniform(0, 0.15)])
            az = rng.uniform(-25, 25)
            dist = rng.uniform(1.1, 2.4)
            el = rng.uniform(-38, -12)
    else:  # table_above
        dist = rb / _TAN * rng.uniform(1.1, 1.8) + colony.height
        el, az = rng.uniform(-89, -68), rng.uniform(0, 360)
        lookat = ref + rng.normal(0, [0.25 * rb, 0.25 * rb, 0.05 * rb])
    if domain == "wild_indeterminate":
        # Aim off the colony or far away: the reference plan cannot be read off.
        lookat = np.asarray(lookat) + np.append(rng.normal(0, 0.4, 2), 0.0)
        dist *= rng.uniform(1.0, 2.0)
    if domain in ("wild", "wild_indeterminate"):
        for i in range(int(rng.integers(2, 9))):
            fp = np.asarray(lookat) + np.append(rng.normal(0, 1.0, 2), rng.uniform(0.2, 1.2))
            hue = rng.uniform(0.2, 0.95, 3)
            placements.append(
                Placement(
                    f"fish{i}",
                    fp[0],
                    fp[1],
                    float(rng.uniform(0, 2 * np.pi)),
                    float(fp[2]),
                    np.append(hue, 1.0),
                )
            )
    scene = Scene(
        region=region,
        origin=(float(rng.uniform(-12, 12)), float(rng.uniform(-12, 12))),
        ground_rgb=tuple(float(g) for g in ground),
        placements=placements,
        lookat=tuple(float(v) for v in lookat),
        distance=float(dist),
        azimuth=float(az),
        elevation=float(el),
        noise_seed=int(rng.integers(2**31)),
        **style,
    )
    return scene, form, background


def _ring(rng: np.random.Generator, r_min: float):
    def sampler():
        a, r = rng.uniform(0, 2 * np.pi), rng.uniform(r_min, 4.0)
        return r * np.cos(a), r * np.sin(a)

    return sampler


# --------------------------------------------------------------- generate
def resolve_config(data_cfg: dict) -> dict:
    """`data.generator` with defaults filled in."""
    cfg = dict(DEFAULTS)
    cfg.update((data_cfg or {}).get("generator") or {})
    unknown = sorted(set(cfg) - set(DEFAULTS))
    if unknown:
        raise ValueError(f"data.generator: unknown key(s) {unknown}")
    return cfg


def record_for(rec: dict, rng: np.random.Generator, world: World) -> tuple[dict, np.ndarray]:
    """One record's row and image."""
    source = rec["source"]
    if source == "wild" and not rec["complete"]:
        domain = "wild_indeterminate"
        kind = SCENE_KINDS[int(rng.integers(len(SCENE_KINDS)))]
    else:
        domain = source
        kind = grammar.draw(rng, SCENE_GIVEN_PRIMITIVE[rec["primitive"]])
    start_view = source == "physical_target" and rng.random() < POOL_START_VIEW_SHARE
    scene, form, background = sample_scene(rng, world, rec, kind, domain, start_view)
    if start_view:
        kind = "start_view"
    state = grammar.visible_state(kind, scene.elevation, scene.distance, form, rec["health"])
    row = {
        "record_id": rec["record_id"],
        "image": f"images/{rec['record_id']}.png",
        "health": rec["health"],
        "source": source,
        "complete": bool(rec["complete"]),
        "target": rec.get("target"),
        "growth_form": form,
        "scene": grammar.scene_name(kind, background),
        "viewpoint": state["viewpoint"],
        "range": state["range"],
        "convention": None,
    }
    if rec["complete"]:
        convention = grammar.draw_convention(rng)
        plan = grammar.sample_plan(rng, rec["primitive"], state, convention)
        text, _tier = grammar.instruction(
            rng, rec["primitive"], state, plan, convention, wild=source == "wild"
        )
        row.update(plan)
        row["instruction"] = text
        row["convention"] = convention
    else:
        row.update({slot: None for slot in vocab.PLAN_SLOTS})
        row["instruction"] = grammar.indeterminate_instruction(rng)
    return row, world.render(scene)


def record_rng(seed: int, rec: dict) -> np.random.Generator:
    """The record's own random stream: fixed by the seed and the record's
    identity, independent of which other records are generated."""
    index = int(rec["record_id"].rsplit("-", 1)[1])
    sub = POOL_TARGETS_INDEX.get(rec.get("target"), 0)
    return np.random.default_rng([seed, _SOURCE_CODE[rec["source"]], sub, index])


def write_png(path: Path, rgb: np.ndarray, clean: bool = True) -> None:
    """PNG with fixed parameters (RGB, or one channel from a 2-D array), written under a
    temporary name then renamed (`clean`: as `io.atomic_path`)."""
    pixels = rgb if rgb.ndim == 2 else cv2.cvtColor(rgb, cv2.COLOR_RGB2BGR)
    ok, buf = cv2.imencode(".png", pixels, [cv2.IMWRITE_PNG_COMPRESSION, 3])
    if not ok:
        raise OSError(f"could not encode {path}")
    with atomic_path(path, ".png", clean=clean) as tmp:
        tmp.write_bytes(buf.tobytes())


def generate(data_cfg: dict, out_dir: Path, limit: int | None = None) -> pd.DataFrame:
    """Render every record's image into `out_dir/images/` and return the records.

    `data_cfg` is the `data` section of the config (only `generator` is read).
    `limit` renders only the first `limit` planned records (benchmarks).
    """
    cfg = resolve_config(data_cfg)
    out_dir = Path(out_dir)
    images = out_dir / "images"
    images.mkdir(parents=True, exist_ok=True)
    remove_folder_partials(images)  # once, not once per image (write_png)
    planned = plan_records(cfg)
    if limit is not None:
        planned = planned[:limit]
    seed = int(cfg["seed"])
    rows = []
    t0 = time.perf_counter()
    with World(seed, int(cfg["image_size"])) as world:
        log.info("compiled the scene world in %.2f s", time.perf_counter() - t0)
        for n, rec in enumerate(planned, 1):
            row, img = record_for(rec, record_rng(seed, rec), world)
            write_png(out_dir / row["image"], img, clean=False)
            rows.append(row)
            if n % 500 == 0:
                log.info(
                    "rendered %d/%d images (%.1f/s)",
                    n,
                    len(planned),
                    n / (time.perf_counter() - t0),
                )
    columns = [
        "record_id",
        "image",
        "health",
        "instruction",
        *vocab.PLAN_SLOTS,
        "source",
        "complete",
        "target",
        "growth_form",
        "scene",
        "viewpoint",
        "range",
        "convention",
    ]
    return pd.DataFrame(rows, columns=columns)


POOL_TARGETS_INDEX = {name: i + 1 for i, name in enumerate(POOL_TARGETS)}
