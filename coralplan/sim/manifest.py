"""The factorial episode manifest (paper, "Execution Trial Matrix").

targets x turbidity x lighting x reference primitives (4 x 4 x 3 x 3 = 144 by
default), ordered and grouped by reference primitive, each with a task text
drawn, seeded by `sim.seed` and the episode's index, from the operator phrasings
of its reference primitive (`resources/sim/task_texts.yaml`, `draw_task_text`).
The reference primitive is never shown to the planner, only the task text and
the on-board frame.

Plus `unlabelled.count` recordings outside the design (ids `U1`, `U2`, ...):
same loop, conditions drawn with `sim.seed`, an `unlabelled` task text, no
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
from coralplan.layout import REPO_ROOT
from coralplan.world import optics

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


TASK_TEXTS = "resources/sim/task_texts.yaml"


@functools.cache
def _load_texts(path: str) -> dict[str, tuple[str, ...]]:
    with open(path, encoding="utf-8") as fh:
        raw = yaml.safe_load(fh)
    out = {}
    for key, texts in raw.items():
        if not isinstance(texts, list) or not texts or not all(isinstance(t, str) for t in texts):
            raise ValueError(f"{path}: '{key}' must be a non-empty list of phrasings")
        out[key] = tuple(texts)
    return out


def task_texts(sim: dict[str, Any], needed=None) -> dict[str, tuple[str, ...]]:
    """Operator phrasings per reference primitive (and 'unlabelled') of `sim.task_texts`."""
    path = Path(sim.get("task_texts", TASK_TEXTS))
    path = path if path.is_absolute() else REPO_ROOT / path
    texts = _load_texts(str(path))
    needed = [*sim["primitives"], "unlabelled"] if needed is None else needed
    missing = [p for p in needed if p not in texts]
    if missing:
        raise KeyError(f"{path}: no task text for {missing}")
    return texts


def draw_task_text(texts: dict[str, tuple[str, ...]], key: str, seed: list[int]) -> str:
    """One phrasing of `key`, drawn with the seed sequence `seed` (an episode's or pair's)."""
    options = texts[key]
    return options[int(np.random.default_rng([*seed, 3]).integers(len(options)))]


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
    # Texts are drawn below from each episode's index, so they do not depend on the order
    # of the draws; the placeholder keeps the row's key.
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
                            task_text=prim,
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
                task_text="unlabelled",
                labelled=False,
            )
        )
    df = pd.DataFrame(rows)
    df.insert(1, "index", np.arange(len(df), dtype=np.int32))
    df["seed"] = [
        int(np.random.default_rng([sim["seed"], 2, i]).integers(2**31)) for i in df["index"]
    ]
    df["task_text"] = [
        draw_task_text(texts, key, [sim["seed"], int(i)])
        for key, i in zip(df["task_text"], df["index"], strict=True)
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
