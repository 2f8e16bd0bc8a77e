"""The execution-margins table on small synthetic logs (every measure set by hand)."""

import json
import warnings

import numpy as np
import pandas as pd
import pytest

from coralplan import tables
from coralplan.scoring import rescore
from coralplan.scoring.__main__ import main
from tests.sim.simcfg import config
from tests.sim.synthlogs import synthetic_log


@pytest.fixture()
def logs(tmp_path):
    lin = np.linspace
    d_patch = np.r_[np.full(16, 0.30), np.full(4, 0.335)]  # 0.035 m off in 4 of 20 frames
    specs = [
        ("O1", "orbit", "orbit", {"azimuth_deg": lin(0, 140, 20)}),
        ("O2", "orbit", "orbit", {"azimuth_deg": lin(0, 170, 20), "kept": 15}),
        ("O3", "orbit", "patch", {}),  # a mismatch: scored by its executed primitive
        ("P1", "patch", "patch", {"distance_m": d_patch}),
        ("S1", "survey", "survey", {"survey_s_m": lin(0, 3.65, 20)}),
        ("U1", None, "survey", {"survey_s_m": lin(0, 1, 20)}),  # unlabelled: excluded
    ]
    paths = [synthetic_log(tmp_path / f"a-{e}.parquet", e, r, x, planner="a", **kw)
             for e, r, x, kw in specs]  # fmt: skip
    paths.append(synthetic_log(tmp_path / "b-O1.parquet", "O1", "orbit", "orbit", planner="b",
                               azimuth_deg=lin(0, 180, 20)))  # fmt: skip
    return paths


def _row(frame, group, measure, setting="Main"):
    sel = frame[(frame.group == group) & (frame.measure == measure) & (frame.setting == setting)]
    assert len(sel) == 1, (group, measure, setting)
    return sel.iloc[0]


def test_margins_count_passes_and_near_misses(logs):
    scoring = config()["scoring"]
    eps, _ = rescore.split_labelled(rescore.load_episode(p) for p in logs[:-1])
    m = rescore.margins(eps, scoring, "a")
    assert list(m.columns) == rescore.MARGIN_COLUMNS and set(m.cohort) == {"a"}
    spans = m[(m.group == "Survey") & (m.measure == "survey span (m)")]
    assert list(spans.setting) == ["Main", "Mild", "Medium", "Strict"]  # loosest first
    k = _row(m, "Orbit", "K")
    assert (k.n, k["min"], k["max"], k.n_pass, k.n_within_10pct) == (3, 0.75, 1.0, 2, 1)
    orbit = _row(m, "Orbit", "orbit sweep (deg)")
    assert orbit.n == 2 and orbit["min"] == pytest.approx(140) and orbit["max"] == 170
    assert (orbit.n_pass, orbit.n_within_10pct, orbit.threshold) == (1, 1, ">= 150")
    # The orbit group's patch execution counts under patch hold, by executed primitive.
    assert _row(m, "Orbit", "patch hold at 0.05 m").n == 1
    hold = {
        s: _row(m, "Patch", f"patch hold at {tol} m", s)
        for s, tol in (("Main", 0.05), ("Mild", 0.04), ("Medium", 0.03), ("Strict", 0.02))
    }
    assert [hold[s]["median"] for s in hold] == pytest.approx([1.0, 1.0, 0.8, 0.8])
    assert [hold[s].n_pass for s in hold] == [1, 1, 0, 0]
    assert [hold[s].n_within_10pct for s in hold] == [0, 0, 0, 0]
    span = {s: _row(m, "Survey", "survey span (m)", s) for s in ("Main", "Mild", "Strict")}
    assert span["Main"]["max"] == pytest.approx(3.65)
    assert [span[s].n_pass for s in span] == [1, 0, 0]
    assert [span[s].n_within_10pct for s in span] == [1, 1, 1]
    assert span["Main"].threshold == "> 3.5"
    overall = _row(m, "Overall", "K")
    assert overall.n == 5  # the unlabelled recording is not in any group
    # A group with no episode executing a measure's primitive: n = 0, no numbers.
    empty = _row(m, "Survey", "orbit sweep (deg)")
    assert empty.n == 0 and np.isnan(empty["median"]) and empty.n_pass == 0


