"""Entry points of the data stage: `python -m coralplan.data <command> ...`."""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from coralplan import layout, vocab
from coralplan.commands import Commands
from coralplan.data import dhash, records, splits
from coralplan.data.generator import generate
from coralplan.io import read_parquet, write_parquet, write_text
from coralplan.provenance import provenance
from coralplan.tables import Table, fmt_pct, write_table

log = logging.getLogger("coralplan.data")
DEV_TEST_PAIRS = (("train", "test"), ("val", "test"))


def cmd_records(args: argparse.Namespace) -> None:
    cfg = args.config
    out_dir = Path(args.out_dir)
    if cfg["source"] == "release":
        table = records.load_release(
            Path(cfg["release"]["root"]), cfg["release"]["manifest"], out_dir
        )
        source = f"release:{cfg['release']['root']}"
    else:
        table = records.normalise_columns(generate(cfg, out_dir))
        records.validate_records(table, out_dir)
        source = "procedural"
    counts = table.groupby(["source", "complete"]).size()
    log.info("records by source/complete:\n%s", counts.to_string())
    write_parquet(out_dir / "records.parquet", table, metadata={"data_source": source})


def cmd_splits(args: argparse.Namespace) -> None:
    cfg = args.config
    out_dir = Path(args.out_dir)
    table = read_parquet(args.records)
    parts, excluded = splits.make_splits(table, cfg["split"])
    summary = splits.split_summary(parts)
    log.info("split summary:\n%s", summary.to_string())
    for name, frame in parts.items():
        write_parquet(layout.split_file(name, out_dir / "splits"), frame)
    write_text(out_dir / "excluded_wild.csv", excluded.to_csv(index=False))
    write_table(out_dir / "split_report", _split_table(summary), provenance({"data": cfg}))


def _split_table(summary) -> Table:
    columns = ["Split", "Records", *[vocab.label("health", h) for h in vocab.HEALTH]]
    columns += [f"{vocab.label('primitive', p)} (%)" for p in vocab.PRIMITIVES]
    table = Table(
        name="splits",
        caption="CoralVLM splits: records per health class and primitive shares.",
        columns=columns,
    )
    for row in summary.to_dict("records"):
        table.add(
            row["split"],
            row["n"],
            *[row[f"n_{h}"] for h in vocab.HEALTH],
            *[fmt_pct(row[f"share_{p}"]) for p in vocab.PRIMITIVES],
        )
    return table


def cmd_dhash(args: argparse.Namespace) -> None:
    cfg = args.config
    data_root = Path(args.data_root)
    out_dir = Path(args.out_dir)
    frames = [read_parquet(layout.split_file(name, args.splits_dir)) for name in splits.SPLITS]
    rows = []
    for frame in frames:
        for rid, image, split in zip(
            frame["record_id"], frame["image"], frame["split"], strict=True
        ):
            rows.append(
                {
                    "record_id": rid,
                    "split": split,
                    "dhash": dhash.dhash_hex(data_root / image, cfg["dhash"]["hash_size"]),
                }
            )
    pairs = DEV_TEST_PAIRS
    if args.pretrain_corpus:
        # The tiny base's pretraining images (coralplan.planner.pretrain) against test too.
        corpus = read_parquet(args.pretrain_corpus)
        root = Path(args.pretrain_corpus).parent
        for rid, image in corpus.loc[corpus["kind"] == "caption", ["doc_id", "image"]].itertuples(
            index=False
        ):
            hexed = dhash.dhash_hex(root / image, cfg["dhash"]["hash_size"])
            rows.append({"record_id": rid, "split": "pretrain", "dhash": hexed})
        pairs = (*DEV_TEST_PAIRS, ("pretrain", "test"))
    import pandas as pd

    hashes = pd.DataFrame(rows).sort_values(["split", "record_id"]).reset_index(drop=True)
    distances = dhash.pair_distances(hashes, pairs)
    summary, histogram = dhash.distance_summary(distances)
    limit = cfg["dhash"]["near_duplicate_max_distance"]
    near = dhash.near_duplicates(hashes, pairs, limit)
    log.info("dHash pairs:\n%s\nnear-duplicates (<= %d): %d", summary.to_string(), limit, len(near))
    if len(near) and cfg["dhash"]["fail_on_near_duplicate"]:
        log.error("near-duplicate pairs:\n%s", near.to_string(index=False))
        raise SystemExit(
            f"{len(near)} development/pretraining-test image pair(s) at dHash distance "
            f"<= {limit} "
            "(data.dhash.fail_on_near_duplicate is true); see the log for the pairs"
        )
    write_parquet(out_dir / "dhash.parquet", hashes)
    write_text(out_dir / "near_duplicates.csv", near.to_csv(index=False))
    write_text(out_dir / "dhash_histogram.csv", histogram.to_csv(index=False))
    table = Table(
        name="dhash",
        caption=(
            "64-bit dHash Hamming distances between the synthetic test split and the "
            "development splits (and the tiny base's pretraining images, 'pretrain-test', "
            f"when the base is pretrained); near-duplicate = distance <= {limit}."
        ),
        columns=["Pairs", "Count", "Minimum distance", f"Pairs at <= {limit}"],
    )
    for row in summary.to_dict("records"):
        key = row["pairs"]
        n_near = len(near) if key == "all" else int((near["pair"] == key).sum())
        table.add(key, row["n_pairs"], row["min_distance"], n_near)
    write_table(out_dir / "dhash_report", table, provenance({"data": cfg}))


COMMANDS = Commands("data", expected=(records.RecordError, splits.SplitError))
command = COMMANDS.add(
    "records", cmd_records, "generate or load, validate and write the records", config=True
)
command.add_argument("--out-dir", required=True)
command = COMMANDS.add(
    "splits", cmd_splits, "wild screening and the balanced stratified split", config=True
)
command.add_argument("--records", required=True)
command.add_argument("--out-dir", required=True)
command = COMMANDS.add(
    "dhash", cmd_dhash, "dHash of the dev/test images and the near-duplicate check", config=True
)
command.add_argument("--data-root", required=True)
command.add_argument("--splits-dir", required=True)
command.add_argument("--pretrain-corpus", help="pretraining corpus.parquet (images beside it)")
command.add_argument("--out-dir", required=True)
main = COMMANDS.main

if __name__ == "__main__":
    sys.exit(main())
