"""The factorial manifest: 144 labelled episodes in three groups of 48, plus 3 unlabelled."""

import pytest

from coralplan.sim import manifest, targets
from coralplan.workflow import ConfigError
from tests.textgrams import four_grams

from .simcfg import config


def test_default_manifest_has_144_rows_in_three_groups():
    cfg = config()
    df = manifest.build_manifest(cfg["sim"])
    lab = df[df["labelled"]]
    assert len(lab) == 144 and df["episode_id"].is_unique
    assert lab.groupby("reference_primitive").size().to_dict() == {
        "orbit": 48,
        "patch": 48,
        "survey": 48,
    }
    # Grouped by reference primitive: contiguous blocks in the vocabulary order.
    assert list(dict.fromkeys(lab["reference_primitive"])) == ["orbit", "patch", "survey"]
    # Full factorial: every (target, turbidity, lighting) cell once per group.
    cells = lab.groupby(["target", "turbidity", "lighting"]).size()
    assert len(cells) == 4 * 4 * 3 and (cells == 3).all()
    # Texts are drawn from each group's own phrasings: several per group, never shared.
    phrasings = manifest.task_texts(cfg["sim"])
    for prim, group in lab.groupby("reference_primitive"):
        assert set(group["task_text"]) <= set(phrasings[prim])
        assert group["task_text"].nunique() >= 4, prim
    assert set(df.loc[~df["labelled"], "task_text"]) <= set(phrasings["unlabelled"])


def test_task_texts_are_independent_of_both_generator_grammars():
    from coralplan.data import grammar
    from coralplan.planner.pretrain import load_lexicon

    templates = [t for v in (grammar._EXPLICIT, grammar._IMPLICIT) for ts in v.values() for t in ts]
    templates += grammar._AMBIGUOUS
    text = load_lexicon()["text"]
    templates += [t for key in ("request", "meaning") for ts in text[key].values() for t in ts]
    templates += [t for ts in text["templates"].values() for t in ts]
    theirs = set().union(*map(four_grams, templates))
    for key, phrasings in manifest.task_texts(config()["sim"]).items():
        for phrasing in phrasings:
            shared = four_grams(phrasing) & theirs
            assert not shared, (key, phrasing, shared)


def test_unlabelled_recordings_are_outside_the_design():
    df = manifest.build_manifest(config()["sim"])
    un = df[~df["labelled"]]
    assert list(un["episode_id"]) == ["U1", "U2", "U3"]
    assert un["reference_primitive"].isna().all()


def test_manifest_is_deterministic_and_seeds_differ():
    a = manifest.build_manifest(config()["sim"])
    b = manifest.build_manifest(config()["sim"])
    assert a.equals(b)
    assert a["seed"].is_unique


def test_ci_subset_and_targets():
    cfg = config(ci=True)
    df = manifest.build_manifest(cfg["sim"])
    assert len(df) == 4 and df["labelled"].sum() == 3
    final = targets.final_targets(cfg)
    assert "results/tables/execution.tex" in final and "results/tables/sensitivity.md" in final
    assert len(targets.episode_logs(cfg, "coralplan_seed42")) == 4


def test_extra_planner_gets_its_own_table_and_cohort():
    cfg = config(planners=[{"name": "coralplan_seed42", "kind": "adapter", "setting": "full", "seed": 42},
                           {"name": "keyword", "kind": "keyword"}])  # fmt: skip
    final = targets.final_targets(cfg)
    assert "results/tables/execution_keyword.md" in final
    assert "results/scoring/sim-keyword/Main.parquet" in final
    assert targets.cohort_planner(cfg, "sim-keyword") == "keyword"


def test_table_names_are_reserved_planner_names():
    for name in ("margins", "targets"):
        cfg = config(planners=[{"name": "coralplan_seed42", "kind": "adapter", "setting": "full", "seed": 42},
                               {"name": name, "kind": "keyword"}])  # fmt: skip
        with pytest.raises(ValueError, match=f"'{name}' is reserved"):
            targets.planner_names(cfg)
    assert "results/tables/execution_targets.md" in targets.final_targets(config())


def test_unknown_levels_fail_with_the_key():
    with pytest.raises(KeyError, match="sim.turbidity"):
        manifest.build_manifest(config(turbidity=["clear", "soup"])["sim"])
    with pytest.raises(ConfigError, match="sim.camera.width"):
        config(camera={"width": "wide"})
