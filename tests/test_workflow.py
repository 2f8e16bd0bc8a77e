"""The Snakefile parses, validates config before any job, and builds the DAG."""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from coralplan.layout import REPO_ROOT
from tests.snakemake_tree import run_snakemake


def test_bad_config_key_stops_before_any_job(tree, tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("data:\n  split:\n    per_clas: 10\n")
    result = run_snakemake(tree, "-n", "--configfile", str(bad))
    assert result.returncode != 0
    assert "config key 'data.split'" in result.stderr + result.stdout
    assert "per_clas" in result.stderr + result.stdout


def test_a_single_target_builds_only_what_it_needs(tree):
    result = run_snakemake(tree, "-n", "results/data/split_report.md", "--quiet", "rules")
    assert result.returncode == 0, result.stderr
    out = result.stdout + result.stderr
    assert "data_splits" in out and "data_records" in out
    assert "data_dhash" not in out


@pytest.mark.parametrize("configfile", [None, "config/ci.yaml"])
def test_dry_run_of_every_profile(tree, configfile):
    args = ["-n", "--quiet", "rules"] + (["--configfile", configfile] if configfile else [])
    result = run_snakemake(tree, *args)
    assert result.returncode == 0, result.stderr[-2000:]


def test_a_batched_hardware_output_of_a_stage_left_out_names_the_stage(tree, tmp_path):
    # The batched rules (one job over every recording) keep their per-recording outputs
    # with the stage off, so naming one refuses with the reason, not "no rule".
    off = tmp_path / "off.yaml"
    off.write_text("hardware:\n  enabled: false\n")
    out = "results/hardware/episodes/hw-P001.parquet"
    result = run_snakemake(tree, "-n", out, "--configfile", "config/ci.yaml", str(off))
    assert result.returncode != 0
    assert "the hardware stage is off" in result.stdout + result.stderr


def test_paper_profile_needs_the_base_model_folder(tree, tmp_path):
    missing = run_snakemake(tree, "-n", "--quiet", "rules", "--configfile", "config/paper.yaml")
    assert missing.returncode != 0
    assert "Qwen2.5-VL-7B-Instruct" in missing.stdout + missing.stderr
    assert "config key 'planner.base'" in missing.stdout + missing.stderr
    base = tmp_path / "Qwen2.5-VL-7B-Instruct"
    base.mkdir()
    local = tmp_path / "site.yaml"
    local.write_text(f"planner:\n  base: {base}\n")
    args = ["-n", "--quiet", "rules", "--configfile", "config/paper.yaml", str(local)]
    no_config = run_snakemake(tree, *args)
    assert no_config.returncode != 0, "a folder without config.json is not a model"
    assert "config key 'planner.base'" in no_config.stdout + no_config.stderr
    (base / "config.json").write_text("{}")
    result = run_snakemake(tree, *args)
    assert result.returncode == 0, result.stderr[-2000:]


# -- Rerun scope: on a finished CI-subset run, a config change schedules only the jobs
# that read the changed keys (params are job-scoped; see workflow/common.smk).

CI_CONFIG = "config/ci.yaml"


@pytest.fixture(scope="module")
def finished_subset(tmp_path_factory):
    """A finished CI-subset run of this tree: the one scripts/test.sh made just before
    ($CORALPLAN_FINISHED_SUBSET), else a fresh run (a few minutes)."""
    given = os.environ.get("CORALPLAN_FINISHED_SUBSET")
    if given:
        tree = Path(given)
    else:
        tree = tmp_path_factory.mktemp("subset") / "tree"
        subprocess.run(
            ["bash", str(REPO_ROOT / "scripts" / "run_subset.sh"), str(tree), "--quiet"],
            check=True,
            env={**os.environ, "PYTHONPATH": str(tree)},
        )
    result = run_snakemake(tree, "-n", "--configfile", CI_CONFIG)
    assert result.returncode == 0, result.stderr[-2000:]
    assert "Nothing to be done" in result.stdout + result.stderr, (
        f"{tree} is not a finished CI-subset run of this checkout"
    )
    return tree


def rerun_jobs(tree: Path, extra_config: str, tmp_path: Path) -> dict[str, int]:
    """Rule -> number of jobs a dry run schedules with `extra_config` on top of the CI subset."""
    extra = tmp_path / "extra.yaml"
    extra.write_text(extra_config)
    result = run_snakemake(tree, "-n", "--quiet", "rules", "--configfile", CI_CONFIG, str(extra))
    assert result.returncode == 0, result.stderr[-2000:]
    jobs = {}
    for line in (result.stdout + result.stderr).splitlines():
        fields = line.split()
        if len(fields) == 2 and fields[1].isdigit() and fields[0] not in ("total", "all"):
            jobs[fields[0]] = int(fields[1])
    return jobs


def test_a_new_threshold_setting_reruns_only_scoring_and_report(finished_subset, tmp_path):
    jobs = rerun_jobs(
        finished_subset,
        "scoring:\n  settings:\n    Loose:\n"
        "      {patch_min_fraction: 0.75, patch_tolerance_m: 0.06, survey_min_span_m: 3.4}\n",
        tmp_path,
    )
    # Its own rescoring of both cohorts, then Table III, the margins and the figures.
    assert jobs.get("scoring_sim") == 2, jobs
    assert "scoring_sim_table_sensitivity" in jobs, jobs
    assert {rule.split("_")[0] for rule in jobs} <= {"scoring", "report"}, jobs
    assert "scoring_sim_table_exec" not in jobs, jobs  # Table II reads the main setting


def test_a_new_training_seed_reruns_only_the_planner_tables(finished_subset, tmp_path):
    jobs = rerun_jobs(finished_subset, "planner:\n  seeds: [42, 43]\n", tmp_path)
    # One adapter per setting for seed 43, their predictions, the scores and Table I.
    assert jobs.get("planner_train") == 3, jobs
    assert jobs.get("planner_predict_full") == 1 and jobs.get("planner_predict") == 2, jobs
    assert "planner_table" in jobs and "report_compare" in jobs, jobs
    assert {rule.split("_")[0] for rule in jobs} <= {"planner", "report"}, jobs
    # Simulation and hardware run the seed-42 planner only.
    assert not any(rule.startswith(("sim_", "hardware_", "scoring_")) for rule in jobs), jobs


def test_a_changed_twin_parameter_reruns_only_hardware_and_report(finished_subset, tmp_path):
    jobs = rerun_jobs(finished_subset, "hardware:\n  twin:\n    current_mps: 0.02\n", tmp_path)
    # One batched job each over the 3 pairs (workflow/rules/hardware.smk).
    assert jobs.get("hardware_emulate") == 1 and jobs.get("hardware_merge") == 1, jobs
    assert "hardware_paired" in jobs, jobs
    # The twin's camera makes the initial frames the planner sees, so the plans and the
    # simulated counterparts may follow; no other stage reads the twin.
    assert {rule.split("_")[0] for rule in jobs} <= {"hardware", "report"}, jobs


def test_a_changed_figure_dpi_reruns_only_the_figures(finished_subset, tmp_path):
    jobs = rerun_jobs(finished_subset, "report:\n  dpi: 120\n", tmp_path)
    assert jobs, "a new dpi must redraw the figures"
    assert all(rule.startswith("report_fig_") for rule in jobs), jobs


# -- CPU numerics: a job the workflow starts runs under the pinned setting ------------

# Loaded by every Python process of the run through PYTHONPATH: records what the
# process saw at start (inherited from Snakemake) and at exit (after its own imports).
_ENV_PROBE = """
import atexit, json, os, sys
_out = os.environ.get("CORALPLAN_TEST_ENV_PROBE")
_keys = {keys!r}
if _out:
    _start = {{k: os.environ.get(k) for k in _keys}}

    def _dump():
        os.makedirs(_out, exist_ok=True)
        record = {{"argv": sys.argv, "start": _start,
                  "exit": {{k: os.environ.get(k) for k in _keys}}}}
        with open(os.path.join(_out, f"{{os.getpid()}}.json"), "w") as fh:
            json.dump(record, fh)

    atexit.register(_dump)
"""


def test_a_job_started_through_the_workflow_sees_the_pinned_numerics(tree, tmp_path):
    from coralplan.runtime import NUMERICS_ENV, cpu_info

    if not cpu_info()["avx2"]:
        pytest.skip("no AVX2 here: the pin does not apply")
    work = tmp_path / "tree"
    shutil.copytree(tree, work)
    probe = tmp_path / "probe"
    probe.mkdir()
    (probe / "sitecustomize.py").write_text(_ENV_PROBE.format(keys=sorted(NUMERICS_ENV)))
    env = {k: v for k, v in os.environ.items() if k not in NUMERICS_ENV and k != "PYTHONPATH"}
    env.update(PYTHONPATH=str(probe), CORALPLAN_TEST_ENV_PROBE=str(tmp_path / "seen"))
    cmd = [sys.executable, "-m", "snakemake", "--configfile", "config/ci.yaml", "--cores", "1"]
    result = subprocess.run(
        [*cmd, "results/hardware/pairs.csv"], capture_output=True, text=True, cwd=work, env=env
    )
    assert result.returncode == 0, result.stderr[-2000:]
    seen = [json.loads(p.read_text()) for p in (tmp_path / "seen").glob("*.json")]
    jobs = [s for s in seen if "coralplan/hardware/__main__.py" in s["argv"][0]]
    assert len(jobs) == 1, [s["argv"] for s in seen]
    # Inherited from Snakemake (which imported coralplan through workflow/common.smk)
    # and set again by the job's own `import coralplan`.
    assert jobs[0]["start"] == NUMERICS_ENV
    assert jobs[0]["exit"] == NUMERICS_ENV


def test_hardware_merge_from_a_logs_dir_with_a_space_a_quote_and_shell_syntax(tree, tmp_path):
    """Rules quote every path: a lab folder like `Pool Trials` neither splits an
    argument nor, with shell syntax in its name, runs anything."""
    from tests.hardware.conftest import make_log

    logs = tmp_path / "Pool Trials" / "it's $(touch PWNED)"
    make_log(logs, "hw-P001", n_frames=40)
    extra = tmp_path / "logs.yaml"
    extra.write_text(f"hardware:\n  logs_dir: {json.dumps(str(logs))}\n")
    out = "results/hardware/episodes/hw-P001.parquet"
    result = run_snakemake(tree, "--configfile", "config/ci.yaml", str(extra), "--cores", "1", out)
    assert result.returncode == 0, (result.stdout + result.stderr)[-3000:]
    assert (tree / out).is_file()
    assert not list(tree.rglob("PWNED")) and not list(tmp_path.rglob("PWNED"))
    report = json.loads((tree / "results/hardware/merge/hw-P001.json").read_text())
    assert report["folder"] == str(logs / "hw-P001")
    shutil.rmtree(tree / "results")  # the module's other tests dry-run an empty tree
