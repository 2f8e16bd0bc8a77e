"""Offline inference: raw model text next to the parsed plan, per model and split."""

from __future__ import annotations

import logging
import time
from pathlib import Path

import numpy as np
import pandas as pd

from coralplan import vocab
from coralplan.planner.data import load_images
from coralplan.planner.parser import parse_plan

log = logging.getLogger("coralplan.planner.predict")

PREDICTION_COLUMNS = (
    "record_id",
    "raw_text",
    "accepted",
    "n_fields",
    *vocab.PLAN_SLOTS,
    "executable",
)


def parsed_table(record_ids, raw_texts) -> pd.DataFrame:
    """The contract's prediction columns from raw texts (docs/contracts.md)."""
    rows = []
    for rid, text in zip(record_ids, raw_texts, strict=True):
        plan = parse_plan(text)
        rows.append(
            {
                "record_id": rid,
                "raw_text": text,
                "accepted": plan.accepted,
                "n_fields": plan.n_fields,
                **plan.slots(),
                "executable": plan.executable,
            }
        )
    frame = pd.DataFrame(rows, columns=list(PREDICTION_COLUMNS))
    frame["n_fields"] = frame["n_fields"].astype("int32")
    # Explicit string type: an all-null slot must not become a null-typed column.
    for col in ("record_id", "raw_text", *vocab.PLAN_SLOTS):
        frame[col] = frame[col].astype("string")
    frame["accepted"] = frame["accepted"].astype(bool)
    frame["executable"] = frame["executable"].astype(bool)
    return frame


def run_planner(
    planner,
    frame: pd.DataFrame,
    data_root: str | Path,
    use_image: bool,
    loaded: dict[str, np.ndarray] | None = None,
) -> list[str]:
    """The planner's raw texts of `frame`; `loaded` (image path -> array) keeps the images
    read by earlier calls of one job, which shows the same split images several times."""
    if not use_image:
        images = [None] * len(frame)
    elif loaded is None:
        images = load_images(frame, data_root)
    else:
        new = frame[~frame["image"].isin(loaded)].drop_duplicates("image")
        loaded.update(zip(new["image"], load_images(new, data_root), strict=True))
        images = [loaded[path] for path in frame["image"]]
    start = time.perf_counter()
    texts = planner.predict(images, list(frame["instruction"]))
    rate = len(frame) / max(time.perf_counter() - start, 1e-9)
    log.info("%s: %d records (%.1f records/s)", getattr(planner, "name", "?"), len(frame), rate)
    return texts
