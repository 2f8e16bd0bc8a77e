"""Atomic, deterministic file writing shared by every stage.

A job that fails leaves no partial output: everything is written to a temporary
file in the destination folder and renamed into place only when complete (and
the next writer of the same file removes what a hard-killed one left).
Parquet files are written without wall-clock metadata so that the same table
gives the same bytes.
"""

from __future__ import annotations

import contextlib
import glob
import json
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq


def _partial_prefix(dest: Path) -> str:
    return f".{dest.name}.partial-"


def remove_partials(dest: Path) -> None:
    """Remove what a killed writer of `dest` left (SIGKILL skips the cleanup below), so
    a rerun after a hard kill leaves the same files as an uninterrupted run. Snakemake
    never runs two jobs writing one output, so no live writer's file is removed."""
    for partial in dest.parent.glob(glob.escape(_partial_prefix(dest)) + "*"):
        _remove(partial)


def remove_folder_partials(folder: str | os.PathLike) -> None:
    """Remove what killed writers left anywhere in `folder`, in one directory scan: a
    batch writing many files there then passes `atomic_path(..., clean=False)`
    (scanning a folder of 2,674 images once per image costs 2 ms an image)."""
    for partial in Path(folder).glob(".*.partial-*"):
        _remove(partial)


def _remove(partial: Path) -> None:
    if partial.is_dir() and not partial.is_symlink():
        shutil.rmtree(partial)
    else:
        partial.unlink()


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, suffix: str = "", clean: bool = True) -> Iterator[Path]:
    """Yield a temporary path next to `path`; rename it onto `path` on success.
    `clean=False` leaves a killed writer's partials of `path` alone, for a batch
    that ran `remove_folder_partials` on the folder first."""
    dest = Path(path)
    dest.parent.mkdir(parents=True, exist_ok=True)
    if clean:
        remove_partials(dest)
    fd, tmp = tempfile.mkstemp(
        prefix=_partial_prefix(dest), suffix=suffix or ".tmp", dir=dest.parent
    )
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        if tmp_path.exists():
            # mkstemp creates 0600 files; outputs should read like any other file.
            tmp_path.chmod(0o644)
        os.replace(tmp_path, dest)
    finally:
        if tmp_path.exists():
            tmp_path.unlink()


@contextlib.contextmanager
def atomic_dir(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary folder next to `path`; on success it replaces `path` (a stale
    folder, or the empty one Snakemake creates for a directory output, is removed first),
    with 0755 folders and 0644 files whatever the writers used (save_pretrained and
    mkdtemp leave 0600/0700)."""
    dest = Path(path)
    dest.parent.mkdir(parents=True, exist_ok=True)
    remove_partials(dest)
    tmp = Path(tempfile.mkdtemp(prefix=_partial_prefix(dest), dir=dest.parent))
    try:
        yield tmp
        for item in [tmp, *tmp.rglob("*")]:
            item.chmod(0o755 if item.is_dir() else 0o644)
        if dest.exists():
            shutil.rmtree(dest)
        os.replace(tmp, dest)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp)


def write_text(path: str | os.PathLike, text: str) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8")


def write_json(path: str | os.PathLike, obj: Any) -> None:
    write_text(path, json.dumps(obj, indent=2, sort_keys=True, default=_json_default) + "\n")


def _json_default(value: Any) -> Any:
    if hasattr(value, "item"):  # numpy scalars
        return value.item()
    if isinstance(value, Path):
        return str(value)
    raise TypeError(f"not JSON serialisable: {type(value).__name__}")


def write_parquet(
    path: str | os.PathLike,
    table: pd.DataFrame | pa.Table,
    metadata: dict[str, Any] | None = None,
) -> None:
    """Write a Parquet file atomically and byte-reproducibly.

    `metadata` is stored as JSON strings in the file's key-value metadata under
    `coralplan.<key>`; read it back with `read_parquet_metadata`.
    """
    if isinstance(table, pd.DataFrame):
        table = pa.Table.from_pandas(table, preserve_index=False)
    if metadata:
        existing = dict(table.schema.metadata or {})
        for key, value in metadata.items():
            existing[f"coralplan.{key}".encode()] = json.dumps(
                value, sort_keys=True, default=_json_default
            ).encode()
        table = table.replace_schema_metadata(existing)
    with atomic_path(path, suffix=".parquet") as tmp:
        pq.write_table(table, tmp, compression="zstd", write_statistics=False)


def read_parquet(path: str | os.PathLike, columns: list[str] | None = None) -> pd.DataFrame:
    """One file as a DataFrame (`columns`: only those). ParquetFile, not read_table:
    the dataset layer read_table goes through costs a few ms a file, more than a small
    table's own reading."""
    with pq.ParquetFile(path) as parquet:
        return parquet.read(columns=columns).to_pandas()


def read_parquet_metadata(path: str | os.PathLike) -> dict[str, Any]:
    raw = pq.read_schema(path).metadata or {}
    out = {}
    for key, value in raw.items():
        name = key.decode()
        if name.startswith("coralplan."):
            out[name.removeprefix("coralplan.")] = json.loads(value)
    return out
