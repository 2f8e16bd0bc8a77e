"""coralplan.commands: one frame for the stages' command lines."""

import logging

import pytest

from coralplan.commands import Commands, batch_items, item_log


class BadRecord(ValueError):
    pass


def frame(seen: dict) -> Commands:
    commands = Commands("demo", expected=(BadRecord,))

    def run(args):
        seen.update(vars(args))
        if args.fail == "record":
            raise BadRecord("record R7: no health label")
        if args.fail == "bug":
            raise RuntimeError("a bug")

    commands.add("run", run, config=True).add_argument("--fail", default="")
    return commands


@pytest.mark.parametrize(
    "argv",
    [
        ["--threads", "3", "run", "--config-json", '{"a": 1}'],
        ["run", "--threads", "3", "--config-json", '{"a": 1}'],
    ],
)
def test_threads_before_or_after_the_command_and_the_config_parsed(argv, monkeypatch):
    pinned = []
    monkeypatch.setattr("coralplan.commands.pin_threads", pinned.append)
    seen = {}
    assert frame(seen).main(argv) == 0
    assert pinned == [3]
    assert seen["config"] == {"a": 1} and seen["command"] == "run"


def test_without_threads_the_job_pins_one(monkeypatch):
    pinned = []
    monkeypatch.setattr("coralplan.commands.pin_threads", pinned.append)
    frame({}).main(["run", "--config-json", "{}"])
    assert pinned == [1]


def test_config_that_is_not_a_json_object_is_refused(capsys):
    with pytest.raises(SystemExit):
        frame({}).main(["run", "--config-json", "[1, 2]"])
    assert "not a JSON object" in capsys.readouterr().err


def test_bad_input_ends_with_one_error_line_and_a_bug_keeps_its_traceback(caplog):
    with pytest.raises(SystemExit, match="error: record R7: no health label"):
        frame({}).main(["run", "--config-json", "{}", "--fail", "record"])
    with caplog.at_level(logging.ERROR), pytest.raises(RuntimeError, match="a bug"):
        frame({}).main(["run", "--config-json", "{}", "--fail", "bug"])
    assert "run failed: a bug" in caplog.text


def test_batch_items_pair_each_name_with_its_paths():
    assert batch_items(["P1", "P2"], ["a", "b"], []) == [("P1", "a", None), ("P2", "b", None)]
    with pytest.raises(SystemExit, match="2 items but 1 paths"):
        batch_items(["P1", "P2"], ["a"])


def test_each_item_of_a_batch_logs_to_its_own_file_too(tmp_path):
    log = logging.getLogger("coralplan.demo")
    log.setLevel(logging.INFO)
    first, second = tmp_path / "P1.log", tmp_path / "P2.log"
    with item_log(str(first)):
        log.info("P1 done")
    with pytest.raises(BadRecord), item_log(str(second)):
        log.info("P2 started")
        raise BadRecord("record P2: no mocap")
    log.info("after the batch")
    assert "P1 done" in first.read_text() and "P2" not in first.read_text()
    text = second.read_text().splitlines()
    assert "P2 started" in text[0] and text[-1].endswith("error: record P2: no mocap")
    assert "after the batch" not in first.read_text() + second.read_text()
    mine = [
        h for h in logging.getLogger().handlers if str(tmp_path) in getattr(h, "baseFilename", "")
    ]
    assert mine == []
