"""Majority and keyword references, and the API for their kinds."""

import numpy as np
import pandas as pd
import pytest

from coralplan.planner import controls
from coralplan.planner.api import load_planner, majority_path
from coralplan.planner.model import read_json
from coralplan.planner.parser import parse_plan


def test_majority_plan_per_slot_with_vocabulary_tie_break():
    recs = pd.DataFrame(
        {
            "primitive": ["survey", "survey", "orbit", "patch"],
            "view": [
                "wide",
                "oblique",
                "oblique",
                "wide",
            ],  # tie -> vocabulary order (oblique first)
            "priority": ["low", "low", "high", None],
            "task_type": ["area_mapping"] * 4,
        }
    )
    assert controls.majority_plan(recs) == {
        "primitive": "survey",
        "view": "oblique",
        "priority": "low",
        "task_type": "area_mapping",
    }


@pytest.mark.parametrize(
    "text, primitive",
    [
        ("Inspect this coral colony from multiple sides to assess its overall structure.", "orbit"),
        ("Take a close look at the surface of this colony to check its condition.", "patch"),
        ("Map the reef area around this colony along a transect.", "survey"),
        ("Circle around this coral.", "orbit"),
        ("Map the reef area along a transect.", "survey"),
        ("Look at it from above.", "top_view"),
        ("Do something.", "survey"),  # default
        (None, "survey"),
    ],
)
def test_keyword_rules(text, primitive):
    assert controls.keyword_primitive(text) == primitive


def test_api_keyword_and_majority(tmp_path):
    from coralplan.io import write_json

    image = np.zeros((8, 8, 3), np.uint8)
    kw = load_planner({"name": "kw", "kind": "keyword"}, tmp_path, tmp_path)
    [text] = kw.predict([image], ["Take a close look at the surface"])
    plan = parse_plan(text)
    assert plan.primitive == "patch" and plan.accepted and plan.executable
    with pytest.raises(FileNotFoundError, match="majority"):
        load_planner({"name": "m", "kind": "majority"}, tmp_path, tmp_path)
    plan_dict = {
        "primitive": "survey",
        "view": "wide",
        "priority": "low",
        "task_type": "area_mapping",
    }
    write_json(majority_path(tmp_path), plan_dict)
    maj = load_planner({"name": "m", "kind": "majority"}, tmp_path, tmp_path)
    assert [parse_plan(t).slots() for t in maj.predict([image] * 2, ["a", "b"])] == [plan_dict] * 2
    assert read_json(majority_path(tmp_path)) == plan_dict
    with pytest.raises(ValueError, match="unknown kind"):
        load_planner({"name": "x", "kind": "oracle"}, tmp_path, tmp_path)
    with pytest.raises(ValueError, match="needs 'seed'"):
        load_planner({"name": "x", "kind": "adapter", "setting": "full"}, tmp_path, tmp_path)


def test_killed_adapter_save_leaves_nothing(tmp_path):
    from coralplan.planner.train import save_adapter

    class Dying:
        def save_pretrained(self, folder, safe_serialization=True):
            (folder / "adapter_model.safetensors").write_bytes(b"half")
            raise KeyboardInterrupt  # killed mid-write

    out = tmp_path / "adapters" / "full" / "seed42"
    with pytest.raises(KeyboardInterrupt):
        save_adapter(Dying(), out, {})
    assert not out.exists()
    assert list((tmp_path / "adapters" / "full").iterdir()) == []  # no temporary folder left

    class Fine:
        def save_pretrained(self, folder, safe_serialization=True):
            (folder / "adapter_model.safetensors").write_bytes(b"ok")

    out.mkdir(parents=True)  # Snakemake pre-creates the output folder
    save_adapter(Fine(), out, {"seed": 42})
    assert (out / "adapter_model.safetensors").read_bytes() == b"ok"
    assert read_json(out / "resolved_config.json") == {"seed": 42}
