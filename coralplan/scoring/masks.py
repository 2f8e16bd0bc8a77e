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
    runs = np.diff(bounds).tolist()  # Python ints already
    if flat[0]:
        runs.insert(0, 0)
    return runs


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


class RunLists:
    """Many RLE masks at once: their runs end to end (`runs`), where each mask's runs
    start and end (`offsets`, one more than masks) and which masks exist (`present`).
    The layout of a Parquet list column, so a log's masks are read without a Python
    object per frame."""

    def __init__(self, runs: np.ndarray, offsets: np.ndarray, present: np.ndarray):
        self.runs = np.asarray(runs, dtype=np.int64)
        self.offsets = np.asarray(offsets, dtype=np.int64)
        self.present = np.asarray(present, dtype=bool)

    @classmethod
    def from_lists(cls, rles: Sequence[Sequence[int] | None]) -> RunLists:
        present = np.array([r is not None for r in rles], dtype=bool)
        parts = [np.asarray(r, dtype=np.int64).ravel() for r in rles if r is not None]
        lengths = np.zeros(len(rles), dtype=np.int64)
        lengths[present] = [p.size for p in parts]
        runs = np.concatenate(parts) if parts else np.zeros(0, np.int64)
        return cls(runs, np.concatenate(([0], np.cumsum(lengths))), present)

    @classmethod
    def from_arrow(cls, column) -> RunLists:
        """From a pyarrow list array (or ChunkedArray) of integer runs."""
        if hasattr(column, "combine_chunks"):  # a ChunkedArray
            column = column.combine_chunks()
        offsets = column.offsets.to_numpy()
        runs = column.values.to_numpy(zero_copy_only=False)[offsets[0] : offsets[-1]]
        present = column.is_valid().to_numpy(zero_copy_only=False)
        return cls(runs, offsets - offsets[0], present)

    def check(self, shapes: np.ndarray) -> None:
        """Each present mask's runs cover its shape ((n, 2) rows, cols): rle_decode's rule."""
        sizes = shapes[:, 0] * shapes[:, 1]
        covered = np.diff(np.concatenate(([0], np.cumsum(self.runs)))[self.offsets])
        bad = np.flatnonzero(self.present & (covered != sizes))
        if bad.size:
            i = bad[0]
            shape = (int(shapes[i, 0]), int(shapes[i, 1]))
            raise ValueError(
                f"RLE covers {int(covered[i])} pixels, mask shape {shape} has {int(sizes[i])}"
            )
        if (self.runs < 0).any():
            raise ValueError("RLE has a negative run")

    def on_intervals(self, keep: np.ndarray, base: np.ndarray):
        """The set pixels of the masks `keep` as intervals [start, end) of one pixel axis
        on which mask i starts at `base[i]`; and the mask of each interval."""
        counts = np.diff(self.offsets)
        mask_of_run = np.repeat(np.arange(counts.size), counts)
        first = self.offsets[mask_of_run]
        ends = np.cumsum(self.runs)
        local_start = ends - self.runs - np.concatenate(([0], ends))[first]
        # Runs alternate 0, 1, 0, ... from each mask's first run.
        on = ((np.arange(self.runs.size) - first) % 2 == 1) & keep[mask_of_run] & (self.runs > 0)
        start = base[mask_of_run[on]] + local_start[on]
        return start, start + self.runs[on], mask_of_run[on]


def ious_rle(observed: RunLists, reference: RunLists, shapes: np.ndarray) -> np.ndarray:
    """`iou_rle` of many frames at once (`shapes`: (n, 2) rows, cols of each frame's
    masks), counted on the runs' intervals instead of decoded pixels: the same integer
    counts and the same division, so the same floats."""
    shapes = np.asarray(shapes, dtype=np.int64).reshape(-1, 2)
    n = len(shapes)
    observed.check(shapes)
    reference.check(shapes)
    both = observed.present & reference.present
    base = np.concatenate(([0], np.cumsum(shapes[:, 0] * shapes[:, 1])))[:-1]
    o_start, o_end, o_mask = observed.on_intervals(both, base)
    r_start, r_end, r_mask = reference.on_intervals(both, base)

    def per_mask(mask: np.ndarray, lengths: np.ndarray) -> np.ndarray:
        # float sums of integers below 2**53: exact
        return np.bincount(mask, weights=lengths, minlength=n).astype(np.int64)

    n_obs, n_ref = per_mask(o_mask, o_end - o_start), per_mask(r_mask, r_end - r_start)
    # Pixels set in both: where the running count of open intervals (one set of
    # disjoint intervals a side) is 2.
    pos = np.concatenate([o_start, r_start, o_end, r_end])
    step = np.repeat([1, -1], [o_start.size + r_start.size, o_end.size + r_end.size])
    order = np.argsort(pos, kind="stable")
    pos, open_ = pos[order], np.cumsum(step[order])
    inside = open_[:-1] == 2
    seg_mask = np.searchsorted(base, pos[:-1][inside], side="right") - 1
    inter = per_mask(seg_mask, np.diff(pos)[inside])
    union = n_obs + n_ref - inter
    out = np.zeros(n, dtype=float)
    scored = both & (n_obs > 0) & (n_ref > 0)
    out[scored] = inter[scored] / union[scored]
    return out
