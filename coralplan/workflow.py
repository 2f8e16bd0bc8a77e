"""Config validation and hashing, shared by the Snakefile and the tests.

Each top-level config section is checked against its own JSON schema in
`workflow/schemas/<section>.schema.yaml`, with defaults filled in. Errors name
the section and the key path, and stop the run before any job.
"""

from __future__ import annotations

import functools
import hashlib
import json
import re
from pathlib import Path
from typing import Any

import yaml

from coralplan.layout import REPO_ROOT, TWIN_LOGS_DIR

SCHEMA_DIR = REPO_ROOT / "workflow" / "schemas"


class ConfigError(ValueError):
    """A config key is missing, unknown or of the wrong value."""


@functools.cache
def _validator():
    """The schema validator that fills in defaults. jsonschema is imported here: only
    Snakemake validates, and every job imports this module for the rest."""
    import jsonschema

    base = jsonschema.Draft202012Validator
    validate_properties = base.VALIDATORS["properties"]

    def set_defaults(validator, properties, instance, schema):
        if isinstance(instance, dict):
            for name, subschema in properties.items():
                if "default" in subschema and name not in instance:
                    instance[name] = json.loads(json.dumps(subschema["default"]))
        yield from validate_properties(validator, properties, instance, schema)

    return jsonschema.validators.extend(base, {"properties": set_defaults})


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
    _check_assumptions(config, schema_dir)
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
    _check_tether(config.get("sim") or {})
    _check_planner_base(config["planner"]["base"])
    _check_logs_dir((config.get("hardware") or {}).get("logs_dir"))
    if config["planner"]["pretrain"]["seed"] == data["generator"]["seed"]:
        raise ConfigError(
            "config key 'planner.pretrain.seed': must differ from data.generator.seed "
            "(the pretraining scenes must not repeat CoralVLM's)"
        )


# Sim keys that define which episodes exist (the suite) or what is read beside the
# episodes, not how an episode runs: an assumption cohort keeps the suite.
SUITE_KEYS = ("targets", "turbidity", "lighting", "primitives", "unlabelled", "task_texts",
              "planners", "sensitivity")  # fmt: skip
LABEL_PATTERN = re.compile(r"^[A-Za-z0-9._-]+$")


def sim_key_value(sim: dict[str, Any], key: str) -> Any:
    """The value at dotted path `key` of the sim config; KeyError naming the missing part."""
    node: Any = sim
    for depth, part in enumerate(key.split(".")):
        if not isinstance(node, dict) or part not in node:
            raise KeyError(".".join(key.split(".")[: depth + 1]))
        node = node[part]
    return node


def with_sim_key(sim: dict[str, Any], key: str, value: Any) -> dict[str, Any]:
    """A deep copy of the sim config with dotted path `key` set to `value`."""
    out = json.loads(json.dumps(sim))
    *parents, leaf = key.split(".")
    node = out
    for part in parents:
        node = node[part]
    node[leaf] = json.loads(json.dumps(value))
    return out


def value_label(value: Any) -> str:
    """A value's name in paths and tables: 0.03 -> '0.03', [0, -3, 2] -> '0_-3_2',
    true -> 'true' (checked to be a plain file name)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list):
        return "_".join(value_label(v) for v in value)
    return str(value)


def _check_assumptions(config: dict[str, Any], schema_dir: Path) -> None:
    """Every assumption entry names an existing sim key outside the suite, and each of
    its values gives a valid sim config (the sim schema and the cross-key rules),
    with a distinct path-safe label."""
    section = config.get("assumptions")
    if not isinstance(section, dict) or not isinstance(config.get("sim"), dict):
        return
    sim_schema = load_schema("sim", schema_dir)
    names = [e["name"] for e in section["entries"]]
    if len(set(names)) != len(names):
        raise ConfigError(f"config key 'assumptions.entries': duplicate names {names}")
    for i, entry in enumerate(section["entries"]):
        where = f"assumptions.entries[{i}] ({entry['name']})"
        key = entry["key"]
        if key.split(".")[0] in SUITE_KEYS:
            raise ConfigError(
                f"config key '{where}.key': 'sim.{key}' defines the episode suite, not an "
                f"assumption of its execution (not one of sim.{', sim.'.join(SUITE_KEYS)})"
            )
        try:
            sim_key_value(config["sim"], key)
        except KeyError as exc:
            raise ConfigError(
                f"config key '{where}.key': 'sim.{key}' is not a key of the sim config "
                f"('sim.{exc.args[0]}' does not exist)"
            ) from None
        labels = [value_label(v) for v in entry["values"]]
        for j, (value, label) in enumerate(zip(entry["values"], labels, strict=True)):
            repeated = labels.count(label) > 1 or entry["values"].count(value) > 1
            if not LABEL_PATTERN.match(label) or repeated:
                raise ConfigError(
                    f"config key '{where}.values[{j}]': {value!r} gives the label '{label}', "
                    "which is not a plain file name or repeats another value's"
                )
            overridden = {**config, "sim": with_sim_key(config["sim"], key, value)}
            try:
                _check(overridden["sim"], sim_schema, "sim")
                _check_cross_keys(overridden)
            except ConfigError as exc:
                raise ConfigError(
                    f"config key '{where}.values[{j}]': sim.{key} = {value!r} is not a valid "
                    f"sim config: {exc}"
                ) from None


def _check_tether(sim: dict[str, Any]) -> None:
    """A tether cannot pay out more than reaches across the pool: a longer one would
    never go taut, so its length would decide nothing while looking like a setting.
    And the mocap rigid body cannot need more markers than its tree has."""
    nav = sim.get("navigation") or {}
    if "min_markers" in nav and nav["min_markers"] > len(nav["marker_tree_m"]):
        raise ConfigError(
            f"config key 'sim.navigation.min_markers': {nav['min_markers']} is more than the "
            f"{len(nav['marker_tree_m'])} markers of sim.navigation.marker_tree_m"
        )
    pool, tether = sim.get("pool"), sim.get("tether")
    if not pool or not tether:
        return
    diagonal = (pool["length_m"] ** 2 + pool["width_m"] ** 2 + pool["depth_m"] ** 2) ** 0.5
    if tether["length_m"] > diagonal:
        raise ConfigError(
            f"config key 'sim.tether.length_m': {tether['length_m']} m is longer than the "
            f"pool's diagonal ({diagonal:.2f} m for sim.pool {pool['length_m']} x "
            f"{pool['width_m']} x {pool['depth_m']} m)"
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
    errors = sorted(_validator()(schema).iter_errors(instance), key=lambda e: list(e.path))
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
