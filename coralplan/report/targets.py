"""Targets, inputs and job configs of the report stage (figures and the paper comparison).

The report reads the other stages' outputs at their contract paths
(docs/contracts.md). A stage's outputs are read when `report.stages` names it
and its config section is present and enabled; otherwise its numbers are listed
as "not available" in the comparison and its figures are not built.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from coralplan import layout
from coralplan.layout import COMPARE_STEM, FIG_DIR, PLANNER_SCORES, SPLIT_NAMES
from coralplan.report import compare
from coralplan.sim import targets as sim_targets
from coralplan.workflow import PROVENANCE_KEYS, config_subset

FIGURES = {
    # figure name -> stages whose outputs it needs
    "orbit_sweep": ("sim",),
    "trajectories": ("sim",),
    "kc_panel": ("hardware",),
    "sensitivity": ("sim",),
    "completion_by_condition": ("sim",),
    "confusion_seed42": ("planner", "data"),
    "failures": ("sim",),
}
# Config key paths each figure command reads, besides report.dpi and what the
# provenance stamp reads: a new dpi reruns the figures only, a new scoring
# setting only the figures that show settings.
FIGURE_KEYS = {
    "orbit_sweep": (("scoring", "orbit_min_span_deg"), ("report", "orbit_sweep")),
    "trajectories": (
        ("report", "trajectories", "episode_ids"),
        ("sim", "pool", "length_m"),
        ("sim", "pool", "width_m"),
        ("sim", "layout", "targets"),
    ),
    "kc_panel": (),
    "sensitivity": (("scoring", "settings"),),
    # Levels in the config's order (clear < low < medium < high), not alphabetical.
    "completion_by_condition": (("sim", "targets"), ("sim", "turbidity"), ("sim", "lighting")),
    "confusion_seed42": (("report", "confusion"),),
    # and the main setting's thresholds (job_config): a new setting reruns nothing
    "failures": (
        ("scoring", "iou_threshold"),
        ("scoring", "keeping_threshold"),
        ("scoring", "orbit_min_span_deg"),
        ("scoring", "patch_standoff_m"),
        ("scoring", "main_setting"),
        ("report", "failures"),
    ),
}


def enabled(config: Mapping[str, Any], stage: str) -> bool:
    """Whether the report reads `stage`'s outputs in this run."""
    section = config.get(stage)
    if stage not in config["report"]["stages"] or not isinstance(section, Mapping):
        return False
    return section.get("enabled") is not False


def job_config(config: Mapping[str, Any], job: str) -> dict[str, Any]:
    """What one report job reads of the config (`compare` or a figure name): its
    params, and what its provenance stamp hashes."""
    if job == "compare":
        keys = compare.config_keys()
    else:
        keys = [("report", "dpi"), *FIGURE_KEYS[job]]
    if job == "failures":
        keys.append(("scoring", "settings", config["scoring"]["main_setting"]))
    return config_subset(dict(config), [*keys, *PROVENANCE_KEYS])


def figure_inputs(config: Mapping[str, Any], name: str) -> dict[str, Any]:
    """Named inputs of one figure's rule. A figure whose stages this run leaves out
    cannot be built, even by naming its file."""
    off = [s for s in FIGURES[name] if not enabled(config, s)]
    if off:
        raise ValueError(
            f"figure {name} reads the outputs of {', '.join(off)}, which report.stages "
            "or the stage's own config leaves out of this run"
        )
    main = config["scoring"]["main_setting"]
    if name == "orbit_sweep":
        return {"scores": factorial_scores(config, main), "episodes": episode_logs(config)}
    if name == "trajectories":
        return trajectory_inputs(config)
    if name == "sensitivity":
        return {"scores": [factorial_scores(config, s) for s in settings(config)]}
    if name == "completion_by_condition":
        return {"scores": factorial_scores(config, main)}
    if name == "kc_panel":
        return {"paired": config["report"]["paired_scores"]}
    if name == "failures":
        cohorts = failure_cohorts(config)
        return {
            "scores": [sim_targets.score_file(config, p, main) for p in cohorts],
            "episodes": [e for p in cohorts for e in sim_targets.episode_logs(config, p)],
        }
    return confusion_files(config)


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


def failure_cohorts(config: Mapping[str, Any]) -> list[str]:
    """The cohorts the failures figure draws from: report.failures.planners, or the
    executor-only cohort (first planner of kind reference; it fails by execution alone)
    and the report's planner (the only one with non-executable plans)."""
    chosen = config["report"]["failures"]["planners"]
    if chosen:
        for name in chosen:
            sim_targets.planner_spec(config, name)  # names a sim planner, or a clear error
        return list(dict.fromkeys(chosen))
    refs = [s["name"] for s in sim_targets.planners(config) if s["kind"] == "reference"]
    return list(dict.fromkeys([*refs[:1], sim_planner(config)]))


def failure_args(config: Mapping[str, Any]) -> list[str]:
    """`--cohort NAME SCORES EPISODES_DIR` for each cohort of `failure_cohorts`, as a
    list the rule quotes item by item (`{params.cohorts:q}`)."""
    main = config["scoring"]["main_setting"]
    args = []
    for p in failure_cohorts(config):
        logs = sim_targets.episode_logs(config, p)
        episodes_dir = logs[0].rsplit("/", 1)[0]
        args += ["--cohort", p, sim_targets.score_file(config, p, main), episodes_dir]
    return args


def settings(config: Mapping[str, Any]) -> list[str]:
    return list(config["scoring"]["settings"])


def confusion_files(config: Mapping[str, Any]) -> dict[str, list[str]]:
    cfg = config["report"]["confusion"]
    return {
        "predictions": [layout.prediction_file(cfg["model"], s) for s in cfg["splits"]],
        "references": [layout.split_file(s) for s in cfg["splits"]],
    }


def compare_inputs(config: Mapping[str, Any]) -> dict[str, list[str]]:
    """Named input lists of the comparison rule (empty lists for stages not read)."""
    out: dict[str, list[str]] = {"published": ["resources/paper/published.yaml"]}
    out["data"] = (
        [layout.RECORDS, layout.DHASH, *(layout.split_file(s) for s in SPLIT_NAMES)]
        if enabled(config, "data")
        else []
    )
    out["planner"] = [PLANNER_SCORES] if enabled(config, "planner") else []
    out["sim"] = (
        [factorial_scores(config, s) for s in settings(config)] if enabled(config, "sim") else []
    )
    out["hardware"] = [config["report"]["paired_scores"]] if enabled(config, "hardware") else []
    return out


def compare_args(config: Mapping[str, Any]) -> list[str]:
    """Command-line arguments naming the same files as `compare_inputs` (the rule
    quotes each one)."""
    args = []
    if enabled(config, "data"):
        args += ["--records", layout.RECORDS, "--dhash", layout.DHASH]
        args += ["--splits-dir", layout.SPLITS_DIR]
    if enabled(config, "planner"):
        args += ["--planner", PLANNER_SCORES]
    if enabled(config, "sim"):
        for s in settings(config):
            args += ["--scores", f"factorial:{s}={factorial_scores(config, s)}"]
    if enabled(config, "hardware"):
        args += ["--paired", config["report"]["paired_scores"]]
    return args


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
