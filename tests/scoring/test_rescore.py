"""Rescoring of frozen sim logs: same numbers as metrics.score_episode, tables written."""

import dataclasses

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from coralplan import io, tables
from coralplan.scoring import metrics, rescore
from coralplan.sim import manifest
from coralplan.sim.episode import PoolSim, log_table, run_episode
from tests.sim.simcfg import config
from tests.sim.synthlogs import synthetic_log


def _logs(tmp_path):
    cfg = config(ci=True)
    pool = PoolSim(cfg["sim"])
    paths = []
    try:
        for row in manifest.build_manifest(cfg["sim"]).to_dict("records"):
            prim = row["reference_primitive"] if row["labelled"] else "survey"
            plan = dict(raw_text="", primitive=prim, view=None, priority=None, task_type=None,
                        accepted=True, n_fields=3, executable=True)  # fmt: skip
            df, meta = run_episode(pool, row, plan, "fake")
            paths.append(tmp_path / f"{row['episode_id']}.parquet")
            io.write_parquet(paths[-1], log_table(df), metadata={"episode": meta})
    finally:
        pool.close()
    return cfg, paths


def test_cached_scores_equal_score_episode_and_tables(tmp_path):
    cfg, paths = _logs(tmp_path)
    frozen = {p: (p.read_bytes(), p.stat().st_mtime_ns) for p in paths}
    eps = [rescore.load_episode(p) for p in paths]
    labelled, unlabelled = rescore.split_labelled(eps)
    assert [e.meta["episode_id"] for e in unlabelled] == ["U1"]
    for setting in cfg["scoring"]["settings"]:
        crit = metrics.Criteria.from_config(cfg["scoring"], setting)
        for ep, path in zip(eps, paths, strict=True):
            if not ep.meta["labelled"]:
                continue
            ref = metrics.score_episode(io.read_parquet(path), ep.meta, crit)
            got = rescore.score_cached(ep, crit)
            assert {k: got[k] for k in ref} == ref
    scores = rescore.score_all(labelled, metrics.Criteria.from_config(cfg["scoring"]))
    assert list(scores.columns) == rescore.SCORE_COLUMNS
    assert list(scores["reference_primitive"]) == ["orbit", "patch", "survey"]
    table = rescore.execution_table(scores)
    labels = [r.cells[0] for r in table.rows]
    assert labels == ["Orbit", "Patch", "Survey", "Overall"]
    counts = rescore.counts_frame(scores)
    assert counts.set_index("group").loc["Overall", "n"] == 3
    grid, sweep = rescore.grids(labelled, cfg["scoring"], cfg["sim"]["sensitivity"])
    assert set(grid["parameter"]) == {
        "patch_min_fraction",
        "patch_tolerance_m",
        "survey_min_span_m",
    }
    # Orbit completions can only fall as the sweep threshold rises.
    orb = sweep[sweep["group"] == "Orbit"].sort_values("orbit_min_span_deg")["n_O"]
    assert orb.is_monotonic_decreasing
    # Logs are read, never rewritten: same bytes, same modification time, no new file.
    assert {p: (p.read_bytes(), p.stat().st_mtime_ns) for p in paths} == frozen
    assert sorted(tmp_path.iterdir()) == sorted(paths)


def test_reference_table_says_executor_only():
    scores = pd.DataFrame(
        {"reference_primitive": ["orbit", "patch"], "S": [1, 1], "O": [0, 1], "J": [0, 1],
         "K": [0.9, 1.0]}
    )  # fmt: skip
    ref = rescore.execution_table(scores, "exec_reference", "reference", kind="reference")
    assert ref.caption.startswith("Executor only (reference primitive)")
    plain = rescore.execution_table(scores, "exec", "coralplan_seed42", kind="adapter")
    assert "Executor only (reference primitive)" not in plain.caption


SETTINGS = {
    "Main": dict(patch_min_fraction=0.8, patch_tolerance_m=0.05, survey_min_span_m=3.5),
    "Strict": dict(patch_min_fraction=0.95, patch_tolerance_m=0.02, survey_min_span_m=4.0),
}


