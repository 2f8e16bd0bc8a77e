"""Print snakemake `--groups` / `--group-components` arguments: one group per stage.

Under SLURM every job costs several seconds of inner-snakemake start-up, so the
cluster test bundles all non-local jobs of a stage into one SLURM job. The stage
of a rule is the rule file it is defined in (`workflow/rules/<stage>.smk`);
rules named in a `localrules:` statement run on the submitting host and are
left out of the groups.

Usage: python scripts/slurm/groups.py [REPO] -> prints
  --groups r1=data r2=data ... --group-components data=1000 ...
(nothing when there is no non-local rule).
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

# Rules may sit inside `if` blocks (indented) or come from `use rule ... as`.
RULE = re.compile(r"^[ \t]*(?:rule|checkpoint)\s+(\w+)\s*:", re.MULTILINE)
USE_RULE = re.compile(r"^[ \t]*use\s+rule\s+\S+(?:\s+from\s+\w+)?\s+as\s+(\w+)", re.MULTILINE)
# `localrules: a, b` on one line or, as snakefmt writes it, one name per line.
LOCALRULES = re.compile(r"^localrules:\s*((?:[\w, \t]*\n?)(?:[ \t]+[\w, \t]+\n?)*)", re.MULTILINE)


def stage_rules(rules_dir: Path) -> tuple[dict[str, list[str]], set[str]]:
    by_stage: dict[str, list[str]] = {}
    local: set[str] = set()
    for smk in sorted(rules_dir.glob("*.smk")):
        text = smk.read_text(encoding="utf-8")
        by_stage[smk.stem] = RULE.findall(text) + USE_RULE.findall(text)
        for block in LOCALRULES.findall(text):
            local.update(name for name in re.split(r"[\s,]+", block) if name)
    return by_stage, local


def group_args(repo: Path, components: int = 1000) -> list[str]:
    by_stage, local = stage_rules(repo / "workflow" / "rules")
    groups, comps = [], []
    for stage, rules in by_stage.items():
        remote = [r for r in rules if r not in local]
        if not remote:
            continue
        groups += [f"{r}={stage}" for r in remote]
        comps.append(f"{stage}={components}")
    if not groups:
        return []
    return ["--groups", *groups, "--group-components", *comps]


if __name__ == "__main__":
    root = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parents[2]
    print(" ".join(group_args(root)))
