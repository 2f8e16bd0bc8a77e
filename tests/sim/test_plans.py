"""The executor-only cohort: planner kind `reference` executes each episode's reference."""

import json

import pandas as pd
import pytest

from coralplan import io
from coralplan.hardware import targets as hwt
from coralplan.planner.api import load_planner
from coralplan.sim import manifest, plans
from coralplan.sim import targets as st
from coralplan.sim.__main__ import main

from .simcfg import config


def test_reference_plans_execute_the_reference_primitive():
    man = manifest.build_manifest(config()["sim"])
    got = plans.reference_plans(man)
    assert list(got.columns) == plans.PLAN_COLUMNS
    assert list(got["episode_id"]) == list(man["episode_id"])
    lab = man["labelled"].to_numpy()
    assert (got.loc[lab, "primitive"].to_numpy() == man.loc[lab, "reference_primitive"]).all()
    assert got.loc[lab, "accepted"].all() and got.loc[lab, "executable"].all()
    assert got.loc[lab, "raw_text"].str.contains("reference primitive: ").all()
    assert all(
        f"reference primitive: {p} " in t
        for p, t in zip(got.loc[lab, "primitive"], got.loc[lab, "raw_text"], strict=True)
    )
    # Unlabelled recordings have no reference: nothing to execute, station-keeping.
    unl = got[~lab]
    assert len(unl) == 3 and not unl["executable"].any() and unl["primitive"].isna().all()


def test_reference_plans_refuse_a_primitive_without_motion():
    man = pd.DataFrame({"episode_id": ["E1"], "reference_primitive": ["top_view"]})
    with pytest.raises(ValueError, match="E1.*top_view"):
        plans.reference_plans(man)
    with pytest.raises(KeyError, match="reference_primitive"):
        plans.reference_plans(pd.DataFrame({"episode_id": ["E1"]}))


def test_reference_kind_has_no_model_and_is_not_a_hardware_planner():
    with pytest.raises(ValueError, match="reference"):
        load_planner({"name": "ref", "kind": "reference"}, "base", "adapters")
    cfg = config()
    assert st.planner_model_inputs(cfg, "reference") == []
    cfg["hardware"]["planner"] = "reference"
    with pytest.raises(ValueError, match="hardware.planner"):
        hwt.planner_spec(cfg)


def test_default_config_runs_the_reference_cohort_beside_seed42():
    cfg = config()
    assert st.default_planner(cfg) == "coralplan_seed42"  # Tables II-IV keep the seed-42 model
    assert st.planner_spec(cfg, "reference")["kind"] == "reference"
    targets = st.final_targets(cfg)
    assert "results/tables/execution_reference.md" in targets
    assert "results/tables/execution.md" in targets


def test_plans_command_writes_reference_plans_without_a_model(tmp_path):
    cfg = config(ci=True)
    man_path, out = tmp_path / "manifest.parquet", tmp_path / "plans.parquet"
    io.write_parquet(man_path, manifest.build_manifest(cfg["sim"]))
    spec = {"name": "reference", "kind": "reference", "setting": None, "seed": None}
    main(["plans", "--manifest", str(man_path),
          "--frames-dir", str(tmp_path / "no-frames"), "--spec-json", json.dumps(spec),
          "--infer-json", "{}", "--base-dir", "none", "--adapters-dir", "none",
          "--out", str(out)])  # fmt: skip
    got = io.read_parquet(out)
    assert got["executable"].sum() == 3 and io.read_parquet_metadata(out)["planner"] == spec
