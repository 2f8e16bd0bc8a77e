"""The frame every `python -m coralplan.<stage>` entry point shares.

One parser per stage with `--threads` accepted before or after the command (the
rules' shell lines use both), the job's config values as JSON (`--config-json`,
parsed once), one log format, thread pinning before the command runs, and one line
in the job log naming the command that failed.
"""

from __future__ import annotations

import argparse
import json
import logging
import sys
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager

from coralplan.runtime import pin_threads

# Third-party libraries log at WARNING; ours at INFO (fontTools, say, logs every PDF
# font subset at INFO).
LOG_FORMAT = "%(asctime)s %(name)s %(levelname)s %(message)s"


def json_object(text: str) -> dict:
    """argparse type of a JSON-object argument (`--config-json`, `--train-json`, ...)."""
    try:
        value = json.loads(text)
    except json.JSONDecodeError as exc:
        raise argparse.ArgumentTypeError(f"not JSON: {exc}") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError("not a JSON object")
    return value


class Commands:
    """`commands.add(name, func, config=True).add_argument(...)`, then `commands.main()`.

    `expected` are the errors of bad input (a record, a log, a key): they end the job
    with one `error: ...` line. Anything else is logged with the command's name and
    re-raised with its traceback.
    """

    def __init__(self, stage: str, expected: tuple[type[Exception], ...] = ()):
        self.stage = stage
        self.expected = expected
        self.log = logging.getLogger(f"coralplan.{stage}")
        # SUPPRESS: a subcommand's own --threads does not reset one given before it.
        self._threads = argparse.ArgumentParser(add_help=False)
        self._threads.add_argument(
            "--threads", type=int, default=argparse.SUPPRESS, help="the job's thread budget"
        )
        self.parser = argparse.ArgumentParser(
            prog=f"python -m coralplan.{stage}", parents=[self._threads]
        )
        self._sub = self.parser.add_subparsers(dest="command", required=True)

    def add(
        self,
        name: str,
        func: Callable[[argparse.Namespace], None],
        help: str | None = None,
        config: bool = False,
        required: Sequence[str] = (),
        many: Sequence[str] = (),
    ) -> argparse.ArgumentParser:
        """A command; `required` options take one value, `many` one or more (paths)."""
        command = self._sub.add_parser(name, help=help, parents=[self._threads])
        for option in required:
            command.add_argument(f"--{option}", required=True)
        for option in many:
            command.add_argument(f"--{option}", nargs="+", required=True)
        if config:
            command.add_argument(
                "--config-json",
                dest="config",
                type=json_object,
                required=True,
                help="the config values this job reads (JSON object)",
            )
        command.set_defaults(func=func)
        return command

    def main(self, argv: Sequence[str] | None = None) -> int:
        args = self.parser.parse_args(argv)
        logging.basicConfig(level=logging.WARNING, format=LOG_FORMAT, stream=sys.stderr)
        logging.getLogger("coralplan").setLevel(logging.INFO)
        pin_threads(threads(args))
        try:
            args.func(args)
        except self.expected as exc:
            raise SystemExit(f"error: {exc}") from None
        except Exception as exc:
            self.log.error("%s failed: %s", args.command, exc)
            raise
        return 0


def threads(args: argparse.Namespace) -> int:
    """The job's thread budget (--threads, the rule's `threads`; 1 if not given)."""
    return getattr(args, "threads", 1)


def batch_items(names: Sequence[str], *columns: Sequence[str]) -> list[tuple[str, ...]]:
    """The items of a batched job: `names` with the matching entry of each column (an
    output, a log, ...); an empty column gives None for every item."""
    rows = []
    for column in columns:
        if column and len(column) != len(names):
            raise SystemExit(f"error: {len(names)} items but {len(column)} paths: {list(column)}")
    for i, name in enumerate(names):
        rows.append((name, *(column[i] if column else None for column in columns)))
    return rows


@contextmanager
def item_log(path: str | None) -> Iterator[None]:
    """While one item of a batched job runs, its log lines (ours at INFO, third-party
    warnings) also go to its own log file `path`, so a batch keeps one log per item;
    an error ending the item is its last line. None: the job's log only."""
    if path is None:
        yield
        return
    handler = logging.FileHandler(path, mode="w", encoding="utf-8")
    handler.setFormatter(logging.Formatter(LOG_FORMAT))
    root = logging.getLogger()
    root.addHandler(handler)
    try:
        yield
    except Exception as exc:
        logging.getLogger("coralplan").error("error: %s", exc)
        raise
    finally:
        root.removeHandler(handler)
        handler.close()
