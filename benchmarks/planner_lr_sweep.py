"""Learning-rate sweep of the LoRA recipe on the tiny base, scored on the VALIDATION split.

Trains the full (image + instruction) adapter of one seed at each learning rate on
the workflow's own training records and base folder, predicts the validation
split and prints Prim, Exact and Plan-F1 (never the test split: the choice must
not see it). Each learning rate runs as its own process, `--jobs` side by side,
with the config's planner thread count. Usage, after the data stage and the base:
`.venv/bin/python benchmarks/planner_lr_sweep.py [--configfile F] [--lrs 3e-4 1e-3 3e-3]
[--seed 42] [--jobs 2] [--out /tmp/lr-sweep]`.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
from coralplan.workflow import load_config  # noqa: E402


def one_run(config_path: str | None, lr: float, seed: int, out: Path, base: str | None) -> dict:
    """Train at `lr`, predict val, score it (runs inside the child process)."""
    from coralplan.runtime import pin_threads

    config = load_config(config_path)
    cfg = config["planner"]
    pin_threads(cfg["threads"])
    import torch

    pin_threads(cfg["threads"])
    torch.use_deterministic_algorithms(True, warn_only=True)
    from coralplan import layout
    from coralplan.planner import api
    from coralplan.planner import targets as PT
    from coralplan.planner.data import read_split, scorable, training_records
    from coralplan.planner.metrics import plan_metrics
    from coralplan.planner.predict import parsed_table, run_planner
    from coralplan.planner.train import train_adapter

    splits = REPO / layout.SPLITS_DIR
    base_dir = Path(base) if base else REPO / PT.base_dir(config)
    records = training_records(
        read_split(splits / "train.parquet"), read_split(splits / "physical.parquet")
    )
    train_cfg = {**cfg["train"], "lr": lr, "compute": cfg["compute"]}
    adapters = out / f"lr{lr:g}"
    t0 = time.perf_counter()
    summary = train_adapter(
        base_dir=base_dir,
        records=records,
        data_root=REPO / PT.data_root(config),
        setting="full",
        seed=seed,
        train_cfg=train_cfg,
        lora_cfg=cfg["lora"],
        out_dir=adapters / "full" / f"seed{seed}",
        resolved={"lr_sweep": lr},
    )
    train_s = time.perf_counter() - t0
    planner = api.load_planner(
        {"name": f"lr{lr:g}", "kind": "adapter", "setting": "full", "seed": seed},
        base_dir,
        adapters,
        **PT.inference_options(config),
    )
    val = scorable(read_split(splits / "val.parquet"))
    texts = run_planner(planner, val, REPO / PT.data_root(config), True)
    m = plan_metrics(val, parsed_table(val["record_id"], texts))
    return {
        "lr": lr,
        "seed": seed,
        "base": str(base_dir),
        "val_n": m["n"],
        "val_prim": round(100 * m["prim"], 1),
        "val_exact": round(100 * m["exact"], 1),
        "val_plan_f1": round(100 * m["plan_f1"], 1),
        "val_accepted": round(100 * m["accepted"], 1),
        "train_seconds": round(train_s, 1),
        "samples_per_s": round(summary["samples"] / summary["seconds"], 1),
        "final_loss": round(summary["final_loss"], 4),
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--configfile")
    ap.add_argument("--lrs", type=float, nargs="+", default=[3e-4, 1e-3, 3e-3])
    ap.add_argument("--seed", type=int, default=42)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", default="/tmp/coralplan-lr-sweep")
    ap.add_argument("--base-dir", help="another base folder (default: the config's)")
    ap.add_argument("--child", type=float, help=argparse.SUPPRESS)
    args = ap.parse_args()
    out = Path(args.out)
    if args.child is not None:
        print(json.dumps(one_run(args.configfile, args.child, args.seed, out, args.base_dir)))
        return
    out.mkdir(parents=True, exist_ok=True)
    pending, running, results = list(args.lrs), [], []
    while pending or running:
        while pending and len(running) < args.jobs:
            lr = pending.pop(0)
            cmd = [sys.executable, __file__, "--child", str(lr), "--seed", str(args.seed)]
            cmd += ["--out", str(out)] + (
                ["--configfile", args.configfile] if args.configfile else []
            )
            cmd += ["--base-dir", args.base_dir] if args.base_dir else []
            log = open(out / f"lr{lr:g}.log", "w")  # noqa: SIM115 - closed when the child ends
            running.append(
                (lr, subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=log, text=True), log)
            )
        for item in list(running):
            lr, proc, log = item
            if proc.poll() is None:
                continue
            running.remove(item)
            log.close()
            if proc.returncode != 0:
                raise SystemExit(f"lr {lr:g} failed; see {out / f'lr{lr:g}.log'}")
            results.append(json.loads(proc.stdout.read().strip().splitlines()[-1]))
            print(json.dumps(results[-1]), flush=True)
        time.sleep(2)
    print(f"\nlr      val Prim  val Exact  val Plan-F1  (seed {args.seed}, full model)")
    for r in sorted(results, key=lambda r: r["lr"]):
        print(f"{r['lr']:<8g}{r['val_prim']:>9}{r['val_exact']:>11}{r['val_plan_f1']:>13}")


if __name__ == "__main__":
    main()
