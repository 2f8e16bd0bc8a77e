"""Benchmark: planner training samples/s, inference records/s, RSS (prints figures).

Targets on 2 cores (default config, tiny base): >= 60 training samples/s; the
whole offline stage (9 trainings, all predictions, controls and probes) in
<= 8 min; no job over 3 GiB RSS. Runs on fixture records of the real split
sizes (1432 train + 96 physical, 180 test, 87 wild; random tinted PNGs), with
the planner sizes of the chosen config. From the measured rates it also
projects the offline stage's compute (job start-up not included). Usage:
`.venv/bin/python benchmarks/planner.py [--configfile config/ci.yaml] [--steps 40]
[--records 64] [--quick]`. `--quick` shrinks everything for a smoke test.
"""

from __future__ import annotations

import argparse
import copy
import resource
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
from coralplan.workflow import load_config  # noqa: E402


def rss_gib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 2**20


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--configfile")
    ap.add_argument("--steps", type=int, default=40, help="training steps to time")
    ap.add_argument("--records", type=int, default=64, help="records to time inference on")
    ap.add_argument("--quick", action="store_true", help="tiny smoke run")
    args = ap.parse_args()
    config = load_config(args.configfile)
    cfg = config["planner"]
    threads = config["threads_per_job"]

    from coralplan.runtime import pin_threads

    pin_threads(threads)
    import torch

    pin_threads(threads)
    from coralplan.planner import model as M
    from coralplan.planner.api import load_planner
    from coralplan.planner.data import read_split, training_records
    from coralplan.planner.predict import run_planner
    from coralplan.planner.train import train_adapter
    from tests.planner.fixtures import make_splits

    sizes = {"train": 1432, "test": 180, "wild": 87, "physical": 96}
    if args.quick:
        sizes = {"train": 48, "test": 16, "wild": 8, "physical": 8}
        args.steps, args.records = 4, 16
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        t0 = time.perf_counter()
        make_splits(root, sizes, size=cfg["tiny"]["image_size"])
        records = training_records(
            read_split(root / "splits/train.parquet"), read_split(root / "splits/physical.parquet")
        )
        print(f"fixture records: {len(records)} training ({time.perf_counter() - t0:.1f} s)")
        t0 = time.perf_counter()
        M.build_tiny_base(records, cfg["tiny"], root / "base")
        print(f"tiny base build: {time.perf_counter() - t0:.1f} s")

        train_cfg = copy.deepcopy(cfg["train"])
        train_cfg.update(max_steps=args.steps, log_every=max(1, args.steps // 4))
        train_cfg["compute"] = cfg["compute"]
        summary = train_adapter(
            base_dir=root / "base",
            records=records,
            data_root=root,
            setting="full",
            seed=42,
            train_cfg=train_cfg,
            lora_cfg=cfg["lora"],
            out_dir=root / "adapters/full/seed42",
            resolved={},
        )
        train_rate = summary["samples"] / summary["seconds"]
        print(
            f"training: {summary['samples']} samples in {summary['seconds']:.1f} s = "
            f"{train_rate:.1f} samples/s (target >= 60), {threads} threads"
        )

        planner = load_planner(
            {"name": "bench", "kind": "adapter", "setting": "full", "seed": 42},
            root / "base",
            root / "adapters",
            constrained=cfg["constrained"],
            batch_size=cfg["inference"]["batch_size"],
            max_new_tokens=cfg["inference"]["max_new_tokens"],
            compute=cfg["compute"],
        )
        test = read_split(root / "splits/test.parquet").head(args.records)
        t0 = time.perf_counter()
        run_planner(planner, test, root, use_image=True)
        infer_rate = len(test) / (time.perf_counter() - t0)
        print(
            f"inference: {len(test)} records = {infer_rate:.1f} records/s "
            f"(batch {cfg['inference']['batch_size']}, constrained={cfg['constrained']})"
        )

    n_seeds, n_set = len(cfg["seeds"]), len(cfg["settings"])
    epochs_samples = len(records) * cfg["train"]["epochs"]
    if cfg["train"]["max_steps"]:
        epochs_samples = min(epochs_samples, cfg["train"]["max_steps"] * cfg["train"]["batch_size"])
    n_eval = 180 + 87
    per_seed = n_eval * (n_set + len(cfg["shuffle_seeds"])) + 2 * 180 * n_set
    train_s = n_seeds * n_set * epochs_samples / train_rate
    infer_s = n_seeds * per_seed / infer_rate
    print(
        f"projected offline stage compute ({n_seeds} seeds x {n_set} settings): training "
        f"{train_s / 60:.1f} min + inference {infer_s / 60:.1f} min = "
        f"{(train_s + infer_s) / 60:.1f} min on one job slot (target <= 8 min; 2 cores run "
        "one 2-thread job at a time)"
    )
    print(f"peak RSS of this process: {rss_gib():.2f} GiB (target <= 3 GiB per job)")
    del torch


if __name__ == "__main__":
    main()
