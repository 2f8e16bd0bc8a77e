"""coralplan.commands: one frame for the stages' command lines."""

import logging

import pytest

from coralplan.commands import Commands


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
