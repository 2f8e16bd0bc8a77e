"""Entry points of the scoring stage: `python -m coralplan.scoring <command> ...`.

Scoring of the frozen simulated episode logs (`coralplan.scoring.rescore`); the
logs are read, never written. Every command takes its job's config as JSON
(`--config-json`), so a job never re-reads config files.

  score          score all frozen logs of a cohort under one named setting
  unlabelled     list the unlabelled recordings (excluded from every analysis)
  table-exec     Table II of one planner and its four-way counts
  table-margins  execution margins of every planner's cohort
  table-sens     Table III, its group counts, the one-parameter grids and the orbit sweep
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

import pandas as pd

from coralplan.io import read_parquet, write_parquet
from coralplan.provenance import provenance
from coralplan.runtime import pin_threads
from coralplan.scoring import rescore
from coralplan.scoring.metrics import Criteria
from coralplan.tables import write_table

log = logging.getLogger("coralplan.scoring")


def _config(args) -> dict:
    return json.loads(args.config_json)


def cmd_score(args) -> None:
    config = _config(args)
    # The job's thread budget: --threads (the rule's `threads`), else threads_per_job.
    pin_threads(int(args.threads or config.get("threads_per_job", 1)))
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
    config = _config(args)
    _, unlabelled = rescore.split_labelled(rescore.load_episode(p) for p in args.logs)
    prov = provenance(config, note="unlabelled recordings: excluded from all analyses")
    rescore.write_csv(args.out, rescore.unlabelled_listing(unlabelled), prov)
    log.info("%d unlabelled recordings listed", len(unlabelled))


def cmd_table_exec(args) -> None:
    config = _config(args)
    scores = read_parquet(args.scores)
    prov = provenance(config, source=args.scores, planner=args.planner)
    name = "exec" if not args.suffix else f"exec_{args.planner}"
    table = rescore.execution_table(scores, name, args.planner, kind=args.kind)
    write_table(args.stem, table, prov)
    rescore.write_csv(args.counts, rescore.counts_frame(scores), prov)


def cmd_table_margins(args) -> None:
    """Execution margins of every cohort (its logs' `planner` metadata names it)."""
    config = _config(args)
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


def cmd_table_sens(args) -> None:
    config = _config(args)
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


def main(argv: list[str] | None = None) -> int:
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s")
    ap = argparse.ArgumentParser(prog="python -m coralplan.scoring")
    sub = ap.add_subparsers(dest="command", required=True)

    def add(name, fn, *opts, many=()):
        p = sub.add_parser(name)
        p.add_argument("--config-json", required=True)
        p.add_argument("--threads", type=int, default=None, help="thread budget of the job")
        for o in opts:
            p.add_argument(f"--{o}", required=True)
        for o in many:
            p.add_argument(f"--{o}", nargs="+", required=True)
        p.set_defaults(fn=fn)
        return p

    add("score", cmd_score, "setting", "out", many=("logs",))
    add("unlabelled", cmd_unlabelled, "out", many=("logs",))
    p = add("table-exec", cmd_table_exec, "scores", "planner", "stem", "counts")
    p.add_argument("--suffix", action="store_true", help="a non-default planner's table")
    p.add_argument("--kind", default="", help="the planner's kind (reference: executor only)")
    add("table-margins", cmd_table_margins, "stem", many=("planners", "logs"))
    add("table-sens", cmd_table_sens, "stem", "groups", "grid", "sweep", many=("scores", "logs"))
    args = ap.parse_args(argv)
    try:
        args.fn(args)
    except Exception as exc:  # one clear line in the job log, then the traceback
        log.error("%s failed: %s", args.command, exc)
        raise
    return 0


if __name__ == "__main__":
    sys.exit(main())
