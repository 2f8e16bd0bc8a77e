"""Benchmark: the cost of the CPU numerics pin on planner training (prints figures).

Trains the same LoRA adapter (tiny base, `full` setting, seed 42, fixture records)
for `--steps` steps in a fresh interpreter per numerics setting, and prints each
setting's training throughput and whether its adapter bytes equal the pinned
run's:
- `pinned`: what every job runs (coralplan.runtime: ATen AVX2, MKL_CBWR=AVX2,
  oneDNN AVX2);
- `native`: CORALPLAN_CPU_NUMERICS=native, the libraries' own choice from the CPU;
- `mkl-compatible`: as pinned but MKL_CBWR=COMPATIBLE (the alternative to AVX2);
- `aten-default`: as pinned but ATEN_CPU_CAPABILITY=default (no vector kernels).
Each setting runs `--repeats` times, interleaved, and the median rate is printed.
Usage: `.venv/bin/python benchmarks/numerics.py [--configfile config/ci.yaml]
[--steps 20] [--train 160] [--repeats 2]`.
"""

from __future__ import annotations

import argparse
import copy
import hashlib
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))
from coralplan.runtime import NUMERICS_ENV, NUMERICS_SWITCH, cpu_info  # noqa: E402
from coralplan.workflow import load_config  # noqa: E402

VARIANTS = {
    "pinned": {},
    "native": {NUMERICS_SWITCH: "native"},
    "mkl-compatible": {
        NUMERICS_SWITCH: "native",
        **NUMERICS_ENV,
        "MKL_CBWR": "COMPATIBLE",
    },
    "aten-default": {NUMERICS_SWITCH: "native", **NUMERICS_ENV, "ATEN_CPU_CAPABILITY": "default"},
}


def child(args: argparse.Namespace) -> None:
    """One training in this interpreter; prints a JSON line (rate, adapter hash)."""
    config = load_config(args.configfile)
    cfg = config["planner"]
    from coralplan.runtime import numerics, pin_threads

    pin_threads(cfg["threads"])
    import torch

    pin_threads(cfg["threads"])
    from coralplan.planner.data import read_split, training_records
    from coralplan.planner.train import train_adapter

    root = Path(args.root)
    records = training_records(
        read_split(root / "splits/train.parquet"), read_split(root / "splits/physical.parquet")
    )
    train_cfg = copy.deepcopy(cfg["train"])
    train_cfg.update(max_steps=args.steps, log_every=args.steps)
    train_cfg["compute"] = cfg["compute"]
    with tempfile.TemporaryDirectory() as out:
        summary = train_adapter(
            base_dir=root / "base",
            records=records,
            data_root=root,
            setting="full",
            seed=42,
            train_cfg=train_cfg,
            lora_cfg=cfg["lora"],
            out_dir=Path(out) / "adapter",
            resolved={},
        )
        weights = (Path(out) / "adapter" / "adapter_model.safetensors").read_bytes()
    print(
        json.dumps(
            {
                "rate": summary["samples"] / summary["seconds"],
                "sha256": hashlib.sha256(weights).hexdigest(),
                "capability": torch.backends.cpu.get_cpu_capability(),
                "level": numerics()["level"],
            }
        )
    )


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--configfile")
    ap.add_argument("--steps", type=int, default=20, help="training steps per run")
    ap.add_argument("--train", type=int, default=160, help="training records")
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--child", help=argparse.SUPPRESS)
    ap.add_argument("--root", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        child(args)
        return
    config = load_config(args.configfile)
    cfg = config["planner"]
    from coralplan.planner import model as M
    from coralplan.planner.data import read_split, training_records
    from tests.planner.fixtures import make_splits

    cpu = cpu_info()
    print(
        f"CPU: {cpu['model']} (AVX2 {cpu['avx2']}, AVX-512 {cpu['avx512']}), {os.cpu_count()} cores"
    )
    results: dict[str, list[dict]] = {name: [] for name in VARIANTS}
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        sizes = {"train": args.train, "test": 8, "wild": 8, "physical": 8}
        make_splits(root, sizes, size=cfg["tiny"]["image_size"])
        records = training_records(
            read_split(root / "splits/train.parquet"), read_split(root / "splits/physical.parquet")
        )
        M.build_tiny_base(list(records["instruction"]), cfg["tiny"], root / "base")
        base_env = {k: v for k, v in os.environ.items() if k not in NUMERICS_ENV}
        cmd = [sys.executable, __file__, "--steps", str(args.steps), "--root", str(root)]
        if args.configfile:
            cmd += ["--configfile", args.configfile]
        for _ in range(args.repeats):
            for name, extra in VARIANTS.items():
                t0 = time.perf_counter()
                out = subprocess.run(
                    [*cmd, "--child", name],
                    env={**base_env, **extra},
                    capture_output=True,
                    text=True,
                    check=True,
                )
                run = json.loads(out.stdout.strip().splitlines()[-1])
                run["wall"] = time.perf_counter() - t0
                results[name].append(run)
    pinned = results["pinned"][0]["sha256"]
    base_rate = statistics.median(r["rate"] for r in results["pinned"])
    print(
        f"{args.steps} steps of the full adapter on {len(records)} records, {cfg['threads']} threads:"
    )
    for name, runs in results.items():
        rate = statistics.median(r["rate"] for r in runs)
        each = ", ".join(f"{r['rate']:.1f}" for r in runs)
        same = {r["sha256"] == pinned for r in runs}
        bytes_ = "same bytes as pinned" if same == {True} else "OTHER bytes than pinned"
        print(
            f"  {name:15s} {rate:6.1f} samples/s ({100 * (rate / base_rate - 1):+5.1f} % vs "
            f"pinned; runs {each}); ATen "
            f"{runs[0]['capability']}, level {runs[0]['level']}; {bytes_}"
        )


if __name__ == "__main__":
    main()
