"""What made a table: config hash, data source, package versions, CPU numerics.

`cpu`, `numerics` and `packages` describe the machine and environment; the
reproduction check compares them with its manifest's rather than hashing them
(coralplan.report.repro, docs/contracts.md).
"""

from __future__ import annotations

import importlib.metadata
import platform
from collections.abc import Mapping
from typing import Any

from coralplan.runtime import cpu_info, numerics
from coralplan.workflow import config_hash

PACKAGES = (
    "coralplan",
    "numpy",
    "pandas",
    "pyarrow",
    "scipy",
    "scikit-learn",
    "torch",
    "transformers",
    "peft",
    "mujoco",
    "opencv-python-headless",
    "matplotlib",
    "snakemake",
)


def package_versions() -> dict[str, str]:
    versions = {"python": platform.python_version()}
    for name in PACKAGES:
        try:
            versions[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            versions[name] = "not installed"
    return versions


def data_source_label(config: Mapping[str, Any]) -> str:
    """Human-readable names of the data behind the results (procedural, emulated...)."""
    data = config.get("data", {})
    parts = []
    if data.get("source", "procedural") == "procedural":
        parts.append("procedural CoralVLM (generated)")
    else:
        parts.append(f"CoralVLM release at {data.get('release', {}).get('root')}")
    hardware = config.get("hardware") or {}
    if hardware:
        if hardware.get("logs_dir"):
            parts.append(f"hardware logs from {hardware['logs_dir']}")
        else:
            parts.append("emulated hardware (pool twin)")
    return "; ".join(parts)


def provenance(config: Mapping[str, Any], **extra: Any) -> dict[str, Any]:
    return {
        "config_hash": config_hash(dict(config)),
        "data_source": data_source_label(config),
        "packages": package_versions(),
        "cpu": cpu_info(),
        "numerics": numerics(),
        **extra,
    }
