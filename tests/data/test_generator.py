"""The procedural CoralVLM generator: counts from config, determinism, health
visible in the images, and a grammar whose words do not decide the primitive."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import re
from collections import Counter

import numpy as np
import pandas as pd
import pytest
from PIL import Image

from coralplan import vocab
from coralplan.data import grammar, records
from coralplan.data.generator import (
    SCENE_GIVEN_PRIMITIVE,
    allocate,
    generate,
    plan_records,
    resolve_config,
    sample_scene,
)
from coralplan.data.render import World
from coralplan.world.corals import POOL_TARGETS

SMALL = {
    "generator": {
        "seed": 7,
        "image_size": 48,
        "synthetic_counts": {
            "healthy": 5,
            "partial_bleaching": 7,
            "severe_bleaching": 3,
            "dead": 4,
        },
        "wild_complete_counts": {
            "healthy": 3,
            "partial_bleaching": 2,
            "severe_bleaching": 1,
            "dead": 0,
        },
        "wild_indeterminate": 2,
        "physical_views_per_target": 3,
    }
}


@pytest.fixture(scope="module")
def run_a(tmp_path_factory):
    out = tmp_path_factory.mktemp("gen_a")
    return out, generate(SMALL, out)


def test_counts_per_class_and_source(run_a):
    out, df = run_a
    assert list(df.columns) == list(records.RECORD_COLUMNS)
    g = SMALL["generator"]
    syn = df[df.source == "synthetic"]
    assert syn.health.value_counts().to_dict() == {
        h: n for h, n in g["synthetic_counts"].items() if n
    }
    wild = df[df.source == "wild"]
    complete = wild[wild.complete]
    assert complete.health.value_counts().to_dict() == {
        h: n for h, n in g["wild_complete_counts"].items() if n
    }
    ind = wild[~wild.complete]
    assert len(ind) == g["wild_indeterminate"]
    assert ind[["health", *vocab.PLAN_SLOTS]].isna().all().all()
    phys = df[df.source == "physical_target"]
    assert phys.target.value_counts().to_dict() == {t: 3 for t in POOL_TARGETS}
    for t, colony in POOL_TARGETS.items():
        sub = phys[phys.target == t]
        assert set(sub.health) == {colony.health}
        assert set(sub.growth_form) == {colony.growth_form}
    assert df[df.source != "physical_target"].target.isna().all()
    # Within a health class the primitives follow the configured mix exactly.
    mix = resolve_config(SMALL)["primitive_mix"]
    for h, n in g["synthetic_counts"].items():
        got = Counter(syn[syn.health == h].primitive)
        assert got == Counter(allocate(n, mix))
    assert df.record_id.is_unique
    assert set(syn.record_id) == {f"syn-{i:05d}" for i in range(1, len(syn) + 1)}
    # The integrator's validation accepts the table as is.
    records.validate_records(records.normalise_columns(df), out)
    for rel in df.image:
        assert re.fullmatch(r"images/[a-z0-9-]+\.png", rel)
        with Image.open(out / rel) as img:
            assert img.size == (48, 48) and img.mode == "RGB"
    assert not list((out / "images").glob(".*"))  # no temporary files left


def test_same_config_gives_identical_bytes(run_a, tmp_path):
    out_a, df_a = run_a
    df_b = generate(SMALL, tmp_path)
    pd.testing.assert_frame_equal(df_a, df_b)
    for rel in df_a.image:
        assert (out_a / rel).read_bytes() == (tmp_path / rel).read_bytes(), rel


def test_other_seed_changes_images(run_a, tmp_path):
    out_a, df_a = run_a
    cfg = {"generator": {**SMALL["generator"], "seed": 8}}
    df_c = generate(cfg, tmp_path)
    same = [(out_a / r).read_bytes() == (tmp_path / r).read_bytes() for r in df_c.image]
    assert not any(same)


def _whiteness(img: np.ndarray) -> float:
    return float(img.astype(float).min(axis=2).mean())


def test_health_drives_image_colour():
    """Same scene, only health changed: bleached colonies render whiter, dead ones greyer."""
    stats = {h: [] for h in vocab.HEALTH}
    sat = {h: [] for h in vocab.HEALTH}
    with World(3, 64) as world:
        for i in range(6):
            for h in vocab.HEALTH:
                # The same seed for every health: identical geometry, water and camera.
                rng = np.random.default_rng([i, 1])
                rec = {"health": h}
                scene, _, _ = sample_scene(rng, world, rec, "close_patch", "synthetic")
                img = world.render(scene)
                stats[h].append(_whiteness(img))
                f = img.astype(float)
                sat[h].append(float((f.max(axis=2) - f.min(axis=2)).mean()))
    mean = {h: np.mean(v) for h, v in stats.items()}
    assert mean["healthy"] < mean["partial_bleaching"] < mean["severe_bleaching"]
    assert mean["dead"] < mean["severe_bleaching"]
    # Grey skeleton and algal turf are less saturated than living pigment.
    assert np.mean(sat["dead"]) < np.mean(sat["healthy"])


def test_allocate_and_config_errors():
    got = allocate(10, {"orbit": 0.26, "patch": 0.17, "survey": 0.31, "top_view": 0.26})
    assert len(got) == 10 and Counter(got) == {"orbit": 3, "patch": 2, "survey": 3, "top_view": 2}
    with pytest.raises(ValueError, match="unknown primitive"):
        allocate(3, {"hover": 1.0})
    with pytest.raises(ValueError, match="positive sum"):
        allocate(3, {"orbit": 0.0})
    with pytest.raises(ValueError, match="unknown key"):
        resolve_config({"generator": {"sed": 1}})
    bad = {"generator": {**SMALL["generator"], "synthetic_counts": {"sick": 3}}}
    with pytest.raises(ValueError, match="synthetic_counts"):
        plan_records(resolve_config(bad))


def test_words_inform_but_do_not_decide_the_primitive():
    rng = np.random.default_rng(0)
    texts = {}
    for i in range(3000):
        prim = vocab.PRIMITIVES[i % 4]
        health = vocab.HEALTH[(i // 4) % 4]
        state = grammar.visible_state("lone_colony", -30.0, 1.0, "massive", health)
        plan = grammar.sample_plan(rng, prim, state, "initial")
        text, _ = grammar.instruction(rng, prim, state, plan, "initial")
        core = text.split(" to ")[0].split(" for ")[0]
        texts.setdefault(core, Counter())[prim] += 1
    # Best possible accuracy from the words alone: majority primitive per text.
    best = sum(c.most_common(1)[0][1] for c in texts.values()) / 3000
    assert 0.5 < best < 0.97
    shared = sum(1 for c in texts.values() if len(c) > 1)
    assert shared > 10  # the same words occur under several primitives


def test_scene_kind_informs_the_primitive():
    for prim, dist in SCENE_GIVEN_PRIMITIVE.items():
        assert abs(sum(dist.values()) - 1) < 1e-9
        best = max(dist, key=dist.get)
        assert 0.4 < dist[best] < 0.9, prim
    # Each primitive has its own most likely scene kind.
    assert len({max(d, key=d.get) for d in SCENE_GIVEN_PRIMITIVE.values()}) == 4


def _noise_floor(img: np.ndarray) -> float:
    """Median absolute Laplacian of the grey image: sensor noise, robust to edges."""
    f = img.astype(float).mean(axis=2)
    lap = f[1:-1, 1:-1] - 0.25 * (f[:-2, 1:-1] + f[2:, 1:-1] + f[1:-1, :-2] + f[1:-1, 2:])
    return float(np.median(np.abs(lap)))


def test_wild_images_look_different():
    """Wild-domain renders are noisier than synthetic ones, indeterminate ones more so."""
    floors = {"synthetic": [], "wild": [], "wild_indeterminate": []}
    with World(5, 64) as world:
        for i in range(8):
            for domain in floors:
                rng = np.random.default_rng([i, 2])
                scene, _, _ = sample_scene(rng, world, {"health": "healthy"}, "lone_colony", domain)
                floors[domain].append(_noise_floor(world.render(scene)))
    mean = {d: np.mean(v) for d, v in floors.items()}
    assert mean["wild"] > 1.3 * mean["synthetic"]
    assert mean["wild_indeterminate"] > mean["wild"]


def test_layout_overlap_test_matches_the_pairwise_definition():
    """`_Layout.free` is the pairwise test hypot(dx, dy) > r + r_item over every placed
    footprint (vectorised; it grows past its initial capacity)."""
    from coralplan.data.generator import _Layout

    rng = np.random.default_rng(5)
    layout, items = _Layout(), []
    for _ in range(300):
        x, y, r = rng.uniform(-4, 4), rng.uniform(-4, 4), rng.uniform(0.01, 0.3)
        expected = all(np.hypot(x - a, y - b) > r + c for a, b, c in items)
        assert layout.free(x, y, r) == expected
        if expected:
            layout.add(x, y, r)
            items.append((x, y, r))
    assert layout.n == len(items) > 32
