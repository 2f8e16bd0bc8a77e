"""Did a run reproduce ours? SHA-256 checksums of a finished run against a manifest.

What is checked (every file under the results folder but `logs/` and `benchmarks/`):
- text tables and reports (`.csv`, `.md`, `.tex`): hashed with their provenance
  stamp dropped, every `# key: ...` line of a CSV, `<!-- key: ... -->` line of a
  Markdown file and `% key: ...` line of a LaTeX file (host-specific: CPU model,
  package versions, paths);
- Parquet frames (splits, records, predictions, episode logs, scores: what the
  tables and figures are drawn from): hashed per column over the Arrow data, with
  the file's `coralplan.*` metadata but `coralplan.provenance`, so neither the
  Parquet writer's version stamp nor provenance enters;
- safetensors (LoRA adapters, the tiny base): the bytes.
Figures' images (`.png`, `.pdf`, drawn by matplotlib/FreeType) and JSON/XML files
are not checked; their data is. The stamp is checked apart: the manifest records
the config hash and the environment (package versions, CPU numerics level, CPU),
and a difference there is reported as such, not as a bare mismatch.
"""

from __future__ import annotations

import csv
import hashlib
import json
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from coralplan.io import write_json
from coralplan.layout import RESOURCES
from coralplan.provenance import package_versions
from coralplan.runtime import cpu_info, numerics
from coralplan.workflow import config_hash, load_config

FORMAT = 1
MANIFEST_DIR = RESOURCES / "repro"
DEFAULT_MANIFEST = MANIFEST_DIR / "default.json"
SKIPPED_DIRS = ("logs", "benchmarks")
TEXT_SUFFIXES = (".csv", ".md", ".tex")
BINARY_SUFFIXES = (".safetensors",)
# Text files up to this size keep their lines in the manifest, so that a
# difference can be shown as the first differing cell or line.
LINES_MAX_BYTES = 64 * 1024
# Provenance stamp lines (coralplan.tables): comment lines `KEY: value`, in the
# comment syntax of each format, wherever they are (compare_to_paper.md has a
# heading above its stamp).
STAMP = {
    ".csv": re.compile(r"^# ([A-Za-z_]\w*): (.*)$"),
    ".md": re.compile(r"^<!-- ([A-Za-z_]\w*): (.*) -->$"),
    ".tex": re.compile(r"^% ([A-Za-z_]\w*): (.*)$"),
}
# Stamp keys that describe the environment (the rest, e.g. data_source, are per run).
ENV_KEYS = ("packages", "numerics", "cpu")


# How each committed manifest is regenerated (printed by verify when files differ).
REGENERATE = {
    "ci-subset.json": (
        "bash scripts/run_subset.sh /tmp/coralplan-ci-subset && python -m coralplan.report "
        "manifest --configfile config/ci.yaml --results /tmp/coralplan-ci-subset/results "
        "--out resources/repro/ci-subset.json"
    ),
    "default.json": (
        "snakemake && python -m coralplan.report manifest --out resources/repro/default.json"
    ),
}


def regenerate_command(configfiles: Sequence[str], results: str, out: str) -> str:
    if Path(out).name in REGENERATE and Path(out).parent.name == MANIFEST_DIR.name:
        return REGENERATE[Path(out).name]
    args = "".join(f" --configfile {c}" for c in configfiles)
    return f"python -m coralplan.report manifest{args} --results {results} --out {out}"


# -- digests -------------------------------------------------------------------


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def split_stamp(text: str, suffix: str) -> tuple[list[str], list[str]]:
    """(stamp lines, the other lines) of a `.csv`, `.md` or `.tex` file."""
    pattern = STAMP[suffix]
    stamp, rest = [], []
    for line in text.splitlines():
        (stamp if pattern.match(line) else rest).append(line)
    return stamp, rest


def stamp_values(stamp: Iterable[str], suffix: str) -> dict[str, Any]:
    """`key: value` of each stamp line (JSON values decoded)."""
    out = {}
    for line in stamp:
        key, value = STAMP[suffix].match(line).groups()
        try:
            out[key] = json.loads(value)
        except json.JSONDecodeError:
            out[key] = value
    return out


def _ipc(table: pa.Table) -> bytes:
    sink = pa.BufferOutputStream()
    with pa.ipc.new_stream(sink, table.schema) as writer:
        writer.write_table(table)
    return sink.getvalue().to_pybytes()