def test_sensitivity_table_prints_table_iii():
    """Table III's layout as the paper prints it (caption, header, thresholds with two
    decimals, 'k/n (rate%)'), and '0/0 (--%)' for a setting without episodes."""
    per_setting = {"Main": pd.DataFrame({"O": [1, 0, 1]}), "Strict": pd.DataFrame({"O": []})}
    table = rescore.sensitivity_table(per_setting, SETTINGS)
    assert [r.cells for r in table.rows] == [
        ["Main", "0.80", "0.05", "3.50", "2/3 (66.7%)"],
        ["Strict", "0.95", "0.02", "4.00", "0/0 (--%)"],
    ]
    assert tables.render_tex(table, {}).splitlines()[2:9] == [
        r"\caption{Observation completion under jointly tightened patch and survey criteria "
        r"on the same frozen episodes. Patch standoff remains 0.30 m; $\epsilon_p$ and $L_s$ "
        r"are in metres. Survey uses strict $>L_s$. The orbit criterion and target keeping "
        r"remain fixed.}",
        r"\label{tab:sensitivity}",
        r"\footnotesize",
        r"\begin{tabular}{@{}lcccc@{}}",
        r"\toprule",
        r"Setting & $\rho_p$ & $\epsilon_p$ & $L_s$ & Overall $O$ \\",
        r"\midrule",
    ]
    assert tables.render_md(table, {}).splitlines()[2] == (
        "| Setting | rho_p | epsilon_p | L_s | Overall O |"
    )


def _outcomes() -> pd.DataFrame:
    """Five scored episodes (no survey), consistent with the paper's definitions (O = 1
    iff K >= 0.8 and coverage passes; J = S*O): orbit (S, O) = (1,1), (1,0) (K fails),
    (0,1); patch (0,0) (non-executable), (1,1)."""
    return pd.DataFrame(
        {
            "episode_id": ["o1", "o2", "o3", "p1", "p2"],
            "reference_primitive": ["orbit", "orbit", "orbit", "patch", "patch"],
            "S": [1, 1, 0, 0, 1],
            "O": [1, 0, 1, 0, 1],
            "J": [1, 0, 0, 0, 1],
            "K": [1.0, 0.25, 1.0, 0.25, 1.0],
            "keeping_pass": [True, False, True, False, True],
            "coverage_pass": [True, True, True, False, True],
            "executable": [True, True, True, False, True],
        }
    )


def test_execution_table_prints_table_ii():
    """Table II's rates per reference group present and Overall: O, mean K, S, O|S=1 (the
    O rate among S = 1) and J in percent, J in bold, a rule above Overall; the paper's
    two-level header; the four-way counts in the note."""
    table = rescore.execution_table(_outcomes(), "exec_p", "p")
    assert table.columns == ["Reference", "Ep.", "Obs. compl.", "Target (mean K)",
                             "Select match", "O|S=1", "Joint success"]  # fmt: skip
    assert list(table.notes) == [
        "Four-way counts (S=1,O=1), (1,0), (0,1), (0,0): "
        "Orbit (1, 1, 1, 0); Patch (1, 0, 0, 1); Overall (2, 1, 1, 1)"
    ]
    tex = tables.render_tex(table, {}).splitlines()
    assert tex[2] == (
        r"\caption{Simulated outcomes grouped by reference primitive. Observation completion "
        r"ignores selection agreement; Joint requires both. $O\mid S=1$ is the "
        r"observation-completion rate among episodes with reference-matched selections. Mean "
        r"$K$ averages episode-level target-keeping scores; the executor-only columns are "
        r"measured on the primitives this planner selected. All rates are percentages. "
        r"Planner: p.}"
    )
    assert tex[3:] == [
        r"\label{tab:exec_p}",
        r"\footnotesize",
        r"\begin{tabular}{@{}lcccccc@{}}",
        r"\toprule",
        r" & & \multicolumn{2}{c}{Executor only} & \multicolumn{3}{c}{Semantic decomposition} \\",
        r"\cmidrule(lr){3-4}\cmidrule(lr){5-7}",
        r"Reference & Ep. & Obs. & Target & Select & $O\mid S=1$ & Joint \\",
        r" & & compl. & (mean $K$) & match & & success \\",
        r"\midrule",
        r"Orbit & 3 & 66.7 & 75.0 & 66.7 & 50.0 & \textbf{33.3} \\",
        r"Patch & 2 & 50.0 & 62.5 & 50.0 & 100.0 & \textbf{50.0} \\",
        r"\midrule",
        r"Overall & 5 & 60.0 & 70.0 & 60.0 & 66.7 & \textbf{40.0} \\",
        r"\bottomrule",
        r"\end{tabular}",
        r"\end{table}",
    ]
    md = tables.render_md(table, {}).splitlines()
    assert md[2] == (
        "| Reference | Ep. | Obs. compl. | Target (mean K) | Select match | O\\|S=1 "
        "| Joint success |"
    )


