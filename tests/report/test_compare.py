"""The comparison with the paper on small hand-made stage outputs."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pytest
import yaml

from coralplan.io import write_parquet
from coralplan.layout import REPO_ROOT
from coralplan.report import compare, targets
from coralplan.report.__main__ import main
from coralplan.report.published import PublishedError, load_published, round_half_up
from coralplan.workflow import validate_config


@pytest.fixture(scope="module")
def config() -> dict:
    with open(REPO_ROOT / "config" / "config.yaml", encoding="utf-8") as fh:
        cfg = yaml.safe_load(fh)
    return validate_config(cfg)


# Four-way counts (S=1,O=1), (1,0), (0,1), (0,0) per reference group, as Sec. VI-C prints them.
GROUPS = {"orbit": (20, 14, 5, 9), "patch": (38, 0, 10, 0), "survey": (39, 0, 9, 0)}
OTHER = {"orbit": "survey", "patch": "survey", "survey": "patch"}


def factorial(groups=GROUPS) -> pd.DataFrame:
    """Per-episode scores with the given four-way counts (K and conditions made up)."""
    rows = []
    for ref, counts in groups.items():
        cells = [(1, 1)] * counts[0] + [(1, 0)] * counts[1] + [(0, 1)] * counts[2]
        cells += [(0, 0)] * counts[3]
        for i, (s, o) in enumerate(cells):
            executable = bool(s or o)  # the mismatched incompletes are non-executable here
            predicted = ref if s else (OTHER[ref] if o else "top_view")
            rows.append(
                {
                    "episode_id": f"{ref}-{i:02d}",
                    "reference_primitive": ref,
                    "predicted_primitive": predicted,
                    "executed_primitive": predicted if executable else None,
                    "executable": executable,
                    "target": f"T{i % 4 + 1}",
                    "turbidity": ["clear", "low", "medium", "high"][i % 4],
                    "lighting": ["ambient", "headlight", "lamps"][i % 3],
                    "K": 1.0,
                    "keeping_pass": True,
                    "coverage_measure": 1.0,
                    "coverage_pass": bool(o),
                    "S": s,
                    "O": o,
                    "J": s * o,
                }
            )
    return pd.DataFrame(rows)


def paired() -> pd.DataFrame:
    """A small wide per-pair table as the hardware stage writes it."""
    n = 6
    return pd.DataFrame(
        {
            "pair_id": [f"P{i:03d}" for i in range(1, n + 1)],
            "target": ["T1", "T1", "T2", "T2", "T3", "T3"],
            "reference_primitive": ["orbit", "patch"] * 3,
            "sim_executed_primitive": ["orbit", "patch", "orbit", "patch", "survey", "patch"],
            "hw_executed_primitive": ["orbit", "survey", "orbit", "patch", "survey", "patch"],
            "sim_predicted_primitive": ["orbit", "patch", "orbit", "patch", "survey", "patch"],
            "hw_predicted_primitive": ["orbit", "survey", "orbit", "patch", "survey", "patch"],
            "sim_executable": True,
            "hw_executable": True,
            "sim_keeping_pass": [True, True, True, True, False, True],
            "hw_keeping_pass": [True, True, False, True, False, True],
            "sim_coverage_pass": [True, True, True, False, True, True],
            "hw_coverage_pass": [True, True, True, False, False, True],
            "sim_S": [1, 1, 1, 1, 0, 1],
            "hw_S": [1, 0, 1, 1, 0, 1],
            "sim_O": [1, 1, 1, 0, 0, 1],
            "hw_O": [1, 1, 0, 0, 0, 1],
            "sim_J": [1, 1, 1, 0, 0, 1],
            "hw_J": [1, 0, 0, 0, 0, 1],
            "sim_K": 0.9,
            "hw_K": 0.9,
        }
    )


def inputs_with(config, scores=None, paired_frame=None) -> compare.Inputs:
    inputs = compare.Inputs(config=config)
    for setting in config["scoring"]["settings"]:
        if scores is not None:
            inputs.scores[("factorial", setting)] = scores
    if paired_frame is not None:
        for cohort, frame in compare.split_paired(paired_frame).items():
            inputs.scores[(cohort, "Main")] = frame
    return inputs


def test_count_determined_cells_match_and_others_are_unavailable(config):
    published = load_published()
    rows = compare.compare_numbers(published, inputs_with(config, factorial())).set_index("id")
    for group in ("orbit", "patch", "survey", "overall"):
        for col in ("n", "O", "S", "O_given_S", "J"):
            assert rows.loc[f"t2.{group}.{col}", "status"] == compare.MATCH, (group, col)
    assert rows.loc["t2.overall.O", "reproduced_counts"] == "121/144"
    assert rows.loc["text.exec.fourway.overall.s0o1", "reproduced"] == "24"
    assert rows.loc["t3.Main.O", "status"] == compare.MATCH
    # mean K was made up (1.0): it differs, with the signed difference
    assert rows.loc["t2.orbit.mean_K", "status"] == compare.DIFFERS
    assert rows.loc["t2.orbit.mean_K", "difference"] == round_half_up(100.0 - 88.5, 1)
    # stages not in this run are not guessed
    assert rows.loc["t1.coralplan.test.prim", "status"] == compare.UNAVAILABLE
    assert rows.loc["t4.O.hw", "status"] == compare.UNAVAILABLE
    assert rows.loc["data.human_quality", "status"] == compare.NOT_REPRODUCED
    # the config thresholds are the paper's
    assert rows.loc["t3.Strict.eps_p", "status"] == compare.MATCH


def test_one_episode_changed_is_a_difference(config):
    scores = factorial()
    scores.loc[0, ["O", "J"]] = 0  # an orbit (S=1, O=1) episode now fails coverage
    rows = compare.compare_numbers(load_published(), inputs_with(config, scores)).set_index("id")
    assert rows.loc["t2.orbit.O", "status"] == compare.DIFFERS
    assert rows.loc["t2.orbit.O", "reproduced_counts"] == "24/48"
    assert rows.loc["t2.orbit.O", "difference"] == round_half_up(100 * 24 / 48 - 52.1, 1)


def test_paired_measures(config):
    inputs = inputs_with(config, paired_frame=paired())
    agree = compare.measure({"source": "paired", "metric": "O", "stat": "agreement"}, inputs)
    assert (agree.k, agree.n) == (5, 6)
    matched = compare.measure(
        {"source": "paired", "metric": "O", "where": "action_matched", "stat": "agreement"}, inputs
    )
    assert (matched.k, matched.n) == (4, 5)
    sim_only = compare.measure(
        {"source": "paired", "metric": "O", "cell": "sim_only", "stat": "count"}, inputs
    )
    assert sim_only.value == 1
    kc = compare.measure(
        {"source": "scores", "cohort": "paired_hardware", "cell": "neither", "stat": "kc"}, inputs
    )
    assert kc.value == 1
    low = compare.measure(
        {"source": "scores", "cohort": "paired_hardware", "metric": "O", "stat": "wilson_low"},
        inputs,
    )
    assert (low.k, low.n) == (3, 6) and 0 < low.value < 50


def test_claims_on_the_papers_counts(config):
    claims = compare.check_claims(load_published(), inputs_with(config, factorial()))
    status = claims.set_index("id")["status"]
    assert status["orbit_bottleneck"] == compare.SUPPORTED
    assert status["matched_incomplete_all_orbit"] == compare.SUPPORTED
    assert status["patch_survey_saturate"] == compare.SUPPORTED
    # needs the paired hardware cohort too
    assert status["oj_gap_is_mismatched_completions"] == compare.NOT_APPLICABLE
    assert status["matched_beats_shuffled"] == compare.NOT_APPLICABLE
    assert set(status.index) == set(load_published()["claims"])


def test_claims_can_fail(config):
    flipped = factorial({"orbit": (38, 0, 10, 0), "patch": (20, 14, 5, 9), "survey": (39, 0, 9, 0)})
    status = compare.check_claims(load_published(), inputs_with(config, flipped))
    status = status.set_index("id")["status"]
    assert status["orbit_bottleneck"] == compare.NOT_SUPPORTED
    assert status["patch_survey_saturate"] == compare.NOT_SUPPORTED
    assert status["matched_incomplete_all_orbit"] == compare.NOT_SUPPORTED


def test_paired_claims(config):
    inputs = inputs_with(config, factorial(), paired())
    status = compare.check_claims(load_published(), inputs).set_index("id")["status"]
    assert status["criteria_separate_failures"] == compare.SUPPORTED
    assert status["execution_follows_prediction"] == compare.SUPPORTED
    # pair P002 executes different actions with equal O
    assert status["action_disagreements_same_O"] == compare.SUPPORTED
    assert status["hardware_below_sim"] == compare.SUPPORTED


def test_planner_summary_uses_the_planner_aggregation():
    rows = []
    for family, seed, shuffle, prim in [
        ("majority", None, None, 0.311),
        ("full", 42, None, 0.75),
        ("full", 43, None, 0.73),
        ("shuffled", 42, 0, 0.60),
        ("shuffled", 42, 1, 0.70),
        ("shuffled", 43, 0, 0.66),
    ]:
        rows.append(
            {"model": f"{family}-{seed}-{shuffle}", "family": family, "seed": seed,
             "shuffle_seed": shuffle, "split": "test", "n": 180,
             "prim": prim, "exact": prim / 2, "plan_f1": prim / 3, "plan_f1_micro": prim / 2}
        )  # fmt: skip
    frame = pd.DataFrame(rows).astype({"seed": "Int64", "shuffle_seed": "Int64"})
    summary = compare.planner_summary(frame).set_index(["setting", "metric"])
    assert summary.loc[("full", "prim"), "mean"] == pytest.approx(74.0)
    assert summary.loc[("full", "prim"), "sd"] == pytest.approx(np.std([75, 73], ddof=1))
    # shuffles averaged within seed 42 first: (65 + 66) / 2
    assert summary.loc[("shuffled", "prim"), "mean"] == pytest.approx(65.5)
    assert np.isnan(summary.loc[("majority", "prim"), "sd"])
    with pytest.raises(compare.Unavailable, match="lack columns"):
        compare.planner_summary(frame.drop(columns="family"))


def test_command_writes_md_and_csv(tmp_path, config):
    for setting in config["scoring"]["settings"]:
        write_parquet(tmp_path / f"{setting}.parquet", factorial())
    write_parquet(tmp_path / "paired.parquet", paired(), metadata={"paired": {"hardware_label": "Emulated hardware (pool twin)"}})  # fmt: skip
    args = [
        "compare",
        "--config-json",
        json.dumps(config),
        "--paired",
        str(tmp_path / "paired.parquet"),
    ]
    for setting in config["scoring"]["settings"]:
        args += ["--scores", f"factorial:{setting}={tmp_path / f'{setting}.parquet'}"]
    args += ["--out-md", str(tmp_path / "c.md"), "--out-csv", str(tmp_path / "c.csv")]
    main(args)
    md = (tmp_path / "c.md").read_text()
    assert "Reproduction compared with the published paper" in md
    assert "hardware_platform: Emulated hardware (pool twin)" in md
    csv = pd.read_csv(tmp_path / "c.csv", comment="#", keep_default_na=False)
    assert set(load_published()["numbers"]) <= set(csv["id"])
    assert set(load_published()["claims"]) <= set(csv["id"])
    first = (tmp_path / "c.csv").read_bytes()
    main(args)
    assert (tmp_path / "c.csv").read_bytes() == first  # deterministic


def test_published_file_errors(tmp_path):
    bad = tmp_path / "bad.yaml"
    entry = {"id": "x", "where": {"table": "II"}, "value": 52.1, "unit": "percent", "digits": 1,
             "k": 24, "n": 48, "measure": {"source": "scores", "stat": "rate"}}  # fmt: skip
    bad.write_text(yaml.safe_dump({"numbers": [entry]}))
    with pytest.raises(PublishedError, match="24/48 does not print as value"):
        load_published(bad)
    bad.write_text(yaml.safe_dump({"numbers": [{**entry, "k": 25}, {**entry, "k": 25}]}))
    with pytest.raises(PublishedError, match="duplicate id"):
        load_published(bad)


def test_round_half_up():
    assert round_half_up(81.25, 1) == "81.3"
    assert round_half_up(93.75, 1) == "93.8"
    assert round_half_up(0.9585, 3) == "0.959"
    assert round_half_up(float("nan"), 1) == "--"


def test_targets_follow_the_enabled_stages(config):
    cfg = json.loads(json.dumps(config))
    cfg["report"]["stages"] = ["data"]
    assert targets.final_targets(cfg) == [
        "results/compare_to_paper.md",
        "results/compare_to_paper.csv",
    ]
    inputs = targets.compare_inputs(cfg)
    assert inputs["planner"] == inputs["sim"] == inputs["hardware"] == []
    args = targets.compare_args(cfg)
    for path in inputs["data"]:
        if "/splits/" not in path:
            assert path in args
    assert "--planner" not in args


def test_sensitivity_claim(config):
    cfg = json.loads(json.dumps(config, sort_keys=True))
    inputs = compare.Inputs(config=cfg)
    counts = {"Main": (48, 48), "Mild": (44, 43), "Medium": (39, 36), "Strict": (22, 24)}
    for setting, (patch, survey) in counts.items():
        groups = {"orbit": (20, 14, 5, 9), "patch": (patch, 48 - patch, 0, 0),
                  "survey": (survey, 48 - survey, 0, 0)}  # fmt: skip
        inputs.scores[("factorial", setting)] = factorial(groups)
    status, evidence = compare.CLAIM_CHECKS["sensitivity_monotone"](inputs)
    assert status == compare.SUPPORTED, evidence
    assert evidence.index("Mild") < evidence.index("Medium")
    inputs.scores[("factorial", "Mild")] = factorial(
        {"orbit": (20, 14, 5, 9), "patch": (48, 0, 0, 0), "survey": (48, 0, 0, 0)}
    ).assign(O=1)
    assert compare.CLAIM_CHECKS["sensitivity_monotone"](inputs)[0] == compare.NOT_SUPPORTED


def test_median_pair_filter_and_config_length(config):
    inputs = inputs_with(config, factorial(), paired())
    pairs = compare.measure(
        {"source": "paired", "pair_where": {"executed_primitive_sim": "patch",
         "executed_primitive_hw": "survey"}, "stat": "count"}, inputs
    )  # fmt: skip
    assert pairs.value == 1
    scores = factorial().assign(coverage_measure=np.arange(144, dtype=float))
    inputs.scores[("factorial", "Main")] = scores
    median = compare.measure(
        {"source": "scores", "cohort": "factorial", "where": {"reference_primitive": "orbit"},
         "metric": "coverage_measure", "stat": "median"}, inputs
    )  # fmt: skip
    assert median.value == pytest.approx(23.5)
    cfg = {**config, "planner": {"seeds": [42, 43, 44]}}
    length = compare.measure(
        {"source": "config", "key": ["planner", "seeds"], "stat": "length"}, compare.Inputs(cfg)
    )
    assert length.value == 3
    with pytest.raises(compare.Unavailable, match="no key"):
        compare.measure({"source": "config", "key": ["nothing", "here"]}, compare.Inputs(cfg))


def test_split_paired_side_columns_win():
    frame = pd.DataFrame({"pair_id": ["P1"], "target": ["T1"], "sim_target": ["T2"], "hw_O": [1]})
    cohorts = compare.split_paired(frame)
    assert list(cohorts["paired_sim"].columns) == ["pair_id", "target"]
    assert cohorts["paired_sim"]["target"].iloc[0] == "T2"
    assert cohorts["paired_hardware"][["target", "O"]].iloc[0].tolist() == ["T1", 1]


def test_majority_plan_f1_claim_names_the_variant(config):
    def frame(macro_test, micro_test):
        rows = [
            {"model": "majority", "family": "majority", "seed": None, "shuffle_seed": None,
             "split": split, "n": 10, "prim": 0.3, "exact": 0.0, "plan_f1": macro,
             "plan_f1_micro": micro}
            for split, macro, micro in (("test", macro_test, micro_test), ("wild", 0.342, 0.5))
        ]  # fmt: skip
        return pd.DataFrame(rows).astype({"seed": "Int64", "shuffle_seed": "Int64"})

    inputs = inputs_with(config, factorial())
    inputs.planner = frame(0.286, 0.40)
    status, text = compare._claim_majority_plan_f1(inputs)
    assert status == compare.SUPPORTED and "macro variant" in text
    inputs.planner = frame(0.20, 0.286)
    status, text = compare._claim_majority_plan_f1(inputs)
    assert status == compare.NOT_SUPPORTED and "neither" in text


def test_constant_plan_macro_f1_bound():
    refs = pd.DataFrame(
        {"primitive": ["orbit"] * 3 + ["patch"], "view": ["wide"] * 4,
         "priority": ["high", "low"] * 2, "task_type": ["area_mapping"] * 4}
    )  # fmt: skip
    # primitive: 2(.75)/1.75/2; view and task: 1; priority: 2(.5)/1.5/2
    expected = 100 * np.mean([1.5 / 1.75 / 2, 1.0, (1 / 1.5) / 2, 1.0])
    assert compare.constant_macro_f1_bound(refs) == pytest.approx(expected)
