import pytest

from tests.snakemake_tree import copy_worktree


@pytest.fixture(scope="module")
def tree(tmp_path_factory):
    """The working tree without results/ (see tests/snakemake_tree.py)."""
    return copy_worktree(tmp_path_factory.mktemp("tree"))
