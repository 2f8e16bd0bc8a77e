"""The report captions render for the configs we ship and name the data sources."""

from __future__ import annotations

import copy
from types import SimpleNamespace

import jinja2
import pytest
import yaml

from coralplan.layout import REPO_ROOT
from coralplan.workflow import validate_config

CAPTIONS = sorted((REPO_ROOT / "workflow" / "report").glob("*.rst"))
REFERENCED = (
    "compare_to_paper.rst",
    "fig_orbit_sweep.rst",
    "fig_kc_panel.rst",
    "fig_sensitivity.rst",
    "fig_completion_by_condition.rst",
    "fig_confusion.rst",
    "fig_failures.rst",
)


@pytest.fixture(scope="module")
def config() -> dict:
    with open(REPO_ROOT / "config" / "config.yaml", encoding="utf-8") as fh:
        return validate_config(yaml.safe_load(fh))


def render(path, config) -> str:
    template = jinja2.Template(path.read_text(encoding="utf-8"), undefined=jinja2.StrictUndefined)
    return template.render(snakemake=SimpleNamespace(config=config))


def test_every_caption_the_rules_use_exists():
    rules = (REPO_ROOT / "workflow" / "rules" / "report.smk").read_text()
    for name in REFERENCED:
        assert f'"../report/{name}"' in rules
        assert (REPO_ROOT / "workflow" / "report" / name).exists()
    assert (REPO_ROOT / "workflow" / "report" / "workflow.rst").exists()


@pytest.mark.parametrize("path", CAPTIONS, ids=lambda p: p.name)
def test_captions_render_and_name_the_data_source(path, config):
    text = render(path, config)
    assert "{{" not in text and "{%" not in text
    if "Data" in text or "data source" in text.lower():
        assert "procedural CoralVLM records" in text
    if "Hardware" in text or "hardware" in path.name or path.name in ("fig_kc_panel.rst",):
        assert "emulated hardware (pool twin)" in text


def test_captions_follow_real_logs_and_a_release(config):
    cfg = copy.deepcopy(config)
    cfg["hardware"]["logs_dir"] = "/data/pool_logs"
    cfg["data"]["source"] = "release"
    cfg["data"]["release"]["root"] = "/data/coralvlm"
    text = render(REPO_ROOT / "workflow" / "report" / "table_paired.rst", cfg)
    assert "/data/pool_logs" in text and "emulated" not in text
    text = render(REPO_ROOT / "workflow" / "report" / "split_report.rst", cfg)
    assert "/data/coralvlm" in text and "procedural" not in text