def test_execution_table_captions_by_cohort_kind():
    """The executor-only cohort's caption says why S is 100 and O|S=1 = J = O; no planner
    named, no 'Planner:' sentence; the default name is 'exec'."""
    ref = rescore.execution_table(_outcomes(), kind="reference")
    assert ref.name == "exec"
    assert ref.caption == (
        "Executor only (reference primitive): simulated outcomes grouped by reference "
        "primitive when every episode executes its reference primitive, so selection match "
        "is 100 by construction and $O\\mid S=1$ and Joint equal observation completion; "
        "observation completion and mean $K$ measure the executor (mapper, controller, "
        "vehicle, tank) apart from selection. Mean $K$ averages episode-level target-keeping "
        "scores. All rates are percentages."
    )
    named = rescore.execution_table(_outcomes(), planner="reference", kind="reference")
    assert named.caption == ref.caption + " Planner: reference."
    plain = rescore.execution_table(_outcomes())
    assert plain.caption.endswith("this planner selected. All rates are percentages.")


def test_counts_frame_known_answer():
    """The per-group counts behind Table II (sums of the episode verdicts)."""
    counts = rescore.counts_frame(_outcomes())
    expected = pd.DataFrame(
        {
            "group": ["Orbit", "Patch", "Overall"],
            "n": [3, 2, 5],
            "n_O": [2, 1, 3],
            "n_S": [2, 1, 3],
            "n_J": [1, 1, 2],
            "S1_O1": [1, 1, 2],
            "S1_O0": [1, 0, 1],
            "S0_O1": [1, 0, 1],
            "S0_O0": [0, 1, 1],
            "keeping_pass": [2, 1, 3],
            "coverage_pass": [3, 1, 4],
            "mean_K": [0.75, 0.625, 0.7],
            "n_non_executable": [0, 1, 1],
        }
    )
    pd.testing.assert_frame_equal(counts, expected, check_exact=True)


def test_group_counts_by_setting_known_answer():
    """One row per setting and reference group present (in the vocabulary's order), then
    Overall: episodes and observation completions."""
    main = _outcomes()
    strict = main.assign(O=[0, 0, 1, 0, 0])
    got = rescore.group_counts_by_setting({"Main": main, "Strict": strict})
    expected = pd.DataFrame(
        {
            "setting": ["Main"] * 3 + ["Strict"] * 3,
            "group": ["Orbit", "Patch", "Overall"] * 2,
            "n": [3, 2, 5, 3, 2, 5],
            "n_O": [2, 1, 3, 1, 0, 1],
        }
    )
    pd.testing.assert_frame_equal(got, expected, check_exact=True)