def parquet_digest(path: Path) -> dict[str, Any]:
    table = pq.read_table(path)
    raw = table.schema.metadata or {}
    metadata = {
        k.decode(): v.decode()
        for k, v in sorted(raw.items())
        if k.startswith(b"coralplan.") and k != b"coralplan.provenance"
    }
    table = table.replace_schema_metadata(None)
    columns = [
        [name, _sha(_ipc(table.select([i]).combine_chunks()))]
        for i, name in enumerate(table.column_names)
    ]
    meta_sha = _sha(json.dumps(metadata, sort_keys=True).encode())
    whole = json.dumps({"rows": table.num_rows, "columns": columns, "metadata": meta_sha})
    return {
        "kind": "parquet",
        "sha256": _sha(whole.encode()),
        "rows": table.num_rows,
        "columns": columns,
        "metadata_sha256": meta_sha,
    }


def text_digest(path: Path) -> dict[str, Any]:
    _, lines = split_stamp(path.read_text(encoding="utf-8"), path.suffix)
    body = "\n".join(lines) + "\n"
    entry: dict[str, Any] = {"kind": "text", "sha256": _sha(body.encode())}
    if len(body.encode()) <= LINES_MAX_BYTES:
        entry["lines"] = lines
    return entry


def digest(path: Path) -> dict[str, Any]:
    if path.suffix == ".parquet":
        return parquet_digest(path)
    if path.suffix in TEXT_SUFFIXES:
        return text_digest(path)
    return {"kind": "bytes", "sha256": _sha(path.read_bytes())}


def checked_files(results: Path) -> list[str]:
    """The files of `results` the check covers, relative to it, sorted."""
    out = []
    for path in results.rglob("*"):
        rel = path.relative_to(results)
        if rel.parts[0] in SKIPPED_DIRS or not path.is_file():
            continue
        if path.suffix in (".parquet", *TEXT_SUFFIXES, *BINARY_SUFFIXES):
            out.append(rel.as_posix())
    return sorted(out)


# -- environment -----------------------------------------------------------------


def run_environment(results: Path) -> dict[str, Any]:
    """The environment the run's tables were made in (from their stamps); this
    process's where no table carries one."""
    for rel in checked_files(results):
        if rel.endswith(".csv"):
            stamp, _ = split_stamp((results / rel).read_text(encoding="utf-8"), ".csv")
            values = stamp_values(stamp, ".csv")
            if "packages" in values:
                return {key: values.get(key, "not recorded") for key in ENV_KEYS}
    return {"packages": package_versions(), "numerics": numerics(), "cpu": cpu_info()}


def environment_differences(manifest: dict, run: dict) -> list[str]:
    """What in the run's environment differs from the manifest's, in words."""
    out = []
    want_pk, have_pk = manifest.get("packages") or {}, run.get("packages") or {}
    if not isinstance(have_pk, dict):
        have_pk = {}
    for name in sorted(set(want_pk) | set(have_pk)):
        if name == "coralplan":
            continue  # the version string does not follow the code; the files do
        if want_pk.get(name) != have_pk.get(name):
            out.append(
                f"library {name} {have_pk.get(name, 'absent')} in this run, "
                f"{want_pk.get(name, 'absent')} in the manifest"
            )
    want_n, have_n = manifest.get("numerics") or {}, run.get("numerics") or {}
    want_level = want_n.get("level") if isinstance(want_n, dict) else want_n
    have_level = have_n.get("level") if isinstance(have_n, dict) else have_n
    if want_level != have_level:
        out.append(
            f"CPU numerics '{have_level}' in this run, '{want_level}' in the manifest "
            "(the bitwise promise holds at the pinned AVX2 level only)"
        )
    have_cpu = run.get("cpu") if isinstance(run.get("cpu"), dict) else {}
    if have_cpu and not have_cpu.get("avx2", True):
        out.append(f"this run's CPU ({have_cpu.get('model')}) has no AVX2: the pin cannot apply")
    return out


# -- manifest and check ---------------------------------------------------------------


def build_manifest(results: Path, configfiles: Sequence[str], out: str) -> dict[str, Any]:
    config = load_config(*configfiles)
    return {
        "format": FORMAT,
        "config_hash": config_hash(config),
        "configfiles": list(configfiles),
        "environment": run_environment(results),
        "regenerate": regenerate_command(configfiles, str(results), out),
        "files": {rel: digest(results / rel) for rel in checked_files(results)},
    }


def write_manifest(results: Path, configfiles: Sequence[str], out: str) -> dict[str, Any]:
    manifest = build_manifest(results, configfiles, out)
    write_json(out, manifest)
    return manifest


@dataclass
class Report:
    lines: list[str] = field(default_factory=list)
    counts: dict[str, int] = field(
        default_factory=lambda: {"same": 0, "differs": 0, "missing": 0, "extra": 0}
    )
    configs_differ: bool = False

    @property
    def ok(self) -> bool:
        return not self.configs_differ and not self.counts["differs"] and not self.counts["missing"]


def _show(value: str, limit: int = 80) -> str:
    return repr(value if len(value) <= limit else value[: limit - 3] + "...")


