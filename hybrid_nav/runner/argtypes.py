"""Argument types for the command line: an out-of-range number is argparse's one-line error.

``type=seed`` for every ``--seed``, ``type=positive`` for counts that must be at least 1
(``--episodes``, ``--n``), ``type=non_negative`` for counts that may be 0.
"""

from __future__ import annotations

import argparse

SEED_MAX = 2**63 - 1


def _int(text: str, what: str) -> int:
    try:
        return int(text, 10)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected {what}, got {text[:40]!r}") from None


def seed(text: str) -> int:
    """A seed: an integer from 0 to 2**63 - 1."""
    value = _int(text, "a seed (an integer >= 0)")
    if not 0 <= value <= SEED_MAX:
        raise argparse.ArgumentTypeError(f"expected a seed from 0 to 2**63 - 1, got {text[:40]}")
    return value


def positive(text: str) -> int:
    """An integer >= 1."""
    value = _int(text, "a positive integer")
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text[:40]}")
    return value


def non_negative(text: str) -> int:
    """An integer >= 0."""
    value = _int(text, "an integer >= 0")
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text[:40]}")
    return value


def add_executor_options(p: argparse.ArgumentParser) -> None:
    """``--workers N`` and ``--address`` (:mod:`hybrid_nav.runner.executor`)."""
    p.add_argument(
        "--workers",
        type=int,
        default=None,
        metavar="N",
        help="episodes at once (default 1: in this process, without Ray; N > 1: "
        "Ray tasks; with --address: the cluster's CPUs)",
    )
    p.add_argument(
        "--address",
        default="local",
        metavar="HOST:PORT",
        help="'local' (default: Ray started here on 127.0.0.1 when N > 1) or the "
        "head node of a running Ray cluster (ray start --head)",
    )
