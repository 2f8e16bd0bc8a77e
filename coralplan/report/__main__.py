"""Entry points of the report stage: `python -m coralplan.report <command> ...`."""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

import pandas as pd

from coralplan.commands import Commands
from coralplan.io import read_parquet, read_parquet_metadata
from coralplan.provenance import provenance
from coralplan.report import compare, figures, repro
from coralplan.scoring.metrics import Criteria, settings_by_tightness
from coralplan.sim.scene import colony_footprints

log = logging.getLogger("coralplan.report")
pd.set_option("display.width", 160)


def _key_path(item: str) -> tuple[str, str]:
    key, sep, path = item.partition("=")
    if not sep:
        raise SystemExit(f"expected KEY=PATH, got '{item}'")
    return key, path


def cmd_compare(args: argparse.Namespace) -> None:
    config = args.config
    scores = {}
    for item in args.scores:
        key, path = _key_path(item)
        cohort, _, setting = key.partition(":")
        scores[(cohort, setting)] = path
    inputs = compare.load_inputs(
        config,
        scores=scores,
        paired=args.paired,
        planner=args.planner,
        splits_dir=args.splits_dir,
        records=args.records,
        dhash=args.dhash,
    )
    prov = provenance(config)
    if args.paired:
        prov["hardware_platform"] = _hardware_label(args.paired)
    numbers, claims = compare.write_comparison(
        inputs, args.out_md, args.out_csv, prov, published_path=args.published
    )
    log.info("numbers: %s", numbers["status"].value_counts().to_dict())
    log.info("claims: %s", claims["status"].value_counts().to_dict())


def _hardware_label(paired_path: str) -> str:
    """The hardware stage's own data-source label, from its output's metadata."""
    meta = read_parquet_metadata(paired_path).get("paired") or {}
    if meta.get("hardware_label"):
        return meta["hardware_label"]
    frame = read_parquet(paired_path)
    if "hw_platform" not in frame:
        raise SystemExit(f"{paired_path}: no hardware_label metadata and no hw_platform column")
    return figures.hardware_label(frame["hw_platform"].tolist())


def _save(fig, args: argparse.Namespace, config: dict) -> None:
    prov = provenance(config)
    text = f"coralplan; config {prov['config_hash']}; data: {prov['data_source']}"
    figures.save_figure(fig, args.out, dpi=config["report"]["dpi"], description=text)


def _episode_log(episodes_dir: str, episode_id: str, key: str):
    """(frames, episode metadata) of one frozen log; errors name the file and `key`,
    the config entry that chose it."""
    path = Path(episodes_dir) / f"{episode_id}.parquet"
    if not path.exists():
        raise SystemExit(f"episode log {path} ({key}) does not exist")
    episode = read_parquet_metadata(path).get("episode")
    if episode is None:
        raise SystemExit(f"{path}: no 'coralplan.episode' metadata")
    return read_parquet(path), episode


def cmd_orbit(args: argparse.Namespace) -> None:
    config = args.config
    min_span = config["scoring"]["orbit_min_span_deg"]
    scores = read_parquet(args.scores)
    episode_id = config["report"]["orbit_sweep"]["episode_id"] or figures.choose_orbit_episode(
        scores, min_span
    )
    frames, episode = _episode_log(args.episodes_dir, episode_id, "report.orbit_sweep.episode_id")
    log.info("orbit sweep of episode %s", episode_id)
    fig = figures.orbit_sweep(frames, episode, min_span)
    _save(fig, args, config)


def cmd_trajectories(args: argparse.Namespace) -> None:
    config = args.config
    ids = config["report"]["trajectories"]["episode_ids"] or figures.choose_trajectory_episodes(
        read_parquet(args.scores)
    )
    episodes = [
        _episode_log(args.episodes_dir, episode_id, "report.trajectories.episode_ids")
        for episode_id in ids
    ]
    log.info("trajectories of episodes %s", ", ".join(ids))
    pool = config["sim"]["pool"]
    fig = figures.trajectories(
        episodes, (pool["length_m"], pool["width_m"]), colony_footprints(config["sim"])
    )
    _save(fig, args, config)


