"""Helpers shared by test modules (import them: ``from tests.helpers import ROOT``).

Fixtures live in ``conftest.py``; plain functions and constants that a test module imports
live here, so that a module's location in the tree never decides where the repository is.
"""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
"""The repository's root (the folder holding ``pyproject.toml``)."""

SCENARIOS = ROOT / "scenarios"
"""The shipped scenarios."""


def write_scenario(folder: Path, text: str, name: str = "scenario.yaml") -> Path:
    """Write scenario ``text`` to ``folder / name`` and return the path."""
    path = folder / name
    path.write_text(text, encoding="utf-8")
    return path


def one_line_error(capsys: pytest.CaptureFixture[str], *parts: str) -> str:
    """The captured stderr is exactly one ``hybrid-nav: error:`` line holding ``parts``."""
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1, err
    assert err.startswith("hybrid-nav: error: ") and "Traceback" not in err, err
    for part in parts:
        assert part in err, (part, err)
    return err
