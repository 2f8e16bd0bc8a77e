import io

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from coralplan import vocab
from coralplan.data import splits
from coralplan.io import write_parquet

PAPER_COUNTS = {"healthy": 460, "partial_bleaching": 928, "severe_bleaching": 494, "dead": 596}
FRACTIONS = {"train": 0.8, "val": 0.1, "test": 0.1}


def synthetic_records(counts=PAPER_COUNTS, wild_complete=87, wild_indeterminate=13):
    rows = []
    rng = np.random.default_rng(0)
    for health, n in counts.items():
        for i in range(n):
            rows.append(
                {
                    "record_id": f"syn-{health[:3]}-{i:04d}",
                    "health": health,
                    "primitive": vocab.PRIMITIVES[rng.integers(4)],
                    "source": "synthetic",
                    "complete": True,
                }
            )
    for i in range(wild_complete + wild_indeterminate):
        rows.append(
            {
                "record_id": f"wild-{i:03d}",
                "image": f"images/wild-{i:03d}.png",
                "health": "healthy" if i < wild_complete else None,
                "primitive": "survey" if i < wild_complete else None,
                "source": "wild",
                "complete": i < wild_complete,
            }
        )
    return pd.DataFrame(rows)


def test_stratum_sizes_follow_the_paper():
    assert splits.stratum_sizes(448, FRACTIONS) == {"train": 358, "val": 45, "test": 45}
    assert sum(splits.stratum_sizes(101, FRACTIONS).values()) == 101


def test_balanced_split_sizes_and_strata():
    parts = splits.balanced_split(synthetic_records(), 448, FRACTIONS, seed=42)
    assert {k: len(v) for k, v in parts.items()} == {"train": 1432, "val": 180, "test": 180}
    for name, per_class in (("train", 358), ("val", 45), ("test", 45)):
        assert parts[name]["health"].value_counts().to_dict() == dict.fromkeys(
            vocab.HEALTH, per_class
        )
    ids = [set(p["record_id"]) for p in parts.values()]
    assert not (ids[0] & ids[1]) and not (ids[0] & ids[2]) and not (ids[1] & ids[2])


def _parquet_bytes(frame):
    buf = io.BytesIO()
    pq.write_table(__import__("pyarrow").Table.from_pandas(frame, preserve_index=False), buf)
    return buf.getvalue()


def test_split_is_deterministic_in_the_seed(tmp_path):
    records = synthetic_records()
    first = splits.balanced_split(records, 448, FRACTIONS, seed=42)
    again = splits.balanced_split(records.sample(frac=1, random_state=3), 448, FRACTIONS, seed=42)
    other = splits.balanced_split(records, 448, FRACTIONS, seed=43)
    for name in splits.SPLITS:
        write_parquet(tmp_path / f"a_{name}.parquet", first[name])
        write_parquet(tmp_path / f"b_{name}.parquet", again[name])
        assert (tmp_path / f"a_{name}.parquet").read_bytes() == (
            tmp_path / f"b_{name}.parquet"
        ).read_bytes()
    assert set(first["test"]["record_id"]) != set(other["test"]["record_id"])


def test_too_few_records_in_a_class_is_an_error():
    counts = dict(PAPER_COUNTS, severe_bleaching=400)
    with pytest.raises(splits.SplitError, match="severe_bleaching.*400"):
        splits.balanced_split(synthetic_records(counts), 448, FRACTIONS, seed=42)


def test_wild_screening_keeps_complete_and_lists_indeterminate():
    parts, excluded = splits.make_splits(
        synthetic_records(), {"per_class": 448, "fractions": FRACTIONS, "seed": 42}
    )
    assert len(parts["wild"]) == 87
    assert len(excluded) == 13
    assert excluded["reason"].str.startswith("indeterminate").all()
    summary = splits.split_summary(parts).set_index("split")
    assert summary.loc["test", "n"] == 180
    shares = summary.loc["test", [f"share_{p}" for p in vocab.PRIMITIVES]]
    assert shares.sum() == pytest.approx(1.0)
