"""Where the workflow's files lie: the one layout the rules and the code share.

A floor module (it imports no stage): every results path or path pattern that
a rule and the package both need is named here once. Functions take the
folder they build under (default: the workflow's own), so a test or a
benchmark can lay the same files out elsewhere, and they accept Snakemake
wildcard strings (`adapter_dir("{lora_setting}", "{seed}")` is a pattern).
"""

from __future__ import annotations

from pathlib import Path

# What the package ships (resources/) and where the workflow lies.
REPO_ROOT = Path(__file__).resolve().parent.parent
RESOURCES = REPO_ROOT / "resources"

RESULTS = "results"
LOGS_DIR = f"{RESULTS}/logs"

# Data stage
DATA_DIR = f"{RESULTS}/data"
RECORDS = f"{DATA_DIR}/records.parquet"
DHASH = f"{DATA_DIR}/dhash.parquet"
SPLITS_DIR = f"{DATA_DIR}/splits"
SPLIT_NAMES = ("train", "val", "test", "wild", "physical")

# Planner stage
PLANNER_DIR = f"{RESULTS}/planner"
TINY_BASE_DIR = f"{PLANNER_DIR}/base"
PRETRAIN_DIR = f"{PLANNER_DIR}/pretrain"
ADAPTERS_DIR = f"{PLANNER_DIR}/adapters"
PLANNER_SCORES = f"{PLANNER_DIR}/scores.parquet"
PLANNER_PROBES = f"{PLANNER_DIR}/probes.parquet"

# Sim and scoring stages
SIM_DIR = f"{RESULTS}/sim"
SIM_SCENE = f"{SIM_DIR}/scene.xml"
SIM_MANIFEST = f"{SIM_DIR}/manifest.parquet"
SIM_FRAMES_DIR = f"{SIM_DIR}/frames"
SCORING_DIR = f"{RESULTS}/scoring"

# Hardware stage
HW_DIR = f"{RESULTS}/hardware"
HW_MANIFEST = f"{HW_DIR}/pairs.csv"
HW_FRAMES_DIR = f"{HW_DIR}/frames"
HW_PLANS = f"{HW_DIR}/plans.parquet"
# The emulated twin's log folders: inside results/, never in hardware.logs_dir,
# so the emulator can never overwrite a real recording.
TWIN_LOGS_DIR = f"{HW_DIR}/logs"

# Tables of every stage, figures and the comparison with the paper
TABLES_DIR = f"{RESULTS}/tables"
FIG_DIR = f"{RESULTS}/figures"
COMPARE_STEM = f"{RESULTS}/compare_to_paper"


def split_file(split: str, splits_dir: str | Path = SPLITS_DIR) -> str:
    return f"{splits_dir}/{split}.parquet"


def adapter_dir(setting: str, seed: int | str, adapters_dir: str | Path = ADAPTERS_DIR) -> str:
    """The LoRA adapter folder of one (setting, seed)."""
    return f"{adapters_dir}/{setting}/seed{seed}"


def majority_plan(adapters_dir: str | Path = ADAPTERS_DIR) -> str:
    """The majority-class plan (the `majority` reference planner's model)."""
    return f"{adapters_dir}/majority/plan.json"


def prediction_file(model: str, split: str, planner_dir: str | Path = PLANNER_DIR) -> str:
    """One scored model's predictions on one split (`model`: targets.adapter_name ...)."""
    return f"{planner_dir}/predictions/{model}/{split}.parquet"


def counterfactual_file(model: str, planner_dir: str | Path = PLANNER_DIR) -> str:
    return f"{planner_dir}/counterfactual/{model}.parquet"


def sim_plans(planner: str) -> str:
    return f"{SIM_DIR}/{planner}/plans.parquet"


def sim_episode_log(planner: str, episode_id: str) -> str:
    """One frozen episode log of a sim planner's cohort."""
    return f"{SIM_DIR}/{planner}/episodes/{episode_id}.parquet"


def score_file(cohort: str, setting: str) -> str:
    """A scoring cohort's per-episode scores under one named acceptance setting."""
    return f"{SCORING_DIR}/{cohort}/{setting}.parquet"


# Assumption cohorts (results/tables/assumptions.*): the executor-only suite rerun with
# one sim key set to one value, under results/sim/assumptions/<name>/<value label>/.
ASSUMPTIONS_DIR = f"{SIM_DIR}/assumptions"
ASSUMPTIONS_SCORING_DIR = f"{SCORING_DIR}/assumptions"
ASSUMPTIONS_STEM = f"{TABLES_DIR}/assumptions"


def assumption_dir(name: str, label: str) -> str:
    return f"{ASSUMPTIONS_DIR}/{name}/{label}"


def assumption_episode_log(name: str, label: str, planner: str, episode_id: str) -> str:
    return f"{assumption_dir(name, label)}/{planner}/episodes/{episode_id}.parquet"


def assumption_score_file(name: str, label: str, setting: str) -> str:
    return f"{ASSUMPTIONS_SCORING_DIR}/{name}/{label}/{setting}.parquet"


def hw_frame(episode_id: str) -> str:
    """The initial on-board frame the hardware stage's batched planner reads."""
    return f"{HW_FRAMES_DIR}/{episode_id}.png"


def hw_episode_log(hw_id: str) -> str:
    """A hardware recording merged into an episode log."""
    return f"{HW_DIR}/episodes/{hw_id}.parquet"


def hw_merge_report(hw_id: str) -> str:
    return f"{HW_DIR}/merge/{hw_id}.json"


def hw_sim_episode_log(sim_id: str) -> str:
    """The simulated counterpart of a pair."""
    return f"{HW_DIR}/sim/episodes/{sim_id}.parquet"


def table_stem(name: str) -> str:
    """A table's path without its extension (the writer adds .tex, .md, .csv)."""
    return f"{TABLES_DIR}/{name}"
