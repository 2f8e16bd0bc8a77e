"""Underwater image formation and lighting presets (pure numpy).

Per colour channel c, the revised underwater image formation model of
Akkaynak & Treibitz (CVPR 2018, "A revised underwater image formation model";
CVPR 2019, "Sea-thru") with range-independent effective coefficients:

    I_c = J_c * exp(-beta_D_c * r) + B_inf_c * (1 - exp(-beta_B_c * r))

J is the rendered (in-air) radiance, r the range along each camera ray in
metres, beta_D the direct-signal attenuation, beta_B the backscatter
coefficient and B_inf the veiling light (water colour). The model is applied
in linear RGB: the 8-bit sRGB image is decoded, attenuated and re-encoded.
Rays that hit nothing (range = inf) see pure veiling light.

MuJoCo's depth image holds the distance along the optical axis (z in the
camera frame); `depth_to_range` converts it to ray range with the pinhole
intrinsics of a MuJoCo camera (fy = (H/2)/tan(fovy/2), fx = fy, principal point
at the image centre).

Turbidity presets (`TURBIDITY`, coefficients in 1/m, (R, G, B)). The four
levels follow the ordering of Jerlov's water types (Jerlov 1976, "Marine
Optics"; diffuse attenuation K_d of types I ... 9C as tabulated by Solonenko &
Mobley 2015, Appl. Opt. 54(17)), rounded, read at about 650 / 525 / 475 nm for
R / G / B:

    clear   a clean pool, slightly above the clearest natural waters (Smith &
            Baker 1981, Appl. Opt. 20(2): K_w about 0.35 / 0.05 / 0.02; type I)
            beta_D = (0.35, 0.07, 0.04), beta_B = (0.02, 0.03, 0.04)
    low     clear oceanic (type II-III)
            beta_D = (0.45, 0.12, 0.10), beta_B = (0.08, 0.10, 0.12)
    medium  coastal (type 1C-3C)
            beta_D = (0.60, 0.30, 0.40), beta_B = (0.30, 0.35, 0.40)
    high    turbid coastal (type 5C-9C)
            beta_D = (1.00, 0.75, 1.00), beta_B = (0.90, 1.00, 1.10)

beta_D values are approximate, rounded values within the ranges those
sources give (not read off a table to the digit); beta_B values are a
choice that grows with turbidity as scattering does. Neither was fitted to
any result. Akkaynak & Treibitz (2018) show that beta_B differs from beta_D
and that both vary with range and reflectance; constant effective values are the usual
first-order approximation for ranges of a few metres. `turbidity_water(name,
water_colour, rng)` draws coefficients inside +-15 % of a preset for data
generation. Veiling-light colours (`WATER_COLOURS`, sRGB) are typical reef and
pool hues.

Lighting presets (`LIGHTING`): the three lighting levels of the trial matrix,
as MuJoCo headlight / ambient / lamp intensities; `apply_lighting(model, name,
lamp_light_ids)` sets them on a compiled model (changes take effect at once,
no recompilation).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

# ------------------------------------------------------------------ water


@dataclass(frozen=True)
class WaterParams:
    """Per-channel (R, G, B) coefficients (1/m) and veiling light (sRGB, 0..1)."""

    beta_d: tuple[float, float, float]
    beta_b: tuple[float, float, float]
    b_inf: tuple[float, float, float] = (0.10, 0.40, 0.50)

    def __post_init__(self) -> None:
        for key in ("beta_d", "beta_b", "b_inf"):
            value = np.asarray(getattr(self, key), float)
            if value.shape != (3,) or not np.all(np.isfinite(value)) or np.any(value < 0):
                raise ValueError(f"WaterParams.{key} must be 3 finite values >= 0, got {value}")
        if np.any(np.asarray(self.b_inf) > 1):
            raise ValueError(f"WaterParams.b_inf is sRGB in [0, 1], got {self.b_inf}")

    def scaled(self, factor: float) -> WaterParams:
        """The same water with both coefficients multiplied by `factor`."""
        return WaterParams(
            tuple(float(x) * factor for x in self.beta_d),
            tuple(float(x) * factor for x in self.beta_b),
            self.b_inf,
        )


# Veiling light B_inf (sRGB): the colour of water at infinite range.
WATER_COLOURS: dict[str, tuple[float, float, float]] = {
    "ocean_blue": (0.05, 0.30, 0.50),
    "reef_turquoise": (0.08, 0.45, 0.52),
    "coastal_green": (0.14, 0.38, 0.33),
    "murky_green": (0.25, 0.34, 0.24),
    "pool": (0.30, 0.58, 0.66),
}

TURBIDITY: dict[str, WaterParams] = {
    "clear": WaterParams((0.35, 0.07, 0.04), (0.02, 0.03, 0.04), WATER_COLOURS["pool"]),
    "low": WaterParams((0.45, 0.12, 0.10), (0.08, 0.10, 0.12), WATER_COLOURS["pool"]),
    "medium": WaterParams((0.60, 0.30, 0.40), (0.30, 0.35, 0.40), WATER_COLOURS["pool"]),
    "high": WaterParams((1.00, 0.75, 1.00), (0.90, 1.00, 1.10), WATER_COLOURS["pool"]),
}
TURBIDITY_LEVELS = tuple(TURBIDITY)

NO_WATER = WaterParams((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))


def turbidity_water(
    level: str,
    water_colour: str | tuple[float, float, float] = "pool",
    rng: np.random.Generator | None = None,
    spread: float = 0.15,
) -> WaterParams:
    """A preset's coefficients with another veiling colour, optionally jittered
    per channel by up to +-`spread` (relative) with `rng`."""
    if level not in TURBIDITY:
        raise ValueError(f"unknown turbidity level {level!r}; expected one of {TURBIDITY_LEVELS}")
    base = TURBIDITY[level]
    if isinstance(water_colour, str):
        if water_colour not in WATER_COLOURS:
            raise ValueError(
                f"unknown water colour {water_colour!r}; expected {list(WATER_COLOURS)}"
            )
        water_colour = WATER_COLOURS[water_colour]
    beta_d, beta_b = np.array(base.beta_d), np.array(base.beta_b)
    if rng is not None:
        beta_d = beta_d * rng.uniform(1 - spread, 1 + spread, 3)
        beta_b = beta_b * rng.uniform(1 - spread, 1 + spread, 3)
    return WaterParams(
        tuple(map(float, beta_d)), tuple(map(float, beta_b)), tuple(map(float, water_colour))
    )


# ------------------------------------------------------------ camera geometry


def intrinsics(fovy_deg: float, width: int, height: int) -> np.ndarray:
    """3x3 pinhole matrix of a MuJoCo camera (square pixels, centred principal point)."""
    fy = (height / 2) / np.tan(np.deg2rad(fovy_deg) / 2)
    return np.array([[fy, 0, width / 2], [0, fy, height / 2], [0, 0, 1.0]])


def depth_to_range(depth: np.ndarray, fovy_deg: float, far: float | None = None) -> np.ndarray:
    """Ray range (m) from MuJoCo's depth image (distance along the optical axis).

    Pixels at or beyond `far` (e.g. `model.vis.map.zfar * model.stat.extent`:
    nothing was hit) become +inf, so they show pure veiling light.
    """
    depth = np.asarray(depth, float)
    h, w = depth.shape
    k = intrinsics(fovy_deg, w, h)
    # Pixel centres: column u + 0.5, row v + 0.5.
    x = (np.arange(w) + 0.5 - k[0, 2]) / k[0, 0]
    y = (np.arange(h) + 0.5 - k[1, 2]) / k[1, 1]
    factor = np.sqrt(1 + x[None, :] ** 2 + y[:, None] ** 2)
    rng = depth * factor
    if far is not None:
        rng = np.where(depth >= far * 0.999, np.inf, rng)
    return rng


# ---------------------------------------------------------------- formation


def _srgb_to_linear(x: np.ndarray) -> np.ndarray:
    return np.where(x <= 0.04045, x / 12.92, ((x + 0.055) / 1.055) ** 2.4)


def _linear_to_srgb(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0, 1)
    return np.where(x <= 0.0031308, x * 12.92, 1.055 * np.power(x, 1 / 2.4) - 0.055)


_DECODE = _srgb_to_linear(np.arange(256) / 255.0)


def apply_water(
    rgb: np.ndarray,
    range_m: np.ndarray,
    water: WaterParams,
    veil_gain: np.ndarray | float | None = None,
) -> np.ndarray:
    """Apply the underwater image formation model to an HxWx3 uint8 sRGB image.

    `range_m` (HxW, metres, +inf allowed) is the range along each pixel's ray.
    `veil_gain` (optional, broadcastable to HxW) scales B_inf per pixel, e.g.
    brighter veiling light on rays pointing towards the surface.
    Returns a new HxWx3 uint8 image; zero coefficients return the input
    unchanged (bit for bit).
    """
    rgb = np.asarray(rgb)
    if rgb.dtype != np.uint8 or rgb.ndim != 3 or rgb.shape[2] != 3:
        raise ValueError(f"apply_water expects HxWx3 uint8, got {rgb.dtype} {rgb.shape}")
    range_m = np.asarray(range_m, float)
    if range_m.shape != rgb.shape[:2]:
        raise ValueError(f"range shape {range_m.shape} does not match image {rgb.shape[:2]}")
    if np.any(np.isnan(range_m)) or np.any(range_m < 0):
        raise ValueError("range must be >= 0 and not NaN")
    beta_d = np.asarray(water.beta_d, float)
    beta_b = np.asarray(water.beta_b, float)
    if not beta_d.any() and not beta_b.any():
        return rgb.copy()
    r = range_m[..., None]
    if beta_d.all() and beta_b.all():
        # No zero coefficient (the usual case): the same values as the guarded
        # branch below, without its two selections.
        direct = np.exp(-beta_d * r)
        veil = 1 - np.exp(-beta_b * r)
    else:
        with np.errstate(invalid="ignore"):
            # exp(-0 * inf) is exp(nan): a zero coefficient attenuates nothing at any range.
            direct = np.where(beta_d == 0, 1.0, np.exp(-beta_d * r))
            veil = np.where(beta_b == 0, 0.0, 1 - np.exp(-beta_b * r))
    b_inf = _srgb_to_linear(np.asarray(water.b_inf, float))
    if veil_gain is not None:
        veil = veil * np.asarray(veil_gain, float)[..., None]
    out = _DECODE[rgb] * direct + b_inf * veil
    return np.round(_linear_to_srgb(out) * 255).astype(np.uint8)


# ------------------------------------------------------------------ lighting


@dataclass(frozen=True)
class LightingPreset:
    """MuJoCo light intensities for one lighting level.

    headlight_ambient / headlight_diffuse go to `model.vis.headlight`;
    lamp_diffuse to every light id the caller passes (the vehicle's lamps or a
    scene's sun light); `ambient` is added as the ambient term of those lights.
    """

    headlight_ambient: float
    headlight_diffuse: float
    lamp_diffuse: float
    ambient: float


# The three lighting levels of the trial matrix: dim ambient only, camera
# headlight, and the vehicle's lamps on.
LIGHTING: dict[str, LightingPreset] = {
    "ambient": LightingPreset(0.25, 0.0, 0.35, 0.10),
    "headlight": LightingPreset(0.15, 0.45, 0.35, 0.05),
    "lamps": LightingPreset(0.15, 0.25, 0.90, 0.05),
}
LIGHTING_LEVELS = tuple(LIGHTING)


def apply_lighting(model, level: str | LightingPreset, lamp_light_ids=()) -> None:
    """Set a lighting preset on a compiled `mujoco.MjModel` (in place, no recompile)."""
    if isinstance(level, str) and level not in LIGHTING:
        raise ValueError(f"unknown lighting level {level!r}; expected {LIGHTING_LEVELS}")
    preset = LIGHTING[level] if isinstance(level, str) else level
    model.vis.headlight.ambient[:] = preset.headlight_ambient
    model.vis.headlight.diffuse[:] = preset.headlight_diffuse
    for i in lamp_light_ids:
        model.light_diffuse[i] = preset.lamp_diffuse
        model.light_ambient[i] = preset.ambient
