"""Procedural coral colonies: the asset library shared by the CoralVLM generator
and the MuJoCo pool simulator.

A `Colony` is deterministic from `(growth_form, seed, scale)`: the same values
give the same vertices, the same MJCF text and the same reference geometry.
Health only changes colours, never geometry, so a compiled model can be
recoloured at run time (`health_rgba` + `model.mat_rgba`) without recompiling.

Geometry
    Every colony is one triangle mesh in its body frame: base on the plane
    z = 0, centred on the z axis, footprint diameter about `scale` metres,
    height `colony.height`. The mesh is split into `N_PATCHES` sub-meshes
    ("patches") by a smooth 3-D noise field, so each patch is a spatially
    coherent blotch of the colony surface. Each patch is one MuJoCo mesh geom
    with its own material; bleaching whitens some patches (white blotches),
    death greys all of them.

Growth forms (`GROWTH_FORMS`)
    branching   tree of tapered cylinders (Acropora / Pocillopora-like thicket)
    massive     lobed boulder (Porites-like hemisphere with low-frequency bumps)
    table       plate on a short stalk, wavy rim (tabular Acropora)
    encrusting  low, irregular sheet draped over the substrate
    columnar    cluster of upright, dome-topped columns

MJCF API (names are prefixed so many colonies fit in one model)
    colony.mjcf_assets(prefix, collision=False)
                                     -> <mesh>/<material>/<texture> lines for <asset>
                                        (plus the collision hull mesh f"{prefix}_hull")
    colony.mjcf_body(name, pos, yaw, prefix=None, mocap=False, group=GEOM_GROUP,
                     collide=False)  -> a <body> whose geoms are named
                                        f"{name}{GEOM_SEP}{i}" (i = patch index) and a
                                        site f"{name}_ref" at the reference point;
                                        with `collide`, one more geom
                                        f"{name}_collision" (see Collisions)
    geom_names(name)                 -> the geom names of one colony body, for
                                        target-instance segmentation (`model.geom(...)`)
    material_names(prefix)           -> the patch material names, for recolouring
    colony.mjcf_model(name)          -> a stand-alone model (colony on a plane)

Collisions
    The visual patch geoms never collide (a patch is a scattered blotch, its
    convex hull would be nonsense). With `collide=True` the body gets one
    collision-only geom: the convex hull of the whole colony mesh (MuJoCo takes
    the hull of a mesh given by vertices alone), in `COLLISION_GROUP`, which is
    not rendered, so images and target-instance segmentation are unchanged.
    A hull is conservative for branching and table forms (it fills the gaps
    between branches and under the plate), which is what a vehicle hull meets.

Colours
    colony.rgba(health=None, variant=0) -> (N_PATCHES, 4) per-patch RGBA, fixed
                                        by (seed, health, variant); what
                                        mjcf_assets writes for colony.health
    health_rgba(health, rng)         -> the same from any generator (random pigment)
    Recolour a compiled model with `model.mat_rgba[material ids] = rgba`.

Reference geometry (body frame, metres), for projecting reference masks with
OpenCV's camera model (`coralplan.world.camera`: `cv2.projectPoints` arithmetic, then one
`cv2.fillConvexPoly` per triangle):
    colony.triangles()        -> float array (T, 3, 3)
    colony.reference_point()  -> float array (3,), the colony centre at mid-height
    colony.bounding_radius    -> radius of the sphere about the reference point
                                 that holds every vertex
    colony.height, colony.footprint_radius
    colony.patch_centroids()  -> (N_PATCHES, 3), e.g. to aim a camera at a lesion
    colony.vertices / faces / face_patch: the raw mesh

`POOL_TARGETS` holds the four physical targets T1..T4 of the pool (four growth
forms, four health states), used by the simulator and photographed for the
physical-target training records.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field

import numpy as np

GROWTH_FORMS = ("branching", "massive", "table", "encrusting", "columnar")
HEALTH_STATES = ("healthy", "partial_bleaching", "severe_bleaching", "dead")
N_PATCHES = 6
GEOM_SEP = "_p"
# MuJoCo geom group of coral geoms (groups 0-2 are drawn by default).
GEOM_GROUP = 2
# Group of the collision-only hull geom: hidden from rendering and segmentation.
COLLISION_GROUP = 3


# --------------------------------------------------------------------------- noise
class _Noise:
    """Smooth deterministic 3-D noise: a sum of random plane waves.

    Cheap, seedable and band-limited, which is all the shapes and patch maps
    need (no lattice artefacts at these resolutions).
    """

    def __init__(self, rng: np.random.Generator, n_waves: int, freq: float, amplitude: float = 1):
        dirs = rng.normal(size=(n_waves, 3))
        dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
        self.k = dirs * freq * rng.uniform(0.6, 1.4, size=(n_waves, 1))
        self.phase = rng.uniform(0, 2 * np.pi, size=n_waves)
        self.scale = amplitude / np.sqrt(n_waves / 2)

    def __call__(self, p: np.ndarray) -> np.ndarray:
        return self.scale * np.sin(p @ self.k.T + self.phase).sum(axis=-1)


# ----------------------------------------------------------------- mesh builders
class _MeshBuilder:
    def __init__(self) -> None:
        self.verts: list[np.ndarray] = []
        self.faces: list[np.ndarray] = []
        self.n = 0

    def add(self, verts: np.ndarray, faces: np.ndarray) -> None:
        self.verts.append(np.asarray(verts, float))
        self.faces.append(np.asarray(faces, int) + self.n)
        self.n += len(verts)

    def build(self) -> tuple[np.ndarray, np.ndarray]:
        return np.concatenate(self.verts), np.concatenate(self.faces)


def _grid_faces(n_rows: int, n_cols: int, wrap: bool) -> np.ndarray:
    """Quads of an (n_rows x n_cols) vertex grid as triangles (CCW seen from outside)."""
    faces = []
    cols = n_cols if wrap else n_cols - 1
    for i in range(n_rows - 1):
        for j in range(cols):
            a = i * n_cols + j
            b = i * n_cols + (j + 1) % n_cols
            c = (i + 1) * n_cols + j
            d = (i + 1) * n_cols + (j + 1) % n_cols
            faces += [(a, b, d), (a, d, c)]
    return np.array(faces, int)


def _frame(axis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    axis = axis / np.linalg.norm(axis)
    helper = np.array([1.0, 0, 0]) if abs(axis[0]) < 0.9 else np.array([0, 1.0, 0])
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u)
    return u, np.cross(axis, u)


def _tube(mb: _MeshBuilder, p0, p1, r0: float, r1: float, sides: int = 6, cap: bool = True) -> None:
    """Tapered open cylinder p0 -> p1, optionally closed by a pointed dome at p1."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    axis = p1 - p0
    u, v = _frame(axis)
    ang = np.linspace(0, 2 * np.pi, sides, endpoint=False)
    ring = np.cos(ang)[:, None] * u + np.sin(ang)[:, None] * v
    verts = np.concatenate([p0 + r0 * ring, p1 + r1 * ring])
    faces = _grid_faces(2, sides, wrap=True)
    if cap:
        tip = p1 + axis / np.linalg.norm(axis) * r1 * 0.9
        verts = np.concatenate([verts, tip[None]])
        t = 2 * sides
        faces = np.concatenate(
            [faces, np.array([(sides + j, sides + (j + 1) % sides, t) for j in range(sides)])]
        )
    mb.add(verts, faces)


