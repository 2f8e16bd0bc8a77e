"""The CoralVLM record schema, its validation, and loading of a real release.

Every record, procedural or released, is validated before anything is
written; an error names the record (or the manifest line) and the problem.
"""

from __future__ import annotations

import json
import re
import shutil
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from PIL import Image

from coralplan import vocab

RECORD_COLUMNS = (
    "record_id",
    "image",
    "health",
    "instruction",
    "primitive",
    "view",
    "priority",
    "task_type",
    "source",
    "complete",
    "target",
    "growth_form",
    "scene",
    "viewpoint",
    "range",
    "convention",
)
REQUIRED_SLOTS = ("health", "instruction", *vocab.PLAN_SLOTS)
SOURCES = tuple(vocab.values("source"))


class RecordError(ValueError):
    """One or more records are invalid; the message lists each record and problem."""


_RECORD_ID = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]{0,127}$")


def _problems_of(row: Mapping[str, Any], root: Path | None) -> list[str]:
    problems = []
    if not _RECORD_ID.match(str(row.get("record_id", ""))):
        problems.append("record_id must be 1-128 letters, digits, '.', '_' or '-'")
    source = row.get("source")
    if source not in SOURCES:
        problems.append(f"unknown source {source!r} (expected one of {', '.join(SOURCES)})")
    complete = bool(row.get("complete")) if source == "wild" else True
    if complete:
        for slot in REQUIRED_SLOTS:
            value = row.get(slot)
            if value is None or (isinstance(value, float) and np.isnan(value)) or value == "":
                problems.append(f"missing slot '{slot}'")
            elif slot != "instruction" and value not in vocab.values(slot):
                problems.append(f"unknown {slot} label {value!r}")
    image = row.get("image")
    if not isinstance(image, str) or not image:
        problems.append("missing image path")
    elif root is not None:
        problems.extend(_image_problems(root, image))
    return problems


def _image_problems(root: Path, image: str) -> list[str]:
    rel = Path(image)
    if rel.is_absolute():
        return [f"image path {image!r} is absolute; it must be relative to the data root"]
    path = (root / rel).resolve()
    if not path.is_relative_to(root.resolve()):
        return [f"image path {image!r} escapes the data root {root}"]
    try:
        with Image.open(path) as img:
            img.verify()
    except FileNotFoundError:
        return [f"image {image!r} does not exist under {root}"]
    except Exception as exc:  # PIL raises many types for broken files
        return [f"image {image!r} is unreadable ({type(exc).__name__}: {exc})"]
    return []


def validate_records(records: pd.DataFrame, root: Path | None) -> pd.DataFrame:
    """Check every record; raise RecordError listing all problems, else return records.

    `root` is the data root the image paths are relative to (None skips the
    image checks, for records whose images are not written yet).
    """
    missing = [c for c in ("record_id", "image", "source", *REQUIRED_SLOTS) if c not in records]
    if missing:
        raise RecordError(f"records lack column(s): {', '.join(missing)}")
    problems = []
    ids = records["record_id"].astype(str)
    for rid in sorted(ids[ids.duplicated()].unique()):
        problems.append(f"record {rid}: duplicate record_id")
    for row in records.to_dict("records"):
        for problem in _problems_of(row, root):
            problems.append(f"record {row['record_id']}: {problem}")
    if problems:
        shown = "\n  ".join(problems[:50])
        more = f"\n  ... and {len(problems) - 50} more" if len(problems) > 50 else ""
        raise RecordError(f"{len(problems)} invalid record field(s):\n  {shown}{more}")
    return records


def normalise_columns(records: pd.DataFrame) -> pd.DataFrame:
    """The canonical column set and order, with explicit nulls and types."""
    out = records.copy()
    for column in RECORD_COLUMNS:
        if column not in out:
            out[column] = None
    out = out[list(RECORD_COLUMNS)]
    out["complete"] = out["complete"].fillna(True).astype(bool)
    for column in RECORD_COLUMNS:
        if column != "complete":
            out[column] = out[column].astype(object).where(out[column].notna(), None)
    return out.sort_values("record_id", kind="stable").reset_index(drop=True)


def read_manifest(path: Path) -> pd.DataFrame:
    """Read a release manifest (JSONL, CSV or Parquet) into flat record columns."""
    if not path.exists():
        raise RecordError(f"manifest {path} does not exist")
    suffix = path.suffix.lower()
    if suffix == ".jsonl":
        rows = []
        for lineno, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            if not line.strip():
                continue
            try:
                rows.append(json.loads(line))
            except json.JSONDecodeError as exc:
                raise RecordError(f"manifest {path} line {lineno}: invalid JSON ({exc})") from None
        frame = pd.DataFrame(rows)
    elif suffix == ".csv":
        frame = pd.read_csv(path, dtype=str, keep_default_na=False).replace({"": None})
    elif suffix == ".parquet":
        frame = pd.read_parquet(path)
    else:
        raise RecordError(f"manifest {path}: unsupported format {suffix!r} (jsonl, csv, parquet)")
    if "plan" in frame:
        frame = _flatten_plans(frame, path)
    if "complete" in frame:
        frame["complete"] = frame["complete"].map(_as_bool)
    return frame


def _flatten_plans(frame: pd.DataFrame, path: Path) -> pd.DataFrame:
    plans = []
    for rid, plan in zip(frame.get("record_id", range(len(frame))), frame["plan"], strict=True):
        if isinstance(plan, str):
            try:
                plan = json.loads(plan)
            except json.JSONDecodeError:
                raise RecordError(f"manifest {path}: record {rid}: plan is not JSON") from None
        if plan is not None and not isinstance(plan, Mapping):
            raise RecordError(f"manifest {path}: record {rid}: plan must be an object")
        plans.append(plan or {})
    out = frame.drop(columns=["plan"])
    for slot in vocab.PLAN_SLOTS:
        out[slot] = [p.get(slot) for p in plans]
    return out


def _as_bool(value: Any) -> bool:
    if isinstance(value, str):
        lowered = value.strip().lower()
        if lowered in {"true", "1", "yes"}:
            return True
        if lowered in {"false", "0", "no"}:
            return False
        raise RecordError(f"complete flag {value!r} is not a boolean")
    return bool(value) if value is not None else True


def load_release(root: Path, manifest: str, out_dir: Path) -> pd.DataFrame:
    """Validate a release and copy its images under `out_dir/images/`.

    Copying gives every later stage one data root (`results/data`) whatever the
    source; images are copied byte for byte.
    """
    root = Path(root)
    records = read_manifest(root / manifest)
    validate_records(records, root)
    records = normalise_columns(records)
    images_dir = out_dir / "images"
    images_dir.mkdir(parents=True, exist_ok=True)
    copied = []
    for rid, image in zip(records["record_id"], records["image"], strict=True):
        dest = f"images/{rid}{Path(image).suffix.lower()}"
        shutil.copyfile(root / image, out_dir / dest)
        copied.append(dest)
    records["image"] = copied
    return records
