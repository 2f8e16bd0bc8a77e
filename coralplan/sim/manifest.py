"""The factorial episode manifest (paper, "Execution Trial Matrix").

targets x turbidity x lighting x reference primitives (4 x 4 x 3 x 3 = 144 by
default), ordered and grouped by reference primitive, each with the manifest
task text of its reference primitive (`resources/sim/task_texts.yaml`). The
reference primitive is never shown to the planner, only the task text and the
on-board frame.

Plus `unlabelled.count` recordings outside the design (ids `U1`, `U2`, ...):
same loop, conditions drawn with `sim.seed`, the `unlabelled` task text, no
reference primitive and `labelled = false`; analyses exclude and list them.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
import yaml

from coralplan import vocab
from coralplan.paths import REPO_ROOT
from coralplan.sim import optics

COLUMNS = [
    "episode_id",
    "index",
    "target",
    "turbidity",
    "lighting",
    "reference_primitive",
    "task_text",
    "labelled",
    "seed",
]


@functools.cache
def _load_texts(path: str) -> dict[str, str]:
    with open(path, encoding="utf-8") as fh:
        return yaml.safe_load(fh)


def task_texts(sim: dict[str, Any]) -> dict[str, str]:
    path = Path(sim["task_texts"])
    path = path if path.is_absolute() else REPO_ROOT / path
    texts = _load_texts(str(path))
    missing = [p for p in [*sim["primitives"], "unlabelled"] if p not in texts]
    if missing:
        raise KeyError(f"{path}: no task text for {missing}")
    return texts


def check_levels(sim: dict[str, Any]) -> None:
    """Clear errors for suite levels that name nothing."""
    checks = (
        ("turbidity", optics.TURBIDITY_LEVELS),
        ("lighting", optics.LIGHTING_LEVELS),
        ("primitives", vocab.SUPPORTED_PRIMITIVES),
        ("targets", tuple(sim["layout"]["targets"])),
    )
    for key, known in checks:
        bad = [v for v in sim[key] if v not in known]
        if bad:
            raise KeyError(f"config key 'sim.{key}': unknown {bad}; expected among {list(known)}")


def episode_id(target: str, turbidity: str, lighting: str, primitive: str) -> str:
    return f"{target}-{turbidity}-{lighting}-{primitive}"


def build_manifest(sim: dict[str, Any]) -> pd.DataFrame:
    check_levels(sim)
    texts = task_texts(sim)
    rows = []
    order = [p for p in vocab.SUPPORTED_PRIMITIVES if p in sim["primitives"]]
    for prim in order:
        for tgt in sim["targets"]:
            for turb in sim["turbidity"]:
                for light in sim["lighting"]:
                    rows.append(
                        dict(
                            episode_id=episode_id(tgt, turb, light, prim),
                            target=tgt,
                            turbidity=turb,
                            lighting=light,
                            reference_primitive=prim,
                            task_text=texts[prim],
                            labelled=True,
                        )
                    )
    rng = np.random.default_rng([sim["seed"], 1])
    for i in range(sim["unlabelled"]["count"]):
        rows.append(
            dict(
                episode_id=f"U{i + 1}",
                target=str(rng.choice(sim["targets"])),
                turbidity=str(rng.choice(sim["turbidity"])),
                lighting=str(rng.choice(sim["lighting"])),
                reference_primitive=None,
                task_text=texts["unlabelled"],
                labelled=False,
            )
        )
    df = pd.DataFrame(rows)
    df.insert(1, "index", np.arange(len(df), dtype=np.int32))
    df["seed"] = [
        int(np.random.default_rng([sim["seed"], 2, i]).integers(2**31)) for i in df["index"]
    ]
    return df[COLUMNS]


def episode_ids(sim: dict[str, Any]) -> list[str]:
    return build_manifest(sim)["episode_id"].tolist()


def manifest_row(sim: dict[str, Any], eid: str) -> dict[str, Any]:
    df = build_manifest(sim)
    sel = df[df["episode_id"] == eid]
    if sel.empty:
        raise KeyError(f"episode {eid!r} is not in the manifest of this config")
    return sel.iloc[0].to_dict()
