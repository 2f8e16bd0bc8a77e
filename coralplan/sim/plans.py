"""Plans of a simulated cohort, one row per manifest episode (`PLAN_COLUMNS`).

A model planner's plans come from `run_planner` (every initial frame and task
text through `planner.predict`, then parsed). A `reference` planner (an entry of
`sim.planners` with `kind: reference`, the executor-only cohort) never looks at
the frame or the task text: every labelled episode executes its manifest
reference primitive, so its episodes measure the executor (mapper, controller,
vehicle, tank) apart from selection. Its plan rows have a model's columns:
primitive = the reference, accepted and executable, `raw_text` saying that it is
the reference (no model text exists), view/priority/task_type empty, `n_fields`
1 (only the primitive is given). An unlabelled recording has no reference: its
plan is not accepted and not executable (the vehicle station-keeps), and it is
excluded from every analysis like the other cohorts' unlabelled recordings.
"""

from __future__ import annotations

from pathlib import Path

import cv2
import pandas as pd

from coralplan import vocab
from coralplan.planner.parser import parse_plan

KIND = "reference"
PLAN_COLUMNS = [
    "episode_id", "raw_text", "accepted", "n_fields", "primitive", "view", "priority",
    "task_type", "executable",
]  # fmt: skip


def reference_raw_text(primitive: str | None) -> str:
    if primitive is None:
        return "reference primitive: none (unlabelled recording; executor-only cohort)"
    return f"reference primitive: {primitive} (executor-only cohort; no planner output)"


def reference_plans(manifest: pd.DataFrame) -> pd.DataFrame:
    """One plan row per manifest episode that executes its reference primitive."""
    missing = [c for c in ("episode_id", "reference_primitive") if c not in manifest]
    if missing:
        raise KeyError(f"manifest has no column(s) {missing}; the reference planner needs them")
    rows = []
    for eid, ref in zip(manifest["episode_id"], manifest["reference_primitive"], strict=True):
        ref = None if ref is None or (isinstance(ref, float) and ref != ref) else str(ref)
        if ref is not None and ref not in vocab.SUPPORTED_PRIMITIVES:
            raise ValueError(
                f"episode {eid!r}: reference primitive {ref!r} has no motion "
                f"(supported: {', '.join(vocab.SUPPORTED_PRIMITIVES)})"
            )
        given = ref is not None
        rows.append(
            dict(episode_id=str(eid), raw_text=reference_raw_text(ref), accepted=given,
                 n_fields=int(given), primitive=ref, view=None, priority=None, task_type=None,
                 executable=given)
        )  # fmt: skip
    return pd.DataFrame(rows, columns=PLAN_COLUMNS)


def read_frame(path: str | Path):
    img = cv2.imread(str(path), cv2.IMREAD_COLOR)
    if img is None:
        raise FileNotFoundError(f"initial frame {path} is missing or unreadable")
    return img[..., ::-1].copy()


def run_planner(planner, manifest, frames_dir: str | Path):
    """Predict and parse a plan for every episode; returns the plans DataFrame."""
    images = [read_frame(Path(frames_dir) / f"{e}.png") for e in manifest["episode_id"]]
    texts = list(manifest["task_text"])
    raw = planner.predict(images, texts)
    if len(raw) != len(texts):
        raise ValueError(f"planner returned {len(raw)} answers for {len(texts)} episodes")
    rows = []
    for eid, text in zip(manifest["episode_id"], raw, strict=True):
        p = parse_plan(text)
        rows.append(
            dict(episode_id=eid, raw_text=str(text), accepted=bool(p.accepted),
                 n_fields=int(p.n_fields), primitive=p.primitive, view=p.view,
                 priority=p.priority, task_type=p.task_type, executable=bool(p.executable))
        )  # fmt: skip
    return pd.DataFrame(rows)
