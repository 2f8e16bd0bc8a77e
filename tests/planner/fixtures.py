"""Small synthetic planner records (random PNGs + split Parquets) for tests and benchmarks.

The instruction names the primitive through one of a few phrasings and the
image carries a primitive-dependent tint, so both modalities hold signal.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from PIL import Image

from coralplan import vocab
from coralplan.io import write_parquet

PHRASES = {
    "orbit": ["Inspect the colony from multiple sides.", "Circle around this coral."],
    "patch": ["Take a close look at the surface.", "Hover near the colony and check it."],
    "survey": ["Map the reef area along a transect.", "Survey the surrounding reef."],
    "top_view": ["Look at the colony from above.", "Get an overhead view of the coral."],
}
PLANS = {
    "orbit": ("oblique", "medium", "reconstruction"),
    "patch": ("close_up", "high", "condition_assessment"),
    "survey": ("wide", "low", "area_mapping"),
    "top_view": ("nadir", "medium", "structure_inspection"),
}
TINTS = {
    "orbit": (200, 60, 60),
    "patch": (60, 200, 60),
    "survey": (60, 60, 200),
    "top_view": (200, 200, 60),
}


def make_records(root: Path, n: int, prefix: str, source: str, seed: int, size: int = 112):
    rng = np.random.default_rng(seed)
    rows = []
    (root / "images").mkdir(parents=True, exist_ok=True)
    prims = list(vocab.PRIMITIVES)
    for i in range(n):
        prim = prims[int(rng.integers(len(prims)))]
        rid = f"{prefix}-{i:05d}"
        noise = rng.integers(0, 80, (size, size, 3))
        img = np.clip(noise + np.array(TINTS[prim]) * 0.7, 0, 255).astype(np.uint8)
        Image.fromarray(img).save(root / "images" / f"{rid}.png")
        view, priority, task = PLANS[prim]
        if rng.random() < 0.2:  # some plan noise so slots are not a function of the primitive
            priority = vocab.values("priority")[int(rng.integers(3))]
        rows.append(
            {
                "record_id": rid,
                "image": f"images/{rid}.png",
                "health": vocab.HEALTH[int(rng.integers(4))],
                "instruction": PHRASES[prim][int(rng.integers(2))],
                "primitive": prim,
                "view": view,
                "priority": priority,
                "task_type": task,
                "source": source,
                "complete": True,
                "target": None,
                "growth_form": None,
                "scene": None,
            }
        )
    return pd.DataFrame(rows)


def make_splits(root: Path, sizes: dict[str, int] | None = None, size: int = 112) -> Path:
    """Write `<root>/splits/{train,val,test,wild,physical}.parquet`; images under root."""
    sizes = sizes or {"train": 48, "val": 8, "test": 16, "wild": 12, "physical": 8}
    source = {"wild": "wild", "physical": "physical_target"}
    for k, (split, n) in enumerate(sizes.items()):
        frame = make_records(
            root, n, split, source.get(split, "synthetic"), seed=100 + k, size=size
        )
        frame["split"] = split
        write_parquet(root / "splits" / f"{split}.parquet", frame)
    return root / "splits"