def cmd_kc(args: argparse.Namespace) -> None:
    config = args.config
    cohorts = compare.split_paired(read_parquet(args.paired))
    fig = figures.kc_panel(
        cohorts["paired_sim"], cohorts["paired_hardware"], _hardware_label(args.paired)
    )
    _save(fig, args, config)


def cmd_sensitivity(args: argparse.Namespace) -> None:
    config = args.config
    scores = dict(_key_path(item) for item in args.scores)
    order = settings_by_tightness(config["scoring"]["settings"])
    frames = {s: read_parquet(scores[s]) for s in order}
    fig = figures.sensitivity(frames, config["scoring"]["settings"])
    _save(fig, args, config)


def cmd_conditions(args: argparse.Namespace) -> None:
    config = args.config
    sim = config.get("sim") or {}
    orders = {"target": sim.get("targets", ()), "turbidity": sim.get("turbidity", ()),
              "lighting": sim.get("lighting", ())}  # fmt: skip
    fig = figures.completion_by_condition(read_parquet(args.scores), orders)
    _save(fig, args, config)


def cmd_failures(args: argparse.Namespace) -> None:
    config = args.config
    crit = Criteria.from_config(config["scoring"])
    scores = {name: read_parquet(path) for name, path, _ in args.cohort}
    dirs = {name: episodes_dir for name, _, episodes_dir in args.cohort}
    picks = figures.choose_failure_episodes(scores, config["report"]["failures"]["per_kind"])
    chosen = {}
    for kind, items in picks.items():
        chosen[kind] = []
        for cohort, episode_id in items:
            frames, episode = _episode_log(dirs[cohort], episode_id, f"cohort {cohort}")
            row = scores[cohort].set_index("episode_id").loc[episode_id].to_dict()
            chosen[kind].append((cohort, frames, episode, row))
        log.info("%s: %s", kind, ", ".join(f"{c}/{e}" for c, e in items) or "none")
    fig = figures.failures(chosen, crit, list(scores))
    _save(fig, args, config)


def cmd_confusion(args: argparse.Namespace) -> None:
    config = args.config
    cfg = config["report"]["confusion"]
    if not (len(args.predictions) == len(args.references) == len(cfg["splits"])):
        raise SystemExit("need one --predictions and one --references per report.confusion.splits")
    panels = {}
    for split, pred_path, ref_path in zip(
        cfg["splits"], args.predictions, args.references, strict=True
    ):
        pred = read_parquet(pred_path).set_index("record_id")
        ref = read_parquet(ref_path)
        ref = ref[ref["primitive"].notna()].set_index("record_id")
        missing = ref.index.difference(pred.index)
        if len(missing):
            raise SystemExit(f"{pred_path}: no prediction for {list(missing[:5])}")
        primitive = pred["primitive"].where(pred["accepted"].astype(bool))
        panels[split] = (ref["primitive"], primitive.reindex(ref.index).astype(object))
    fig = figures.confusion_matrices(panels, cfg["model"])
    _save(fig, args, config)


def cmd_manifest(args: argparse.Namespace) -> None:
    manifest = repro.write_manifest(Path(args.results), args.configfile, args.out)
    log.info(
        "manifest of %d files, config %s, written to %s",
        len(manifest["files"]), manifest["config_hash"], args.out,
    )  # fmt: skip


def cmd_verify(args: argparse.Namespace) -> None:
    against = Path(args.against)
    if not against.is_file():
        raise SystemExit(
            f"error: no manifest at {against}; write one from a finished run with "
            f"{repro.regenerate_command(args.configfile, args.results, str(against))}"
        )
    report = repro.verify(Path(args.results), against, args.configfile)
    lines = report.lines
    if args.quiet:
        lines = [x for x in lines if not x.startswith(("same ", "extra "))]
    print("\n".join(lines))
    if not report.ok:
        raise SystemExit(1)


