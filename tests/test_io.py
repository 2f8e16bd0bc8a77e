"""coralplan.io: atomic files and folders, readable permissions, nothing left on failure."""

import os
import stat

import pytest

from coralplan.io import atomic_dir, atomic_path, remove_folder_partials


def mode(path) -> int:
    return stat.S_IMODE(os.stat(path).st_mode)


def test_atomic_path_renames_a_complete_file_with_0644(tmp_path):
    dest = tmp_path / "out" / "table.csv"
    with atomic_path(dest) as tmp:
        tmp.write_text("a,b\n")
        assert not dest.exists()
    assert dest.read_text() == "a,b\n" and mode(dest) == 0o644
    assert sorted(p.name for p in dest.parent.iterdir()) == ["table.csv"]


def test_atomic_dir_replaces_a_stale_folder_with_readable_modes(tmp_path):
    dest = tmp_path / "adapter"
    dest.mkdir()
    (dest / "stale.bin").write_text("old")
    with atomic_dir(dest) as tmp:
        (tmp / "sub").mkdir(mode=0o700)
        (tmp / "sub" / "weights.bin").write_text("new")
        (tmp / "sub" / "weights.bin").chmod(0o600)
        assert (dest / "stale.bin").exists()  # untouched until the writer finishes
    assert sorted(p.name for p in dest.rglob("*")) == ["sub", "weights.bin"]
    assert mode(dest) == 0o755 and mode(dest / "sub") == 0o755
    assert mode(dest / "sub" / "weights.bin") == 0o644
    assert [p.name for p in tmp_path.iterdir()] == ["adapter"]


def test_atomic_dir_leaves_the_old_folder_and_no_temporary_on_failure(tmp_path):
    dest = tmp_path / "logs"
    dest.mkdir()
    (dest / "kept.csv").write_text("old")
    with pytest.raises(RuntimeError, match="halfway"), atomic_dir(dest) as tmp:
        (tmp / "partial.csv").write_text("half")
        raise RuntimeError("killed halfway")
    assert [p.name for p in dest.iterdir()] == ["kept.csv"]
    assert [p.name for p in tmp_path.iterdir()] == ["logs"]


def test_a_rerun_removes_what_a_killed_writer_left(tmp_path):
    # What SIGKILL leaves mid-write: a partial file and a partial folder of this output.
    (tmp_path / ".table.csv.partial-abc.tmp").write_text("half")
    (tmp_path / ".images.partial-xyz").mkdir()
    (tmp_path / ".images.partial-xyz" / "0001.png").write_bytes(b"half")
    # Other outputs' partials and plain hidden files are not this writer's.
    (tmp_path / ".table.csv.bak.partial-q.tmp").write_text("another output's")
    (tmp_path / ".snakemake_timestamp").write_text("")
    with atomic_path(tmp_path / "table.csv") as tmp:
        tmp.write_text("a,b\n")
    with atomic_dir(tmp_path / "images") as tmp:
        (tmp / "0001.png").write_bytes(b"png")
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        ".snakemake_timestamp",
        ".table.csv.bak.partial-q.tmp",
        "images",
        "table.csv",
    ]


def test_a_batch_cleans_its_folder_once_then_writes_without_scanning(tmp_path):
    (tmp_path / ".0001.png.partial-abc.png").write_bytes(b"half")
    (tmp_path / ".images.partial-xyz").mkdir()
    (tmp_path / ".snakemake_timestamp").write_text("")
    (tmp_path / "kept.png").write_bytes(b"done")
    remove_folder_partials(tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == [".snakemake_timestamp", "kept.png"]
    # clean=False leaves a partial alone (the batch removed them before it started).
    (tmp_path / ".0002.png.partial-late.png").write_bytes(b"half")
    with atomic_path(tmp_path / "0002.png", ".png", clean=False) as tmp:
        tmp.write_bytes(b"png")
    assert (tmp_path / "0002.png").read_bytes() == b"png"
    assert (tmp_path / ".0002.png.partial-late.png").exists()
