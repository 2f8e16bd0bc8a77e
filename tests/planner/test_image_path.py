"""One image path: pool frames and training images reach the vision tower alike."""

from pathlib import Path

import numpy as np
import yaml
from transformers import Qwen2VLImageProcessorPil

from coralplan.data import generator as G
from coralplan.planner import model as M
from coralplan.workflow import validate_config
from coralplan.world import optics

CONFIG = Path(__file__).resolve().parents[2] / "config" / "config.yaml"


def _tiny_processor(side: int) -> Qwen2VLImageProcessorPil:
    # As build_tiny_base makes it.
    return Qwen2VLImageProcessorPil(
        size={"shortest_edge": side**2, "longest_edge": side**2}, patch_size=14, merge_size=2
    )


class _Tok:
    chat_template = "x"
    pad_token_id = 0

    def convert_tokens_to_ids(self, token):
        return 1


def test_pool_frame_gets_the_training_image_grid():
    rng = np.random.default_rng(0)
    frame = rng.integers(0, 255, (120, 160, 3), dtype=np.uint8)  # sim.camera 160x120
    train = rng.integers(0, 255, (112, 112, 3), dtype=np.uint8)  # CoralVLM image
    for image_processor in (_tiny_processor(112), Qwen2VLImageProcessorPil()):
        proc = M.PlanProcessor(_Tok(), image_processor)
        assert proc.image_side == 112
        grids = proc.pixels([frame, train])["image_grid_thw"]
        assert grids[0].tolist() == grids[1].tolist() == [1, 8, 8]
        # Without the common view the frame keeps its aspect and another grid.
        raw = image_processor(images=[frame], return_tensors="pt")["image_grid_thw"]
        assert raw[0].tolist() != [1, 8, 8]


def test_training_view_crops_the_centre_and_keeps_training_images():
    image = np.zeros((120, 160, 3), np.uint8)
    image[:, 20:140] = 200  # the centre square
    view = M.training_view(image, 112)
    assert view.shape == (112, 112, 3) and view.min() == 200
    train = np.arange(112 * 112 * 3, dtype=np.uint8).reshape(112, 112, 3)
    assert M.training_view(train, 112) is train


def test_pool_photos_cover_every_condition_and_the_start_pose():
    rng = np.random.default_rng(1)
    seen = {G.pool_conditions(rng) for _ in range(400)}
    assert seen == {(t, li) for t in optics.TURBIDITY_LEVELS for li in optics.LIGHTING_LEVELS}
    sim = validate_config(yaml.safe_load(CONFIG.read_text()))["sim"]
    assert G.POOL_START_TILT_DEG == sim["camera"]["tilt_deg"]
    assert G.POOL_START_STANDOFF_M == sim["episode"]["start_standoff_m"]
    assert G.POOL_START_JITTER_M == sim["episode"]["start_jitter_m"]


def _same(a, b):
    for key in ("pixel_values", "image_grid_thw"):
        x, y = a[key], b[key]
        assert x.dtype == y.dtype and x.shape == y.shape and x.is_contiguous()
        assert x.numpy().tobytes() == y.numpy().tobytes(), key


def test_exact_pixels_is_the_processor_bit_for_bit():
    from coralplan.planner.pretrain import augment

    rng = np.random.default_rng(3)
    train = [rng.integers(0, 256, (112, 112, 3), dtype=np.uint8) for _ in range(5)]
    train.append(np.full((112, 112, 3), 255, np.uint8))
    train.append(np.zeros((112, 112, 3), np.uint8))
    frames = [M.training_view(rng.integers(0, 256, (120, 160, 3), dtype=np.uint8), 112)]
    augmented = [augment(rng, im) for im in train]
    for image_processor in (_tiny_processor(112), Qwen2VLImageProcessorPil()):
        for views in (train, frames, augmented, train[:1]):
            fast = M.exact_pixels(image_processor, views)
            assert fast is not None
            _same(fast, image_processor(images=views, return_tensors="pt"))
        proc = M.PlanProcessor(_Tok(), image_processor)
        _same(
            proc.pixels(train + frames), image_processor(images=train + frames, return_tensors="pt")
        )


def test_exact_pixels_leaves_other_inputs_to_the_processor():
    rng = np.random.default_rng(4)
    image = rng.integers(0, 256, (112, 112, 3), dtype=np.uint8)
    tiny = _tiny_processor(112)
    unnormalised = _tiny_processor(112)
    unnormalised.do_normalize = False
    others = [
        (tiny, [image.astype(np.float32)]),  # not uint8
        (tiny, [np.dstack([image, image[..., :1]])]),  # RGBA
        (tiny, [image, image[:56, :56]]),  # mixed sizes
        (Qwen2VLImageProcessorPil(), [image[:100, :100]]),  # the processor would resize it
        (unnormalised, [image]),  # other options
        (tiny, []),
    ]
    for image_processor, views in others:
        assert M.exact_pixels(image_processor, views) is None
    # Through PlanProcessor.pixels the processor then runs as before (here on a view
    # training_view does not touch: another side than the pinned one is not resized).
    proc = M.PlanProcessor(_Tok(), unnormalised)
    _same(proc.pixels([image]), unnormalised(images=[image], return_tensors="pt"))
