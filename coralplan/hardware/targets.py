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

from coralplan import layout
from coralplan.hardware import logformat, pairs
from coralplan.layout import HW_DIR, TABLES_DIR, TWIN_LOGS_DIR
from coralplan.planner import targets as pt
from coralplan.sim import targets as st
from coralplan.workflow import provenance_keys, scoring_with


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


def pair_ids(config: Mapping[str, Any]) -> list[str]:
    return pair_manifest(config)["pair_id"].tolist()


def log_folder(config: Mapping[str, Any], hw_id: str) -> str:
    root = config["hardware"]["logs_dir"] if uses_real_logs(config) else TWIN_LOGS_DIR
    return str(Path(root) / hw_id)


def frame_paths(config: Mapping[str, Any]) -> list[str]:
    """Initial frames the plans job reads (twin episodes only without real logs)."""
    m = pair_manifest(config)
    ids = list(m["sim_episode_id"]) + ([] if uses_real_logs(config) else list(m["hw_episode_id"]))
    return [layout.hw_frame(e) for e in ids]


def real_log_folders(config: Mapping[str, Any]) -> list[str]:
    """Folders of the paired real recordings (their start poses fix the counterparts')."""
    if not uses_real_logs(config):
        return []
    return [log_folder(config, e) for e in hw_episode_ids(config)]


def episode_paths(config: Mapping[str, Any]) -> dict[str, list[str]]:
    """Per-recording paths, in pair-manifest order: the recordings' folders (`folders`,
    the merge's inputs), their episode logs (`hw`) and merge reports (`merge`), and the
    simulated counterparts (`sim`)."""
    hw_ids = hw_episode_ids(config)
    return {
        "folders": [log_folder(config, e) for e in hw_ids],
        "hw": [layout.hw_episode_log(e) for e in hw_ids],
        "sim": [layout.hw_sim_episode_log(e) for e in sim_episode_ids(config)],
        "merge": [layout.hw_merge_report(e) for e in hw_ids],
    }


def twin_pair_ids(config: Mapping[str, Any]) -> list[str]:
    """The pairs of the `hardware.pairs` design, which the twin emulates. Their folders
    are outputs of the twin's rule even with `hardware.logs_dir` set (then naming one
    fails with a clear message instead of finding no rule)."""
    return pairs.design_manifest(config)["pair_id"].tolist()


def twin_log_folders(config: Mapping[str, Any]) -> list[str]:
    return [str(Path(TWIN_LOGS_DIR) / f"hw-{p}") for p in twin_pair_ids(config)]


# The per-recording jobs run batched, one job per command over every recording (a
# process start-up costs about as much as one recording's work); each recording
# keeps its own log file, named by the id the command gets.
RECORDING_LOGS = "results/logs/hardware/{job}/{id}.log"


def recording_logs(job: str, ids: list[str]) -> list[str]:
    """Per-recording log files of the batched job `job` (emulate, merge, simulate)."""
    return [RECORDING_LOGS.format(job=job, id=i) for i in ids]


def final_targets(config: Mapping[str, Any]) -> list[str]:
    if not enabled(config):
        return []
    return [
        *(f"{TABLES_DIR}/paired.{ext}" for ext in ("tex", "md", "csv")),
        f"{TABLES_DIR}/paired_agreement.md",
        f"{TABLES_DIR}/paired_agreement.csv",
        f"{TABLES_DIR}/paired_kc.csv",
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
    return pt.model_files(config, planner_spec(config))


# hardware keys each job reads. The pair manifest (logs_dir, pairs) is rebuilt
# from the config by every job that looks a pair up; `planner` names the in-loop
# planner, whose sim.planners entry alone the job gets.
MANIFEST_KEYS = ("logs_dir", "pairs")
JOB_HARDWARE_KEYS = {
    "manifest": MANIFEST_KEYS,
    "frames": (*MANIFEST_KEYS, "turbidity", "lighting", "sync", "bag", "twin"),
    "plans": ("planner",),
    "emulate": (*MANIFEST_KEYS, "turbidity", "lighting", "bag", "twin", "planner"),
    "simulate": (*MANIFEST_KEYS, "turbidity", "lighting", "sync", "bag", "planner"),
    "merge": ("sync", "bag", "merge"),
    "merge_report": (),
    "paired": (),
}


def job_config(config: Mapping[str, Any], job: str) -> dict[str, Any]:
    """What the hardware job `job` reads of the config: its params, and what its
    provenance stamp hashes. A new training seed, scoring setting or report option
    reruns no hardware job; a twin parameter reruns the jobs that draw the twin and,
    through their outputs, those downstream."""
    hw, sim = config["hardware"], config["sim"]
    if job in ("merge_report", "paired"):
        out = provenance_keys(config)
        if job == "paired":
            out["scoring"] = scoring_with(config)  # Table IV: the main setting
        return out
    out: dict[str, Any] = {"hardware": {k: hw.get(k) for k in JOB_HARDWARE_KEYS[job]}}
    if job == "manifest":
        # pairs.layout_id and the operator phrasings of each pair's task text.
        out["sim"] = {"layout": {"id": sim["layout"]["id"]}, "task_texts": sim["task_texts"]}
    elif job == "merge":
        # The simulator's frame rules, the same on both platforms (merge.MergeSettings.from_config).
        out["sim"] = {
            "episode": {"transient_s": sim["episode"]["transient_s"]},
            "camera": {"ref_supersample": sim["camera"]["ref_supersample"]},
        }
    elif job != "plans":
        out["sim"] = st.episode_config(config)
    if job in ("plans", "emulate", "simulate"):
        spec = planner_spec(config)
        out.setdefault("sim", {})["planners"] = [spec]
        out["hardware"]["planner"] = spec["name"]
    if job == "plans":
        # Decoded as the offline predictions are (planner.targets.inference_options).
        out["planner"] = {k: config["planner"][k] for k in ("constrained", "compute", "inference")}
    return out


def enabled(config: Mapping[str, Any]) -> bool:
    return bool((config.get("hardware") or {}).get("enabled", True))
