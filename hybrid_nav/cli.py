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
import sys

from hybrid_nav import __version__
from hybrid_nav.errors import HybridNavError, UsageError

__all__ = ["UsageError", "build_parser", "main"]


def build_parser() -> argparse.ArgumentParser:
    from hybrid_nav.runner import commands, evaluate, replay, tools, training

    parser = argparse.ArgumentParser(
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
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except HybridNavError as exc:
        print(f"hybrid-nav: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("hybrid-nav: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
