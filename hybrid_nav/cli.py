"""``hybrid-nav``: the command line.

Sub-commands live beside the code they drive:
:mod:`hybrid_nav.runner.tools` (show, perceive),
:mod:`hybrid_nav.runner.evaluate` (eval), :mod:`hybrid_nav.runner.training` (train) and
:mod:`hybrid_nav.runner.commands` (run, tree, behaviours, validate). Each module's
``add_parsers(subparsers)`` adds its commands and sets ``func`` on them. A user's mistake
(any :class:`hybrid_nav.errors.HybridNavError`) prints one line and exits 2.
"""

from __future__ import annotations

import argparse
import os
import sys
from typing import NoReturn

from hybrid_nav import __version__
from hybrid_nav.errors import HybridNavError, UsageError

__all__ = ["UsageError", "build_parser", "main"]


class _Parser(argparse.ArgumentParser):
    """argparse, with a mistake on the command line as one line (``hybrid-nav: error: ...``)
    and exit status 2, as every other user mistake (no usage block)."""

    def error(self, message: str) -> NoReturn:
        command = self.prog.removeprefix("hybrid-nav").strip()
        where = f"{command}: " if command else ""
        self.exit(2, f"hybrid-nav: error: {where}{_one_line(message)} (see {self.prog} --help)\n")


def _one_line(text: object) -> str:
    return " ".join(str(text).split("\n")).strip()


def build_parser() -> argparse.ArgumentParser:
    from hybrid_nav.runner import commands, evaluate, falsify, replay, tools, training, tune

    parser = _Parser(
        prog="hybrid-nav",
        description="Hybrid behaviour orchestration: behaviour trees handing control to "
        "learned and classical controllers in PyBullet.",
    )
    parser.add_argument("--version", action="version", version=f"hybrid-nav {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    commands.add_parsers(sub)
    tools.add_parsers(sub)
    evaluate.add_parsers(sub)
    training.add_parsers(sub)
    replay.add_parsers(sub)
    falsify.add_parsers(sub)
    tune.add_parsers(sub)
    return parser


def check_display(args: argparse.Namespace) -> None:
    """``--gui`` needs a display: on Linux without ``DISPLAY`` it is a :class:`UsageError`
    before any work starts."""
    from hybrid_nav.runner import check_display as check

    check(bool(getattr(args, "gui", False)))


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # a command-line mistake (one line, 2), --help or --version (0)
        return exc.code if isinstance(exc.code, int) else 2
    try:
        check_display(args)
        rc = int(args.func(args) or 0)
        sys.stdout.flush()  # a closed pipe shows here, not at exit
        return rc
    except BrokenPipeError:
        # the reader went away (``hybrid-nav behaviours | head``): stop quietly; point stdout
        # at devnull so that the interpreter's flush at exit does not fail again
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 141  # 128 + SIGPIPE, as a shell reports a process a closed pipe ended
    except HybridNavError as exc:
        print(f"hybrid-nav: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("hybrid-nav: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
