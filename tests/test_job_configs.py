"""Job-scoped configs and the shared layout of paths (no Snakemake needed).

A job's params are the config keys it reads, so these tests say which jobs a
config change reaches through params; the dry runs in test_workflow.py check
the same on a finished tree.
"""

from __future__ import annotations

import copy
import json

import pytest

from coralplan import layout
from coralplan.data import targets as data_targets
from coralplan.hardware import targets as hw_targets
from coralplan.planner import api
from coralplan.planner import targets as planner_targets
from coralplan.report import compare
from coralplan.report import targets as report_targets
from coralplan.sim import targets as sim_targets
from coralplan.workflow import ConfigError, config_subset, load_config, refuse_unless


@pytest.fixture(scope="module")
def config():
    return load_config()


def all_job_configs(config) -> dict[str, str]:
    jobs = {}
    for job in data_targets.JOB_KEYS:
        jobs[f"data:{job}"] = data_targets.job_config(config, job)
    for job in planner_targets.JOB_KEYS:
        jobs[f"planner:{job}"] = planner_targets.job_config(config, job)
    jobs["sim:episode"] = sim_targets.episode_config(config)
    for job in hw_targets.JOB_HARDWARE_KEYS:
        jobs[f"hardware:{job}"] = hw_targets.job_config(config, job)
    for job in ["compare", *report_targets.FIGURES]:
        jobs[f"report:{job}"] = report_targets.job_config(config, job)
    return {name: json.dumps(cfg, sort_keys=True) for name, cfg in jobs.items()}


def changed_jobs(config, change) -> set[str]:
    other = copy.deepcopy(config)
    change(other)
    before, after = all_job_configs(config), all_job_configs(other)
    return {name for name in before if before[name] != after[name]}


def test_a_new_training_seed_reaches_no_hardware_or_sim_job(config):
    changed = changed_jobs(config, lambda c: c["planner"]["seeds"].append(45))
    # diagnostics: the held-out phrasings run every seed's adapters.
    assert changed == {"planner:score", "planner:table", "planner:diagnostics", "report:compare"}


def test_a_twin_parameter_reaches_only_the_twin_jobs(config):
    changed = changed_jobs(config, lambda c: c["hardware"]["twin"].update(mass_rel_sd=0.2))
    assert changed == {"hardware:frames", "hardware:emulate"}


def test_report_dpi_reaches_only_the_figures(config):
    changed = changed_jobs(config, lambda c: c["report"].update(dpi=100))
    assert changed == {f"report:{name}" for name in report_targets.FIGURES}


def test_a_new_scoring_setting_reaches_only_the_jobs_that_show_settings(config):
    new = {"patch_min_fraction": 0.99, "patch_tolerance_m": 0.01, "survey_min_span_m": 4.2}
    changed = changed_jobs(config, lambda c: c["scoring"]["settings"].update(Extra=new))
    assert changed == {"report:compare", "report:sensitivity"}


def test_the_in_loop_planner_is_the_only_planner_a_hardware_job_sees(config):
    for job in ("plans", "emulate", "simulate"):
        cfg = hw_targets.job_config(config, job)
        assert cfg["sim"]["planners"] == [hw_targets.planner_spec(config)]
        assert hw_targets.planner_spec(cfg) == hw_targets.planner_spec(config)
    assert "seeds" not in hw_targets.job_config(config, "plans")["planner"]


def test_config_subset_keeps_only_the_named_paths():
    config = {"a": {"b": 1, "c": {"d": 2, "e": 3}}, "f": 4}
    assert config_subset(config, [("a", "c", "d"), ("f",), ("a", "x")]) == {
        "a": {"c": {"d": 2}},
        "f": 4,
    }


def test_a_refused_rule_says_why():
    assert refuse_unless(True, "off") == []
    with pytest.raises(ConfigError, match="stage is off"):
        refuse_unless(False, "the stage is off")({})


def test_the_twin_folder_cannot_hold_real_logs(tmp_path):
    override = tmp_path / "real.yaml"
    override.write_text(f"hardware:\n  logs_dir: {layout.TWIN_LOGS_DIR}\n")
    with pytest.raises(ConfigError, match="hardware.logs_dir"):
        load_config(override)


def test_one_adapter_folder_for_rules_and_code(config):
    pattern = layout.adapter_dir("{lora_setting}", "{seed}")
    assert pattern == "results/planner/adapters/{lora_setting}/seed{seed}"
    built = api.adapter_dir(layout.ADAPTERS_DIR, "full", 42)
    assert str(built) == pattern.format(lora_setting="full", seed=42)
    spec = {"name": "p", "kind": "adapter", "setting": "full", "seed": 42}
    assert planner_targets.model_files(config, spec)[1] == f"{built}/adapter_model.safetensors"


def test_a_figure_of_a_stage_left_out_cannot_be_built(config):
    cfg = copy.deepcopy(config)
    cfg["report"]["stages"] = ["data", "planner"]
    with pytest.raises(ValueError, match="orbit_sweep reads the outputs of sim"):
        report_targets.figure_inputs(cfg, "orbit_sweep")
    assert report_targets.figure_inputs(cfg, "confusion_seed42")["predictions"]


def test_the_comparison_gets_every_key_it_reads(config):
    cfg = report_targets.job_config(config, "compare")
    for path in compare.config_keys():
        node_full, node_job = config, cfg
        for part in path:
            node_full, node_job = node_full[part], node_job[part]
        assert node_job == node_full, path
    assert "dpi" not in cfg["report"]
