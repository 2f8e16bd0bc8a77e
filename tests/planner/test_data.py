"""Shuffled-image control and counterfactual probe inputs."""

import numpy as np
import pandas as pd

from coralplan.planner.data import counterfactual_pairs, derangement, shuffled_images


def frame(n=12):
    prims = ["orbit", "patch", "survey", "top_view"]
    return pd.DataFrame(
        {
            "record_id": [f"r{i}" for i in range(n)],
            "image": [f"images/r{i}.png" for i in range(n)],
            "instruction": [f"text {i}" for i in range(n)],
            "primitive": [prims[i % 4] for i in range(n)],
            "view": ["wide"] * n,
            "priority": ["low"] * n,
            "task_type": ["area_mapping"] * n,
        }
    )


def test_shuffle_keeps_instructions_and_references_and_moves_every_image():
    f = frame()
    s = shuffled_images(f, seed=0)
    cols = ["record_id", "instruction", "primitive", "view", "priority", "task_type"]
    pd.testing.assert_frame_equal(s[cols], f[cols])
    assert sorted(s["image"]) == sorted(f["image"])  # a reassignment within the split
    assert (s["image"] != f["image"]).all()  # no record keeps its own image
    assert (s["image_record"].str[1:] == s["image"].str.extract(r"r(\d+)")[0]).all()


def test_shuffles_are_deterministic_and_differ_by_seed():
    assert (derangement(20, 1) == derangement(20, 1)).all()
    assert not (derangement(20, 1) == derangement(20, 2)).all()
    assert not (derangement(20, 1, salt=1) == derangement(20, 1, salt=2)).all()


def test_counterfactual_pairs_cross_primitives():
    f = frame()
    pairs = counterfactual_pairs(f, seed=3)
    assert len(pairs) == 2 * len(f)
    assert (pairs["image_primitive"] != pairs["instruction_primitive"]).all()
    swap_ins = pairs[pairs.probe == "swap_instruction"]
    assert (swap_ins["image_record"] == swap_ins["record_id"]).all()
    swap_img = pairs[pairs.probe == "swap_image"]
    assert (swap_img["instruction_record"] == swap_img["record_id"]).all()
    lookup = dict(zip(f.record_id, f.instruction, strict=True))
    assert (pairs["instruction"] == pairs["instruction_record"].map(lookup)).all()
    assert counterfactual_pairs(f, seed=3).equals(pairs)


def test_length_grouped_batches_cover_every_example_once_in_plain_batch_count():
    from coralplan.planner.data import length_grouped_batches

    lengths = np.random.default_rng(0).integers(5, 60, 203)
    batches = length_grouped_batches(np.random.default_rng(1), lengths, 8, pool_batches=4)
    assert len(batches) == -(-203 // 8)
    assert sorted(np.concatenate(batches).tolist()) == list(range(203))
    again = length_grouped_batches(np.random.default_rng(1), lengths, 8, pool_batches=4)
    assert all(np.array_equal(a, b) for a, b in zip(batches, again, strict=True))
    # Padding (longest minus each length) is far below that of plain random batches.
    order = np.random.default_rng(1).permutation(203)
    plain = [order[i : i + 8] for i in range(0, 203, 8)]

    def padding(bs):
        return sum(int(lengths[b].max() * len(b) - lengths[b].sum()) for b in bs)

    assert padding(batches) < 0.5 * padding(plain)