def _polar_surface(
    mb: _MeshBuilder, radius_fn, height_fn, n_rings: int, n_sectors: int, flip: bool = False
) -> np.ndarray:
    """A disc-topology surface: centre vertex + rings; returns the outer-ring vertex ids."""
    phi = np.linspace(0, 2 * np.pi, n_sectors, endpoint=False)
    rho = np.linspace(0, 1, n_rings + 1)[1:]
    rr = radius_fn(phi)  # (S,)
    xy = rho[:, None, None] * np.stack([np.cos(phi) * rr, np.sin(phi) * rr], -1)[None]
    z = height_fn(rho[:, None] * np.ones_like(phi)[None], xy)
    ring_verts = np.concatenate([xy, z[..., None]], -1).reshape(-1, 3)
    centre = np.array([[0.0, 0.0, float(height_fn(np.zeros((1, 1)), np.zeros((1, 1, 2)))[0, 0])]])
    verts = np.concatenate([centre, ring_verts])
    faces = [(0, 1 + j, 1 + (j + 1) % n_sectors) for j in range(n_sectors)]
    # Grid rows run outwards, so the quads must be flipped to face +z.
    grid = _grid_faces(n_rings, n_sectors, wrap=True)[:, ::-1] + 1
    faces = np.concatenate([np.array(faces), grid])
    if flip:
        faces = faces[:, ::-1]
    base = mb.n
    mb.add(verts, faces)
    return base + 1 + (n_rings - 1) * n_sectors + np.arange(n_sectors)


