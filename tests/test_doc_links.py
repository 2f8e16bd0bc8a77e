"""Every relative link of the README and the docs pages names a file that exists,
and a `#section` that is one of its headings (GitHub's anchor rule)."""

import re

import pytest

from coralplan.layout import REPO_ROOT

PAGES = [REPO_ROOT / "README.md", REPO_ROOT / "config" / "README.md"] + sorted(
    (REPO_ROOT / "docs").glob("*.md")
)
LINK = re.compile(r"\]\(([^)\s]+)\)")


def anchor(heading: str) -> str:
    """GitHub's anchor of a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower())
    return text.replace(" ", "-")


def anchors(path) -> set[str]:
    text = re.sub(r"```.*?```", "", path.read_text(), flags=re.S)
    return {anchor(m) for m in re.findall(r"^#+ (.+)$", text, flags=re.M)}


def test_anchor():
    assert anchor("data.generator (procedural CoralVLM)") == "datagenerator-procedural-coralvlm"
    assert anchor("Episode logs (sim stage writes)") == "episode-logs-sim-stage-writes"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(REPO_ROOT)))
def test_relative_links_resolve(page):
    broken = []
    for target in LINK.findall(page.read_text()):
        if re.match(r"[a-z]+:", target):
            continue
        name, _, section = target.partition("#")
        dest = (page.parent / name).resolve() if name else page
        if not dest.exists():
            broken.append(f"{target}: no such file")
        elif section and dest.suffix == ".md" and section not in anchors(dest):
            broken.append(f"{target}: no heading with that anchor")
    assert not broken, f"{page.relative_to(REPO_ROOT)}: " + "; ".join(broken)
