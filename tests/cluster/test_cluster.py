"""The cluster path: profiles, SLURM scripts and (opt-in) a real SLURM run.

The real run (`scripts/slurm/ci_cluster_test.sh`: Debian SLURM + munge on
loopback, the CI subset through `snakemake --executor slurm`, byte-identical
tables) is a step of `scripts/test.sh`, not a test here; these tests check the
static parts everywhere.
"""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[2]
SLURM_DIR = REPO / "scripts" / "slurm"
PROFILES = REPO / "profiles"
RULES_DIR = REPO / "workflow" / "rules"

# Options snakemake-executor-plugin-slurm 2.8.0 sets itself and refuses in
# slurm_extra (its validation.get_forbidden_slurm_options).
FORBIDDEN_EXTRA = re.compile(
    r"--(gres|gpus|mem|time|partition|account|ntasks|cpus-per-task|job-name|output)\b"
)


def _load_module(name: str, path: Path):
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


groups = _load_module("coralplan_slurm_groups", SLURM_DIR / "groups.py")
cluster_jobs = _load_module("coralplan_cluster_jobs", REPO / "benchmarks" / "cluster_jobs.py")


def _profile(name: str) -> dict:
    with open(PROFILES / name / "config.yaml", encoding="utf-8") as fh:
        return yaml.safe_load(fh)


def _rule_blocks():
    """(rule file, rule name, the rule's text) of every rule in workflow/rules."""
    for smk in sorted(RULES_DIR.glob("*.smk")):
        text = smk.read_text(encoding="utf-8")
        for block in re.split(r"\n(?=[ \t]*rule \w+:)", text):
            if m := re.match(r"\s*rule (\w+):", block):
                yield smk, m.group(1), block


def _workflow_rules() -> tuple[set[str], set[str]]:
    by_stage, local = groups.stage_rules(RULES_DIR)
    return {r for rules in by_stage.values() for r in rules}, local


def test_default_profile_is_local_and_minimal():
    prof = _profile("default")
    # Loaded automatically and merged over any --profile: it must not pick an
    # executor, job limits or per-rule resources that would override a cluster
    # profile; its default-resources are the rules' own needs, nothing site-specific.
    for key in ("executor", "set-resources", "jobs", "set-threads"):
        assert key not in prof, f"profiles/default sets {key}"
    assert set(prof["default-resources"]) == {"mem_mb", "runtime"}
    assert prof["rerun-incomplete"] is True
    assert prof["keep-going"] is False


@pytest.mark.parametrize("name", ["slurm", "paper-slurm"])
def test_slurm_profiles_are_valid_for_the_plugin(name):
    prof = _profile(name)
    assert prof["executor"] == "slurm"
    rules, _ = _workflow_rules()
    resources = [prof.get("default-resources") or {}, *(prof.get("set-resources") or {}).values()]
    for res in resources:
        assert not FORBIDDEN_EXTRA.search(str(res.get("slurm_extra", ""))), res
        for key in res:
            assert key not in {"slurm_account", "slurm_partition"} or not str(res[key]).startswith(
                "<"
            ), f"profiles/{name}: placeholder {key} left active"
    # A renamed rule would silently lose its GPU request.
    for rule in prof.get("set-resources") or {}:
        assert rule in rules, f"profiles/{name}: set-resources names unknown rule {rule}"


def test_paper_profile_gives_every_planner_loading_rule_a_gpu():
    prof = _profile("paper-slurm")
    gpu_rules = {
        r
        for r, res in prof["set-resources"].items()
        if res.get("gres") == "gpu:1" or res.get("gpu")
    }
    # Rules whose command loads the planner model (the 7B at paper scale):
    # they pass a base-model folder to their command.
    loading = {
        rule
        for _, rule, block in _rule_blocks()
        if re.search(r"--base-dir|planner_files\(config\)", block)
    }
    assert loading, "found no planner-loading rule; has the rule layout changed?"
    assert loading <= gpu_rules, f"no GPU request for {sorted(loading - gpu_rules)}"


