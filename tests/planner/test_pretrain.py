"""Pretraining corpus and pretraining of the tiny base."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import numpy as np
import pytest
import torch

from coralplan import vocab
from coralplan.data import grammar
from coralplan.io import read_parquet
from coralplan.planner import model as M
from coralplan.planner import pretrain as P

from .test_model import SIZES

CFG = {
    "seed": 4242,
    "images": 8,
    "texts": 40,
    "pool_share": 0.25,
    "image_size": 56,
    "vision_epochs": 2,
    "vision_lr": 0.003,
    "epochs": 3,
    "lr": 0.003,
    "batch_size": 4,
    "log_every": 1,
}


@pytest.fixture(scope="module")
def corpus(tmp_path_factory):
    torch.set_num_threads(1)
    root = tmp_path_factory.mktemp("pretrain")
    P.write_corpus(CFG, root)
    return root, read_parquet(root / "corpus.parquet")


def test_corpus_is_deterministic_and_its_own(corpus, tmp_path):
    root, frame = corpus
    assert list(frame.columns) == P.CORPUS_COLUMNS
    assert (frame["kind"] == "caption").sum() == CFG["images"]
    assert (frame["kind"] == "text").sum() == CFG["texts"]
    assert frame["doc_id"].str.startswith("pre-").all()  # no CoralVLM record id
    captions = frame[frame["kind"] == "caption"]
    for image, tissue in zip(captions["image"], captions["tissue_map"], strict=True):
        assert (root / image).is_file() and (root / tissue).is_file()
    # A second, independent build: the same table and the same image and map bytes.
    P.write_corpus(CFG, tmp_path)
    assert (tmp_path / "corpus.parquet").read_bytes() == (root / "corpus.parquet").read_bytes()
    images = sorted(p.relative_to(root) for p in root.rglob("*.png"))
    assert len(images) == 2 * CFG["images"]
    assert sorted(p.relative_to(tmp_path) for p in tmp_path.rglob("*.png")) == images
    for rel in images:
        assert (tmp_path / rel).read_bytes() == (root / rel).read_bytes(), rel
    # None of the CoralVLM instruction templates (any primitive) appears in the text.
    templates = [t for ts in (*grammar._EXPLICIT.values(), *grammar._IMPLICIT.values()) for t in ts]
    cores = {c.split("{")[0].strip().lower() for c in templates}
    text = " ".join(frame["text"]).lower()
    assert [c for c in cores if len(c) > 12] and not [c for c in cores if len(c) > 12 and c in text]


def test_captions_say_what_is_rendered(corpus):
    lex = P.load_lexicon()
    _, frame = corpus
    caps = frame[frame["kind"] == "caption"]
    for row in caps.itertuples():
        assert any(w.lower() in row.text.lower() for w in lex["caption"]["health"][row.health])
        assert any(w.lower() in row.text.lower() for w in lex["caption"]["form"][row.growth_form])


def test_bins_and_surface_variation():
    assert P.viewpoint_bin(-80) == "above" and P.viewpoint_bin(-40) == "oblique"
    assert P.viewpoint_bin(-10) == "side"
    assert P.range_bin(0.3) == "near" and P.range_bin(1.0) == "mid" and P.range_bin(3) == "far"
    rng = np.random.default_rng(0)
    lex = P.load_lexicon()
    forms = {P.vary_surface(rng, "orbit the coral.", lex) for _ in range(200)}
    assert "ORBIT THE CORAL" in {f.rstrip(".!?") for f in forms}
    assert any(f.endswith("?") for f in forms) and any(f[-1].isalpha() for f in forms)


def test_every_primitive_is_defined_in_the_text():
    frame = P.text_corpus({**CFG, "texts": 400})
    text = " ".join(frame["text"]).lower()
    names = P.load_lexicon()["text"]["names"]
    for prim in vocab.PRIMITIVES:
        assert any(n.lower() in text for n in names[prim]), prim


def test_pretraining_trains_every_weight_and_lowers_the_loss(corpus, tmp_path):
    root, frame = corpus
    summary = M.build_tiny_base(
        list(frame["text"]),
        SIZES,
        tmp_path / "base",
        train=lambda model, proc: P.pretrain_model(model, proc, frame, root, CFG),
    )
    assert summary["caption_final_loss"] < summary["caption_first_loss"]
    assert summary["text_final_loss"] < summary["text_first_loss"]
    pretrained, _ = M.load_base(tmp_path / "base")
    random = M.random_init_like(tmp_path / "base", SIZES["seed"])
    moved = {
        name: not torch.equal(p, dict(random.named_parameters())[name])
        for name, p in pretrained.named_parameters()
    }
    # Every weight tensor of both towers (and the head) moved away from the initialisation.
    assert [n for n in moved if "visual" in n] and [n for n in moved if "language_model" in n]
    assert [n for n, m in moved.items() if not m] == [], "pretraining left these untrained"
    # random_init_like reproduces the initialisation the build started from.
    M.build_tiny_base(list(frame["text"]), SIZES, tmp_path / "random")
    untrained, _ = M.load_base(tmp_path / "random")
    for name, p in untrained.named_parameters():
        assert torch.equal(p, dict(random.named_parameters())[name]), name
