"""Final targets of the data stage (for `rule all`)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

DATA_DIR = "results/data"
SPLIT_NAMES = ("train", "val", "test", "wild", "physical")


def final_targets(config: Mapping[str, Any]) -> list[str]:
    return [
        f"{DATA_DIR}/split_report.md",
        f"{DATA_DIR}/split_report.csv",
        f"{DATA_DIR}/split_report.tex",
        f"{DATA_DIR}/dhash_report.md",
        f"{DATA_DIR}/dhash_report.csv",
        f"{DATA_DIR}/dhash_report.tex",
        f"{DATA_DIR}/near_duplicates.csv",
    ]
