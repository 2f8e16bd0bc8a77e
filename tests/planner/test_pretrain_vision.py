"""The vision stage of pretraining: scene-attribute heads give the vision tower features."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest
import torch

from coralplan.io import read_parquet
from coralplan.planner import diagnostics as D
from coralplan.planner import model as M
from coralplan.planner import pretrain as P
from coralplan.planner.data import load_image

from .test_model import SIZES

CFG = {
    "seed": 4243,
    "images": 96,
    "texts": 8,
    "pool_share": 0.0,
    "image_size": 56,
    "vision_epochs": 12,
    "vision_lr": 0.003,
    "epochs": 0,
    "lr": 0.003,
    "batch_size": 16,
    "log_every": 50,
}


@pytest.fixture(scope="module")
def corpus(tmp_path_factory):
    torch.set_num_threads(1)
    root = tmp_path_factory.mktemp("pretrain_vision")
    P.write_corpus(CFG, root)
    return root, read_parquet(root / "corpus.parquet")


def test_attributes_and_augmentation(corpus):
    _, frame = corpus
    caps = frame[frame["kind"] == "caption"].reset_index(drop=True)
    labels = P.scene_attributes(caps)
    assert set(labels) == set(P.ATTRIBUTES)
    assert all(len(v) == len(caps) for v in labels.values())
    image = np.random.default_rng(0).integers(0, 255, (56, 56, 3), dtype=np.uint8)
    a = P.augment(np.random.default_rng(1), image)
    assert a.shape == image.shape and a.dtype == np.uint8 and not np.array_equal(a, image)
    assert np.array_equal(a, P.augment(np.random.default_rng(1), image))


def test_a_probe_after_pretraining_beats_the_probe_at_init(corpus, tmp_path):
    root, frame = corpus
    caps = frame[frame["kind"] == "caption"].reset_index(drop=True)
    seen = 64  # pretrain and fit the probe on these; score it on the rest, never seen
    train_frame = frame.drop(frame.index[frame["kind"] == "caption"][seen:])
    M.build_tiny_base(
        list(frame["text"]),
        SIZES,
        tmp_path / "base",
        train=lambda model, proc: P.pretrain_model(model, proc, train_frame, root, CFG),
    )
    pretrained, proc = M.load_base(tmp_path / "base")
    init = M.random_init_like(tmp_path / "base", SIZES["seed"])
    images = [load_image(root / rel) for rel in caps["image"]]
    health = caps["health"].to_numpy()
    half = seen

    def probe(model):
        x = D.vision_features(model, proc, images)
        return D.probe_accuracy(x[:half], health[:half], x[half:], health[half:])

    assert probe(pretrained) > probe(init) + 0.1
