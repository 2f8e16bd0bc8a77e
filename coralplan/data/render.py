"""One compiled MuJoCo world that renders every CoralVLM image.

Compiling a model per image would cost far more than rendering it, so the
generator compiles a single world once and changes only run-time state between
renders: mocap poses of colonies, rocks and fish, material colours (health),
geom visibility (alpha 0 hides a geom: MuJoCo skips it), the sun light, the
headlight and the free camera. Water, colour cast, blur, noise and marine snow
are applied afterwards in numpy (`coralplan.world.optics.apply_water` on the ray
range from the depth render).

The world has two regions far apart (beyond the far clipping plane of each
other): the open seabed at the origin (sand or reef rubble, recoloured per
scene) and a tiled pool at x = POOL_X holding the four physical targets
`POOL_TARGETS` in a row. Scene coordinates (`Scene`) are relative to the
region's origin.
"""

from __future__ import annotations

import functools
import os

os.environ.setdefault("MUJOCO_GL", "egl")

from dataclasses import dataclass, field  # noqa: E402

import cv2  # noqa: E402
import numpy as np  # noqa: E402

from coralplan.world import optics  # noqa: E402
from coralplan.world.corals import (  # noqa: E402
    GROWTH_FORMS,
    N_PATCHES,
    POOL_TARGETS,
    Colony,
    geom_names,
    material_names,
    yaw_quat,
)

FOVY_DEG = 60.0
POOL_X = 200.0
POOL_HALF = (4.0, 3.0)  # pool floor half-size (m)
# Pool targets in a row along x, 0.9 m apart (region coordinates).
POOL_LAYOUT = {name: (-1.35 + 0.9 * i, 0.0) for i, name in enumerate(POOL_TARGETS)}
N_ROCKS = 30
SAND_TILE_M = 6.0  # the seabed texture repeats every 6 m
N_FISH = 12
_HIDDEN_POS = np.array([1000.0, 1000.0, -100.0])
_EXTENT = 10.0  # model.stat.extent: znear/zfar below are fractions of it
_ZNEAR, _ZFAR = 0.002, 4.0  # 2 cm .. 40 m


@dataclass
class Placement:
    """One visible object: `key` names a colony slot (see World.slots), a rock
    ("rock<i>") or a fish ("fish<i>"); rgba is per patch (colonies) or one colour."""

    key: str
    x: float
    y: float
    yaw: float = 0.0
    z: float = 0.0
    rgba: np.ndarray | None = None
    # Colonies: each patch's tissue (index into corals.TISSUES), when the caller needs
    # the per-pixel ground truth (`World.render(..., segment=True)`).
    tissue: np.ndarray | None = None


@dataclass
class Scene:
    """Everything that changes between two renders of the world."""

    region: str  # "seabed" | "pool"
    ground_rgb: tuple[float, float, float]
    placements: list[Placement]
    lookat: tuple[float, float, float]
    distance: float
    azimuth: float  # degrees, MuJoCo free-camera convention
    elevation: float  # degrees, negative looks down
    water: optics.WaterParams
    sun_dir: tuple[float, float, float] = (0.2, 0.1, -1.0)
    sun_diffuse: tuple[float, float, float] = (0.7, 0.75, 0.75)
    headlight_ambient: float = 0.2
    headlight_diffuse: float = 0.3
    veil_gradient: float = 0.25  # veiling light brighter towards the image top
    post: dict = field(default_factory=dict)  # see `postprocess`
    noise_seed: int = 0
    # Where on the seabed the scene is set (the ground texture differs from
    # place to place); ignored in the pool.
    origin: tuple[float, float] = (0.0, 0.0)


def postprocess(img: np.ndarray, rng: np.random.Generator, post: dict) -> np.ndarray:
    """Camera effects after the water model.

    gains (3,): colour cast; blur: Gaussian sigma (px); noise: sensor noise
    sigma (8-bit units); vignette: 0..1 darkening at the corners; snow: number
    of marine-snow particles.
    """
    out = img.astype(np.float32)
    h, w = img.shape[:2]
    if post.get("gains") is not None:
        out *= np.asarray(post["gains"], np.float32)[None, None]
    snow = int(post.get("snow", 0))
    if snow:
        ys = rng.integers(0, h, snow)
        xs = rng.integers(0, w, snow)
        out[ys, xs] = out[ys, xs] * 0.3 + 255 * rng.uniform(0.5, 0.9, (snow, 1)).astype(np.float32)
    if post.get("vignette", 0) > 0:
        out *= (1 - post["vignette"] * _vignette_radius(h, w))[..., None].astype(np.float32)
    if post.get("blur", 0) > 0:
        out = cv2.GaussianBlur(out, (0, 0), float(post["blur"]))
    if post.get("noise", 0) > 0:
        out += rng.normal(0, post["noise"], out.shape).astype(np.float32)
    return np.clip(np.round(out), 0, 255).astype(np.uint8)


