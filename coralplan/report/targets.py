"""Targets and input paths of the report stage (figures and the paper comparison).

The report reads the other stages' outputs at their contract paths
(docs/contracts.md). A stage's outputs are wired in once the stage has landed
(its `coralplan.<stage>.targets` module exists), its config section is present
and `report.stages` names it; until then its numbers are listed as "not
available" in the comparison and its figures are not built.
"""

from __future__ import annotations

import importlib.util
import shlex
from collections.abc import Mapping
from typing import Any

from coralplan.sim import targets as sim_targets

FIG_DIR = "results/figures"
COMPARE_STEM = "results/compare_to_paper"
DATA_DIR = "results/data"
PLANNER_SCORES = "results/planner/scores.parquet"
SPLIT_NAMES = ("train", "val", "test", "wild", "physical")
FIGURES = {
    # figure name -> stages whose outputs it needs
    "orbit_sweep": ("sim",),
    "trajectories": ("sim",),
    "kc_panel": ("hardware",),
    "sensitivity": ("sim",),
    "completion_by_condition": ("sim",),
    "confusion_seed42": ("planner", "data"),
}


def stage_landed(stage: str) -> bool:
    return importlib.util.find_spec(f"coralplan.{stage}.targets") is not None


def enabled(config: Mapping[str, Any], stage: str) -> bool:
    """Whether the report reads `stage`'s outputs in this run."""
    section = config.get(stage)
    if stage not in config["report"]["stages"] or not isinstance(section, Mapping):
        return False
    if section.get("enabled") is False:
        return False
    return stage_landed(stage)


def sim_planner(config: Mapping[str, Any]) -> str:
    """The planner whose factorial episodes are read: report.sim_planner or the sim default."""
    return config["report"]["sim_planner"] or sim_targets.default_planner(config)


def factorial_scores(config: Mapping[str, Any], setting: str) -> str:
    return sim_targets.score_file(config, sim_planner(config), setting)


def episode_logs(config: Mapping[str, Any]) -> list[str]:
    """Every frozen episode log of the report's planner: the orbit-sweep figure picks one
    of them from the scores at run time, so all are its inputs."""
    return sim_targets.episode_logs(config, sim_planner(config))


def trajectories_planner(config: Mapping[str, Any]) -> str:
    """The cohort the trajectories figure draws: report.trajectories.planner; if null,
    the executor-only cohort (first planner of kind reference: every primitive is
    executed), else the report's planner."""
    chosen = config["report"]["trajectories"]["planner"]
    if chosen is not None:
        sim_targets.planner_spec(config, chosen)  # names a sim planner, or a clear error
        return chosen
    for spec in sim_targets.planners(config):
        if spec["kind"] == "reference":
            return spec["name"]
    return sim_planner(config)


def trajectory_inputs(config: Mapping[str, Any]) -> dict[str, Any]:
    planner = trajectories_planner(config)
    return {
        "scores": sim_targets.score_file(config, planner, config["scoring"]["main_setting"]),
        "episodes": sim_targets.episode_logs(config, planner),
    }


def settings(config: Mapping[str, Any]) -> list[str]:
    return list(config["scoring"]["settings"])


def confusion_files(config: Mapping[str, Any]) -> dict[str, list[str]]:
    cfg = config["report"]["confusion"]
    return {
        "predictions": [
            f"results/planner/predictions/{cfg['model']}/{s}.parquet" for s in cfg["splits"]
        ],
        "references": [f"{DATA_DIR}/splits/{s}.parquet" for s in cfg["splits"]],
    }


def compare_inputs(config: Mapping[str, Any]) -> dict[str, list[str]]:
    """Named input lists of the comparison rule (empty lists for stages not wired)."""
    out: dict[str, list[str]] = {"published": ["resources/paper/published.yaml"]}
    out["data"] = (
        [
            f"{DATA_DIR}/records.parquet",
            f"{DATA_DIR}/dhash.parquet",
            *(f"{DATA_DIR}/splits/{s}.parquet" for s in SPLIT_NAMES),
        ]
        if enabled(config, "data")
        else []
    )
    out["planner"] = [PLANNER_SCORES] if enabled(config, "planner") else []
    out["sim"] = (
        [factorial_scores(config, s) for s in settings(config)] if enabled(config, "sim") else []
    )
    out["hardware"] = [config["report"]["paired_scores"]] if enabled(config, "hardware") else []
    return out


def compare_args(config: Mapping[str, Any]) -> str:
    """Command-line arguments naming the same files as `compare_inputs`."""
    args = []
    if enabled(config, "data"):
        args += [
            "--records", f"{DATA_DIR}/records.parquet",
            "--dhash", f"{DATA_DIR}/dhash.parquet",
            "--splits-dir", f"{DATA_DIR}/splits",
        ]  # fmt: skip
    if enabled(config, "planner"):
        args += ["--planner", PLANNER_SCORES]
    if enabled(config, "sim"):
        for s in settings(config):
            args += ["--scores", f"factorial:{s}={factorial_scores(config, s)}"]
    if enabled(config, "hardware"):
        args += ["--paired", config["report"]["paired_scores"]]
    return " ".join(shlex.quote(a) for a in args)


def figure_names(config: Mapping[str, Any]) -> list[str]:
    return [
        name
        for name, stages in FIGURES.items()
        if name in config["report"]["figures"] and all(enabled(config, s) for s in stages)
    ]


def final_targets(config: Mapping[str, Any]) -> list[str]:
    out = [f"{COMPARE_STEM}.md", f"{COMPARE_STEM}.csv"]
    for name in figure_names(config):
        out += [f"{FIG_DIR}/{name}.png", f"{FIG_DIR}/{name}.pdf"]
    return out
