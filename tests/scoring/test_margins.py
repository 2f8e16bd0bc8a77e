"""The execution-margins table on small synthetic logs (every measure set by hand)."""

import json

import numpy as np
import pandas as pd
import pytest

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
