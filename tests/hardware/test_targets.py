"""Real logs in a configured folder: ids, the pair manifest and the unlabelled list."""

from __future__ import annotations

from coralplan.hardware import targets
from coralplan.hardware.logformat import read_log
from coralplan.hardware.merge import MergeSettings, merge_log, merge_report_table

from .conftest import make_log


def test_real_logs_drive_the_ids_and_list_unlabelled(log_root):
    make_log(log_root, "hw-P001")
    make_log(log_root, "rec-U1", labelled=False)
    config = {"hardware": {"logs_dir": str(log_root), "enabled": True}}
    assert targets.uses_real_logs(config)
    assert targets.hw_episode_ids(config) == ["hw-P001"]
    assert targets.unlabelled_recordings(config) == ["rec-U1"]
    assert targets.log_folder(config, "hw-P001") == str(log_root / "hw-P001")
    _, _, report = merge_log(read_log(log_root / "hw-P001"), MergeSettings())
    table = merge_report_table([report], ["rec-U1"], "Physical ROV")
    status = {r.cells[0]: r.cells[1] for r in table.rows}
    assert status == {"hw-P001": "merged", "rec-U1": "excluded: unlabelled recording"}


def test_twin_mode_uses_the_design():
    config = {
        "hardware": {"logs_dir": None, "enabled": True,
                     "pairs": {"targets": ["T1"], "primitives": ["orbit", "patch"],
                               "repetitions": 2, "seed": 7}},
        "sim": {"layout": {"id": "pool-a"}},
    }  # fmt: skip
    assert targets.hw_episode_ids(config) == ["hw-P001", "hw-P002", "hw-P003", "hw-P004"]
    assert targets.log_folder(config, "hw-P001") == "results/hardware/logs/hw-P001"
    assert targets.unlabelled_recordings(config) == []