COMMANDS = Commands("report")
p = COMMANDS.add("compare", cmd_compare, "reproduced vs published numbers and claims", config=True)
p.add_argument("--published", default=None, help="default resources/paper/published.yaml")
p.add_argument("--scores", action="append", default=[], help="COHORT:SETTING=PATH")
p.add_argument("--paired", default=None, help="hardware stage per-pair scores")
p.add_argument("--planner", default=None, help="results/planner/scores.parquet")
p.add_argument("--splits-dir", default=None)
p.add_argument("--records", default=None)
p.add_argument("--dhash", default=None)
p.add_argument("--out-md", required=True)
p.add_argument("--out-csv", required=True)

p = COMMANDS.add("fig-orbit", cmd_orbit, "orbit sweep of one episode vs the criterion", config=True)
p.add_argument("--scores", required=True, help="factorial scores, main setting")
p.add_argument("--episodes-dir", required=True)
p.add_argument("--out", nargs="+", required=True, help="figure files (.png, .pdf)")

p = COMMANDS.add(
    "fig-trajectories",
    cmd_trajectories,
    "top-down paths of a few episodes in the tank",
    config=True,
)
p.add_argument("--scores", required=True, help="factorial scores, main setting")
p.add_argument("--episodes-dir", required=True)
p.add_argument("--out", nargs="+", required=True, help="figure files (.png, .pdf)")

p = COMMANDS.add("fig-kc", cmd_kc, "K/C 2x2 panel, simulation and hardware", config=True)
p.add_argument("--paired", required=True)
p.add_argument("--out", nargs="+", required=True, help="figure files (.png, .pdf)")

p = COMMANDS.add(
    "fig-sensitivity", cmd_sensitivity, "observation completion per setting", config=True
)
p.add_argument("--scores", action="append", required=True, help="SETTING=PATH")
p.add_argument("--out", nargs="+", required=True, help="figure files (.png, .pdf)")

p = COMMANDS.add(
    "fig-conditions", cmd_conditions, "completion by target and condition", config=True
)
p.add_argument("--scores", required=True)
p.add_argument("--out", nargs="+", required=True, help="figure files (.png, .pdf)")

p = COMMANDS.add(
    "fig-failures", cmd_failures, "a few failed episodes of each failure kind", config=True
)
p.add_argument(
    "--cohort", nargs=3, action="append", required=True,
    metavar=("PLANNER", "SCORES", "EPISODES_DIR"), help="a cohort's main-setting scores and logs",
)  # fmt: skip
p.add_argument("--out", nargs="+", required=True, help="figure files (.png, .pdf)")

p = COMMANDS.add(
    "fig-confusion", cmd_confusion, "primitive confusion matrix of one model", config=True
)
p.add_argument("--predictions", nargs="+", required=True)
p.add_argument("--references", nargs="+", required=True)
p.add_argument("--out", nargs="+", required=True, help="figure files (.png, .pdf)")

p = COMMANDS.add("manifest", cmd_manifest, "write the reproduction manifest of a finished run")
p.add_argument("--results", default="results", help="the run's results folder")
p.add_argument(
    "--configfile", action="append", default=[], help="config files the run used, in order"
)
p.add_argument("--out", default=str(repro.DEFAULT_MANIFEST), help="the manifest to write")

p = COMMANDS.add(
    "verify", cmd_verify, "did a finished run reproduce the manifest? (exit 0 only if so)"
)
p.add_argument("--results", default="results", help="the run's results folder")
p.add_argument(
    "--configfile", action="append", default=[], help="config files the run used, in order"
)
p.add_argument("--against", default=str(repro.DEFAULT_MANIFEST), help="the manifest")
p.add_argument("--quiet", action="store_true", help="print only what is not the same")

main = COMMANDS.main

if __name__ == "__main__":
    sys.exit(main())
