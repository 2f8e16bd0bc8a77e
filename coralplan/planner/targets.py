"""Targets and file names of the planner stage (used by rules, scoring and tests)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from coralplan import layout
from coralplan.workflow import provenance_keys

# planner.pretrain keys that decide the corpus (rendering, text) and the training.
PRETRAIN_DATA_KEYS = ("seed", "images", "texts", "pool_share")
PRETRAIN_TRAIN_KEYS = (
    "seed",
    "vision_epochs",
    "vision_lr",
    "attribute_weights",
    "epochs",
    "lr",
    "batch_size",
    "log_every",
)
RULE_MODELS = ("majority", "keyword")


def base_dir(config: Mapping[str, Any]) -> str:
    """The base model folder: built by planner_base (tiny) or a local 7B folder."""
    base = config["planner"]["base"]
    return layout.TINY_BASE_DIR if base == "tiny" else str(base)


def model_files(config: Mapping[str, Any], spec: Mapping[str, Any]) -> list[str]:
    """What the planner of one `sim.planners` entry loads (so its jobs wait for training):
    the base and the adapter, the majority plan, or nothing (keyword rules, reference)."""
    if spec["kind"] == "adapter":
        adapter = layout.adapter_dir(spec["setting"], int(spec["seed"]))
        return [base_dir(config), f"{adapter}/adapter_model.safetensors"]
    if spec["kind"] == "majority":
        return [layout.majority_plan()]
    return []


def pretrain_data_config(config: Mapping[str, Any]) -> dict[str, Any]:
    """What the pretraining corpus depends on (images at the tiny base's resolution)."""
    cfg = config["planner"]["pretrain"]
    return {
        **{k: cfg[k] for k in PRETRAIN_DATA_KEYS},
        "image_size": config["planner"]["tiny"]["image_size"],
    }


def pretrain_corpus_files(config: Mapping[str, Any]) -> list[str]:
    """The pretraining corpus, when there is one (tiny base only)."""
    return [f"{layout.PRETRAIN_DIR}/corpus.parquet"] if config["planner"]["base"] == "tiny" else []


def pretrain_train_config(config: Mapping[str, Any]) -> dict[str, Any]:
    cfg = config["planner"]["pretrain"]
    return {k: cfg[k] for k in PRETRAIN_TRAIN_KEYS}


def data_root(config: Mapping[str, Any]) -> str:
    data = config.get("data", {})
    if data.get("source") == "release":
        return str(data["release"]["root"])
    return layout.DATA_DIR


def inference_options(config: Mapping[str, Any]) -> dict[str, Any]:
    """The planner's decoding options, as `api.load_planner` keywords: every stage that runs
    the planner (offline predictions, sim and hardware plans) decodes the same way."""
    planner = config["planner"]
    return {
        "constrained": planner["constrained"],
        "compute": planner["compute"],
        **planner["inference"],
    }


# The adapter settings whose held-out operator phrasings planner_diagnostics reports.
HELDOUT_SETTINGS = ("full", "instruction_only")


def heldout_adapter_files(config: Mapping[str, Any]) -> list[str]:
    """The adapters the diagnostics' held-out phrasings run (full and instruction-only)."""
    cfg = config["planner"]
    return [
        f"{layout.adapter_dir(st, int(sd))}/adapter_model.safetensors"
        for st in HELDOUT_SETTINGS
        if st in cfg["settings"]
        for sd in cfg["seeds"]
    ]


def adapter_name(setting: str, seed: int | str) -> str:
    """A trained model's name (a string seed may be a wildcard, "{seed}")."""
    return f"{setting}-seed{seed}"


def shuffle_name(seed: int | str, shuffle_seed: int) -> str:
    return f"{adapter_name('full', seed)}-shuffle{int(shuffle_seed)}"


def full_model_names(seed: int | str, shuffle_seeds) -> list[str]:
    """What one `full` adapter's predict job writes: itself, then its image shuffles."""
    return [adapter_name("full", seed), *(shuffle_name(seed, s) for s in shuffle_seeds)]


# planner keys each table job reads (with the data source its provenance stamp names).
JOB_KEYS = {
    "score": ("eval_splits", "settings", "seeds", "shuffle_seeds"),
    "table": ("eval_splits", "seeds"),
    "counterfactual": (),
    "probes": ("compute",),
    "diagnostics": ("eval_splits", "compute", "seeds", "settings", "constrained", "inference"),
}


def job_config(config: Mapping[str, Any], job: str) -> dict[str, Any]:
    """What the planner table job `job` reads of the config: its params, and what its
    provenance stamp hashes (a change elsewhere does not rerun it)."""
    return {
        "planner": {key: config["planner"][key] for key in JOB_KEYS[job]},
        **provenance_keys(config, hardware=False),
    }


def models(config: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Every scored model: name, family (Table I row), training seed, shuffle seed."""
    cfg = config["planner"]
    out = [{"model": m, "family": m, "seed": None, "shuffle_seed": None} for m in RULE_MODELS]
    for setting in cfg["settings"]:
        for seed in cfg["seeds"]:
            out.append(
                {
                    "model": adapter_name(setting, seed),
                    "family": setting,
                    "seed": int(seed),
                    "shuffle_seed": None,
                }
            )
            if setting == "full":
                for s in cfg["shuffle_seeds"]:
                    out.append(
                        {
                            "model": shuffle_name(seed, s),
                            "family": "shuffled",
                            "seed": int(seed),
                            "shuffle_seed": int(s),
                        }
                    )
    return out


def prediction_files(config: Mapping[str, Any]) -> list[str]:
    splits = config["planner"]["eval_splits"]
    return [layout.prediction_file(m["model"], s) for m in models(config) for s in splits]


def counterfactual_files(config: Mapping[str, Any]) -> list[str]:
    cfg = config["planner"]
    return [
        layout.counterfactual_file(adapter_name(st, sd))
        for st in cfg["settings"]
        for sd in cfg["seeds"]
    ]


def final_targets(config: Mapping[str, Any]) -> list[str]:
    return [
        f"{layout.TABLES_DIR}/{t}.{ext}"
        for t in ("planning", "counterfactual", "planner_diagnostics")
        for ext in ("tex", "md", "csv")
    ]
