"""File names and target lists of the sim stage (used by workflow/rules/sim.smk
and workflow/rules/scoring.smk; no `def` in rule files).

Cohorts: the default planner (the first of `sim.planners`) scores into
`results/scoring/sim/`, every other planner into `results/scoring/sim-<name>/`;
Table II is `results/tables/execution.*` for the default planner and
`results/tables/execution_<name>.*` for the others (four-way and pass counts
beside the scores, `results/scoring/<cohort>/execution_counts.csv`); Table III and the extra
sensitivity outputs use the default planner; `results/tables/execution_margins.*`
covers every planner.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from coralplan import layout
from coralplan.layout import SCORING_DIR, TABLES_DIR
from coralplan.planner import targets as pt
from coralplan.sim.manifest import episode_id, episode_ids

SCENE = layout.SIM_SCENE
MANIFEST = layout.SIM_MANIFEST
FRAMES_DIR = layout.SIM_FRAMES_DIR
# sim keys an episode does not read: a planner's spec reaches only its own jobs,
# the rescoring grids only Table III.
NOT_EPISODE_KEYS = ("planners", "sensitivity")

# Planner names whose Table II would clash with another table (execution_<name>.*).
RESERVED_NAMES = ("margins", "targets")


def episode_config(config: Mapping[str, Any]) -> dict[str, Any]:
    """What the pool, the vehicle and an episode read of config['sim'] (the sim and
    hardware jobs that build or run the pool get this), so adding a planner or a grid
    value reruns no existing episode."""
    return {k: v for k, v in config["sim"].items() if k not in NOT_EPISODE_KEYS}


def planners(config: Mapping[str, Any]) -> list[dict[str, Any]]:
    return list(config["sim"]["planners"])


def planner_names(config: Mapping[str, Any]) -> list[str]:
    names = [p["name"] for p in planners(config)]
    if len(set(names)) != len(names):
        raise ValueError(f"config key 'sim.planners': duplicate names {names}")
    for reserved in RESERVED_NAMES:
        if reserved in names:
            raise ValueError(
                f"config key 'sim.planners': the name '{reserved}' is reserved "
                f"({TABLES_DIR}/execution_{reserved}.* would clash with that planner's Table II)"
            )
    return names


def planner_spec(config: Mapping[str, Any], name: str) -> dict[str, Any]:
    for spec in planners(config):
        if spec["name"] == name:
            return spec
    raise KeyError(f"planner {name!r} is not in config sim.planners")


def default_planner(config: Mapping[str, Any]) -> str:
    return planner_names(config)[0]


def cohort(config: Mapping[str, Any], planner: str) -> str:
    return "sim" if planner == default_planner(config) else f"sim-{planner}"


def cohort_planner(config: Mapping[str, Any], name: str) -> str:
    for p in planner_names(config):
        if cohort(config, p) == name:
            return p
    raise KeyError(f"no sim planner gives scoring cohort {name!r}")


def frames(config: Mapping[str, Any]) -> list[str]:
    return [f"{FRAMES_DIR}/{e}.png" for e in episode_ids(config["sim"])]


def episode_logs(config: Mapping[str, Any], planner: str) -> list[str]:
    return [layout.sim_episode_log(planner, e) for e in episode_ids(config["sim"])]


def batch_outputs(config: Mapping[str, Any]) -> list[str]:
    """Output patterns of one episode batch job: every turbidity x lighting episode of
    one planner, target and reference primitive (wildcards planner, target, primitive),
    at the per-episode paths of `episode_logs`."""
    sim = config["sim"]
    return [
        layout.sim_episode_log("{planner}", episode_id("{target}", turb, light, "{primitive}"))
        for turb in sim["turbidity"]
        for light in sim["lighting"]
    ]


def batch_episode_ids(config: Mapping[str, Any], target: str, primitive: str) -> list[str]:
    sim = config["sim"]
    return [
        episode_id(target, t, lt, primitive) for t in sim["turbidity"] for lt in sim["lighting"]
    ]


def cohort_logs(config: Mapping[str, Any], name: str) -> list[str]:
    return episode_logs(config, cohort_planner(config, name))


def planner_model_inputs(config: Mapping[str, Any], planner: str) -> list[str]:
    """Files the planner needs before it can predict (none for keyword rules)."""
    return pt.model_files(config, planner_spec(config, planner))


def score_file(config: Mapping[str, Any], planner: str, setting: str) -> str:
    return layout.score_file(cohort(config, planner), setting)


def settings(config: Mapping[str, Any]) -> list[str]:
    return list(config["scoring"]["settings"])


def execution_stem(config: Mapping[str, Any], planner: str) -> str:
    suffix = "" if planner == default_planner(config) else f"_{planner}"
    return f"{TABLES_DIR}/execution{suffix}"


def sensitivity_outputs(csv_wrapper=lambda path: path) -> dict[str, str]:
    """Outputs of the Table III rule; `csv_wrapper` lets the rule mark the CSV for the report."""
    return {
        "tex": f"{TABLES_DIR}/sensitivity.tex",
        "md": f"{TABLES_DIR}/sensitivity.md",
        "csv": csv_wrapper(f"{TABLES_DIR}/sensitivity.csv"),
        "groups": f"{TABLES_DIR}/sensitivity_groups.csv",
        "grid": f"{TABLES_DIR}/sensitivity_grids.csv",
        "sweep": f"{TABLES_DIR}/orbit_threshold_sweep.csv",
    }


MARGINS_STEM = f"{TABLES_DIR}/execution_margins"


def margins_outputs() -> list[str]:
    return [f"{MARGINS_STEM}.{ext}" for ext in ("tex", "md", "csv")]


TARGETS_STEM = f"{TABLES_DIR}/execution_targets"


def targets_outputs() -> list[str]:
    """Completion per target, turbidity and lighting level of every cohort."""
    return [f"{TARGETS_STEM}.{ext}" for ext in ("tex", "md", "csv")]


def all_episode_logs(config: Mapping[str, Any]) -> list[str]:
    """Every planner's frozen logs, planners in config order (the margins table's input)."""
    return [log for p in planner_names(config) for log in episode_logs(config, p)]


def final_targets(config: Mapping[str, Any]) -> list[str]:
    out = [SCENE, MANIFEST]
    for p in planner_names(config):
        stem = execution_stem(config, p)
        out += [f"{stem}.{ext}" for ext in ("tex", "md", "csv")]
        out.append(f"{SCORING_DIR}/{cohort(config, p)}/execution_counts.csv")
        out.append(f"{SCORING_DIR}/{cohort(config, p)}/excluded_unlabelled.csv")
        out += [score_file(config, p, s) for s in settings(config)]
    out += list(sensitivity_outputs().values())
    out += margins_outputs()
    out += targets_outputs()
    return out