def test_grids_vary_one_threshold_at_a_time(tmp_path):
    """Per-parameter grids (the others at Main) and the orbit sweep on five synthetic logs:
    an orbit of 140 deg; a patch execution in the orbit group (S = 0) holding 0.30 m
    throughout; a patch holding 16/20 frames within 0.05 m and 14/20 within 0.03 m; a
    patch that loses the target (K = 0.75); a survey of 3.65 m. Thresholds apply by the
    executed primitive; each row counts O and J per reference group."""
    d = np.r_[np.full(14, 0.30), np.full(2, 0.34), np.full(4, 0.36)]
    specs = [
        ("O1", "orbit", "orbit", {"azimuth_deg": np.linspace(0, 140, 20)}),
        ("X1", "orbit", "patch", {}),
        ("P1", "patch", "patch", {"distance_m": d}),
        ("P2", "patch", "patch", {"kept": 15}),
        ("S1", "survey", "survey", {"survey_s_m": np.linspace(0, 3.65, 20)}),
    ]
    eps = [rescore.load_episode(synthetic_log(tmp_path / f"{e}.parquet", e, r, x, **kw))
           for e, r, x, kw in specs]  # fmt: skip
    for ep in eps:  # the planner's parse was accepted: S = 1 where executed = reference
        ep.meta["accepted"] = True
    sens = {"patch_min_fraction": [0.8, 0.85], "patch_tolerance_m": [0.03, 0.05],
            "survey_min_span_m": [3.5, 3.7], "orbit_min_span_deg": [135, 150]}  # fmt: skip
    grid, sweep = rescore.grids(eps, config()["scoring"], sens)
    groups = ["Orbit", "Patch", "Survey", "Overall"]
    n = [2, 2, 1, 5]
    # (n_O, n_J) per group under each value; Main: Orbit 1/0 (X1 completes, unmatched)
    main = [(1, 0), (1, 1), (1, 1), (3, 2)]
    per_value = {
        ("patch_min_fraction", 0.8): main,
        ("patch_min_fraction", 0.85): [(1, 0), (0, 0), (1, 1), (2, 1)],
        ("patch_tolerance_m", 0.03): [(1, 0), (0, 0), (1, 1), (2, 1)],
        ("patch_tolerance_m", 0.05): main,
        ("survey_min_span_m", 3.5): main,
        ("survey_min_span_m", 3.7): [(1, 0), (1, 1), (0, 0), (2, 1)],
    }
    expected = pd.DataFrame(
        [dict(parameter=p, value=v, group=g, n=k, n_O=o, n_J=j)
         for (p, v), counts in per_value.items()
         for g, k, (o, j) in zip(groups, n, counts, strict=True)]
    )  # fmt: skip
    pd.testing.assert_frame_equal(grid, expected, check_exact=True)
    per_orbit = {135.0: [(2, 1), (1, 1), (1, 1), (4, 3)], 150.0: main}
    expected_sweep = pd.DataFrame(
        [dict(orbit_min_span_deg=v, group=g, n=k, n_O=o, n_J=j)
         for v, counts in per_orbit.items()
         for g, k, (o, j) in zip(groups, n, counts, strict=True)]
    )  # fmt: skip
    pd.testing.assert_frame_equal(sweep, expected_sweep, check_exact=True)


def _by_level(o: list[int]) -> pd.DataFrame:
    return pd.DataFrame(
        {
            "episode_id": ["e1", "e2", "e3", "e4"],
            "target": ["T2", "T1", "T1", "T2"],
            "turbidity": ["clear", "high", "clear", "high"],
            "lighting": ["lamps", "ambient", "ambient", "lamps"],
            "reference_primitive": ["orbit", "orbit", "patch", "patch"],
            "O": o,
        }
    )


def test_targets_table_prints_every_cell_header_and_caption():
    """Executor-only cohorts first whatever the names; levels in the config's order (T2
    before T1), or sorted where the config names none (lighting); 'k/n' per reference
    group and 'rate (k/n)' overall; the two-level LaTeX header."""
    ref, planner = _by_level([1, 0, 1, 1]), _by_level([0, 0, 1, 0])
    orders = {"target": ["T2", "T1"], "turbidity": ["clear", "high"]}
    table = rescore.targets_table(
        [("a_planner", "adapter", planner), ("reference", "reference", ref)], orders
    )
    assert table.name == "execution_targets"
    groups = ["Orbit", "Patch", "Overall"]
    assert table.columns == ["Level", "Ep.", *(f"Executor only (reference): {g}" for g in groups),
                             *(f"Planner a_planner: {g}" for g in groups)]  # fmt: skip
    rows = [r.title if isinstance(r, tables.Section) else r.cells for r in table.rows]
    assert rows == [
        "By target",
        ["T2", "2", "1/1", "1/1", "100.0 (2/2)", "0/1", "0/1", "0.0 (0/2)"],
        ["T1", "2", "0/1", "1/1", "50.0 (1/2)", "0/1", "1/1", "50.0 (1/2)"],
        "By turbidity",
        ["clear", "2", "1/1", "1/1", "100.0 (2/2)", "0/1", "1/1", "50.0 (1/2)"],
        ["high", "2", "0/1", "1/1", "50.0 (1/2)", "0/1", "0/1", "0.0 (0/2)"],
        "By lighting",
        ["ambient", "2", "0/1", "1/1", "50.0 (1/2)", "0/1", "1/1", "50.0 (1/2)"],
        ["lamps", "2", "1/1", "1/1", "100.0 (2/2)", "0/1", "0/1", "0.0 (0/2)"],
        "All episodes",
        ["All", "4", "1/2", "2/2", "75.0 (3/4)", "0/2", "1/2", "25.0 (1/4)"],
    ]
    tex = tables.render_tex(table, {}).splitlines()
    assert tex[2:10] == [
        r"\caption{Observation completion per target, turbidity and lighting level, per "
        r"reference group (completed/episodes) and overall (percentage, completed/episodes), "
        r"for the executor-only cohort (every episode executes its reference primitive) and "
        r"each planner (main setting).}",
        r"\label{tab:execution_targets}",
        r"\footnotesize",
        r"\begin{tabular}{@{}lccccccc@{}}",
        r"\toprule",
        r"& & \multicolumn{3}{c}{Executor only (reference)} & "
        r"\multicolumn{3}{c}{Planner a\_planner} \\",
        r"\cmidrule(lr){3-5}\cmidrule(lr){6-8}",
        r"Level & Ep. & Orbit & Patch & Overall & Orbit & Patch & Overall \\",
    ]


