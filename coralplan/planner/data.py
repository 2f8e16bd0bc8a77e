"""Reading records and images for the planner, and the shuffled-image control."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from PIL import Image

from coralplan import vocab
from coralplan.io import read_parquet

REQUIRED = ("record_id", "image", "instruction", *vocab.PLAN_SLOTS)


def read_split(path: str | Path) -> pd.DataFrame:
    frame = read_parquet(path)
    missing = [c for c in REQUIRED if c not in frame]
    if missing:
        raise KeyError(f"{path}: missing columns {missing}")
    return frame.reset_index(drop=True)


def training_records(train: pd.DataFrame, physical: pd.DataFrame) -> pd.DataFrame:
    """Training split + physical-target photographs (paper, Model and Adaptation)."""
    frame = pd.concat([train, physical], ignore_index=True)
    for slot in vocab.PLAN_SLOTS:
        bad = frame[~frame[slot].isin(vocab.values(slot))]
        if len(bad):
            rid = bad["record_id"].iloc[0]
            raise ValueError(f"training record {rid}: {slot}={bad[slot].iloc[0]!r} not in vocab")
    return frame


def length_grouped_batches(
    rng: np.random.Generator, lengths, batch: int, pool_batches: int = 16
) -> list[np.ndarray]:
    """One epoch's batches of example indices: a random order cut into pools of
    `pool_batches` batches, each pool sorted by length and cut into batches, the batches
    then shuffled. Padding is paid to the longest sequence of a batch, so batches of like
    lengths cost less; the pools keep every batch a random draw of its length range. The
    batch count is that of plain batching (only the last pool can end short)."""
    lengths = np.asarray(lengths)
    order = rng.permutation(len(lengths))
    batches = []
    for first in range(0, len(order), batch * pool_batches):
        pool = order[first : first + batch * pool_batches]
        pool = pool[np.argsort(lengths[pool], kind="stable")]
        batches += [pool[i : i + batch] for i in range(0, len(pool), batch)]
    return [batches[i] for i in rng.permutation(len(batches))]


def scorable(frame: pd.DataFrame) -> pd.DataFrame:
    """Records with a complete reference plan (all four slots known)."""
    keep = frame[list(vocab.PLAN_SLOTS)].notna().all(axis=1)
    return frame[keep].reset_index(drop=True)


def load_image(path: Path) -> np.ndarray:
    try:
        with Image.open(path) as im:
            return np.asarray(im.convert("RGB"), dtype=np.uint8).copy()
    except (OSError, ValueError) as err:
        raise OSError(f"cannot read planner image {path}: {err}") from err


def load_images(frame: pd.DataFrame, data_root: str | Path) -> list[np.ndarray]:
    root = Path(data_root)
    return [load_image(root / rel) for rel in frame["image"]]


def derangement(n: int, seed: int, salt: int = 0) -> np.ndarray:
    """A random permutation without fixed points (every record gets another's image)."""
    if n < 2:
        raise ValueError("shuffling images needs at least two records")
    rng = np.random.default_rng([seed, salt])
    while True:
        perm = rng.permutation(n)
        if not np.any(perm == np.arange(n)):
            return perm


def shuffled_images(frame: pd.DataFrame, seed: int, salt: int = 0) -> pd.DataFrame:
    """Reassign images within the split; instructions and reference plans are kept."""
    perm = derangement(len(frame), seed, salt)
    out = frame.copy()
    out["image"] = frame["image"].to_numpy()[perm]
    out["image_record"] = frame["record_id"].to_numpy()[perm]
    return out


def counterfactual_pairs(frame: pd.DataFrame, seed: int) -> pd.DataFrame:
    """Probe inputs on one split: each image with the instruction of a record of another
    primitive (`swap_instruction`), and each instruction with the image of a record of
    another primitive (`swap_image`). Partners are drawn uniformly and deterministically."""
    rng = np.random.default_rng(seed)
    prims = frame["primitive"].to_numpy()
    rows = []
    for probe in ("swap_instruction", "swap_image"):
        for i in range(len(frame)):
            others = np.flatnonzero(prims != prims[i])
            if len(others) == 0:
                raise ValueError("counterfactual probes need records of at least two primitives")
            j = int(rng.choice(others))
            img, ins = (i, j) if probe == "swap_instruction" else (j, i)
            rows.append(
                {
                    "probe": probe,
                    "record_id": frame["record_id"].iloc[i],
                    "image_record": frame["record_id"].iloc[img],
                    "instruction_record": frame["record_id"].iloc[ins],
                    "image": frame["image"].iloc[img],
                    "instruction": frame["instruction"].iloc[ins],
                    "image_primitive": prims[img],
                    "instruction_primitive": prims[ins],
                }
            )
    return pd.DataFrame(rows)