# --------------------------------------------------------------- growth forms
def _branching(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    mb = _MeshBuilder()
    n_trunks = int(rng.integers(5, 9))
    budget = [140]

    def grow(p, d, r, length, depth):
        if budget[0] <= 0:
            return
        budget[0] -= 1
        d = d + rng.normal(scale=0.18, size=3)
        d[2] = max(d[2], 0.25)  # corals grow towards the light
        d /= np.linalg.norm(d)
        q = p + d * length
        terminal = depth >= 4 or r < 0.012
        _tube(mb, p, q, r, r * 0.82, sides=6, cap=terminal)
        if terminal:
            return
        n_children = 2 if rng.random() < 0.7 else 1
        for _ in range(n_children):
            spread = rng.normal(scale=0.45, size=3)
            grow(q, d + spread, r * 0.78, length * rng.uniform(0.75, 0.95), depth + 1)

    for k in range(n_trunks):
        a = 2 * np.pi * k / n_trunks + rng.uniform(-0.3, 0.3)
        rad = rng.uniform(0.0, 0.18)
        p = np.array([np.cos(a) * rad, np.sin(a) * rad, 0.0])
        d = np.array([np.cos(a) * 0.6, np.sin(a) * 0.6, 1.0])
        grow(p, d, rng.uniform(0.035, 0.05), rng.uniform(0.12, 0.17), 0)
    return mb.build()


def _massive(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    lobes = _Noise(rng, 10, 2.5, 0.22)
    bumps = _Noise(rng, 24, 9.0, 0.035)
    n_lat, n_lon = 14, 28
    theta = np.linspace(0, np.pi * 0.55, n_lat)  # polar angle from the top, to below equator
    phi = np.linspace(0, 2 * np.pi, n_lon, endpoint=False)
    dirs = np.stack(
        [
            np.sin(theta)[:, None] * np.cos(phi)[None],
            np.sin(theta)[:, None] * np.sin(phi)[None],
            np.cos(theta)[:, None] * np.ones_like(phi)[None],
        ],
        -1,
    )
    r = 0.5 * (1 + lobes(dirs) + bumps(dirs))
    verts = dirs * r[..., None]
    verts[..., 2] *= rng.uniform(0.75, 1.0)
    zmin = verts[-1, :, 2].min()
    verts[..., 2] -= zmin
    verts[..., 2] = np.maximum(verts[..., 2], 0)
    verts = verts.reshape(-1, 3)
    top = np.array([[0, 0, verts[:n_lon, 2].mean()]])
    verts = np.concatenate([top, verts[n_lon:]])
    faces = [(0, 1 + j, 1 + (j + 1) % n_lon) for j in range(n_lon)]
    grid = _grid_faces(n_lat - 1, n_lon, wrap=True)[:, ::-1] + 1  # outward normals
    faces = np.concatenate([np.array(faces), grid])
    return verts, faces


def _table(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    mb = _MeshBuilder()
    stalk_h = rng.uniform(0.12, 0.2)
    _tube(mb, (0, 0, 0), (0, 0, stalk_h), 0.07, 0.05, sides=8, cap=False)
    rim = _Noise(rng, 8, 1.0, 0.13)
    wave = _Noise(rng, 16, 6.0, 0.012)
    tilt = rng.normal(scale=0.06, size=2)
    cup = rng.uniform(0.03, 0.09)
    thick = 0.035

    def radius_fn(phi):
        pts = np.stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)], -1)
        return 0.5 * (1 + rim(pts * 3))

    def top_fn(rho, xy):
        p = np.concatenate([xy * 4, np.zeros(xy.shape[:-1] + (1,))], -1)
        return stalk_h + thick + cup * rho**2 + xy @ tilt + wave(p)

    def bottom_fn(rho, xy):
        return top_fn(rho, xy) - thick * (1 - 0.7 * rho)

    outer_top = _polar_surface(mb, radius_fn, top_fn, 7, 36)
    outer_bot = _polar_surface(mb, radius_fn, bottom_fn, 7, 36, flip=True)
    verts, faces = mb.build()
    s = len(outer_top)
    rim_faces = []
    for j in range(s):
        a, b = outer_top[j], outer_top[(j + 1) % s]
        c, d = outer_bot[j], outer_bot[(j + 1) % s]
        rim_faces += [(a, c, d), (a, d, b)]
    return verts, np.concatenate([faces, np.array(rim_faces)])