def test_targets_table_one_cohort_planners_in_config_order_and_errors():
    """One cohort is enough; planners keep the config's order (not the alphabet's); no
    cohort, or cohorts over different episodes, are errors naming the table."""
    ref = _by_level([1, 0, 1, 1])
    one = rescore.targets_table([("reference", "reference", ref)], {})
    assert one.columns[2:] == [f"Executor only (reference): {g}" for g in
                               ("Orbit", "Patch", "Overall")]  # fmt: skip
    assert one.rows[-1].cells == ["All", "4", "1/2", "2/2", "75.0 (3/4)"]
    two = rescore.targets_table([("z", "adapter", ref), ("b", "adapter", ref)], {})
    assert [c for c in two.columns if c.endswith("Overall")] == [
        "Planner z: Overall",
        "Planner b: Overall",
    ]
    with pytest.raises(ValueError, match=r"^execution_targets: no cohort given$"):
        rescore.targets_table([], {})
    msg = r"^execution_targets: cohort 'b' holds other episodes$"
    with pytest.raises(ValueError, match=msg):
        rescore.targets_table([("z", "adapter", ref), ("b", "adapter", ref.iloc[1:])], {})


def test_episode_meta_from_the_footer_or_an_open_schema(tmp_path):
    """The metadata the runner wrote, read from the file's footer or from an arrow schema
    already open; a Parquet file without it is no episode log (named in the error)."""
    path = synthetic_log(tmp_path / "U1.parquet", "U1", None, "survey")
    meta = rescore.episode_meta(path)
    assert (meta["episode_id"], meta["labelled"], meta["reference_primitive"]) == (
        "U1",
        False,
        None,
    )
    assert rescore.episode_meta(path, pq.read_schema(path)) == meta
    other = tmp_path / "other.parquet"
    pq.write_table(pa.table({"x": [1]}), other)
    with pytest.raises(ValueError) as err:
        rescore.episode_meta(other)
    assert str(err.value) == f"{other}: no 'coralplan.episode' metadata; not an episode log"


def test_load_episode_names_the_file_it_cannot_score(tmp_path):
    """A log without the episode metadata, or without a column scoring reads, is an
    error naming the file (and the missing columns), not a pyarrow error."""
    other = tmp_path / "other.parquet"
    pq.write_table(pa.table({"x": [1]}), other)
    with pytest.raises(ValueError) as err:
        rescore.load_episode(other)
    assert str(err.value) == f"{other}: no 'coralplan.episode' metadata; not an episode log"
    short = tmp_path / "short.parquet"
    io.write_parquet(short, pa.table({"valid": [True], "distance_m": [0.3]}),
                     metadata={"episode": {"episode_id": "E"}})  # fmt: skip
    with pytest.raises(ValueError) as err:
        rescore.load_episode(short)
    missing = ["post_transient", "azimuth_deg", "survey_s_m", "mask_h", "mask_w", "obs_rle",
               "ref_rle"]  # fmt: skip
    assert str(err.value) == f"{short}: episode log lacks columns {missing}"


