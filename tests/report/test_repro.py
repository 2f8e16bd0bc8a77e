"""`report verify` / `report manifest` on tiny fake result trees."""

from __future__ import annotations

import json

import pandas as pd
import pytest

from coralplan.io import write_parquet
from coralplan.layout import REPO_ROOT
from coralplan.provenance import provenance
from coralplan.report import repro
from coralplan.report.__main__ import main
from coralplan.tables import Table, write_table

CI = str(REPO_ROOT / "config" / "ci.yaml")


def make_run(root, prim="65.7", prov_extra=None, column=(1.0, 2.0, 3.0)):
    """A results folder with one table (3 formats), one Parquet frame, one adapter."""
    results = root / "results"
    prov = {**provenance({"data": {"source": "procedural"}}), **(prov_extra or {})}
    table = Table("planning", "Planning", ["Model", "Prim", "Exact"])
    table.add("CoralPlan synthetic", prim, "11.9")
    table.add("Image-only synthetic", "42.0", "3.0")
    write_table(results / "tables" / "planning", table, prov)
    frame = pd.DataFrame({"record_id": ["a", "b", "c"], "score": list(column)})
    write_parquet(results / "planner" / "scores.parquet", frame, metadata={"provenance": prov})
    (results / "planner" / "adapters").mkdir(parents=True)
    (results / "planner" / "adapters" / "adapter_model.safetensors").write_bytes(b"\x00" * 64)
    (results / "logs").mkdir()
    (results / "logs" / "job.log").write_text("not checked")
    return results


@pytest.fixture
def run_and_manifest(tmp_path):
    results = make_run(tmp_path / "ours")
    manifest = tmp_path / "manifest.json"
    repro.write_manifest(results, [], str(manifest))
    return results, manifest


def test_an_identical_run_reproduces(run_and_manifest, tmp_path):
    _, manifest = run_and_manifest
    # Another machine: other stamp (CPU, data source path), same content.
    theirs = make_run(tmp_path / "theirs", prov_extra={"cpu": {"model": "Xeon", "avx2": True}})
    report = repro.verify(theirs, manifest, [])
    assert report.ok, report.lines
    assert report.counts == {"same": 5, "differs": 0, "missing": 0, "extra": 0}
    assert "logs/job.log" not in json.loads(manifest.read_text())["files"]


def test_one_changed_cell_names_the_file_and_the_cell(run_and_manifest, tmp_path, capsys):
    _, manifest = run_and_manifest
    theirs = make_run(tmp_path / "theirs", prim="68.3")
    with pytest.raises(SystemExit) as exit_:
        main(["verify", "--results", str(theirs), "--against", str(manifest)])
    assert exit_.value.code == 1
    out = capsys.readouterr().out
    line = next(x for x in out.splitlines() if x.startswith("differs  tables/planning.csv"))
    assert "row 1 ('CoralPlan synthetic'), column 'Prim'" in line
    assert "'68.3' here, '65.7' in the manifest" in line
    assert "differs  tables/planning.md: first differing line" in out
    assert "same     planner/scores.parquet" in out
    assert "differs  tables/planning.tex: first differing line" in out
    assert "NOT reproduced: 2 same, 3 differ, 0 missing" in out


def test_a_missing_file_is_reported_not_raised(run_and_manifest):
    results, manifest = run_and_manifest
    (results / "planner" / "scores.parquet").unlink()
    report = repro.verify(results, manifest, [])
    assert "missing  planner/scores.parquet" in report.lines
    assert not report.ok and report.counts["missing"] == 1
    # No results folder at all: every file missing, still no exception.
    report = repro.verify(results.parent / "nowhere", manifest, [])
    assert report.counts["missing"] == 5 and not report.ok


def test_a_manifest_from_another_config_says_the_configs_differ(run_and_manifest):
    results, manifest = run_and_manifest
    report = repro.verify(results, manifest, [CI])
    assert report.configs_differ and not report.ok
    assert report.lines[0].startswith("the configs differ: the manifest was made with config ")
    assert report.counts["same"] == 5  # the files are still compared


def test_a_changed_parquet_column_is_named(run_and_manifest, tmp_path):
    _, manifest = run_and_manifest
    theirs = make_run(tmp_path / "theirs", column=(1.0, 2.0, 3.5))
    report = repro.verify(theirs, manifest, [])
    assert "differs  planner/scores.parquet: first differing column 'score'" in report.lines


def test_other_libraries_or_no_avx2_are_said_so(run_and_manifest, tmp_path):
    _, manifest = run_and_manifest
    prov = provenance({})
    packages = {**prov["packages"], "torch": "9.9.9"}
    theirs = make_run(
        tmp_path / "theirs",
        prim="68.3",
        prov_extra={
            "packages": packages,
            "numerics": {**prov["numerics"], "level": "unpinned (no AVX2)"},
            "cpu": {**prov["cpu"], "avx2": False, "model": "Old CPU"},
        },
    )
    text = "\n".join(repro.verify(theirs, manifest, []).lines)
    assert "the environment differs, so differing files may come from it" in text
    assert "library torch 9.9.9 in this run" in text
    assert "CPU numerics 'unpinned (no AVX2)' in this run" in text
    assert "this run's CPU (Old CPU) has no AVX2" in text


def test_stamp_lines_are_the_comment_lines_of_each_format():
    stamp, body = repro.split_stamp("# config_hash: abc\n# cpu: {}\nsection,Prim\n", ".csv")
    assert stamp == ["# config_hash: abc", "# cpu: {}"] and body == ["section,Prim"]
    md = '# Heading: not a stamp\n\ntext\n<!-- packages: {"a": "1"} -->\n**Table**\n'
    stamp, body = repro.split_stamp(md, ".md")
    assert body == ["# Heading: not a stamp", "", "text", "**Table**"]
    assert repro.stamp_values(stamp, ".md") == {"packages": {"a": "1"}}
    assert repro.split_stamp("% cpu: {}\n\\begin{table}\n", ".tex")[1] == ["\\begin{table}"]


def test_verify_without_a_manifest_says_how_to_write_one(tmp_path):
    with pytest.raises(SystemExit, match="no manifest at .*python -m coralplan.report manifest"):
        main(["verify", "--results", str(tmp_path), "--against", str(tmp_path / "none.json")])
