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


def test_tissue_maps_show_each_colonys_own_tissue(corpus):
    # The main colony's pixels carry the tissue its health gives: healthy colonies only
    # pigmented, dead only dead, partial bleaching pigmented and bleached, severe pale and
    # bleached; a close view of a patch shows mostly the main colony.
    root, frame = corpus
    caps = frame[frame["kind"] == "caption"].reset_index(drop=True)
    allowed = {
        "healthy": {"pigmented"},
        "dead": {"dead"},
        "partial_bleaching": {"pigmented", "bleached"},
        "severe_bleaching": {"pale", "bleached"},
    }
    names = P.TISSUE_CLASSES
    for row in caps.itertuples():
        tissue = P.load_tissue_map(root / row.tissue_map)
        assert tissue.shape == (CFG["image_size"],) * 2
        seen = {names[k].removeprefix("main_") for k in np.unique(tissue) if k in range(1, 5)}
        assert seen <= allowed[row.health], (row.doc_id, row.health, seen)
        if row.scene.startswith("close_patch"):
            main, other = (np.isin(tissue, r).mean() for r in (range(1, 5), range(5, 9)))
            assert main > 0.15 and main > other, row.doc_id


def test_augmentation_moves_the_tissue_map_with_the_image():
    # A bright square and its map label must stay together through crop and flip; the
    # image part is the same draw with or without a map.
    image = np.full((56, 56, 3), 20, np.uint8)
    image[10:22, 30:44] = 230
    tissue = np.zeros((56, 56), np.uint8)
    tissue[10:22, 30:44] = 2
    noise = P.noise_bank(np.random.default_rng(0), 56)
    for seed in range(20):
        out, moved = P.augment(np.random.default_rng(seed), image, tissue, noise)
        assert np.array_equal(out, P.augment(np.random.default_rng(seed), image, None, noise))
        bright = out.astype(int).sum(axis=2) > out.astype(int).sum(axis=2).mean()
        ys, xs = np.nonzero(moved == 2)
        by, bx = np.nonzero(bright)
        assert abs(ys.mean() - by.mean()) < 1.5 and abs(xs.mean() - bx.mean()) < 1.5, seed


def test_token_shares_follow_the_merged_token_order():
    # Token t of an image covers the t-th square in row-major order, as the vision tower
    # emits its merged tokens; shares sum to one per token.
    maps = [np.zeros((56, 84), np.uint8), np.zeros((56, 84), np.uint8)]
    maps[1][28:56, 28:56] = 3  # second image, row 1, column 1: token 1 * 3 + 1
    shares = P.token_shares(maps, 28)
    assert shares.shape == (12, len(P.TISSUE_CLASSES))
    assert np.allclose(shares.sum(axis=1), 1)
    assert shares[6 + 4, 3] == 1 and shares[:, 3].sum() == 1


def test_attribute_weights_default_to_one_and_name_a_bad_key():
    weights = P.attribute_weights({"attribute_weights": {"health": 6}})
    assert list(weights) == list(P.LOSS_TERMS) == [*P.ATTRIBUTES, "tissue"]
    assert weights["health"] == 6 and {v for k, v in weights.items() if k != "health"} == {1}
    assert P.attribute_weights({}) == dict.fromkeys(weights, 1.0)
    with pytest.raises(ValueError, match="attribute_weights.*'colour'"):
        P.attribute_weights({"attribute_weights": {"colour": 2}})
    with pytest.raises(ValueError, match="not all 0"):
        P.attribute_weights({"attribute_weights": dict.fromkeys(weights, 0)})


def test_the_schema_names_every_loss_term():
    import yaml

    from coralplan.layout import REPO_ROOT

    schema = yaml.safe_load((REPO_ROOT / "workflow/schemas/planner.schema.yaml").read_text())
    weights = schema["properties"]["pretrain"]["properties"]["attribute_weights"]
    assert list(weights["properties"]) == list(P.LOSS_TERMS)
    assert set(weights["default"]) <= set(P.LOSS_TERMS)


