"""Images per second of the procedural CoralVLM generator (prints figures; not a test).

    python benchmarks/data_generator.py                 # the default config (2,674 images)
    python benchmarks/data_generator.py --count 200     # the first 200 planned records
    python benchmarks/data_generator.py --config config/ci.yaml --image-size 112

Renders into a temporary folder that is removed afterwards. Pin threads as a
job does (`--threads`, default 1); numbers from a loaded machine are not
meaningful.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", default=None, help="a config YAML with a data section")
    parser.add_argument("--count", type=int, default=None, help="render only this many records")
    parser.add_argument("--image-size", type=int, default=None)
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    os.environ.setdefault("MUJOCO_GL", "egl")
    from coralplan.runtime import pin_threads

    pin_threads(args.threads)
    import yaml

    from coralplan.data import generator

    data_cfg: dict = {}
    if args.config:
        with open(args.config, encoding="utf-8") as fh:
            data_cfg = (yaml.safe_load(fh) or {}).get("data", {}) or {}
    if args.image_size:
        data_cfg = {
            **data_cfg,
            "generator": {**data_cfg.get("generator", {}), "image_size": args.image_size},
        }
    cfg = generator.resolve_config(data_cfg)
    planned = generator.plan_records(cfg)
    records = planned if args.count is None else planned[: args.count]
    seed, size = int(cfg["seed"]), int(cfg["image_size"])
    with tempfile.TemporaryDirectory(prefix="coralvlm-bench-") as tmp:
        (Path(tmp) / "images").mkdir()
        t0 = time.perf_counter()
        world = generator.World(seed, size)
        t1 = time.perf_counter()
        try:
            # The same per-record work as generator.generate: scene, render, PNG.
            for rec in records:
                rng = generator.record_rng(seed, rec)
                row, img = generator.record_for(rec, rng, world)
                generator.write_png(Path(tmp) / row["image"], img)
        finally:
            world.close()
        t2 = time.perf_counter()
    rate = len(records) / (t2 - t1)
    print(f"records planned        {len(planned)}")
    print(f"images rendered        {len(records)} ({size}x{size} px)")
    print(f"world compile + GL     {t1 - t0:.2f} s (once per run)")
    print(f"render + write         {t2 - t1:.2f} s")
    print(f"images per second      {rate:.1f}")
    print(f"projected generation   {t1 - t0 + len(planned) / rate:.1f} s for {len(planned)} images")


if __name__ == "__main__":
    main()