def test_score_cached_keeping_and_executability_rules():
    """One contract row per episode, its conditions copied from the log; the criteria's
    IoU threshold decides K; K = 0 with no evaluated frame; a
    non-executable plan has no executed primitive, so no coverage and O = 0 (S still
    counts the selection), whatever its log names."""
    main = metrics.Criteria.from_config(config()["scoring"])
    meta = dict(episode_id="e", reference_primitive="patch", predicted_primitive="patch",
                executed_primitive="patch", executable=True, accepted=True, target="T2",
                turbidity="high", lighting="lamps")  # fmt: skip
    held = {"distance_m": np.full(2, 0.30)}
    ep = rescore.EpisodeCache(meta, held, np.array([0.6, 1.0]), 2)
    out = rescore.score_cached(ep, dataclasses.replace(main, iou_threshold=0.9, name="X"))
    assert list(out) == rescore.SCORE_COLUMNS
    assert [out[c] for c in ("setting", "target", "turbidity", "lighting", "K")] == [
        "X", "T2", "high", "lamps", 0.5
    ]  # fmt: skip
    none = rescore.EpisodeCache(meta, {"distance_m": np.zeros(0)}, np.zeros(0), 3)
    out = rescore.score_cached(none, main)
    assert (out["K"], out["keeping_pass"], out["n_scored"], out["n_frames"]) == (0.0, False, 0, 3)
    stuck = rescore.EpisodeCache({**meta, "executable": False}, held, np.ones(2), 2)
    out = rescore.score_cached(stuck, main)
    assert (out["executed_primitive"], out["executable"], out["coverage_pass"]) == (
        None, False, False
    )  # fmt: skip
    assert np.isnan(out["coverage_measure"]) and (out["S"], out["O"], out["J"]) == (1, 0, 0)


def test_a_recording_is_labelled_unless_it_says_otherwise():
    """Logs without a `labelled` key (the hardware merge) count as labelled."""
    assert rescore.is_labelled({}) is True
    assert rescore.is_labelled({"labelled": False}) is False


def test_score_all_orders_by_reference_primitive_then_episode(tmp_path):
    """Rows follow the vocabulary's primitive order (orbit, patch, survey), then episode
    id; no episode gives an empty frame with the contract's columns."""
    specs = [("a", "survey"), ("b", "orbit"), ("c", "patch"), ("d", "orbit")]
    eps = [rescore.load_episode(synthetic_log(tmp_path / f"{e}.parquet", e, r, r))
           for e, r in specs]  # fmt: skip
    crit = metrics.Criteria.from_config(config()["scoring"])
    scores = rescore.score_all(eps, crit)
    assert list(scores["episode_id"]) == ["b", "d", "c", "a"]
    assert list(scores.index) == [0, 1, 2, 3]
    assert list(scores["setting"]) == ["Main"] * 4
    empty = rescore.score_all([], crit)
    assert list(empty.columns) == rescore.SCORE_COLUMNS and len(empty) == 0


def test_unlabelled_listing_and_write_csv(tmp_path):
    """One row per unlabelled recording (a key its metadata lacks is empty), written
    under the provenance header with floats to six significant digits."""
    metas = [
        dict(episode_id="U1", target="T1", turbidity="clear", lighting="lamps", task_text="x",
             predicted_primitive="survey", executed_primitive="survey", executable=True,
             planner="p"),
        dict(episode_id="U2", executable=False),
    ]  # fmt: skip
    listing = rescore.unlabelled_listing(metas)
    assert list(listing.columns) == ["episode_id", "target", "turbidity", "lighting",
                                     "task_text", "predicted_primitive", "executed_primitive",
                                     "executable"]  # fmt: skip
    assert listing.iloc[0].tolist() == ["U1", "T1", "clear", "lamps", "x", "survey", "survey",
                                        True]  # fmt: skip
    second = listing.iloc[1]
    assert (second["episode_id"], second["executable"]) == ("U2", False)
    assert second.drop(["episode_id", "executable"]).isna().all()
    assert list(rescore.unlabelled_listing([]).columns) == list(listing.columns)
    path = tmp_path / "out.csv"
    frame = pd.DataFrame({"group": ["Orbit"], "mean_K": [0.123456789], "n": [3], "d": [1.5e-7]})
    rescore.write_csv(path, frame, {"config_hash": "abc", "inputs": ["a", "b"]})
    assert path.read_bytes() == (
        b'# config_hash: abc\n# inputs: ["a", "b"]\ngroup,mean_K,n,d\nOrbit,0.123457,3,1.5e-07\n'
    )


def test_assumption_value_labels():
    """How the assumptions table prints a value: JSON-like booleans and lists, floats
    in the shortest `g` form."""
    assert [rescore._label(v) for v in (True, False, 0.25, 2.0, 3, "x", [0.5, True])] == [
        "true",
        "false",
        "0.25",
        "2",
        "3",
        "x",
        "[0.5, true]",
    ]
