"""A copy of the working tree without results/, and Snakemake run in it, for tests
whose dry runs must not depend on what a developer's checkout has built already."""

import shutil
import subprocess
import sys
from pathlib import Path

from coralplan.layout import REPO_ROOT


def copy_worktree(dest: Path) -> Path:
    """Copy the tracked and the untracked, not ignored files of this checkout to `dest`."""
    files = subprocess.run(
        ["git", "ls-files", "-z", "--cached", "--others", "--exclude-standard"],
        capture_output=True,
        cwd=REPO_ROOT,
        check=True,
    ).stdout.split(b"\0")
    for name in filter(None, (f.decode() for f in files)):
        source = REPO_ROOT / name
        if source.is_file():
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(source, dest / name)
    return dest


def run_snakemake(tree: Path, *args):
    cmd = [sys.executable, "-m", "snakemake", "--directory", str(tree), *args]
    return subprocess.run(cmd, capture_output=True, text=True, cwd=tree)
