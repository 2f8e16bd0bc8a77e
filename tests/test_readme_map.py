"""The README's results map names only files the default DAG makes, each with the rule
that makes it, and names every table, figure and comparison the DAG makes.

The DAG's outputs come from `snakemake --summary` (one row per output file of every
job of the default target, with its rule) in a copy of the tree without results/.
"""

import itertools
import re

import pytest

from coralplan.layout import REPO_ROOT
from tests.snakemake_tree import run_snakemake

MAP_HEADING = "## Results map"
# What the map must cover: every table, figure and the comparison with the paper.
COVERED = re.compile(r"results/(tables|figures)/|results/compare_to_paper\.")


def map_rows(readme: str) -> list[tuple[list[str], list[str]]]:
    """(path patterns, rules) of each row of the map's tables."""
    assert MAP_HEADING in readme, f"README.md has no '{MAP_HEADING}' section"
    section = readme.split(MAP_HEADING, 1)[1].split("\n## ", 1)[0]
    rows = []
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if not line.startswith("|") or len(cells) < 3 or set(cells[0]) <= set("-: "):
            continue
        paths = re.findall(r"`(results/[^`]+)`", cells[1])
        rules = re.findall(r"`([a-z0-9_]+)`", cells[2])
        if paths or rules:
            rows.append((paths, rules))
    return rows


def expand(pattern: str) -> re.Pattern:
    """`a.{tex,md}` -> a.tex | a.md; `{name}` (no comma) is a wildcard of one path part."""
    parts = re.split(r"(\{[^}]*\})", pattern)
    choices = []
    for part in parts:
        if part.startswith("{") and "," in part:
            choices.append([re.escape(p) for p in part[1:-1].split(",")])
        elif part.startswith("{"):
            choices.append(["[^/]+"])
        else:
            choices.append([re.escape(part)])
    return re.compile("|".join("".join(c) for c in itertools.product(*choices)))


def test_expand():
    assert expand("a/b.{tex,md}").fullmatch("a/b.md")
    assert not expand("a/b.{tex,md}").fullmatch("a/b.csv")
    assert expand("a/{planner}/x.parquet").fullmatch("a/sim/x.parquet")
    assert not expand("a/{planner}/x.parquet").fullmatch("a/sim/y/x.parquet")


def test_map_rows_reads_paths_and_rules():
    readme = (
        "# t\n## Results map\n\n| what | file | rule | question |\n|---|---|---|---|\n"
        "| Table I | `results/tables/planning.{tex,md}` | `planner_table` | how good? |\n"
        "\n## Next\n| x | `results/other.csv` | `other` | no |\n"
    )
    assert map_rows(readme) == [(["results/tables/planning.{tex,md}"], ["planner_table"])]


@pytest.fixture(scope="module")
def dag_outputs(tree) -> dict[str, str]:
    """Output file -> rule, for every job of the default DAG."""
    result = run_snakemake(tree, "--summary", "--quiet", "all")
    assert result.returncode == 0, result.stderr[-2000:]
    lines = result.stdout.splitlines()
    header = next(i for i, line in enumerate(lines) if line.startswith("output_file\t"))
    outputs = {}
    for line in lines[header + 1 :]:
        fields = line.split("\t")
        if len(fields) >= 3:
            outputs[fields[0].rstrip("/")] = fields[2]
    assert len(outputs) > 100, result.stdout[-2000:]
    return outputs


@pytest.fixture(scope="module")
def rows():
    rows = map_rows((REPO_ROOT / "README.md").read_text())
    assert rows, "the README's results map has no rows"
    return rows


def test_every_mapped_path_is_made_by_the_rule_the_map_names(rows, dag_outputs):
    problems = []
    for paths, rules in rows:
        if not paths or not rules:
            problems.append(f"row without a results path or a rule: {paths} {rules}")
            continue
        makers = set()
        for path in paths:
            pattern = expand(path)
            made = {out: rule for out, rule in dag_outputs.items() if pattern.fullmatch(out)}
            if not made:
                problems.append(f"{path}: no job of the default DAG writes it")
            wrong = sorted({rule for rule in made.values() if rule not in rules})
            if wrong:
                problems.append(f"{path}: written by {wrong}, the map names {rules}")
            makers |= set(made.values())
        stray = sorted(set(rules) - makers)
        if stray and makers:
            problems.append(f"{paths}: the map names {stray}, which write none of them")
    assert not problems, "\n".join(problems)


def test_every_table_and_figure_is_in_the_map(rows, dag_outputs):
    patterns = [expand(p) for paths, _ in rows for p in paths]
    missing = sorted(
        out
        for out in dag_outputs
        if COVERED.match(out) and not any(p.fullmatch(out) for p in patterns)
    )
    assert not missing, f"outputs of the default DAG the README's results map omits: {missing}"
