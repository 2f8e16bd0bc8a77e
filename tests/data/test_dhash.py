import numpy as np
import pandas as pd
from PIL import Image

from coralplan.data import dhash


def _save(tmp_path, array, name):
    path = tmp_path / name
    Image.fromarray(array.astype(np.uint8), mode="L").save(path)
    return path


def test_known_answers_for_monotone_rows(tmp_path):
    rising = np.tile(np.arange(9) * 28, (8, 1))  # each pixel brighter than its left neighbour
    assert dhash.dhash_hex(_save(tmp_path, rising, "up.png")) == "f" * 16
    assert dhash.dhash_hex(_save(tmp_path, rising[:, ::-1], "down.png")) == "0" * 16
    flat = np.full((8, 9), 100)
    assert dhash.dhash_hex(_save(tmp_path, flat, "flat.png")) == "0" * 16


def test_hamming_matrix_matches_bit_counting():
    rng = np.random.default_rng(1)
    a = rng.integers(0, 2**63, size=7, dtype=np.uint64)
    b = rng.integers(0, 2**63, size=5, dtype=np.uint64)
    got = dhash.hamming_matrix(a, b)
    for i in range(7):
        for j in range(5):
            assert got[i, j] == bin(int(a[i]) ^ int(b[j])).count("1")


def _hashes(n_train, n_val, n_test, seed=0):
    rng = np.random.default_rng(seed)
    rows = []
    for split, n in (("train", n_train), ("val", n_val), ("test", n_test)):
        for i in range(n):
            rows.append(
                {
                    "record_id": f"{split}-{i:04d}",
                    "split": split,
                    "dhash": f"{int(rng.integers(0, 2**63)):016x}",
                }
            )
    return pd.DataFrame(rows)


def test_pair_counts_of_the_paper_splits():
    distances = dhash.pair_distances(_hashes(1432, 180, 180), (("train", "test"), ("val", "test")))
    summary, histogram = dhash.distance_summary(distances)
    counts = summary.set_index("pairs")["n_pairs"].to_dict()
    assert counts == {"train-test": 257_760, "val-test": 32_400, "all": 290_160}
    assert histogram["all"].sum() == 290_160


def test_near_duplicates_are_listed():
    hashes = _hashes(3, 2, 2)
    hashes.loc[hashes["record_id"] == "train-0001", "dhash"] = (
        f"{int(hashes.loc[hashes.record_id == 'test-0000', 'dhash'].iloc[0], 16) ^ 0b10101:016x}"
    )
    near = dhash.near_duplicates(hashes, (("train", "test"), ("val", "test")), max_distance=5)
    row = near[(near.record_a == "train-0001") & (near.record_b == "test-0000")]
    assert len(row) == 1 and row["distance"].iloc[0] == 3