def test_every_rule_declares_threads_log_and_resources_or_takes_the_default():
    default = _profile("default")["default-resources"]
    missing = []
    for smk, rule, block in _rule_blocks():
        for key in ("threads:", "log:"):
            if key not in block:
                missing.append(f"{smk.name}:{rule} lacks {key}")
        for key in ("mem_mb", "runtime"):
            if f"{key}=" not in block and key not in default:
                missing.append(f"{smk.name}:{rule} lacks {key} and profiles/default has none")
    assert not missing, missing


@pytest.mark.parametrize("name", ["slurm", "paper-slurm"])
def test_slurm_defaults_give_no_rule_less_than_the_local_default(name):
    # --workflow-profile replaces profiles/default, so a rule without a
    # resources: block gets these values on the cluster.
    local = _profile("default")["default-resources"]
    cluster = _profile(name)["default-resources"]
    for key, value in local.items():
        assert cluster.get(key, 0) >= value, f"profiles/{name}: {key} below {value}"


RESOURCES = re.compile(r"^    resources: (.+)$", re.MULTILINE)


@pytest.mark.parametrize("profile", ["default", "slurm", "paper-slurm"])
def test_every_job_gets_mem_and_runtime(profile):
    # What Snakemake resolves per job (the rule's block, set-resources or the
    # profile's default-resources), over every job of the CI subset.
    proc = subprocess.run(
        [sys.executable, "-m", "snakemake", "-n", "--forceall", "--nolock"]
        + ["--workflow-profile", f"profiles/{profile}", "--configfile", "config/ci.yaml"],
        cwd=REPO,
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    jobs = re.split(r"\n(?=(?:local)?rule \w+:\n)", proc.stdout)[1:]
    assert len(jobs) > 40, proc.stdout[-2000:]
    lacking = set()
    for job in jobs:
        m = RESOURCES.search(job)
        keys = {kv.split("=")[0] for kv in m.group(1).split(", ")} if m else set()
        if not {"mem_mb", "runtime"} <= keys:
            lacking.add(job.split(":")[0].split()[-1])
    assert not lacking, f"no mem_mb/runtime: {sorted(lacking)}"


def test_groups_one_per_stage_without_local_rules(tmp_path):
    rules = tmp_path / "workflow" / "rules"
    rules.mkdir(parents=True)
    (rules / "a.smk").write_text(
        "localrules:\n    a_small,\n    a_table,\n\n\nrule a_big:\n    shell: 'x'\n\n\n"
        "rule a_small:\n    shell: 'x'\n\n\nif True:\n\n    rule a_cond:\n        shell: 'x'\n\n\n"
        "rule a_table:\n    shell: 'x'\n\n\nuse rule a_big as a_copy with:\n    threads: 2\n"
    )
    (rules / "b.smk").write_text("localrules: b_only\n\n\nrule b_only:\n    shell: 'x'\n")
    args = groups.group_args(tmp_path, components=7)
    assert args[0] == "--groups"
    split = args.index("--group-components")
    assert sorted(args[1:split]) == ["a_big=a", "a_cond=a", "a_copy=a"]
    assert args[split + 1 :] == ["a=7"]


def test_groups_split_where_a_path_leaves_a_stage_and_returns(tmp_path):
    # a_train -> a_score (local) -> a_probe: one group {a_train, a_probe} would depend
    # on itself through a_score. Ranks count the steps through local rules: a_setup
    # (local) -> a_train is 1, a_score -> a_probe 2.
    rules = tmp_path / "workflow" / "rules"
    rules.mkdir(parents=True)
    (rules / "a.smk").write_text(
        "localrules:\n    a_setup,\n    a_score,\n\n\n"
        + "".join(
            f"rule {r}:\n    shell: 'x'\n\n\n" for r in ("a_setup", "a_train", "a_score", "a_probe")
        )  # fmt: skip
    )
    dot = (
        'digraph {\n\t0[label = "a_setup", color = "x"];\n\t1[label = "a_train"];\n'
        '\t2[label = "a_score"];\n\t3[label = "a_probe"];\n\t0 -> 1\n\t1 -> 2\n\t2 -> 3\n}\n'
    )
    edges = groups.rulegraph_edges(dot)
    assert edges == {("a_setup", "a_train"), ("a_train", "a_score"), ("a_score", "a_probe")}
    args = groups.group_args(tmp_path, components=3, edges=edges)
    split = args.index("--group-components")
    assert sorted(args[1:split]) == ["a_probe=a_2", "a_train=a_1"]
    assert args[split + 1 :] == ["a_1=3", "a_2=3"]
    with pytest.raises(ValueError, match="cycle"):
        groups.ranks({"x": "a", "y": "a"}, set(), {("x", "y"), ("y", "x")})


def test_groups_cover_the_real_workflow():
    rules, local = _workflow_rules()
    args = groups.group_args(REPO)
    grouped = {a.split("=")[0] for a in args[1 : args.index("--group-components")]}
    assert grouped == rules - local
    assert not grouped & local


# The rules the issue asks a benchmark of: training, prediction, frames, episodes,
# twin, merge, records and the dHash check.
BENCHMARKED = {
    "data_records",
    "data_dhash",
    "planner_pretrain_data",
    "planner_pretrain",
    "planner_train",
    "planner_predict_full",
    "planner_predict",
    "planner_probes",
    "planner_diagnostics",
    "sim_frames",
    "sim_plans",
    "sim_episode_batch",
    "sim_episode",
    "hardware_frames",
    "hardware_plans",
    "hardware_emulate",
    "hardware_merge",
    "hardware_simulate",
}


def test_benchmark_files_name_their_rule():
    # benchmarks/cluster_jobs.py maps a benchmark file to its rule by its path.
    patterns = {}
    for _, rule, block in _rule_blocks():
        if m := re.search(r'\n\s*benchmark:\s*\n\s*"([^"]+)"', block):
            patterns[rule] = m.group(1)
    assert BENCHMARKED <= set(patterns), f"no benchmark: in {sorted(BENCHMARKED - set(patterns))}"
    root = Path("results/benchmarks")
    for rule, pattern in patterns.items():
        path = Path(re.sub(r"\{\w+\}", "x", pattern))
        assert path.suffix == ".tsv" and path.is_relative_to(root), (rule, pattern)
        assert cluster_jobs.rule_of(path, root) == rule, (rule, pattern)


def test_read_benchmarks(tmp_path):
    header = "s\th:m:s\tmax_rss\tmax_vms\tmax_uss\tmax_pss\tio_in\tio_out\tmean_load\tcpu_time\n"
    files = {
        "sim/episode_batch/reference/T1-orbit.tsv": "2.89\t0:00:02\t334.99\t1\t1\t1\t0\t0\t33\t1.3\n",
        "sim/episode_batch/reference/T1-patch.tsv": "4.00\t0:00:04\t300.00\t1\t1\t1\t0\t0\t33\t1.3\n",
        "data/records.tsv": "20.5\t0:00:20\tNA\tNA\tNA\tNA\tNA\tNA\tNA\tNA\n",
    }
    for name, row in files.items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(header + row)
    runs = cluster_jobs.read_benchmarks(tmp_path)
    assert sorted(runs) == ["data_records", "sim_episode_batch"]
    assert runs["sim_episode_batch"].seconds == [2.89, 4.0]
    assert runs["sim_episode_batch"].max_rss_mb == [334.99, 300.0]
    assert runs["data_records"].seconds == [20.5]
    assert runs["data_records"].max_rss_mb == []
    assert cluster_jobs.main([str(tmp_path), "--markdown"]) == 0
    assert cluster_jobs.main([str(tmp_path / "none")]) == 1


@pytest.mark.parametrize("script", sorted(p.name for p in SLURM_DIR.glob("*.sh")))
def test_scripts_parse(script):
    subprocess.run(["bash", "-n", str(SLURM_DIR / script)], check=True)


def test_slurm_conf_binds_loopback_only():
    start = (SLURM_DIR / "start.sh").read_text(encoding="utf-8")
    for line in (
        "SlurmctldHost=localhost(127.0.0.1)",
        "CommunicationParameters=NoCtldInAddrAny,NoInAddrAny",
        "AccountingStorageType=accounting_storage/none",
        "NodeAddr=127.0.0.1",
    ):
        assert line in start, line
