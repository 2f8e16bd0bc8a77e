"""Entry points of the scoring stage: `python -m coralplan.scoring <command> ...`.

Scoring of the frozen simulated episode logs (`coralplan.scoring.rescore`); the
logs are read, never written. Every command takes its job's config as JSON
(`--config-json`), so a job never re-reads config files.

  score          score all frozen logs of a cohort under one named setting
  unlabelled     list the unlabelled recordings (excluded from every analysis)
  table-exec     Table II of one planner and its four-way counts
  table-margins  execution margins of every planner's cohort
  table-targets  completion per target, turbidity and lighting level of every cohort
  table-assumptions  executor-only completion under each value of each assumption
  table-sens     Table III, its group counts, the one-parameter grids and the orbit sweep
"""

from __future__ import annotations

import logging
import sys
from pathlib import Path

import pandas as pd

from coralplan.commands import Commands
from coralplan.io import read_parquet, write_parquet
from coralplan.provenance import provenance
from coralplan.scoring import rescore
from coralplan.scoring.metrics import Criteria, settings_by_tightness
from coralplan.tables import write_table

log = logging.getLogger("coralplan.scoring")


def cmd_score(args) -> None:
    config = args.config
    episodes = [rescore.load_episode(p) for p in args.logs]
    labelled, unlabelled = rescore.split_labelled(episodes)
    crit = Criteria.from_config(config["scoring"], args.setting)
    scores = rescore.score_all(labelled, crit)
    write_parquet(
        args.out, scores, metadata={"scoring": {"setting": args.setting, "n": len(scores)}}
    )
    log.info(
        "%s: %d episodes scored, %d unlabelled excluded", args.setting, len(scores), len(unlabelled)
    )


def cmd_unlabelled(args) -> None:
    """List the unlabelled recordings that every analysis excludes."""
    config = args.config
    # The listing reads the logs' metadata only (their footers).
    metas = [rescore.episode_meta(p) for p in args.logs]
    unlabelled = [meta for meta in metas if not rescore.is_labelled(meta)]
    prov = provenance(config, note="unlabelled recordings: excluded from all analyses")
    rescore.write_csv(args.out, rescore.unlabelled_listing(unlabelled), prov)
    log.info("%d unlabelled recordings listed", len(unlabelled))


def cmd_table_exec(args) -> None:
    config = args.config
    scores = read_parquet(args.scores)
    prov = provenance(config, source=args.scores, planner=args.planner)
    name = "exec" if not args.suffix else f"exec_{args.planner}"
    table = rescore.execution_table(scores, name, args.planner, kind=args.kind)
    write_table(args.stem, table, prov)
    rescore.write_csv(args.counts, rescore.counts_frame(scores), prov)


def cmd_table_margins(args) -> None:
    """Execution margins of every cohort (its logs' `planner` metadata names it)."""
    config = args.config
    by_planner: dict[str, list] = {p: [] for p in args.planners}
    for path in args.logs:
        ep = rescore.load_episode(path)
        planner = ep.meta.get("planner")
        if planner not in by_planner:
            raise ValueError(
                f"{path}: planner {planner!r} is not one of --planners {args.planners}"
            )
        by_planner[planner].append(ep)
    frames = []
    for planner, episodes in by_planner.items():
        labelled, _ = rescore.split_labelled(episodes)
        if not labelled:
            raise ValueError(f"planner {planner!r}: no labelled episode logs given")
        frames.append(rescore.margins(labelled, config["scoring"], planner))
    prov = provenance(config, planners=list(args.planners))
    write_table(args.stem, rescore.margins_table(pd.concat(frames, ignore_index=True)), prov)


def cmd_table_targets(args) -> None:
    """Completion per target, turbidity and lighting level of every cohort."""
    config = args.config
    if not (len(args.planners) == len(args.kinds) == len(args.scores)):
        raise ValueError("--planners, --kinds and --scores must name one entry per cohort")
    cohorts = [
        (planner, kind, read_parquet(path))
        for planner, kind, path in zip(args.planners, args.kinds, args.scores, strict=True)
    ]
    sim = config["sim"]
    orders = {"target": sim["targets"], "turbidity": sim["turbidity"], "lighting": sim["lighting"]}
    prov = provenance(config, source=list(args.scores), planners=list(args.planners))
    write_table(args.stem, rescore.targets_table(cohorts, orders), prov)


def cmd_table_assumptions(args) -> None:
    """Executor-only completion under each value of each assumption (one cohort each)."""
    config = args.config
    section = config["assumptions"]
    entries = section["entries"]
    if not entries:
        raise ValueError("config key 'assumptions.entries': no assumption to tabulate")
    scores, labels = {}, {}
    for name, label, setting, path in args.cohort:
        scores[(name, label, setting)] = read_parquet(path)
        if label not in labels.setdefault(name, []):
            labels[name].append(label)
    order = settings_by_tightness(config["scoring"]["settings"])
    table, long = rescore.assumptions_table(
        entries, scores, labels, order, config["scoring"]["main_setting"],
        config["sim_values"], section["decides_pp"],
    )  # fmt: skip
    prov = provenance(config, source=sorted({p for *_, p in args.cohort}))
    write_table(args.stem, table, prov)
    rescore.write_csv(f"{args.stem}_long.csv", long, prov)


def cmd_table_sens(args) -> None:
    config = args.config
    settings = config["scoring"]["settings"]
    # Rows in the order of --scores (config order; the JSON config is key-sorted).
    per = {Path(p).stem: read_parquet(p) for p in args.scores}
    unknown = [name for name in per if name not in settings]
    if unknown:
        raise KeyError(f"score files {unknown} name no setting of config scoring.settings")
    prov = provenance(config, source=list(args.scores))
    write_table(args.stem, rescore.sensitivity_table(per, settings), prov)
    rescore.write_csv(args.groups, rescore.group_counts_by_setting(per), prov)
    episodes, _ = rescore.split_labelled(rescore.load_episode(p) for p in args.logs)
    grid, sweep = rescore.grids(episodes, config["scoring"], config["sim"]["sensitivity"])
    rescore.write_csv(args.grid, grid, prov)
    rescore.write_csv(args.sweep, sweep, prov)


COMMANDS = Commands("scoring")
COMMANDS.add("score", cmd_score, config=True, required=("setting", "out"), many=("logs",))
COMMANDS.add("unlabelled", cmd_unlabelled, config=True, required=("out",), many=("logs",))
command = COMMANDS.add(
    "table-exec",
    cmd_table_exec,
    config=True,
    required=("scores", "planner", "stem", "counts"),
)
command.add_argument("--suffix", action="store_true", help="a non-default planner's table")
command.add_argument("--kind", default="", help="the planner's kind (reference: executor only)")
COMMANDS.add(
    "table-margins",
    cmd_table_margins,
    config=True,
    required=("stem",),
    many=("planners", "logs"),
)
COMMANDS.add(
    "table-targets",
    cmd_table_targets,
    config=True,
    required=("stem",),
    many=("planners", "kinds", "scores"),
)
command = COMMANDS.add("table-assumptions", cmd_table_assumptions, config=True, required=("stem",))
command.add_argument(
    "--cohort", nargs=4, action="append", required=True,
    metavar=("ASSUMPTION", "VALUE", "SETTING", "SCORES"), help="one cohort's scores",
)  # fmt: skip
COMMANDS.add(
    "table-sens",
    cmd_table_sens,
    config=True,
    required=("stem", "groups", "grid", "sweep"),
    many=("scores", "logs"),
)
main = COMMANDS.main

if __name__ == "__main__":
    sys.exit(main())