def test_margins_command_writes_one_table_for_every_cohort(logs, tmp_path):
    cfg = config()
    stem = tmp_path / "out" / "execution_margins"
    main(["table-margins", "--config-json", json.dumps(cfg), "--stem", str(stem),
          "--planners", "a", "b", "--logs", *map(str, logs)])  # fmt: skip
    table = pd.read_csv(f"{stem}.csv", comment="#")
    assert list(table["Cohort"].unique()) == ["a", "b"]
    b = table[(table.Cohort == "b") & (table.Measure == "orbit sweep (deg)")]
    assert b.set_index("Reference").loc["Orbit", "Median"] == "180.0"
    assert b.set_index("Reference").loc["Orbit", "Pass"] == 1
    md = (stem.with_suffix(".md")).read_text()
    assert "Within 10%" in md and "| b | Orbit | orbit sweep (deg) |" in md
    with pytest.raises(ValueError, match="not one of --planners"):
        main(["table-margins", "--config-json", json.dumps(cfg), "--stem", str(stem),
              "--planners", "a", "--logs", *map(str, logs)])  # fmt: skip


def test_margin_row_boundaries_of_pass_and_within_10pct():
    """`>=` passes a measure equal to its threshold, `>` (the survey's strict span) does
    not; "within 10 %" is |m - theta| <= 0.1 theta, its edge included (165 and 135 deg
    lie exactly 15 deg from 150)."""
    values = [135.0, 150.0, 165.0, 170.0]
    row = rescore._margin_row("a", "Orbit", "orbit sweep (deg)", "Main", ">=", 150.0, values)
    assert row == dict(
        cohort="a", group="Orbit", measure="orbit sweep (deg)", setting="Main",
        threshold=">= 150", n=4, min=135.0, median=157.5, max=170.0, n_pass=3,
        n_within_10pct=3,
    )  # fmt: skip
    assert list(row) == rescore.MARGIN_COLUMNS
    strict = rescore._margin_row("a", "Survey", "survey span (m)", "Strict", ">", 4.0,
                                 [3.5, 4.0, 4.0, 4.5])  # fmt: skip
    assert (strict["threshold"], strict["n_pass"], strict["n_within_10pct"]) == ("> 4", 1, 2)
    assert strict["median"] == 4.0


