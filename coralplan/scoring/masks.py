"""Binary masks: compact run-length encoding and IoU with the paper's rules.

RLE: row-major (C order) runs of alternating values, starting with a run of
zeros (possibly of length 0). A missing mask is `None`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def rle_encode(mask: np.ndarray) -> list[int]:
    flat = np.asarray(mask, dtype=bool).ravel()
    if flat.size == 0:
        return []
    change = np.flatnonzero(flat[1:] != flat[:-1]) + 1
    bounds = np.concatenate(([0], change, [flat.size]))
    runs = np.diff(bounds).tolist()
    if flat[0]:
        runs.insert(0, 0)
    return [int(r) for r in runs]


def rle_decode(rle: Sequence[int] | None, shape: tuple[int, int]) -> np.ndarray | None:
    if rle is None:
        return None
    runs = np.asarray(rle, dtype=np.int64)
    total = int(shape[0]) * int(shape[1])
    if runs.sum() != total:
        raise ValueError(f"RLE covers {int(runs.sum())} pixels, mask shape {shape} has {total}")
    values = np.zeros(runs.size, dtype=bool)
    values[1::2] = True
    return np.repeat(values, runs).reshape(shape)


def clip_to_image(mask: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """Crop (or zero-pad) a mask to the image bounds `shape` (rows, cols)."""
    out = np.zeros(shape, dtype=bool)
    h = min(shape[0], mask.shape[0])
    w = min(shape[1], mask.shape[1])
    out[:h, :w] = mask[:h, :w]
    return out


def iou(observed: np.ndarray | None, reference: np.ndarray | None) -> float:
    """Target-mask IoU. Empty or missing masks give 0, also when both are empty."""
    if observed is None or reference is None:
        return 0.0
    obs = np.asarray(observed, dtype=bool)
    ref = np.asarray(reference, dtype=bool)
    if obs.shape != ref.shape:
        raise ValueError(f"mask shapes differ: observed {obs.shape}, reference {ref.shape}")
    if not obs.any() or not ref.any():
        return 0.0
    inter = np.logical_and(obs, ref).sum()
    union = np.logical_or(obs, ref).sum()
    return float(inter / union)


def iou_rle(
    obs_rle: Sequence[int] | None, ref_rle: Sequence[int] | None, shape: tuple[int, int]
) -> float:
    return iou(rle_decode(obs_rle, shape), rle_decode(ref_rle, shape))
