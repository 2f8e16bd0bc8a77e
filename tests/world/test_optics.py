"""Underwater image formation: identity without water, monotone attenuation,
veiling light at infinite range, ray range from MuJoCo depth."""

from __future__ import annotations

import numpy as np
import pytest

from coralplan.world import optics
from coralplan.world.optics import TURBIDITY, WaterParams, apply_water


@pytest.fixture
def image():
    rng = np.random.default_rng(0)
    return rng.integers(0, 256, size=(24, 32, 3), dtype=np.uint8)


def test_zero_coefficients_leave_image_unchanged(image):
    r = np.full(image.shape[:2], 3.0)
    assert np.array_equal(apply_water(image, r, optics.NO_WATER), image)
    water = WaterParams((0, 0, 0), (0, 0, 0), (0.3, 0.5, 0.6))
    assert np.array_equal(apply_water(image, np.full(image.shape[:2], np.inf), water), image)


def test_zero_range_is_identity(image):
    # Exercises the sRGB decode/encode round trip with non-zero coefficients.
    out = apply_water(image, np.zeros(image.shape[:2]), TURBIDITY["high"])
    assert np.array_equal(out, image)


def test_attenuation_is_monotone_in_range_and_turbidity():
    white = np.full((1, 1, 3), 255, np.uint8)
    black_veil = WaterParams((0.6, 0.3, 0.4), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    values = [apply_water(white, np.array([[r]]), black_veil)[0, 0] for r in (0, 0.5, 1, 2, 4)]
    for a, b in zip(values, values[1:], strict=False):
        assert np.all(b <= a) and np.any(b < a)
    # Red is absorbed fastest in every preset.
    for name, water in TURBIDITY.items():
        no_veil = WaterParams(water.beta_d, (0, 0, 0), (0, 0, 0))
        px = apply_water(white, np.array([[3.0]]), no_veil)[0, 0]
        assert px[0] < px[1], name
    # More turbid water hides a fixed-range object more (contrast to the veil falls).
    grey = np.full((1, 2, 3), 200, np.uint8)
    grey[0, 1] = 20
    contrast = []
    for name in optics.TURBIDITY_LEVELS:
        out = apply_water(grey, np.array([[2.0, 2.0]]), TURBIDITY[name]).astype(int)
        contrast.append(np.abs(out[0, 0] - out[0, 1]).sum())
    assert contrast == sorted(contrast, reverse=True) and contrast[0] > contrast[-1]


def test_infinite_range_is_veiling_light():
    img = np.zeros((2, 2, 3), np.uint8)
    water = WaterParams((0.5, 0.5, 0.5), (0.5, 0.5, 0.5), (0.2, 0.4, 0.6))
    out = apply_water(img, np.full((2, 2), np.inf), water)
    np.testing.assert_array_equal(out[0, 0], np.round(np.array([0.2, 0.4, 0.6]) * 255))


def test_depth_to_range():
    fovy, h, w = 60.0, 40, 60
    depth = np.full((h, w), 2.0)
    r = optics.depth_to_range(depth, fovy, far=10.0)
    k = optics.intrinsics(fovy, w, h)
    # Corner pixel centre: ray direction (x, y, 1) scaled by z = 2.
    x, y = (0.5 - k[0, 2]) / k[0, 0], (0.5 - k[1, 2]) / k[1, 1]
    assert r[0, 0] == pytest.approx(2.0 * np.sqrt(1 + x * x + y * y))
    assert r.min() >= 2.0 and r[h // 2, w // 2] == pytest.approx(2.0, rel=1e-3)
    depth[0, 0] = 10.0
    assert np.isinf(optics.depth_to_range(depth, fovy, far=10.0)[0, 0])


def test_bad_inputs():
    with pytest.raises(ValueError, match="uint8"):
        apply_water(np.zeros((2, 2, 3)), np.zeros((2, 2)), TURBIDITY["low"])
    with pytest.raises(ValueError, match="shape"):
        apply_water(np.zeros((2, 2, 3), np.uint8), np.zeros((3, 2)), TURBIDITY["low"])
    with pytest.raises(ValueError, match="beta_d"):
        WaterParams((-1, 0, 0), (0, 0, 0))
    with pytest.raises(ValueError, match="turbidity"):
        optics.turbidity_water("soup")


def test_lighting_presets_apply():
    import mujoco

    model = mujoco.MjModel.from_xml_string("<mujoco><worldbody><light/></worldbody></mujoco>")
    optics.apply_lighting(model, "lamps", [0])
    assert model.light_diffuse[0, 0] == pytest.approx(optics.LIGHTING["lamps"].lamp_diffuse)
    assert model.vis.headlight.diffuse[0] == pytest.approx(0.25)
    with pytest.raises(ValueError, match="lighting"):
        optics.apply_lighting(model, "disco")