def test_margin_row_of_no_episode_has_no_numbers_and_no_warning():
    """A group where no episode executed the measure's primitive: n = 0, NaN min, median
    and max (set, not computed: numpy warns on the median of nothing)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        row = rescore._margin_row("a", "Patch", "orbit sweep (deg)", "Main", ">=", 150.0, [])
    assert (row["n"], row["n_pass"], row["n_within_10pct"]) == (0, 0, 0)
    assert all(np.isnan(row[c]) for c in ("min", "median", "max"))


def test_margins_pass_a_measure_equal_to_its_threshold(tmp_path):
    """K = 0.8 (16 of 20 frames kept) and a patch hold of 0.8 (4 of 20 frames 6 cm off)
    meet K >= 0.8 and rho_p = 0.80 at Main; every row names its threshold."""
    d = np.r_[np.full(16, 0.30), np.full(4, 0.36)]
    path = synthetic_log(tmp_path / "P1.parquet", "P1", "patch", "patch", kept=16, distance_m=d)
    m = rescore.margins([rescore.load_episode(path)], config()["scoring"], "a")
    assert list(m.group.unique()) == ["Patch", "Overall"]
    k = _row(m, "Patch", "K")
    assert (k.threshold, k.n, k["median"], k.n_pass, k.n_within_10pct) == (">= 0.8", 1, 0.8, 1, 1)
    hold = _row(m, "Patch", "patch hold at 0.05 m")
    assert (hold.threshold, hold["median"], hold.n_pass) == (">= 0.8", 0.8, 1)
    thresholds = m[m.group == "Patch"].set_index(["measure", "setting"]).threshold
    assert thresholds.to_dict() == {
        ("K", "Main"): ">= 0.8",
        ("orbit sweep (deg)", "Main"): ">= 150",
        ("patch hold at 0.05 m", "Main"): ">= 0.8",
        ("patch hold at 0.04 m", "Mild"): ">= 0.9",
        ("patch hold at 0.03 m", "Medium"): ">= 0.9",
        ("patch hold at 0.02 m", "Strict"): ">= 0.95",
        ("survey span (m)", "Main"): "> 3.5",
        ("survey span (m)", "Mild"): "> 3.7",
        ("survey span (m)", "Medium"): "> 3.8",
        ("survey span (m)", "Strict"): "> 4",
    }


def _margins_frame() -> pd.DataFrame:
    rows = [
        ("a", "Orbit", "K", "Main", ">= 0.8", 3, 0.75, 0.95, 1.0, 2, 1),
        ("a", "Orbit", "orbit sweep (deg)", "Main", ">= 150", 2, 140.04, 155.55, 171.06, 1, 1),
        ("a", "Orbit", "patch hold at 0.05 m", "Main", ">= 0.8", 1, 0.8125, 0.8125, 0.8125, 1, 0),
        ("a", "Survey", "survey span (m)", "Strict", "> 4", 0, np.nan, np.nan, np.nan, 0, 0),
        ("b", "Survey", "K", "Main", ">= 0.8", 2, 0.8, 0.85, 0.9, 2, 1),
    ]
    return pd.DataFrame(rows, columns=rescore.MARGIN_COLUMNS)


def test_margins_table_prints_every_cell_and_rules_between_groups():
    """Digits per measure (K and spans in m: 3, orbit degrees: 1, patch hold: 3), "--"
    for a measure with no episode, and a rule above each new (cohort, group)."""
    table = rescore.margins_table(_margins_frame())
    assert table.name == "execution_margins"
    assert [r.cells for r in table.rows] == [
        ["a", "Orbit", "K", "Main", ">= 0.8", "3", "0.750", "0.950", "1.000", "2", "1"],
        ["a", "Orbit", "orbit sweep (deg)", "Main", ">= 150", "2", "140.0", "155.6", "171.1",
         "1", "1"],
        ["a", "Orbit", "patch hold at 0.05 m", "Main", ">= 0.8", "1", "0.813", "0.813", "0.813",
         "1", "0"],
        ["a", "Survey", "survey span (m)", "Strict", "> 4", "0", "--", "--", "--", "0", "0"],
        ["b", "Survey", "K", "Main", ">= 0.8", "2", "0.800", "0.850", "0.900", "2", "1"],
    ]  # fmt: skip
    tex = tables.render_tex(table, {}).splitlines()
    assert tex[:9] == [
        r"\begin{table}[t]",
        r"\centering",
        r"\caption{Execution margins per cohort (planner) and reference group: minimum, median "
        r"and maximum of each measure, how many episodes pass its threshold and how many lie "
        r"within 10 percent of it ($|m - \theta| \le 0.1\,\theta$). K is taken over every "
        r"labelled episode of the group; each coverage measure over the episodes that executed "
        r"that primitive (n), the patch hold ratio at each setting's tolerance against its "
        r"$\rho_p$, the survey span against its $L_s$ (strict).}",
        r"\label{tab:execution_margins}",
        r"\footnotesize",
        r"\begin{tabular}{@{}lllllcccccc@{}}",
        r"\toprule",
        r"Cohort & Reference & Measure & Setting & Threshold & n & Min & Median & Max & Pass & "
        r"Within 10\% \\",
        r"\midrule",
    ]
    body = [line.split(" & ")[:3] for line in tex[9:-3]]
    assert body == [
        ["a", "Orbit", "K"],
        ["a", "Orbit", "orbit sweep (deg)"],
        ["a", "Orbit", "patch hold at 0.05 m"],
        [r"\midrule"],
        ["a", "Survey", "survey span (m)"],
        [r"\midrule"],
        ["b", "Survey", "K"],
    ]
