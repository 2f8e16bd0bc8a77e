"""Entry points of the hardware stage: `python -m coralplan.hardware <command> ...`."""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path

from coralplan.hardware import targets, twin
from coralplan.hardware.bag import BagSettings, inspect_recording
from coralplan.hardware.logformat import HardwareLogError
from coralplan.hardware.merge import MergeError, merge_folder, merge_report_table
from coralplan.hardware.paired import hardware_label, run_paired
from coralplan.hardware.pairs import PairingError
from coralplan.io import write_text
from coralplan.provenance import provenance
from coralplan.runtime import pin_threads
from coralplan.tables import render_csv, render_md
from coralplan.workflow import load_config

log = logging.getLogger("coralplan.hardware")


def cmd_manifest(args: argparse.Namespace) -> None:
    cfg = json.loads(args.config_json)
    manifest = targets.pair_manifest(cfg)
    write_text(args.out, manifest.to_csv(index=False, lineterminator="\n"))
    log.info("pair manifest: %d pairs", len(manifest))


def cmd_merge(args: argparse.Namespace) -> None:
    cfg = json.loads(args.config_json)
    report = merge_folder(args.folder, args.out, args.report, twin.merge_settings(cfg))
    log.info(
        "%s: %d frames, %d valid, excluded %s, missing masks %d",
        report["episode_id"], report["n_frames"], report["n_valid"],
        report["excluded_by_reason"], len(report["missing_masks"]),
    )  # fmt: skip


def cmd_merge_report(args: argparse.Namespace) -> None:
    cfg = json.loads(args.config_json)
    reports = [json.loads(Path(p).read_text(encoding="utf-8")) for p in args.reports]
    label = hardware_label([r["platform"] for r in reports])
    table = merge_report_table(reports, args.unlabelled or [], label)
    prov = provenance(cfg, hardware_platform=label)
    stem = Path(args.out_stem)
    write_text(stem.with_suffix(".md"), render_md(table, prov))
    write_text(stem.with_suffix(".csv"), render_csv(table, prov))


def cmd_paired(args: argparse.Namespace) -> None:
    cfg = json.loads(args.config_json)
    scores = run_paired(
        cfg, args.manifest, args.hw, args.sim, args.out_scores,
        args.out_table, args.out_agreement, args.out_kc,
    )  # fmt: skip
    log.info("paired: %d pairs scored", len(scores))


def cmd_frames(args: argparse.Namespace) -> None:
    cfg = json.loads(args.config_json)
    table = twin.write_frames(cfg, Path(args.out_dir))
    log.info("%d initial frames in %s", len(table), args.out_dir)


def cmd_plans(args: argparse.Namespace) -> None:
    cfg = json.loads(args.config_json)
    plans = twin.plan_all(
        cfg, Path(args.frames_dir), Path(args.out), Path(args.base_dir), Path(args.adapters_dir)
    )
    log.info("%d plans, %d executable", len(plans), int(plans["executable"].sum()))


def cmd_emulate(args: argparse.Namespace) -> None:
    twin.emulate_pair(json.loads(args.config_json), args.pair_id, Path(args.out), Path(args.plans))


def cmd_simulate(args: argparse.Namespace) -> None:
    cfg = json.loads(args.config_json)
    twin.simulate_counterpart(cfg, args.pair_id, Path(args.out), Path(args.plans))


def cmd_inspect(args: argparse.Namespace) -> None:
    settings = BagSettings.from_config(load_config(*args.configfile)["hardware"])
    text, complete = inspect_recording(args.path, settings)
    sys.stdout.write(text)
    if not complete:
        raise SystemExit(1)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m coralplan.hardware")
    parser.add_argument("--threads", type=int, default=1)
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("manifest", help="write the 36-pair manifest")
    p.add_argument("--config-json", required=True, help="what the job reads (targets.job_config)")
    p.add_argument("--out", required=True)
    p.set_defaults(func=cmd_manifest)
    p = sub.add_parser("merge", help="merge one log folder into an episode log")
    p.add_argument("--config-json", required=True)
    p.add_argument("--folder", required=True)
    p.add_argument("--out", required=True)
    p.add_argument("--report", required=True)
    p.set_defaults(func=cmd_merge)
    p = sub.add_parser("merge-report", help="summarise the merge reports")
    p.add_argument("--config-json", required=True)
    p.add_argument("--reports", nargs="+", required=True)
    p.add_argument("--unlabelled", nargs="*", default=[])
    p.add_argument("--out-stem", required=True)
    p.set_defaults(func=cmd_merge_report)
    p = sub.add_parser("paired", help="paired scoring, Table IV and agreement")
    p.add_argument("--config-json", required=True)
    p.add_argument("--manifest", required=True)
    p.add_argument("--hw", nargs="+", required=True)
    p.add_argument("--sim", nargs="+", required=True)
    p.add_argument("--out-scores", required=True)
    p.add_argument("--out-table", required=True, help="stem of paired.{tex,md,csv}")
    p.add_argument("--out-agreement", required=True, help="stem of paired_agreement.{md,csv}")
    p.add_argument("--out-kc", required=True)
    p.set_defaults(func=cmd_paired)
    p = sub.add_parser("frames", help="initial on-board frames of every planned episode")
    p.add_argument("--config-json", required=True)
    p.add_argument("--out-dir", required=True)
    p.set_defaults(func=cmd_frames)
    p = sub.add_parser("plans", help="one batched planner run over the initial frames")
    p.add_argument("--config-json", required=True)
    p.add_argument("--frames-dir", required=True)
    p.add_argument("--base-dir", required=True, help="the planner's base model folder")
    p.add_argument("--adapters-dir", required=True, help="where its adapter or plan lies")
    p.add_argument("--out", required=True)
    p.set_defaults(func=cmd_plans)
    p = sub.add_parser(
        "inspect", help="topics, counts, duration, rate and gaps of a recording (bag or folder)"
    )
    p.add_argument("path", help="one recording: a ROS 2 bag folder or a log folder")
    p.add_argument(
        "--configfile", nargs="*", default=[], help="config overrides holding hardware.bag"
    )
    p.set_defaults(func=cmd_inspect)
    for name, func, what in (
        ("emulate", cmd_emulate, "emulated pool twin: write one log folder"),
        ("simulate", cmd_simulate, "simulated counterpart of one pair"),
    ):
        p = sub.add_parser(name, help=what)
        p.add_argument("--config-json", required=True)
        p.add_argument("--pair-id", required=True)
        p.add_argument("--plans", required=True)
        p.add_argument("--out", required=True)
        p.set_defaults(func=func)
    args = parser.parse_args(argv)
    logging.basicConfig(
        level=logging.INFO, format="%(asctime)s %(name)s %(message)s", stream=sys.stderr
    )
    pin_threads(args.threads)
    try:
        args.func(args)
    except (HardwareLogError, MergeError, PairingError) as exc:
        raise SystemExit(f"error: {exc}") from None


if __name__ == "__main__":
    main()
