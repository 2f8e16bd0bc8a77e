"""Config validation and hashing, shared by the Snakefile and the tests.

Each top-level config section is checked against its own JSON schema in
`workflow/schemas/<section>.schema.yaml`, with defaults filled in. Errors name
the section and the key path, and stop the run before any job.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import jsonschema
import yaml

from coralplan.layout import REPO_ROOT, TWIN_LOGS_DIR

SCHEMA_DIR = REPO_ROOT / "workflow" / "schemas"


class ConfigError(ValueError):
    """A config key is missing, unknown or of the wrong value."""


def _with_defaults(validator_class):
    validate_properties = validator_class.VALIDATORS["properties"]

    def set_defaults(validator, properties, instance, schema):
        if isinstance(instance, dict):
            for name, subschema in properties.items():
                if "default" in subschema and name not in instance:
                    instance[name] = json.loads(json.dumps(subschema["default"]))
        yield from validate_properties(validator, properties, instance, schema)

    return jsonschema.validators.extend(validator_class, {"properties": set_defaults})


_Validator = _with_defaults(jsonschema.Draft202012Validator)


def load_schema(name: str, schema_dir: Path | None = None) -> dict:
    with open((schema_dir or SCHEMA_DIR) / f"{name}.schema.yaml", encoding="utf-8") as fh:
        return yaml.safe_load(fh)


def validate_config(config: dict[str, Any], basedir: str | Path | None = None) -> dict[str, Any]:
    """Validate `config` in place (filling defaults); raise ConfigError naming the key."""
    schema_dir = Path(basedir) / "schemas" if basedir else SCHEMA_DIR
    top = load_schema("config", schema_dir)
    _check(config, top, "config")
    for section in top["properties"]:
        sub = schema_dir / f"{section}.schema.yaml"
        if sub.exists() and isinstance(config.get(section), dict):
            _check(config[section], load_schema(section, schema_dir), section)
    _check_cross_keys(config)
    return config


def _check_cross_keys(config: dict[str, Any]) -> None:
    """Rules a JSON schema cannot express naturally."""
    scoring = config["scoring"]
    if scoring["main_setting"] not in scoring["settings"]:
        raise ConfigError(
            f"config key 'scoring.main_setting': '{scoring['main_setting']}' is not one of "
            f"scoring.settings ({', '.join(scoring['settings'])})"
        )
    data = config["data"]
    if data["source"] == "release":
        _check_release(data["release"])
    fractions = data["split"]["fractions"]
    total = sum(fractions.values())
    if abs(total - 1.0) > 1e-9:
        raise ConfigError(f"config key 'data.split.fractions': fractions sum to {total}, not 1")
    _check_planner_base(config["planner"]["base"])
    _check_logs_dir((config.get("hardware") or {}).get("logs_dir"))
    if config["planner"]["pretrain"]["seed"] == data["generator"]["seed"]:
        raise ConfigError(
            "config key 'planner.pretrain.seed': must differ from data.generator.seed "
            "(the pretraining scenes must not repeat CoralVLM's)"
        )


def _check_release(release: dict[str, Any]) -> None:
    """A release root and its manifest that exist now, checked at parse time like
    `planner.base`: else the dry run passes and every job is scheduled, to fail in
    data_records."""
    root = release["root"]
    if not root:
        raise ConfigError("config key 'data.release.root': required when data.source is 'release'")
    if not Path(root).is_dir():
        raise ConfigError(
            f"config key 'data.release.root': '{root}' is not a folder (a CoralVLM release "
            "holding the manifest and the images)"
        )
    if not (Path(root) / release["manifest"]).is_file():
        raise ConfigError(
            f"config key 'data.release.manifest': '{release['manifest']}' is not a file in "
            f"the release root '{root}'"
        )


def _check_planner_base(base: str) -> None:
    """`planner.base` is 'tiny' or a model folder that exists now. Checked at parse time
    because Snakemake keeps an existing output whose producer's input is missing: with
    a finished run in results/, a wrong folder would silently rescore the old model."""
    if base == "tiny":
        return
    if not (Path(base) / "config.json").is_file():
        raise ConfigError(
            f"config key 'planner.base': '{base}' is neither 'tiny' nor a model folder "
            "holding config.json (a local Qwen2.5-VL-7B-Instruct in save_pretrained layout; "
            "nothing is downloaded)"
        )


def _check_logs_dir(logs_dir: str | None) -> None:
    """Real recordings never lie where the emulated twin writes its own: the twin's rule
    could otherwise overwrite one."""
    if logs_dir is None:
        return
    # Both relative to the working directory, as the rules read them.
    twin, given = Path(TWIN_LOGS_DIR).resolve(), Path(logs_dir).resolve()
    if given == twin or twin in given.parents or given in twin.parents:
        raise ConfigError(
            f"config key 'hardware.logs_dir': '{logs_dir}' holds or lies in the emulated "
            f"twin's folder {TWIN_LOGS_DIR}; keep real recordings outside results/"
        )


def _check(instance: Any, schema: dict, where: str) -> None:
    errors = sorted(_Validator(schema).iter_errors(instance), key=lambda e: list(e.path))
    if errors:
        lines = []
        for err in errors:
            key = ".".join([where, *map(str, err.absolute_path)])
            lines.append(f"config key '{key}': {err.message}")
        raise ConfigError("invalid configuration:\n  " + "\n  ".join(lines))


def merge_config(base: dict[str, Any], override: dict[str, Any]) -> dict[str, Any]:
    """Recursive update of `base` by `override`, as Snakemake applies `--configfile`."""
    for key, value in override.items():
        if isinstance(value, dict) and isinstance(base.get(key), dict):
            merge_config(base[key], value)
        else:
            base[key] = value
    return base


def load_config(*overrides: str | Path | None) -> dict[str, Any]:
    """The embedded default config with override files applied, validated (for scripts)."""
    with open(REPO_ROOT / "config" / "config.yaml", encoding="utf-8") as fh:
        config = yaml.safe_load(fh)
    for path in overrides:
        if path:
            with open(path, encoding="utf-8") as fh:
                merge_config(config, yaml.safe_load(fh) or {})
    return validate_config(config)


def config_hash(config: dict[str, Any]) -> str:
    """Short stable hash of the resolved config, stamped on every table."""
    blob = json.dumps(config, sort_keys=True, default=str).encode()
    return hashlib.sha256(blob).hexdigest()[:12]


# What a provenance stamp's data-source label reads (coralplan.provenance.data_source_label).
PROVENANCE_KEYS = (("data", "source"), ("data", "release"), ("hardware", "logs_dir"))


def provenance_keys(config: dict[str, Any], hardware: bool = True) -> dict[str, Any]:
    """The keys every job config carries beside its own, for its provenance stamp.
    `hardware=False` for the stages whose stamp names only the CoralVLM data (data,
    planner)."""
    return config_subset(config, PROVENANCE_KEYS if hardware else PROVENANCE_KEYS[:2])


def scoring_with(config: dict[str, Any], *settings: str) -> dict[str, Any]:
    """config['scoring'] holding only the named settings (default: the main one): a
    scoring job gets the settings it scores under, so a new one reruns no other job."""
    scoring = config["scoring"]
    names = settings or (scoring["main_setting"],)
    return {
        **{k: v for k, v in scoring.items() if k != "settings"},
        "settings": {name: scoring["settings"][name] for name in names},
    }


def refuse_unless(allowed: bool, message: str):
    """A rule input that is nothing while `allowed`, else an input function failing with
    `message`: the rules of a stage the config leaves out stay defined (the target lists
    decide what is built), but naming one of their outputs cannot build it."""
    if allowed:
        return []

    def refuse(wildcards):  # noqa: ARG001 (Snakemake passes the job's wildcards)
        raise ConfigError(message)

    return refuse


def config_subset(config: dict[str, Any], keys) -> dict[str, Any]:
    """The part of `config` at the key paths `keys` (tuples of keys), nested as in
    `config`; a path the config does not hold is left out."""
    out: dict[str, Any] = {}
    for path in keys:
        node: Any = config
        for part in path:
            if not isinstance(node, dict) or part not in node:
                break
            node = node[part]
        else:
            target = out
            for part in path[:-1]:
                target = target.setdefault(part, {})
            target[path[-1]] = json.loads(json.dumps(node))
    return out
