"""Benchmark: the planner's image path, transformers' processor vs `exact_pixels` (prints
figures). Times `PlanProcessor.pixels`' two routes on batches of 112x112 uint8 images (the
pretraining vision stage's 16 augmented images a step, the 64-image encoding batches) and
of 160x120 frames (cropped and resized by `training_view` first), and checks the two give
the same pixel_values and image_grid_thw bytes. Usage:
`.venv/bin/python benchmarks/image_pixels.py [--repeats 50]`.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")
REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=50)
    args = parser.parse_args()

    import numpy as np
    from transformers import Qwen2VLImageProcessorPil

    from coralplan.planner import model as M
    from coralplan.planner.pretrain import augment

    side = M.TRAINING_IMAGE_SIDE
    processor = Qwen2VLImageProcessorPil(
        size={"shortest_edge": side**2, "longest_edge": side**2}, patch_size=14, merge_size=2
    )
    rng = np.random.default_rng(0)
    train = [rng.integers(0, 256, (side, side, 3), dtype=np.uint8) for _ in range(64)]
    cases = {
        "16 augmented 112x112": [augment(rng, im) for im in train[:16]],
        "64 112x112": train,
        "32 160x120 frames": [
            M.training_view(rng.integers(0, 256, (120, 160, 3), dtype=np.uint8), side)
            for _ in range(32)
        ],
    }
    for name, views in cases.items():
        ref = processor(images=views, return_tensors="pt")
        fast = M.exact_pixels(processor, views)
        same = fast is not None and all(
            fast[k].numpy().tobytes() == ref[k].numpy().tobytes()
            for k in ("pixel_values", "image_grid_thw")
        )
        times = {}
        for route, call in (
            ("processor", lambda v=views: processor(images=v, return_tensors="pt")),
            ("exact_pixels", lambda v=views: M.exact_pixels(processor, v)),
        ):
            t0 = time.perf_counter()
            for _ in range(args.repeats):
                call()
            times[route] = (time.perf_counter() - t0) / args.repeats * 1e3
        print(
            f"{name}: processor {times['processor']:.2f} ms, exact_pixels "
            f"{times['exact_pixels']:.2f} ms ({times['processor'] / times['exact_pixels']:.1f}x), "
            f"same bytes: {same}"
        )


if __name__ == "__main__":
    main()
