"""The assumption-sensitivity table on small hand-made score frames."""

import pandas as pd

from coralplan import tables
from coralplan.scoring import rescore

SETTINGS = ["Main", "Strict"]


def scores(n_fail: dict[str, int], n: int = 4) -> pd.DataFrame:
    """n episodes per reference group; the first n_fail[group] fail."""
    rows = []
    for prim in ("orbit", "patch", "survey"):
        for i in range(n):
            rows.append(dict(episode_id=f"{prim}{i}", reference_primitive=prim,
                             O=int(i >= n_fail.get(prim, 0))))  # fmt: skip
    return pd.DataFrame(rows)


ENTRIES = [
    {"name": "pull", "key": "tether.pull_n", "values": [0.0, 1.0, 3.0], "range": "0-3 N"},
    {"name": "arc", "key": "mapper.orbit.arc_deg", "values": [170.0, 180.0], "range": "r"},
]
LABELS = {"pull": ["0.0", "1.0", "3.0"], "arc": ["170.0", "180.0"]}
CURRENT = {"pull": 1.0, "arc": 180.0}


def cohorts():
    out = {}
    # pull decides patch (0, 1, 3 of 4 fail: 75 points) and Strict overall
    for label, fails in zip(LABELS["pull"], [0, 1, 3], strict=True):
        out[("pull", label, "Main")] = scores({"patch": fails})
        out[("pull", label, "Strict")] = scores({"patch": fails, "survey": 4})
    # arc moves nothing beyond 10 points: one orbit of four is 25 points, none moves here
    for label in LABELS["arc"]:
        out[("arc", label, "Main")] = scores({"orbit": 1})
        out[("arc", label, "Strict")] = scores({"orbit": 1, "survey": 4})
    return out


def test_values_ranges_and_what_each_assumption_decides(tmp_path):
    table, long = rescore.assumptions_table(
        ENTRIES, cohorts(), LABELS, SETTINGS, "Main", CURRENT, decides_pp=10.0
    )
    assert table.columns == ["Assumption", "Value", "Orbit", "Patch", "Survey", "Overall",
                             "Overall Strict"]  # fmt: skip
    rows = [r for r in table.rows if isinstance(r, tables.Row)]
    pull = [r.cells for r in rows if r.cells[0] == "pull"]
    assert [c[1] for c in pull[:3]] == ["0", "1 (config)", "3"]
    assert pull[2][3] == "25.0 (1/4)" and pull[2][5] == "75.0 (9/12)"
    # the range rows: patch 100 - 25 = 75 points, overall 25, Strict overall 25
    ranges = {r.cells[0]: r.cells for r in rows if r.cells[1].startswith("decides")}
    assert ranges["pull"][1] == "decides Patch, Overall, Overall Strict"
    assert ranges["pull"][2:] == ["0.0", "75.0 *", "0.0", "25.0 *", "25.0 *"]
    assert ranges["arc"][1] == "decides nothing"
    assert "pull (Patch, Overall, Overall Strict)" in table.notes[0]
    titles = [r.title for r in table.rows if isinstance(r, tables.Section)]
    assert titles[0] == "pull: sim.tether.pull_n; range: 0-3 N"
    assert titles[-1].startswith("Range across values")
    # long form: one row per assumption, value, setting and group
    assert len(long) == (3 + 2) * 2 * 4
    sel = long[(long["assumption"] == "pull") & (long["value"] == "1.0")]
    assert sel["config_value"].all()
    assert tables.write_table(tmp_path / "assumptions", table, {"config_hash": "x"})


def test_a_larger_threshold_decides_less():
    table, _ = rescore.assumptions_table(
        ENTRIES, cohorts(), LABELS, SETTINGS, "Main", CURRENT, decides_pp=30.0
    )
    ranges = {r.cells[0]: r.cells[1] for r in table.rows
              if isinstance(r, tables.Row) and r.cells[1].startswith("decides")}  # fmt: skip
    assert ranges == {"pull": "decides Patch", "arc": "decides nothing"}


