"""Final targets of the data stage (for `rule all`)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from coralplan.layout import DATA_DIR

# What each data job reads of the config's data section (its params, and what its
# provenance stamp hashes): a new split seed does not regenerate the records.
JOB_KEYS = {
    "records": ("source", "release", "generator"),
    "splits": ("source", "release", "split"),
    "dhash": ("source", "release", "dhash"),
}


def job_config(config: Mapping[str, Any], job: str) -> dict[str, Any]:
    """The keys of config['data'] that the data job `job` reads."""
    return {key: config["data"][key] for key in JOB_KEYS[job]}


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
