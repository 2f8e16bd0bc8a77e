"""64-bit difference hashes and the near-duplicate check between splits.

Convention (imagehash 4.3.2 `dhash`, hash_size 8): the image is converted to
8-bit greyscale ("L"), resized to 9x8 (width x height) with Lanczos
resampling, and bit (r, c) is 1 when pixel (r, c+1) is brighter than pixel
(r, c); the 64 bits are read row-major, most significant first, and written
as 16 hex digits.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

import imagehash
import numpy as np
import pandas as pd
from PIL import Image


def dhash_hex(path: str | Path, hash_size: int = 8) -> str:
    with Image.open(path) as img:
        return str(imagehash.dhash(img, hash_size=hash_size))


def hex_to_uint64(hashes: Iterable[str]) -> np.ndarray:
    return np.array([int(h, 16) for h in hashes], dtype=np.uint64)


def hamming_matrix(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Pairwise Hamming distances between two arrays of 64-bit hashes, (len(a), len(b))."""
    xor = np.bitwise_xor(a[:, None], b[None, :])
    return np.bitwise_count(xor).astype(np.uint8)


def pair_distances(hashes: pd.DataFrame, pairs: Iterable[tuple[str, str]]) -> dict[str, np.ndarray]:
    """Distance matrices for each (split_a, split_b) pair, keyed 'a-b'."""
    values = {
        name: hex_to_uint64(group.sort_values("record_id")["dhash"])
        for name, group in hashes.groupby("split")
    }
    return {f"{a}-{b}": hamming_matrix(values[a], values[b]) for a, b in pairs}


def near_duplicates(
    hashes: pd.DataFrame, pairs: Iterable[tuple[str, str]], max_distance: int
) -> pd.DataFrame:
    """Every pair at Hamming distance <= max_distance."""
    rows = []
    ids = {
        name: group.sort_values("record_id")["record_id"].to_numpy()
        for name, group in hashes.groupby("split")
    }
    for key, dist in pair_distances(hashes, pairs).items():
        a, b = key.split("-")
        for i, j in zip(*np.nonzero(dist <= max_distance), strict=True):
            rows.append(
                {
                    "pair": key,
                    "record_a": ids[a][i],
                    "record_b": ids[b][j],
                    "distance": int(dist[i, j]),
                }
            )
    return pd.DataFrame(rows, columns=["pair", "record_a", "record_b", "distance"])


def distance_summary(distances: dict[str, np.ndarray]) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(per pair-set counts and minimum, histogram of distances 0..64 per pair-set)."""
    summary, hist = [], {"distance": np.arange(65)}
    for key, dist in distances.items():
        summary.append(
            {
                "pairs": key,
                "n_pairs": int(dist.size),
                "min_distance": int(dist.min()) if dist.size else -1,
            }
        )
        hist[key] = np.bincount(dist.ravel(), minlength=65)
    all_d = np.concatenate([d.ravel() for d in distances.values()]) if distances else np.array([])
    summary.append(
        {
            "pairs": "all",
            "n_pairs": int(all_d.size),
            "min_distance": int(all_d.min()) if all_d.size else -1,
        }
    )
    frame = pd.DataFrame(hist)
    frame["all"] = frame[[k for k in distances]].sum(axis=1)
    return pd.DataFrame(summary), frame