def test_attribute_loss_is_the_weighted_mean_of_its_terms():
    # Each term alone (all other weights 0) is that attribute's cross-entropy; with
    # weights, the loss is their weighted mean.
    torch.manual_seed(0)
    heads = torch.nn.ModuleDict(
        {name: torch.nn.Linear(8, len(c)) for name, c in P.ATTRIBUTES.items()}
        | {"tissue": torch.nn.Linear(8, len(P.TISSUE_CLASSES))}
    )
    tokens = [torch.randn(4, 8) for _ in range(3)]
    labels = {name: np.arange(3) % len(c) for name, c in P.ATTRIBUTES.items()}
    shares = np.full((12, len(P.TISSUE_CLASSES)), 1 / len(P.TISSUE_CLASSES), np.float32)
    idx = np.arange(3)
    names = list(P.LOSS_TERMS)
    alone = {
        name: float(
            P.attribute_loss(
                heads, tokens, labels, idx, shares, {**dict.fromkeys(names, 0.0), name: 1.0}
            ).detach()
        )
        for name in names
    }
    pooled = torch.stack([t.mean(0) for t in tokens])
    health = torch.nn.functional.cross_entropy(
        heads["health"](pooled), torch.as_tensor(labels["health"])
    )
    assert alone["health"] == pytest.approx(float(health.detach()))
    weights = {**dict.fromkeys(names, 1.0), "health": 6.0}
    expected = sum(weights[n] * alone[n] for n in names) / sum(weights.values())
    got = float(P.attribute_loss(heads, tokens, labels, idx, shares, weights).detach())
    assert got == pytest.approx(expected, rel=1e-6)
    assert got != pytest.approx(float(np.mean(list(alone.values()))), rel=1e-3)


def test_pixel_patches_of_a_token_are_its_square():
    # The processor's patch rows, four to a merged token, come from the token's square in
    # row-major order (what token_shares assumes).
    from coralplan.planner.model import tiny_image_processor

    processor = tiny_image_processor(56)
    image = np.zeros((56, 56, 3), np.uint8)
    image[28:56, 0:28] = 255  # row 1, column 0: token 2
    rows, black = (
        processor(images=[x], return_tensors="pt")["pixel_values"].numpy()
        for x in (image, np.zeros_like(image))
    )
    lit = np.nonzero((rows != black).any(axis=1))[0]
    assert sorted(set(lit // 4)) == [2]


# The probe test pretrains the default tiny base's vision tower at its own resolution:
# at 56 px a one-layer tower learns health too slowly for a small corpus to show it.
PROBE_CFG = {**CFG, "images": 320, "image_size": 112, "vision_epochs": 20, "epochs": 0}
PROBE_SIZES = {
    **SIZES,
    "vision_hidden_size": 64,
    "vision_depth": 2,
    "vision_heads": 4,
    "vision_intermediate_size": 128,
    "image_size": 112,
}


def test_a_probe_after_pretraining_beats_the_probe_at_init(tmp_path):
    # Health on pretraining renders never trained on, by the diagnostics' probe (fit on the
    # renders the vision stage saw): the random init's features read it at chance.
    root = tmp_path / "corpus"
    P.write_corpus(PROBE_CFG, root)
    frame = read_parquet(root / "corpus.parquet")
    caps = frame[frame["kind"] == "caption"].reset_index(drop=True)
    seen = 240
    train_frame = frame.drop(frame.index[frame["kind"] == "caption"][seen:])
    M.build_tiny_base(
        list(frame["text"]),
        PROBE_SIZES,
        tmp_path / "base",
        train=lambda model, proc: P.pretrain_model(model, proc, train_frame, root, PROBE_CFG),
    )
    pretrained, proc = M.load_base(tmp_path / "base")
    init = M.random_init_like(tmp_path / "base", PROBE_SIZES["seed"])
    images = [load_image(root / rel) for rel in caps["image"]]
    health = caps["health"].to_numpy()

    def probe(model):
        x = D.vision_features(model, proc, images)
        return D.probe_accuracy(x[:seen], health[:seen], x[seen:], health[seen:])

    assert probe(pretrained) > probe(init) + 0.1
