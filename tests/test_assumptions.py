"""The assumption-sensitivity section: parse-time checks (every dotted key exists in
the sim config, every value gives a valid sim config) and the cohorts' job configs."""

import copy

import pytest
import yaml

from coralplan.layout import REPO_ROOT
from coralplan.sim import targets as st
from coralplan.workflow import ConfigError, validate_config, value_label


@pytest.fixture(scope="module")
def base():
    with open(REPO_ROOT / "config" / "config.yaml") as fh:
        return validate_config(yaml.safe_load(fh))


def with_entry(base, **entry):
    config = copy.deepcopy(base)
    config["assumptions"]["entries"] = [
        {"name": "x", "key": "tether.pull_n", "values": [0.0, 2.0], "range": "r",
         "rationale": "y", **entry}
    ]  # fmt: skip
    return config


def test_default_entries_cover_the_outcome_deciding_assumptions(base):
    keys = {e["key"] for e in st.assumption_entries(base)}
    assert {"tether.pull_n", "tether.anchor_m", "current.mean_mps", "mapper.approach_speed_mps",
            "mapper.orbit.arc_deg", "mapper.survey.length_m", "controller.bandwidth_hz",
            "navigation.latency_s"} <= keys  # fmt: skip
    assert all(len(e["values"]) >= 3 for e in st.assumption_entries(base))


@pytest.mark.parametrize(
    ("entry", "message"),
    [
        ({"key": "tether.pul_n"}, r"'sim.tether.pul_n' is not a key of the sim config"),
        ({"key": "controller.no_such_gain"}, r"'sim.controller.no_such_gain' does not exist"),
        ({"key": "nope.x"}, r"'sim.nope' does not exist"),
        ({"key": "turbidity"}, r"defines the episode suite"),
        ({"values": [1.0, -1.0]}, r"values\[1\]'.*sim.tether.pull_n = -1.0"),
        ({"values": [1.0, 1]}, r"repeats another value"),
        ({"values": [1.0]}, r"assumptions.entries.0.values"),
    ],
)
def test_bad_entries_are_rejected_at_parse_time_naming_the_key(base, entry, message):
    with pytest.raises(ConfigError, match=message):
        validate_config(with_entry(base, **entry))


def test_cohort_job_config_overrides_one_key_only(base):
    config = with_entry(base, key="mapper.orbit.arc_deg", values=[165.0, 180.0])
    job = st.assumption_episode_config(config, "x", "165.0")["sim"]
    default = st.episode_config(config)
    assert job["mapper"]["orbit"]["arc_deg"] == 165.0
    job["mapper"]["orbit"]["arc_deg"] = 180.0
    assert job == default
    assert config["sim"]["mapper"]["orbit"]["arc_deg"] == 180.0  # the config is untouched


def test_the_configs_own_value_reuses_the_executor_only_cohort(base):
    config = with_entry(base, values=[1.0, 3.0])
    assert st.assumption_score_file(config, "x", "1.0", "Main") == st.score_file(
        config, "reference", "Main"
    )
    assert st.assumption_score_file(config, "x", "3.0", "Main") == (
        "results/scoring/assumptions/x/3.0/Main.parquet"
    )
    # without an executor-only planner every value is simulated
    config["sim"]["planners"] = config["sim"]["planners"][:1]
    assert st.reused_cohort(config, "x", "1.0") is None
    logs = st.assumption_logs(config, "x", "3.0")
    assert len(logs) == 144 and all("/assumptions/x/3.0/reference/episodes/" in p for p in logs)


def test_value_labels():
    assert value_label(0.03) == "0.03"
    assert value_label([0.0, -3.0, 2.0]) == "0.0_-3.0_2.0"
    assert value_label(True) == "true"
