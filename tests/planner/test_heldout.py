"""Held-out operator phrasings, raw colour baseline and bootstrap intervals of the probes."""

from pathlib import Path

import numpy as np
import pandas as pd
import yaml

from coralplan import vocab
from coralplan.data import grammar
from coralplan.planner import diagnostics as D
from coralplan.planner import pretrain as P
from coralplan.sim import manifest
from coralplan.workflow import validate_config
from tests.textgrams import four_grams

ROOT = Path(__file__).resolve().parents[2]


def test_heldout_phrasings_are_their_own():
    held = D.heldout_phrasings()
    assert set(held) == set(vocab.PRIMITIVES)
    assert all(len(v) >= 10 for v in held.values())
    config = validate_config(yaml.safe_load((ROOT / "config" / "config.yaml").read_text()))
    corpus = P.text_corpus(config["planner"]["pretrain"])  # the default run's documents
    templates = [t for v in (grammar._EXPLICIT, grammar._IMPLICIT) for ts in v.values() for t in ts]
    others = [*templates, *grammar._AMBIGUOUS, *corpus["text"]]
    others += [t for ts in manifest.task_texts(config["sim"]).values() for t in ts]
    theirs = set().union(*map(four_grams, others))
    for prim, phrasings in held.items():
        for text in phrasings:
            assert not four_grams(text) & theirs, (prim, text)


def test_heldout_pairs_use_images_of_the_phrasings_primitive():
    test = pd.DataFrame(
        {
            "primitive": [p for p in vocab.PRIMITIVES for _ in range(5)],
            "image": [f"images/{p}-{i}.png" for p in vocab.PRIMITIVES for i in range(5)],
        }
    )
    pairs = D.heldout_pairs(test)
    assert pairs.equals(D.heldout_pairs(test))
    n = sum(len(v) for v in D.heldout_phrasings().values())
    assert len(pairs) == n * D.HELDOUT_IMAGES
    assert all(
        img.split("/")[1].startswith(p) for img, p in zip(pairs.image, pairs.primitive, strict=True)
    )


def test_colour_statistics_and_bootstrap_intervals():
    rng = np.random.default_rng(0)
    images = [rng.integers(0, 255, (56, 56, 3), dtype=np.uint8) for _ in range(3)]
    stats = D.colour_statistics(images)
    assert stats.shape == (3, 54)
    assert np.allclose(stats[:, :3], [im.mean(axis=(0, 1)) / 255 for im in images])
    correct = np.r_[np.ones(70), np.zeros(30)]
    acc, lo, hi = D.bootstrap_interval(correct)
    assert acc == 0.7 and 0.6 < lo < 0.7 < hi < 0.8
    d, lo, hi = D.bootstrap_interval(correct, correct)
    assert d == lo == hi == 0.0
    d, lo, hi = D.bootstrap_interval(np.ones(100), np.r_[np.ones(50), np.zeros(50)])
    assert d == 0.5 and lo > 0.35


def test_table_shows_intervals_differences_and_heldout():
    acc = pd.DataFrame([{"family": "full", "split": "test", **{s: 50.0 for s in vocab.PLAN_SLOTS}}])
    probes = [
        {"base": "pretrained", "target": "health", "accuracy": 0.5, "lo": 0.4, "hi": 0.6,
         "majority": 0.3},
        {"base": "pretrained - random-init", "target": "health", "accuracy": 0.1, "lo": 0.02,
         "hi": 0.18, "majority": 0.3, "difference": True},
    ]  # fmt: skip
    heldout = {"full": {"all": 0.5, "orbit": 0.25}}
    table = D.diagnostics_table(acc, {}, probes, heldout)
    flat = [" | ".join(r.cells) for r in table.rows if hasattr(r, "cells")]
    assert any("50.0 [40.0, 60.0]" in r for r in flat)
    assert any("pretrained - random-init" in r and "10.0 [2.0, 18.0]" in r for r in flat)
    assert any("held-out" in r and "25.0" in r for r in flat)


def test_scene_kind_rule_reads_the_primitive_from_the_true_scene_kind_only():
    train = pd.DataFrame(
        {
            "scene": [
                "lone_colony-sand",
                "lone_colony-reef",
                "lone_colony-sand",
                "close_patch-reef",
            ],
            "primitive": ["orbit", "orbit", "survey", "patch"],
        }
    )
    test = pd.DataFrame({"scene": ["lone_colony-reef", "close_patch-sand", "table_above-sand"]})
    # table_above is not in train: the training split's most frequent primitive.
    assert D.scene_kind_rule(train, test).tolist() == ["orbit", "patch", "orbit"]
    assert D.scene_kind_rule(train.drop(columns="scene"), test) is None
    # A release's records carry no scene (records.normalise_columns writes nulls).
    assert D.scene_kind_rule(train.assign(scene=None), test) is None
    assert D.scene_kind_rule(train, test.assign(scene=[None, "close_patch-sand", None])) is None
