import copy
import os
import subprocess
import sys

import pytest
import yaml

from coralplan.layout import REPO_ROOT
from coralplan.workflow import ConfigError, config_hash, validate_config


@pytest.fixture
def config():
    with open(REPO_ROOT / "config" / "config.yaml") as fh:
        return yaml.safe_load(fh)


def test_default_config_is_valid_and_gets_defaults(config):
    del config["data"]["dhash"]
    validate_config(config)
    assert config["data"]["dhash"]["near_duplicate_max_distance"] == 5


@pytest.mark.parametrize(
    ("mutate", "key"),
    [
        (lambda c: c["data"]["split"].update(seeed=1), "data.split"),
        (lambda c: c["data"]["split"].update(per_class="many"), "data.split.per_class"),
        (lambda c: c.update(bogus=1), "config"),
        (lambda c: c["data"].update(source="ftp"), "data.source"),
        (lambda c: c["scoring"].update(main_setting="Nope"), "scoring.main_setting"),
        (lambda c: c["data"]["split"]["fractions"].update(train=0.7), "data.split.fractions"),
        (lambda c: c["data"].update(source="release"), "data.release.root"),
        (lambda c: c["planner"].update(base="/nonexistent/Qwen2.5-VL-7B"), "planner.base"),
        # A tether longer than the pool's diagonal (10 x 6 x 2 m: 11.83 m), a negative pull.
        (lambda c: c["sim"]["tether"].update(length_m=12.0), "sim.tether.length_m"),
        (lambda c: c["sim"]["tether"].update(pull_n=-0.5), "sim.tether.pull_n"),
        (lambda c: c["sim"]["navigation"].update(min_markers=5), "sim.navigation.min_markers"),
    ],
)
def test_bad_keys_name_the_key(config, mutate, key):
    mutate(config)
    with pytest.raises(ConfigError, match=f"config key '{key}"):
        validate_config(config)


def test_release_root_and_manifest_exist_at_parse_time(config, tmp_path):
    config["data"].update(source="release")
    config["data"]["release"].update(root=str(tmp_path / "no such release"))
    with pytest.raises(ConfigError, match="config key 'data.release.root': '.*no such release'"):
        validate_config(copy.deepcopy(config))
    config["data"]["release"]["root"] = str(tmp_path)
    with pytest.raises(ConfigError, match="config key 'data.release.manifest'"):
        validate_config(copy.deepcopy(config))
    (tmp_path / config["data"]["release"]["manifest"]).write_text("")
    validate_config(config)


def test_planner_base_is_a_model_folder(config, tmp_path):
    config["planner"]["base"] = str(tmp_path)
    with pytest.raises(ConfigError, match="config key 'planner.base'"):
        validate_config(config)  # a folder, but no config.json
    (tmp_path / "config.json").write_text("{}")
    validate_config(config)


def _reversed_keys(value):
    if isinstance(value, dict):
        return {k: _reversed_keys(value[k]) for k in reversed(list(value))}
    return value


def test_config_hash_is_stable(config):
    # Key order does not matter (a job gets its config as key-sorted JSON).
    assert config_hash(_reversed_keys(config)) == config_hash(config)
    # Nor the process: the stamp is the same under another hash seed.
    code = (
        "import yaml; from coralplan.workflow import config_hash; "
        "print(config_hash(yaml.safe_load(open('config/config.yaml'))))"
    )
    env = {**os.environ, "PYTHONHASHSEED": "12345", "PYTHONPATH": str(REPO_ROOT)}
    out = subprocess.run(
        [sys.executable, "-c", code], cwd=REPO_ROOT, env=env, capture_output=True, text=True
    )
    assert out.stdout.strip() == config_hash(config), out.stderr
    # A pinned value: stamps written by an earlier version stay comparable.
    assert config_hash({"b": [1, 2.5, None], "a": {"y": "z"}}) == "816fb8885b0c"
    other = copy.deepcopy(config)
    other["data"]["split"]["seed"] = 7
    assert config_hash(config) != config_hash(other)


def test_override_files_merge_key_by_key(tmp_path):
    from coralplan.workflow import load_config

    override = tmp_path / "o.yaml"
    override.write_text("data:\n  split:\n    per_class: 20\n")
    config = load_config(override)
    assert config["data"]["split"]["per_class"] == 20
    assert config["data"]["split"]["seed"] == 42  # untouched siblings stay
    assert load_config(REPO_ROOT / "config" / "ci.yaml")["data"]["split"]["per_class"] == 20