@functools.lru_cache(maxsize=8)
def _vignette_radius(h: int, w: int) -> np.ndarray:
    """Squared distance from the image centre over 2 (1 at the corners), clipped to
    [0, 1]; the same for every image of a size (read-only: it is shared)."""
    yy, xx = np.mgrid[0:h, 0:w]
    r2 = ((xx - w / 2 + 0.5) / (w / 2)) ** 2 + ((yy - h / 2 + 0.5) / (h / 2)) ** 2
    out = np.clip(r2 / 2, 0, 1)
    out.flags.writeable = False
    return out


@dataclass
class _Slot:
    key: str
    colony: Colony
    mocap: int
    geoms: np.ndarray
    mats: np.ndarray


class World:
    """The compiled scene template and its renderer. Use as a context manager
    (or call `close`): the GL context is released explicitly."""

    def __init__(self, seed: int, image_size: int, per_form: int = 10):
        rng = np.random.default_rng([seed, 1])
        self.image_size = image_size
        colonies: dict[str, Colony] = {}
        for form in GROWTH_FORMS:
            for i in range(per_form):
                colonies[f"{form}{i}"] = Colony(
                    form, seed=int(rng.integers(2**31)), scale=float(rng.uniform(0.3, 0.8))
                )
        self.forms = {
            f: [k for k in colonies if colonies[k].growth_form == f] for f in GROWTH_FORMS
        }
        rocks = [
            np.array([1.0, rng.uniform(0.55, 1.0), rng.uniform(0.3, 0.65)])
            * rng.uniform(0.06, 0.32)
            for _ in range(N_ROCKS)
        ]
        fish = [rng.uniform(0.05, 0.14) for _ in range(N_FISH)]
        xml = self._xml(colonies, rocks, fish, image_size)
        sand = _sand_texture(np.random.default_rng([seed, 2]))
        # Imported here: the planner's jobs import this module (pretraining renders) but
        # most of them never render, and mujoco costs a job's start-up a tenth of a second.
        import mujoco

        self.model = mujoco.MjModel.from_xml_string(xml, assets={"sand.png": sand})
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.slots: dict[str, _Slot] = {}
        for key, col in [*colonies.items(), *POOL_TARGETS.items()]:
            self.slots[key] = _Slot(
                key,
                col,
                int(m.body(key).mocapid[0]),
                np.array([m.geom(g).id for g in geom_names(key)]),
                np.array([m.material(n).id for n in material_names(key)]),
            )
        for i in range(N_ROCKS):
            self.slots[f"rock{i}"] = self._simple_slot(f"rock{i}", [f"rock{i}_g"])
        for i in range(N_FISH):
            self.slots[f"fish{i}"] = self._simple_slot(
                f"fish{i}", [f"fish{i}_body", f"fish{i}_tail"]
            )
        self.rock_sizes = rocks
        self.ground_mat = m.material("ground_mat").id
        self._ground = m.geom("ground").id
        self._ground_alpha = float(m.geom_rgba[self._ground, 3])
        self._dynamic_geoms = np.concatenate([s.geoms for s in self.slots.values()])
        self._movable_mocaps = np.array(
            [s.mocap for k, s in self.slots.items() if k not in POOL_TARGETS]
        )
        self.far = m.vis.map.zfar * m.stat.extent
        self.renderer = mujoco.Renderer(m, image_size, image_size)
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        self._range_factor = optics.depth_to_range(
            np.ones((image_size, image_size)), FOVY_DEG
        )  # ray length per unit depth, fixed by the intrinsics

    def _simple_slot(self, body: str, geoms: list[str]) -> _Slot:
        m = self.model
        ids = np.array([m.geom(g).id for g in geoms])
        return _Slot(body, None, int(m.body(body).mocapid[0]), ids, m.geom_matid[ids].copy())

    @staticmethod
    def _xml(colonies, rocks, fish, size) -> str:
        off = max(size, 640)
        assets = [
            '<texture name="sand_tex" type="2d" file="sand.png"/>',
            f'<material name="ground_mat" texture="sand_tex" texrepeat="{1 / SAND_TILE_M:.5g} '
            f'{1 / SAND_TILE_M:.5g}" texuniform="true" rgba="0.75 0.7 0.55 1" specular="0.05"/>',
            '<texture name="tile_tex" type="2d" builtin="checker" width="64" height="64" '
            'rgb1="0.82 0.9 0.93" rgb2="0.7 0.84 0.9" mark="edge" markrgb="0.55 0.62 0.66"/>',
            '<material name="pool_mat" texture="tile_tex" texrepeat="6 6" texuniform="true"/>',
            '<texture name="rock_tex" type="2d" builtin="flat" width="64" height="64" '
            'rgb1="1 1 1" rgb2="1 1 1" mark="random" random="0.4" markrgb="0.55 0.55 0.5"/>',
        ]
        bodies = []
        for key, col in [*colonies.items(), *POOL_TARGETS.items()]:
            assets.append(col.mjcf_assets(key))
            pos = (
                (POOL_X + POOL_LAYOUT[key][0], POOL_LAYOUT[key][1], 0)
                if key in POOL_TARGETS
                else _HIDDEN_POS
            )
            bodies.append(col.mjcf_body(key, pos=pos, mocap=True))
        for i, r in enumerate(rocks):
            assets.append(
                f'<material name="rock{i}_mat" texture="rock_tex" rgba="0.5 0.48 0.42 1"/>'
            )
            bodies.append(
                f'<body name="rock{i}" mocap="true" pos="{_v(_HIDDEN_POS)}"><geom name="rock{i}_g" '
                f'type="ellipsoid" size="{_v(r)}" material="rock{i}_mat" contype="0" '
                f'conaffinity="0"/></body>'
            )
        for i, length in enumerate(fish):
            assets.append(f'<material name="fish{i}_mat" rgba="0.6 0.6 0.3 1" specular="0.4"/>')
            bodies.append(
                f'<body name="fish{i}" mocap="true" pos="{_v(_HIDDEN_POS)}">'
                f'<geom name="fish{i}_body" type="ellipsoid" size="{_v([length, length * 0.22, length * 0.38])}" '
                f'material="fish{i}_mat" contype="0" conaffinity="0"/>'
                f'<geom name="fish{i}_tail" type="ellipsoid" pos="{_v([-length * 1.05, 0, 0])}" '
                f'size="{_v([length * 0.25, length * 0.05, length * 0.3])}" material="fish{i}_mat" '
                f'contype="0" conaffinity="0"/></body>'
            )
        px, (hx, hy) = POOL_X, POOL_HALF
        walls = "".join(
            f'<geom type="box" pos="{_v(p)}" size="{_v(s)}" material="pool_mat" contype="0" conaffinity="0"/>'
            for p, s in [
                ((px + hx, 0, 0.8), (0.05, hy, 0.8)),
                ((px - hx, 0, 0.8), (0.05, hy, 0.8)),
                ((px, hy, 0.8), (hx, 0.05, 0.8)),
                ((px, -hy, 0.8), (hx, 0.05, 0.8)),
            ]
        )
        return f"""<mujoco model="coralvlm_world">
  <statistic extent="{_EXTENT}" center="0 0 0"/>
  <visual>
    <global fovy="{FOVY_DEG}" offwidth="{off}" offheight="{off}"/>
    <map znear="{_ZNEAR}" zfar="{_ZFAR}"/>
    <quality shadowsize="0"/>
    <headlight ambient="0.2 0.2 0.2" diffuse="0.3 0.3 0.3" specular="0.05 0.05 0.05"/>
  </visual>
  <asset>
{chr(10).join(assets)}
  </asset>
  <worldbody>
    <light name="sun" directional="true" pos="0 0 20" dir="0.2 0.1 -1" castshadow="false"
           diffuse="0.7 0.75 0.75" specular="0.1 0.1 0.1"/>
    <geom name="ground" type="plane" size="40 40 0.1" material="ground_mat" contype="0" conaffinity="0"/>
    <geom name="pool_floor" type="plane" pos="{px} 0 0.001" size="{hx} {hy} 0.1" material="pool_mat"
          contype="0" conaffinity="0"/>
    {walls}
{chr(10).join(bodies)}
  </worldbody>
</mujoco>"""

    # ------------------------------------------------------------------ render
    def render(self, scene: Scene, segment: bool = False):
        """Render one scene: HxWx3 uint8 after water and camera effects; with `segment`,
        also the (H, W) int32 id of the geom each pixel shows (-1: none), unblurred."""
        import mujoco  # loaded by __init__ already

        m, d = self.model, self.data
        ox, oy = (POOL_X, 0.0) if scene.region == "pool" else scene.origin
        # Hide every movable object; pool targets stay in their layout.
        m.geom_rgba[self._dynamic_geoms, 3] = 0.0
        d.mocap_pos[self._movable_mocaps] = _HIDDEN_POS
        if scene.region == "pool":
            for key in POOL_TARGETS:
                m.geom_rgba[self.slots[key].geoms, 3] = 1.0
        # The seabed plane lies wholly beyond the far clipping plane of every pool view
        # (the regions are POOL_X apart): hiding it there leaves every pixel as it is
        # and saves drawing its grid (a third of a render).
        m.geom_rgba[self._ground, 3] = 0.0 if scene.region == "pool" else self._ground_alpha
        for p in scene.placements:
            slot = self.slots.get(p.key)
            if slot is None:
                raise KeyError(f"scene places unknown object {p.key!r}")
            d.mocap_pos[slot.mocap] = (ox + p.x, oy + p.y, p.z)
            d.mocap_quat[slot.mocap] = yaw_quat(p.yaw)
            m.geom_rgba[slot.geoms, 3] = 1.0
            if p.rgba is not None:
                rgba = np.asarray(p.rgba, float)
                if slot.colony is not None:
                    m.mat_rgba[slot.mats] = rgba.reshape(N_PATCHES, 4)
                else:
                    m.mat_rgba[slot.mats] = rgba.reshape(-1, 4)[0]
        m.mat_rgba[self.ground_mat, :3] = scene.ground_rgb
        m.light_dir[0] = np.asarray(scene.sun_dir) / np.linalg.norm(scene.sun_dir)
        m.light_diffuse[0] = scene.sun_diffuse
        m.vis.headlight.ambient[:] = scene.headlight_ambient
        m.vis.headlight.diffuse[:] = scene.headlight_diffuse
        mujoco.mj_forward(m, d)
        cam = self.camera
        cam.lookat[:] = (ox + scene.lookat[0], oy + scene.lookat[1], scene.lookat[2])
        cam.distance = scene.distance
        cam.azimuth = scene.azimuth
        cam.elevation = scene.elevation
        r = self.renderer
        r.update_scene(d, cam)
        rgb = r.render().copy()
        r.enable_depth_rendering()
        try:
            depth = r.render().astype(np.float64)
        finally:
            r.disable_depth_rendering()
        rng_m = np.where(depth >= self.far * 0.999, np.inf, depth * self._range_factor)
        h = rgb.shape[0]
        gain = 1 + scene.veil_gradient * (0.5 - (np.arange(h) + 0.5) / h) * 2
        img = optics.apply_water(rgb, rng_m, scene.water, veil_gain=gain[:, None])
        img = postprocess(img, np.random.default_rng(scene.noise_seed), scene.post)
        if not segment:
            return img
        r.enable_segmentation_rendering()
        try:
            seg = r.render()
        finally:
            r.disable_segmentation_rendering()
        ids = np.where(seg[:, :, 1] == int(mujoco.mjtObj.mjOBJ_GEOM), seg[:, :, 0], -1)
        return img, ids.astype(np.int32)

    def close(self) -> None:
        if getattr(self, "renderer", None) is not None:
            self.renderer.close()
            self.renderer = None

    def __enter__(self) -> World:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _sand_texture(rng: np.random.Generator, size: int = 512) -> bytes:
    """Seabed albedo (PNG bytes, grey, tinted by the material): low-frequency
    mottling, wind-free sand ripples and fine grain over SAND_TILE_M metres.
    Coarse structure matters: it keeps distant views of the seabed from looking
    alike (and from sharing a difference hash)."""
    yy, xx = np.mgrid[0:size, 0:size] / size * 2 * np.pi
    mottle = np.zeros((size, size))
    for _ in range(10):  # integer wave numbers keep the texture seamless
        kx, ky = rng.integers(-4, 5, 2)
        mottle += np.sin(kx * xx + ky * yy + rng.uniform(0, 2 * np.pi))
    mottle /= np.abs(mottle).max()
    kx, ky = rng.integers(20, 30), rng.integers(-6, 7)
    ripples = np.sin(kx * xx + ky * yy + 1.5 * np.sin(2 * xx + yy))
    grain = rng.normal(0, 1, (size, size))
    albedo = 0.78 + 0.16 * mottle + 0.05 * ripples + 0.05 * grain
    img = np.clip(albedo * 255, 0, 255).astype(np.uint8)
    ok, buf = cv2.imencode(".png", np.repeat(img[..., None], 3, axis=2))
    assert ok
    return buf.tobytes()


def _v(a) -> str:
    return " ".join(f"{x:.5g}" for x in np.asarray(a, float).ravel())