def _encrusting(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    mb = _MeshBuilder()
    outline = _Noise(rng, 10, 1.0, 0.22)
    relief = _Noise(rng, 18, 7.0, 0.025)
    h = rng.uniform(0.14, 0.22)

    def radius_fn(phi):
        pts = np.stack([np.cos(phi), np.sin(phi), np.zeros_like(phi)], -1)
        return 0.5 * (1 + outline(pts * 2.5))

    def height_fn(rho, xy):
        p = np.concatenate([xy * 3, np.zeros(xy.shape[:-1] + (1,))], -1)
        return np.maximum(h * np.sqrt(np.clip(1 - rho**2, 0, 1)) + relief(p) * (1 - rho), 0.003)

    _polar_surface(mb, radius_fn, height_fn, 8, 40)
    return mb.build()


def _columnar(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    mb = _MeshBuilder()
    n = int(rng.integers(6, 11))
    for _ in range(n):
        a, rad = rng.uniform(0, 2 * np.pi), 0.34 * np.sqrt(rng.uniform(0, 1))
        base = np.array([np.cos(a) * rad, np.sin(a) * rad, 0])
        top = base + np.array([*rng.normal(scale=0.04, size=2), rng.uniform(0.25, 0.6)])
        r = rng.uniform(0.05, 0.08)
        _tube(mb, base, top, r, r * 0.9, sides=8, cap=True)
    return mb.build()


_BUILDERS = {
    "branching": _branching,
    "massive": _massive,
    "table": _table,
    "encrusting": _encrusting,
    "columnar": _columnar,
}


# ------------------------------------------------------------------- colours
# Linear-ish sRGB base colours. Pigmented coral tissue owes its colour to
# zooxanthellae (browns, olive greens) and host pigments (purples, pinks);
# bleached tissue shows the white skeleton; dead skeleton is grey and soon
# overgrown by brown-green algal turf.
_PIGMENTS = np.array(
    [
        (0.48, 0.33, 0.18),  # brown
        (0.40, 0.30, 0.14),  # dark brown
        (0.36, 0.42, 0.20),  # olive green
        (0.28, 0.45, 0.30),  # green
        (0.46, 0.26, 0.44),  # purple
        (0.58, 0.36, 0.40),  # pinkish
        (0.52, 0.44, 0.22),  # golden
    ]
)
_BLEACHED = np.array((0.93, 0.92, 0.88))
_DEAD_GREY = np.array((0.50, 0.50, 0.47))
_ALGAL_TURF = np.array((0.36, 0.38, 0.22))

# Fraction of patches that are bleached, per health state (drawn per call).
_BLEACHED_FRACTION = {
    "healthy": (0.0, 0.0),
    "partial_bleaching": (0.2, 0.5),
    "severe_bleaching": (0.75, 1.0),
    "dead": (0.0, 0.0),
}


# What each patch of a colony shows (`health_patches`): tissue classes, in this order.
TISSUES = ("pigmented", "bleached", "pale", "dead")


def health_rgba(
    health: str, rng: np.random.Generator, n_patches: int = N_PATCHES, pigment: int | None = None
) -> np.ndarray:
    """Per-patch RGBA (n_patches x 4) for a health state (`health_patches`' colours)."""
    return health_patches(health, rng, n_patches, pigment)[0]


def health_patches(
    health: str, rng: np.random.Generator, n_patches: int = N_PATCHES, pigment: int | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """Per-patch RGBA (n_patches x 4) for a health state, and each patch's tissue (index
    into `TISSUES`: what the patch shows, the renderer's ground truth per pixel).

    healthy: every patch pigmented (one pigment, per-patch jitter);
    partial_bleaching: 20-50 % of the patches white, the rest pigmented;
    severe_bleaching: 75-100 % white, the rest pale pigment;
    dead: grey skeleton mixed with algal turf (30-80 % turf per patch), darker.
    `pigment` picks the base pigment (index into the palette); random if None.
    """
    if health not in HEALTH_STATES:
        raise ValueError(f"unknown health {health!r}; expected one of {HEALTH_STATES}")
    base = _PIGMENTS[int(rng.integers(len(_PIGMENTS))) if pigment is None else pigment]
    jitter = rng.uniform(0.85, 1.15, size=(n_patches, 1)) * rng.uniform(0.95, 1.05, (n_patches, 3))
    rgb = np.clip(base[None] * jitter, 0, 1)
    tissue = np.zeros(n_patches, dtype=np.uint8)
    if health == "dead":
        turf = rng.uniform(0.3, 0.8, size=(n_patches, 1))
        rgb = (1 - turf) * _DEAD_GREY + turf * _ALGAL_TURF
        rgb = rgb * rng.uniform(0.8, 1.1, size=(n_patches, 1))
        tissue[:] = TISSUES.index("dead")
    else:
        lo, hi = _BLEACHED_FRACTION[health]
        k = int(round(rng.uniform(lo, hi) * n_patches))
        if health == "partial_bleaching":
            k = min(max(k, 1), n_patches - 1)
        if health == "severe_bleaching":
            k = max(k, n_patches - 2)
            # Remnant tissue of a severely bleached colony is pale.
            rgb = 0.45 * rgb + 0.55 * _BLEACHED
            tissue[:] = TISSUES.index("pale")
        white = rng.permutation(n_patches)[:k]
        rgb[white] = _BLEACHED * rng.uniform(0.93, 1.0, size=(k, 1))
        tissue[white] = TISSUES.index("bleached")
    rgba = np.concatenate([np.clip(rgb, 0, 1), np.ones((n_patches, 1))], axis=1)
    return rgba, tissue


# ------------------------------------------------------------------- colony
def _fmt(a: np.ndarray) -> str:
    # Python scalars (tolist) format as numpy's do, with less overhead per number.
    return " ".join(map("{:.5g}".format, np.asarray(a).ravel().tolist()))


def yaw_quat(yaw: float) -> np.ndarray:
    """MuJoCo quaternion (w, x, y, z) of a rotation by `yaw` radians about +z."""
    return np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])


def geom_names(name: str, n_patches: int = N_PATCHES) -> list[str]:
    """Names of the geoms of the colony body `name` (as written by `mjcf_body`)."""
    return [f"{name}{GEOM_SEP}{i}" for i in range(n_patches)]


def material_names(prefix: str, n_patches: int = N_PATCHES) -> list[str]:
    """Names of the patch materials of the assets written with `prefix`."""
    return [f"{prefix}_mat{i}" for i in range(n_patches)]


@dataclass(frozen=True)
class Colony:
    """One procedural coral colony.

    growth_form: one of GROWTH_FORMS; health: one of HEALTH_STATES (colours
    only); seed: geometry, patch map and default colours; scale: footprint
    diameter in metres (the nominal shape is 1 unit across).
    """

    growth_form: str
    health: str = "healthy"
    seed: int = 0
    scale: float = 0.4
    _cache: dict = field(default_factory=dict, repr=False, compare=False, hash=False)

    def __post_init__(self) -> None:
        if self.growth_form not in GROWTH_FORMS:
            raise ValueError(f"unknown growth form {self.growth_form!r}; expected {GROWTH_FORMS}")
        if self.health not in HEALTH_STATES:
            raise ValueError(f"unknown health {self.health!r}; expected {HEALTH_STATES}")
        if not self.scale > 0:
            raise ValueError(f"colony scale must be > 0, got {self.scale}")

    # geometry ---------------------------------------------------------------
    @property
    def _geometry(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return self._cached(
            "geom", lambda: _build_geometry(self.growth_form, self.seed, self.scale)
        )

    @property
    def vertices(self) -> np.ndarray:
        """(V, 3) body-frame vertices of the whole colony (metres)."""
        return self._geometry[0]

    @property
    def faces(self) -> np.ndarray:
        """(F, 3) vertex indices, counter-clockwise seen from outside."""
        return self._geometry[1]

    @property
    def face_patch(self) -> np.ndarray:
        """(F,) patch index of each face (0..N_PATCHES-1)."""
        return self._geometry[2]

    def triangles(self) -> np.ndarray:
        """(T, 3, 3) body-frame triangles of the whole colony, for mask projection."""
        return self.vertices[self.faces]

    def _cached(self, key, compute):
        # The geometry is fixed per colony: built, measured and formatted once (the
        # scene generator asks for the radii tens of thousands of times).
        if key not in self._cache:
            self._cache[key] = compute()
        return self._cache[key]

    @property
    def height(self) -> float:
        return self._cached("height", lambda: float(self.vertices[:, 2].max()))

    @property
    def footprint_radius(self) -> float:
        return self._cached(
            "footprint_radius",
            lambda: float(np.linalg.norm(self.vertices[:, :2], axis=1).max()),
        )

    def reference_point(self) -> np.ndarray:
        """The target reference point in the body frame: colony centre at mid-height."""
        return np.array([0.0, 0.0, self.height / 2])

    @property
    def bounding_radius(self) -> float:
        return self._cached(
            "bounding_radius",
            lambda: float(np.linalg.norm(self.vertices - self.reference_point(), axis=1).max()),
        )

    def patch_centroids(self) -> np.ndarray:
        """(N_PATCHES, 3) body-frame area-weighted centroid of each patch."""
        tri = self.triangles()
        area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
        cen = tri.mean(axis=1)
        out = np.zeros((N_PATCHES, 3))
        for i in range(N_PATCHES):
            sel = self.face_patch == i
            out[i] = (cen[sel] * area[sel, None]).sum(0) / max(area[sel].sum(), 1e-12)
        return out

    # colours ----------------------------------------------------------------
    def rgba(self, health: str | None = None, variant: int = 0) -> np.ndarray:
        """Per-patch RGBA for `health` (default: the colony's own), deterministic in
        (seed, health, variant); the pigment is fixed by the seed."""
        return self.patches(health, variant)[0]

    def patches(self, health: str | None = None, variant: int = 0) -> tuple[np.ndarray, np.ndarray]:
        """`rgba(health, variant)` and each patch's tissue (`health_patches`)."""
        health = health or self.health
        pigment = int(np.random.default_rng([self.seed, 7]).integers(len(_PIGMENTS)))
        rng = np.random.default_rng([self.seed, HEALTH_STATES.index(health), variant])
        return health_patches(health, rng, pigment=pigment)

    # MJCF -------------------------------------------------------------------
    def mjcf_assets(self, prefix: str, collision: bool = False) -> str:
        """<asset> children: one mesh and one material per patch, plus a speckle
        texture (corallite-like grain). Names: f"{prefix}_mesh{i}",
        f"{prefix}_mat{i}", f"{prefix}_tex"; with `collision`, also the hull mesh
        f"{prefix}_hull" that `mjcf_body(..., collide=True)` uses. Kept per colony:
        formatting the vertices is most of a scene build, and the hardware jobs
        compile one pool per recording."""
        return self._cached(
            ("assets", prefix, collision), lambda: self._mjcf_assets(prefix, collision)
        )

    def _mjcf_assets(self, prefix: str, collision: bool) -> str:
        lines = [
            f'<texture name="{prefix}_tex" type="2d" builtin="flat" width="64" height="64" '
            f'rgb1="1 1 1" rgb2="1 1 1" mark="random" random="0.35" markrgb="0.62 0.62 0.6"/>'
        ]
        rgba = self.rgba()
        for i, mat in enumerate(material_names(prefix)):
            lines.append(
                f'<material name="{mat}" texture="{prefix}_tex" texrepeat="1 1" '
                f'rgba="{_fmt(rgba[i])}" specular="0.15" shininess="0.2" reflectance="0"/>'
            )
        for i, (verts, faces, uv) in enumerate(self._patch_meshes()):
            lines.append(
                f'<mesh name="{prefix}_mesh{i}" vertex="{_fmt(verts)}" face="{_fmt(faces)}" '
                f'texcoord="{_fmt(uv)}" inertia="shell"/>'
            )
        if collision:
            lines.append(f'<mesh name="{prefix}_hull" vertex="{_fmt(self.vertices)}"/>')
        return "\n".join(lines)

    def mjcf_body(
        self,
        name: str,
        pos=(0.0, 0.0, 0.0),
        yaw: float = 0.0,
        prefix: str | None = None,
        mocap: bool = False,
        group: int = GEOM_GROUP,
        collide: bool = False,
    ) -> str:
        """A <body> holding the colony (assets written with `prefix`, default `name`).

        Geoms are named f"{name}{GEOM_SEP}{i}" and drawn in `group`; a site
        f"{name}_ref" marks the reference point. `mocap=True` makes the body a
        mocap body (pose set through `data.mocap_pos/quat`). Patch geoms never
        collide; `collide` adds the hull geom f"{name}_collision" (needs the
        assets written with `collision=True`).
        """
        prefix = prefix or name
        geoms = "\n".join(
            f'  <geom name="{g}" type="mesh" mesh="{prefix}_mesh{i}" '
            f'material="{prefix}_mat{i}" group="{group}" contype="0" conaffinity="0" '
            f'mass="1"/>'
            for i, g in enumerate(geom_names(name))
        )
        if collide:
            geoms += (
                f'\n  <geom name="{name}_collision" type="mesh" mesh="{prefix}_hull" '
                f'group="{COLLISION_GROUP}" contype="1" conaffinity="1" mass="1" '
                f'rgba="1 0 0 0.3"/>'
            )
        ref = _fmt(self.reference_point())
        return (
            f'<body name="{name}" pos="{_fmt(pos)}" quat="{_fmt(yaw_quat(yaw))}"'
            f"{' mocap=' + chr(34) + 'true' + chr(34) if mocap else ''}>\n{geoms}\n"
            f'  <site name="{name}_ref" pos="{ref}" size="0.005" group="5"/>\n</body>'
        )

    def mjcf_model(self, name: str = "coral") -> str:
        """A complete stand-alone MJCF model of this colony on a plane (for tests/previews)."""
        return (
            f'<mujoco model="{name}"><asset>{self.mjcf_assets(name)}</asset><worldbody>'
            f'<light pos="0 0 3" dir="0 0 -1" diffuse=".8 .8 .8"/><light pos="1 1 2" dir="-1 -1 -2" diffuse=".4 .4 .4"/><geom type="plane" size="2 2 0.1" rgba=".8 .75 .6 1"/>'
            f"{self.mjcf_body(name)}</worldbody></mujoco>"
        )

    def _patch_meshes(self) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """Per patch: (vertices, faces re-indexed, texcoords) of that patch's faces."""
        if "patches" in self._cache:
            return self._cache["patches"]
        out = []
        v, f = self.vertices, self.faces
        # Cylindrical texture coordinates; the speckle only needs to be dense.
        ang = np.arctan2(v[:, 1], v[:, 0]) / (2 * np.pi) + 0.5
        uv = np.stack([ang * 6, v[:, 2] / self.scale * 3 + np.hypot(v[:, 0], v[:, 1]) * 2], 1)
        for i in range(N_PATCHES):
            pf = f[self.face_patch == i]
            used, inv = np.unique(pf.ravel(), return_inverse=True)
            out.append((v[used], inv.reshape(-1, 3), uv[used]))
        self._cache["patches"] = out
        return out


@functools.lru_cache(maxsize=256)
def _build_geometry(growth_form: str, seed: int, scale: float):
    rng = np.random.default_rng([seed, GROWTH_FORMS.index(growth_form)])
    verts, faces = _BUILDERS[growth_form](rng)
    # Normalise: centred on z, base on z = 0, footprint diameter 1 -> `scale` m.
    verts = verts - np.array([verts[:, 0].mean(), verts[:, 1].mean(), verts[:, 2].min()])
    verts = verts * (scale / (2 * np.linalg.norm(verts[:, :2], axis=1).max()))
    verts = np.round(verts, 5)  # what the MJCF text carries, so both agree exactly
    faces = _drop_degenerate(verts, faces)
    patch = _patch_map(verts, faces, np.random.default_rng([seed, 99]))
    for arr in (verts, faces, patch):
        arr.setflags(write=False)
    return verts, faces, patch


def _drop_degenerate(verts: np.ndarray, faces: np.ndarray) -> np.ndarray:
    tri = verts[faces]
    area = np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    return faces[area > 1e-10]


def _patch_map(verts: np.ndarray, faces: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Assign faces to N_PATCHES coherent blotches: quantile bins of smooth noise."""
    size = np.ptp(verts, axis=0).max()
    noise = _Noise(rng, 12, 2 * np.pi * 1.6 / size)
    value = noise(verts[faces].mean(axis=1))
    edges = np.quantile(value, np.linspace(0, 1, N_PATCHES + 1)[1:-1])
    return np.searchsorted(edges, value).astype(np.int64)


# ---------------------------------------------------------------- pool targets
# The four physical targets (printed coral models) of the pool: four growth
# forms, four health states, about 0.3-0.45 m across.
POOL_TARGETS: dict[str, Colony] = {
    "T1": Colony("massive", "healthy", seed=101, scale=0.40),
    "T2": Colony("branching", "partial_bleaching", seed=202, scale=0.45),
    "T3": Colony("table", "severe_bleaching", seed=303, scale=0.45),
    "T4": Colony("encrusting", "dead", seed=404, scale=0.40),
}
