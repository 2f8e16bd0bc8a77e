"""Entry points of the hardware stage: `python -m coralplan.hardware <command> ...`."""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

from coralplan.commands import Commands, batch_items, item_log, threads
from coralplan.hardware import targets, twin
from coralplan.hardware.bag import BagSettings, inspect_recording
from coralplan.hardware.logformat import HardwareLogError
from coralplan.hardware.merge import MergeError, MergeSettings, merge_folder, merge_report_table
from coralplan.hardware.paired import hardware_label, run_paired
from coralplan.hardware.pairs import PairingError
from coralplan.io import write_text
from coralplan.provenance import provenance
from coralplan.sim.episode import PoolSim
from coralplan.tables import render_csv, render_md
from coralplan.workflow import load_config

log = logging.getLogger("coralplan.hardware")


def cmd_manifest(args: argparse.Namespace) -> None:
    cfg = args.config
    manifest = targets.pair_manifest(cfg)
    write_text(args.out, manifest.to_csv(index=False, lineterminator="\n"))
    log.info("pair manifest: %d pairs", len(manifest))


def cmd_merge(args: argparse.Namespace) -> None:
    settings = MergeSettings.from_config(args.config)
    for folder, out, report_path, log_path in batch_items(
        args.folder, args.out, args.report, args.log
    ):
        with item_log(log_path):
            report = merge_folder(folder, out, report_path, settings)
            log.info(
                "%s: %d frames, %d valid, excluded %s, missing masks %d",
                report["episode_id"], report["n_frames"], report["n_valid"],
                report["excluded_by_reason"], len(report["missing_masks"]),
            )  # fmt: skip


def cmd_merge_report(args: argparse.Namespace) -> None:
    cfg = args.config
    reports = [json.loads(Path(p).read_text(encoding="utf-8")) for p in args.reports]
    label = hardware_label([r["platform"] for r in reports])
    table = merge_report_table(reports, args.unlabelled or [], label)
    prov = provenance(cfg, hardware_platform=label)
    stem = Path(args.out_stem)
    write_text(stem.with_suffix(".md"), render_md(table, prov))
    write_text(stem.with_suffix(".csv"), render_csv(table, prov))


def cmd_paired(args: argparse.Namespace) -> None:
    cfg = args.config
    scores = run_paired(
        cfg, args.manifest, args.hw, args.sim, args.out_scores,
        args.out_table, args.out_agreement, args.out_kc,
    )  # fmt: skip
    log.info("paired: %d pairs scored", len(scores))


def cmd_frames(args: argparse.Namespace) -> None:
    cfg = args.config
    table = twin.write_frames(cfg, Path(args.out_dir))
    log.info("%d initial frames in %s", len(table), args.out_dir)


def cmd_plans(args: argparse.Namespace) -> None:
    cfg = args.config
    plans = twin.plan_all(
        cfg,
        Path(args.frames_dir),
        Path(args.out),
        Path(args.base_dir),
        Path(args.adapters_dir),
        threads(args),
    )
    log.info("%d plans, %d executable", len(plans), int(plans["executable"].sum()))


def cmd_emulate(args: argparse.Namespace) -> None:
    for pair_id, out, log_path in batch_items(args.pair_id, args.out, args.log):
        with item_log(log_path):
            twin.emulate_pair(args.config, pair_id, Path(out), Path(args.plans))
            log.info("%s: twin recording %s", pair_id, out)


def cmd_simulate(args: argparse.Namespace) -> None:
    # One compiled pool and renderer for the batch, as the simulator's batches.
    pool = PoolSim(args.config["sim"])
    try:
        for pair_id, out, log_path in batch_items(args.pair_id, args.out, args.log):
            with item_log(log_path):
                twin.simulate_counterpart(args.config, pair_id, Path(out), Path(args.plans), pool)
                log.info("%s: simulated counterpart %s", pair_id, out)
    finally:
        pool.close()


def cmd_inspect(args: argparse.Namespace) -> None:
    settings = BagSettings.from_config(load_config(*args.configfile)["hardware"])
    text, complete = inspect_recording(args.path, settings)
    sys.stdout.write(text)
    if not complete:
        raise SystemExit(1)


COMMANDS = Commands("hardware", expected=(HardwareLogError, MergeError, PairingError))
command = COMMANDS.add("manifest", cmd_manifest, "write the 36-pair manifest", config=True)
command.add_argument("--out", required=True)
# The per-recording commands take one recording or a batch: the i-th --out (and
# --report, --log) belongs to the i-th recording.
LOGS_HELP = "one log file per recording (default: the job's log only)"
command = COMMANDS.add(
    "merge", cmd_merge, "merge log folders into episode logs", config=True,
    many=("folder", "out", "report"),
)  # fmt: skip
command.add_argument("--log", nargs="+", default=[], help=LOGS_HELP)
command = COMMANDS.add("merge-report", cmd_merge_report, "summarise the merge reports", config=True)
command.add_argument("--reports", nargs="+", required=True)
command.add_argument("--unlabelled", nargs="*", default=[])
command.add_argument("--out-stem", required=True)
command = COMMANDS.add("paired", cmd_paired, "paired scoring, Table IV and agreement", config=True)
command.add_argument("--manifest", required=True)
command.add_argument("--hw", nargs="+", required=True)
command.add_argument("--sim", nargs="+", required=True)
command.add_argument("--out-scores", required=True)
command.add_argument("--out-table", required=True, help="stem of paired.{tex,md,csv}")
command.add_argument("--out-agreement", required=True, help="stem of paired_agreement.{md,csv}")
command.add_argument("--out-kc", required=True)
command = COMMANDS.add(
    "frames", cmd_frames, "initial on-board frames of every planned episode", config=True
)
command.add_argument("--out-dir", required=True)
command = COMMANDS.add(
    "plans", cmd_plans, "one batched planner run over the initial frames", config=True
)
command.add_argument("--frames-dir", required=True)
command.add_argument("--base-dir", required=True, help="the planner's base model folder")
command.add_argument("--adapters-dir", required=True, help="where its adapter or plan lies")
command.add_argument("--out", required=True)
command = COMMANDS.add(
    "inspect", cmd_inspect, "topics, counts, duration, rate and gaps of a recording (bag or folder)"
)
command.add_argument("path", help="one recording: a ROS 2 bag folder or a log folder")
command.add_argument(
    "--configfile", nargs="*", default=[], help="config overrides holding hardware.bag"
)
for name, func, what in (
    ("emulate", cmd_emulate, "emulated pool twin: one log folder per pair"),
    ("simulate", cmd_simulate, "simulated counterpart of each pair"),
):
    command = COMMANDS.add(name, func, what, config=True, many=("pair-id", "out"))
    command.add_argument("--plans", required=True)
    command.add_argument("--log", nargs="+", default=[], help=LOGS_HELP)
main = COMMANDS.main

if __name__ == "__main__":
    sys.exit(main())
