"""Episode ids, input paths and final targets of the hardware stage.

With `hardware.logs_dir` set, the recordings found there are used as they are
(the episode ids are their folder names); otherwise the emulated pool twin
writes one folder per pair under `results/hardware/logs/`.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pandas as pd

from coralplan.hardware import logformat, pairs
from coralplan.planner import targets as pt

HW_DIR = "results/hardware"
TABLES = "results/tables"
TWIN_LOGS = f"{HW_DIR}/logs"


def uses_real_logs(config: Mapping[str, Any]) -> bool:
    return config["hardware"].get("logs_dir") is not None


def manifest_rows(config: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Manifest rows of every recording in the configured real-log folder."""
    root = config["hardware"]["logs_dir"]
    return [logformat.read_manifest_row(f) for f in logformat.list_log_folders(root)]


def pair_manifest(config: Mapping[str, Any]) -> pd.DataFrame:
    if uses_real_logs(config):
        return pairs.manifest_from_logs(manifest_rows(config))
    return pairs.design_manifest(config)


def unlabelled_recordings(config: Mapping[str, Any]) -> list[str]:
    if not uses_real_logs(config):
        return []
    return [m["episode_id"] for m in manifest_rows(config) if not logformat.is_labelled(m)]


def hw_episode_ids(config: Mapping[str, Any]) -> list[str]:
    return pair_manifest(config)["hw_episode_id"].tolist()


def sim_episode_ids(config: Mapping[str, Any]) -> list[str]:
    return pair_manifest(config)["sim_episode_id"].tolist()


def log_folder(config: Mapping[str, Any], hw_id: str) -> str:
    root = config["hardware"]["logs_dir"] if uses_real_logs(config) else TWIN_LOGS
    return str(Path(root) / hw_id)


def log_folder_input(config: Mapping[str, Any]):
    """Snakemake input function: the log folder of wildcard `hw_id`."""
    return lambda wildcards: log_folder(config, wildcards.hw_id)


def real_log_input(config: Mapping[str, Any]):
    """Snakemake input function of a counterpart: its recording's folder (real logs only)."""
    if not uses_real_logs(config):
        return []
    by_pair = dict(
        zip(*[pair_manifest(config)[c] for c in ("pair_id", "hw_episode_id")], strict=True)
    )
    return lambda wildcards: log_folder(config, by_pair[wildcards.pair_id])


def frame_paths(config: Mapping[str, Any]) -> list[str]:
    """Initial frames the plans job reads (twin episodes only without real logs)."""
    m = pair_manifest(config)
    ids = list(m["sim_episode_id"]) + ([] if uses_real_logs(config) else list(m["hw_episode_id"]))
    return [f"{HW_DIR}/frames/{e}.png" for e in ids]


def real_log_folders(config: Mapping[str, Any]) -> list[str]:
    """Folders of the paired real recordings (their start poses fix the counterparts')."""
    if not uses_real_logs(config):
        return []
    return [log_folder(config, e) for e in hw_episode_ids(config)]


def episode_paths(config: Mapping[str, Any]) -> dict[str, list[str]]:
    return {
        "hw": [f"{HW_DIR}/episodes/{e}.parquet" for e in hw_episode_ids(config)],
        "sim": [f"{HW_DIR}/sim/episodes/{e}.parquet" for e in sim_episode_ids(config)],
        "merge": [f"{HW_DIR}/merge/{e}.json" for e in hw_episode_ids(config)],
    }


def final_targets(config: Mapping[str, Any]) -> list[str]:
    if "hardware" not in config or not config["hardware"].get("enabled", True):
        return []
    return [
        *(f"{TABLES}/paired.{ext}" for ext in ("tex", "md", "csv")),
        f"{TABLES}/paired_agreement.md",
        f"{TABLES}/paired_agreement.csv",
        f"{TABLES}/paired_kc.csv",
        f"{HW_DIR}/merge_report.md",
        f"{HW_DIR}/merge_report.csv",
    ]


def planner_spec(config: Mapping[str, Any]) -> dict[str, Any]:
    """The `sim.planners` entry that plans on both platforms."""
    planners = config["sim"]["planners"]
    name = config["hardware"].get("planner")
    spec = None
    if name is None:
        spec = dict(planners[0])
    for entry in planners:
        if spec is None and entry["name"] == name:
            spec = dict(entry)
    if spec is None:
        known = [p["name"] for p in planners]
        raise KeyError(
            f"config key 'hardware.planner': '{name}' is not a sim.planners name {known}"
        )
    if spec["kind"] == "reference":
        # The paired study compares what each platform's planner selects from its own frame.
        raise ValueError(
            f"config key 'hardware.planner': '{spec['name']}' is a reference (executor-only) "
            "planner; the paired cohort needs a planner that selects from its own frames"
        )
    return spec


def planner_files(config: Mapping[str, Any]) -> list[str]:
    """Files the planner of `planner_spec` loads (so its jobs wait for training)."""
    spec = planner_spec(config)
    if spec["kind"] == "adapter":
        adapter = f"{pt.ADAPTERS_DIR}/{spec['setting']}/seed{int(spec['seed'])}"
        return [pt.base_dir(config), f"{adapter}/adapter_model.safetensors"]
    if spec["kind"] == "majority":
        return [f"{pt.ADAPTERS_DIR}/majority/plan.json"]
    return []


def planner_dirs(config: Mapping[str, Any]) -> dict[str, str]:
    return {"base": pt.base_dir(config), "adapters": pt.ADAPTERS_DIR}
