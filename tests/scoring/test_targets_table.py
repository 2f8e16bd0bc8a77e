"""Completion per target, turbidity and lighting level (execution_targets.*), on small
hand-made score frames."""

import itertools

import pandas as pd
import pytest

from coralplan import tables
from coralplan.scoring import rescore

ORDERS = {
    "target": ["T1", "T2"],
    "turbidity": ["clear", "low", "medium", "high"],
    "lighting": ["ambient", "lamps"],
}


def scores(fail) -> pd.DataFrame:
    """Every target x turbidity x lighting x primitive; O = 0 where fail(row)."""
    rows = []
    for tgt, turb, light, prim in itertools.product(
        ORDERS["target"], ORDERS["turbidity"], ORDERS["lighting"], ["orbit", "patch", "survey"]
    ):
        row = dict(episode_id=f"{tgt}-{turb}-{light}-{prim}", target=tgt, turbidity=turb,
                   lighting=light, reference_primitive=prim)  # fmt: skip
        row["O"] = int(not fail(row))
        rows.append(row)
    return pd.DataFrame(rows).sample(frac=1.0, random_state=0)  # any row order


def test_per_level_counts_config_order_and_executor_first(tmp_path):
    # executor-only: T2 patch always fails; planner: every high-turbidity episode fails
    ref = scores(lambda r: r["target"] == "T2" and r["reference_primitive"] == "patch")
    planner = scores(lambda r: r["turbidity"] == "high")
    table = rescore.targets_table(
        [("seed_42", "adapter", planner), ("reference", "reference", ref)], ORDERS
    )
    assert table.columns[2] == "Executor only (reference): Orbit"
    assert table.columns[6] == "Planner seed_42: Orbit"
    rows = {r.cells[0]: r.cells for r in table.rows if isinstance(r, tables.Row)}
    # T2: 8 episodes per group; executor-only patch 0/8, planner loses its 2 high ones
    assert rows["T2"][1] == "24"
    assert rows["T2"][2:6] == ["8/8", "0/8", "8/8", "66.7 (16/24)"]
    assert rows["T2"][6:10] == ["6/8", "6/8", "6/8", "75.0 (18/24)"]
    assert rows["high"][6:10] == ["0/4", "0/4", "0/4", "0.0 (0/12)"]
    assert rows["All"][5] == "83.3 (40/48)"
    # sections and levels follow the config, not the alphabet
    order = [r.title if isinstance(r, tables.Section) else r.cells[0] for r in table.rows]
    assert order == ["By target", "T1", "T2", "By turbidity", "clear", "low", "medium", "high",
                     "By lighting", "ambient", "lamps", "All episodes", "All"]  # fmt: skip
    paths = tables.write_table(tmp_path / "execution_targets", table, {"config_hash": "x"})
    tex = paths[0].read_text()
    assert r"\multicolumn{4}{c}{Executor only (reference)}" in tex
    assert r"\cmidrule(lr){3-6}\cmidrule(lr){7-10}" in tex
    assert r"\multicolumn{4}{c}{Planner seed\_42}" in tex
    csv = pd.read_csv(paths[2], comment="#")
    assert list(csv["section"].unique()) == [
        "By target",
        "By turbidity",
        "By lighting",
        "All episodes",
    ]


def test_cohorts_must_hold_the_same_episodes():
    ref = scores(lambda r: False)
    with pytest.raises(ValueError, match="other episodes"):
        rescore.targets_table(
            [("reference", "reference", ref), ("p", "adapter", ref.iloc[1:])], ORDERS
        )
    with pytest.raises(ValueError, match="no cohort"):
        rescore.targets_table([], ORDERS)