def test_known_answer_caption_spec_long_form_and_the_threshold_edge():
    # pull moves patch (0, 1, 3 of 4 fail) at Main and survey (4, 2, 0 of 4) at Strict
    # only; arc moves orbit by one of four (25 points). At decides_pp = 25 a range of
    # exactly 25 points decides nothing and carries no star: "over" is strict.
    out = {}
    for label, fails, strict_fails in zip(LABELS["pull"], [0, 1, 3], [4, 2, 0], strict=True):
        out[("pull", label, "Main")] = scores({"patch": fails})
        out[("pull", label, "Strict")] = scores({"patch": fails, "survey": strict_fails})
    for label, fails in zip(LABELS["arc"], [2, 1], strict=True):
        out[("arc", label, "Main")] = scores({"orbit": fails})
        out[("arc", label, "Strict")] = scores({"orbit": fails})
    table, long = rescore.assumptions_table(
        ENTRIES, out, LABELS, SETTINGS, "Main", CURRENT, decides_pp=25.0
    )
    assert table.name == "assumptions"
    assert table.caption == (
        "Assumption sensitivity (beyond the paper): executor-only observation completion "
        "(every episode executes its reference primitive) when one assumed sim value is "
        "set across its plausible range, the rest as configured. Groups at the Main "
        "setting (Table II); the overall completion at the other acceptance settings "
        "(Table III). The last section gives each assumption's range across its values "
        "in percentage points; * marks a range over 25 points: that "
        "assumption decides the number."
    )
    assert table.colspec == "@{}llccccc@{}"
    ranges = {r.cells[0]: r.cells[1:] for r in table.rows
              if isinstance(r, tables.Row) and r.cells[1].startswith("decides")}  # fmt: skip
    # pull: patch 75 at Main; overall at Main 25 (the edge); Strict overall
    # (12 - 4, 12 - 3, 12 - 3 of 12 complete: 8, 9, 9) 8.3.
    assert ranges["pull"] == ["decides Patch", "0.0", "75.0 *", "0.0", "25.0", "8.3"]
    assert ranges["arc"] == ["decides nothing", "25.0", "0.0", "0.0", "8.3", "8.3"]
    assert table.notes == [
        "Decides Table II (a group at the main setting) or Table III (overall at a "
        "setting): pull (Patch)"
    ]
    assert list(long.columns) == [
        "assumption", "key", "value", "config_value", "setting", "group", "n", "n_O"
    ]  # fmt: skip
    assert set(long.loc[long["assumption"] == "pull", "key"]) == {"sim.tether.pull_n"}
    assert long.groupby(["assumption", "value"])["config_value"].first().to_dict() == {
        ("arc", "170.0"): False, ("arc", "180.0"): True,
        ("pull", "0.0"): False, ("pull", "1.0"): True, ("pull", "3.0"): False,
    }  # fmt: skip
    strict = long[(long["assumption"] == "pull") & (long["setting"] == "Strict")]
    assert strict.loc[strict["group"] == "Survey", "n_O"].tolist() == [0, 2, 4]


def test_two_deciding_assumptions_are_listed_in_order_and_none_says_so():
    out = {}
    for label, fails in zip(LABELS["pull"], [0, 1, 3], strict=True):
        for setting in SETTINGS:
            out[("pull", label, setting)] = scores({"patch": fails})
    for label, fails in zip(LABELS["arc"], [1, 0], strict=True):
        for setting in SETTINGS:
            out[("arc", label, setting)] = scores({"orbit": fails}, n=1)
    table, _ = rescore.assumptions_table(
        ENTRIES, out, LABELS, SETTINGS, "Main", CURRENT, decides_pp=10.0
    )
    # arc's groups hold one episode each: a rate of 0 or 100 per group (n = 1 counts).
    assert table.notes[0].endswith(
        "setting): pull (Patch, Overall, Overall Strict); arc (Orbit, Overall, Overall Strict)"
    )
    table, _ = rescore.assumptions_table(
        ENTRIES, out, LABELS, SETTINGS, "Main", CURRENT, decides_pp=200.0
    )
    assert table.notes[0].endswith("setting): none (no range over 200 points)")
