"""The hardware stage's batched jobs (one process over every recording) write the same
bytes per recording as one process per recording, and one log per recording."""

from __future__ import annotations

import json
import os

import pytest

from coralplan.hardware import twin
from coralplan.hardware.__main__ import main
from coralplan.hardware.targets import job_config

from .twincfg import small_twin_config

os.environ.setdefault("MUJOCO_GL", "egl")


@pytest.fixture(scope="module")
def config():
    return small_twin_config(2)


def _files(folder):
    return {p.relative_to(folder): p.read_bytes() for p in sorted(folder.rglob("*")) if p.is_file()}


def test_a_batch_writes_what_one_job_per_recording_writes(config, tmp_path):
    twin.write_frames(config, tmp_path / "frames")
    plans = tmp_path / "plans.parquet"
    twin.plan_all(config, tmp_path / "frames", plans, tmp_path, tmp_path)
    cfg = {job: json.dumps(job_config(config, job)) for job in ("emulate", "simulate", "merge")}
    batch, alone = tmp_path / "batch", tmp_path / "alone"
    batch.mkdir()
    alone.mkdir()
    pairs = ["P001", "P002"]
    # A recording's folder is named by its episode id.
    for command, out in (("emulate", "hw-{}"), ("simulate", "simhw-{}.parquet")):
        # The second pair runs after the first in the batch, alone in its own process.
        main([command, "--config-json", cfg[command], "--plans", str(plans),
              "--pair-id", *pairs, "--out", *(str(batch / out.format(p)) for p in pairs),
              "--log", *(str(batch / f"{command}-{p}.log") for p in pairs)])  # fmt: skip
        main([command, "--config-json", cfg[command], "--plans", str(plans),
              "--pair-id", "P002", "--out", str(alone / out.format("P002"))])  # fmt: skip
        for p in pairs:
            log = (batch / f"{command}-{p}.log").read_text()
            assert p in log and ({*pairs} - {p}).pop() not in log, log
    assert _files(batch / "hw-P002") == _files(alone / "hw-P002")
    assert _files(batch / "hw-P001") != _files(batch / "hw-P002")
    got = (batch / "simhw-P002.parquet").read_bytes()
    assert got == (alone / "simhw-P002.parquet").read_bytes()
    # The merge of both twin recordings in one process, and of the second alone.
    folders = [str(batch / f"hw-{p}") for p in pairs]
    main(["merge", "--config-json", cfg["merge"], "--folder", *folders,
          "--out", *(str(batch / f"hw-{p}.parquet") for p in pairs),
          "--report", *(str(batch / f"hw-{p}.json") for p in pairs)])  # fmt: skip
    main(["merge", "--config-json", cfg["merge"], "--folder", folders[1],
          "--out", str(alone / "hw-P002.parquet"), "--report", str(alone / "hw-P002.json")])  # fmt: skip
    assert (batch / "hw-P002.parquet").read_bytes() == (alone / "hw-P002.parquet").read_bytes()
    assert (batch / "hw-P002.json").read_bytes() == (alone / "hw-P002.json").read_bytes()


def test_a_batch_needs_one_output_per_recording(config, tmp_path):
    with pytest.raises(SystemExit, match="2 items but 1 paths"):
        main(["merge", "--config-json", json.dumps(job_config(config, "merge")),
              "--folder", "a", "b", "--out", "a.parquet", "--report", "a.json", "b.json"])  # fmt: skip
