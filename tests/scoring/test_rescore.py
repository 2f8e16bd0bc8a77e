"""Rescoring of frozen sim logs: same numbers as metrics.score_episode, tables written."""

import pandas as pd

from coralplan import io
from coralplan.scoring import metrics, rescore
from coralplan.sim import manifest
from coralplan.sim.episode import PoolSim, log_table, run_episode
from tests.sim.simcfg import config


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