def first_difference(rel: str, want: dict, have: dict) -> str:
    """Where a file differs, as precisely as the manifest allows."""
    if want.get("kind") != have.get("kind"):
        return f"{have.get('kind')} here, {want.get('kind')} in the manifest"
    if want["kind"] == "parquet":
        if want["rows"] != have["rows"]:
            return f"{have['rows']} rows here, {want['rows']} in the manifest"
        want_cols, have_cols = [c[0] for c in want["columns"]], [c[0] for c in have["columns"]]
        if want_cols != have_cols:
            return f"columns {have_cols} here, {want_cols} in the manifest"
        for (name, a), (_, b) in zip(want["columns"], have["columns"], strict=True):
            if a != b:
                return f"first differing column '{name}'"
        return "its coralplan metadata differs"
    if want["kind"] == "text" and "lines" in want and "lines" in have:
        return _first_text_difference(rel, want["lines"], have["lines"])
    return "checksum differs"


def _first_text_difference(rel: str, want: list[str], have: list[str]) -> str:
    if rel.endswith(".csv"):
        want_rows, have_rows = list(csv.reader(want)), list(csv.reader(have))
        header = want_rows[0] if want_rows else []
        for i, (a, b) in enumerate(zip(want_rows, have_rows, strict=False)):
            for j in range(max(len(a), len(b))):
                x = a[j] if j < len(a) else "<none>"
                y = b[j] if j < len(b) else "<none>"
                if x != y:
                    column = header[j] if j < len(header) else f"#{j + 1}"
                    label = next((cell for cell in b if cell), "")  # the row's name
                    row = f"row {i}" + (f" ({_show(label, 40)})" if label else "")
                    if i == 0:
                        row = "header"
                    return f"first differing cell: {row}, column {column!r}: {_show(y)} here, {_show(x)} in the manifest"
        return f"{len(have_rows)} rows here, {len(want_rows)} in the manifest"
    for i, (a, b) in enumerate(zip(want, have, strict=False)):
        if a != b:
            return f"first differing line {i + 1}: {_show(b)} here, {_show(a)} in the manifest"
    return f"{len(have)} lines here, {len(want)} in the manifest"


def verify(results: Path, manifest_path: Path, configfiles: Sequence[str]) -> Report:
    """Compare `results` with the manifest at `manifest_path`; never raises on the
    run's files (a missing or unreadable file is reported)."""
    report = Report()
    manifest = json.loads(manifest_path.read_text(encoding="utf-8"))
    if manifest.get("format") != FORMAT:
        report.configs_differ = True
        report.lines.append(f"manifest format {manifest.get('format')}, expected {FORMAT}")
        return report
    here = config_hash(load_config(*configfiles))
    if here != manifest["config_hash"]:
        report.configs_differ = True
        report.lines.append(
            f"the configs differ: the manifest was made with config {manifest['config_hash']} "
            f"({' + '.join(['config/config.yaml', *manifest.get('configfiles', [])])}), "
            f"this check's config is {here} "
            f"({' + '.join(['config/config.yaml', *configfiles])}); files are compared anyway"
        )
    if not results.is_dir():
        report.lines.append(f"no results folder at {results}")
    env = environment_differences(manifest.get("environment", {}), run_environment(results))
    if env:
        report.lines.append("the environment differs, so differing files may come from it:")
        report.lines += [f"  {line}" for line in env]
    else:
        report.lines.append("environment: same libraries and CPU numerics level as the manifest")
    present = set(checked_files(results)) if results.is_dir() else set()
    for rel, want in sorted(manifest["files"].items()):
        if rel not in present:
            report.counts["missing"] += 1
            report.lines.append(f"missing  {rel}")
            continue
        try:
            have = digest(results / rel)
        except Exception as exc:  # an unreadable file is a finding, not a crash
            report.counts["differs"] += 1
            report.lines.append(f"differs  {rel}: unreadable ({exc})")
            continue
        if have["sha256"] == want["sha256"]:
            report.counts["same"] += 1
            report.lines.append(f"same     {rel}")
        else:
            report.counts["differs"] += 1
            report.lines.append(f"differs  {rel}: {first_difference(rel, want, have)}")
    for rel in sorted(present - set(manifest["files"])):
        report.counts["extra"] += 1
        report.lines.append(f"extra    {rel} (not in the manifest, not checked)")
    c = report.counts
    verdict = "reproduced" if report.ok else "NOT reproduced"
    report.lines.append(
        f"{verdict}: {c['same']} same, {c['differs']} differ, {c['missing']} missing, "
        f"{c['extra']} extra (against {manifest_path})"
    )
    if not report.ok and manifest.get("regenerate"):
        report.lines.append(
            "if the change is intended, regenerate the manifest: " + manifest["regenerate"]
        )
    return report
