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

import shlex
from collections.abc import Mapping
from typing import Any

from coralplan import layout
from coralplan.layout import SCORING_DIR, TABLES_DIR
from coralplan.planner import targets as pt
from coralplan.sim import plans
from coralplan.sim.manifest import build_manifest, episode_id, episode_ids
from coralplan.workflow import sim_key_value, value_label, with_sim_key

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


# ----------------------------------------------------------------- assumption cohorts
# `assumptions.entries` (results/tables/assumptions.*, not in the default target): the
# executor-only suite rerun once per value of one sim key, through the sim and scoring
# rules themselves (workflow/rules/assumptions.smk: `use rule ... with:`), each job
# getting the sim config with that one key overridden.


def assumption_entries(config: Mapping[str, Any]) -> list[dict[str, Any]]:
    return list((config.get("assumptions") or {}).get("entries", []))


def assumption_entry(config: Mapping[str, Any], name: str) -> dict[str, Any]:
    for entry in assumption_entries(config):
        if entry["name"] == name:
            return entry
    raise KeyError(f"assumption {name!r} is not in config assumptions.entries")


def assumption_value(config: Mapping[str, Any], name: str, label: str) -> Any:
    entry = assumption_entry(config, name)
    for value in entry["values"]:
        if value_label(value) == label:
            return value
    raise KeyError(f"assumption {name!r} has no value labelled {label!r}")


def assumption_sim(config: Mapping[str, Any], name: str, label: str) -> dict[str, Any]:
    """The sim config of one assumption cohort: this one key set to this one value."""
    entry = assumption_entry(config, name)
    return with_sim_key(config["sim"], entry["key"], assumption_value(config, name, label))


def assumption_episode_config(config: Mapping[str, Any], name: str, label: str) -> dict:
    """What the cohort's scene, manifest and episode jobs read (as `episode_config`)."""
    return {"sim": episode_config({**config, "sim": assumption_sim(config, name, label)})}


def assumption_planner_spec(planner: str) -> dict[str, Any]:
    """Assumption cohorts are executor-only: every episode executes its reference primitive."""
    return {"name": planner, "kind": plans.KIND, "setting": None, "seed": None}


def assumption_batch_outputs(config: Mapping[str, Any]) -> list[str]:
    """`batch_outputs` of an assumption cohort (wildcards assumption, value, planner,
    target, primitive); the suite is the default run's (suite keys are not assumptions)."""
    sim = config["sim"]
    return [
        layout.assumption_episode_log(
            "{assumption}", "{value}", "{planner}",
            episode_id("{target}", turb, light, "{primitive}"),
        )
        for turb in sim["turbidity"]
        for light in sim["lighting"]
    ]  # fmt: skip


def labelled_episode_ids(config: Mapping[str, Any]) -> list[str]:
    man = build_manifest(config["sim"])
    return man.loc[man["labelled"].astype(bool), "episode_id"].tolist()


def assumption_logs(config: Mapping[str, Any], name: str, label: str) -> list[str]:
    """The labelled frozen logs of one assumption cohort (unlabelled recordings are
    excluded from every score, so the cohort does not run them)."""
    return [
        layout.assumption_episode_log(name, label, plans.KIND, e)
        for e in labelled_episode_ids(config)
    ]


def reference_planner(config: Mapping[str, Any]) -> str | None:
    """The first sim planner of kind reference (the executor-only cohort), if any."""
    for spec in planners(config):
        if spec["kind"] == plans.KIND:
            return spec["name"]
    return None


def reused_cohort(config: Mapping[str, Any], name: str, label: str) -> str | None:
    """The default run's executor-only planner when this value is the config's own (its
    episodes would be byte-identical), else None: that cohort is not simulated twice."""
    ref = reference_planner(config)
    entry = assumption_entry(config, name)
    if ref is None or sim_key_value(config["sim"], entry["key"]) != assumption_value(
        config, name, label
    ):
        return None
    return ref


def assumption_score_file(config: Mapping[str, Any], name: str, label: str, setting: str) -> str:
    ref = reused_cohort(config, name, label)
    if ref is not None:
        return score_file(config, ref, setting)
    return layout.assumption_score_file(name, label, setting)


def assumption_cohorts(config: Mapping[str, Any]) -> list[tuple[str, str, str, str]]:
    """(assumption, value label, setting, score file) of every cohort and setting, in
    config order: the assumptions table's inputs."""
    out = []
    for entry in assumption_entries(config):
        for value in entry["values"]:
            label = value_label(value)
            for setting in settings(config):
                out.append((entry["name"], label, setting,
                            assumption_score_file(config, entry["name"], label, setting)))  # fmt: skip
    return out


def assumption_cohort_args(config: Mapping[str, Any]) -> str:
    """`--cohort NAME LABEL SETTING SCORES` for each of `assumption_cohorts`, shell-quoted."""
    args = []
    for cohort in assumption_cohorts(config):
        args += ["--cohort", *cohort]
    return " ".join(shlex.quote(a) for a in args)


def assumptions_outputs() -> list[str]:
    """The table (tex, md, csv) and its long form (one row per cohort, setting, group)."""
    stem = layout.ASSUMPTIONS_STEM
    return [f"{stem}.{ext}" for ext in ("tex", "md", "csv")] + [f"{stem}_long.csv"]
