"""One error hierarchy (as ``gymnasium/error.py``): a user's mistake is a :class:`HybridNavError`.

The CLI prints any :class:`HybridNavError` as one line (``hybrid-nav: error: ...``) and exits
with status 2; anything else is a bug and keeps its traceback.
"""

from __future__ import annotations

from typing import Any


class HybridNavError(Exception):
    """A user's mistake (bad file, bad option, incompatible checkpoint): one line, exit 2."""


class UsageError(HybridNavError):
    """A mistake on the command line."""


class CheckpointError(HybridNavError):
    """A checkpoint that cannot be used: corrupt, another learner or phase, or an observation
    layout that changed since it was trained."""


class ConfigError(HybridNavError):
    """A learner option that does not exist or has the wrong type (``--set KEY=VALUE``)."""


class ChoiceError(ValueError):
    """A scenario's controller choice that does not fit: ``loc`` is the key path under the
    phase (``()`` for the name itself, ``("checkpoint",)``, ...). The scenario loader reports
    it as a :class:`~hybrid_nav.scenario.ScenarioError` (or, when ``checkpoint``, a
    :class:`CheckpointError`) with the file and line."""

    def __init__(self, loc: tuple[Any, ...], msg: str, checkpoint: bool = False) -> None:
        super().__init__(msg)
        self.loc, self.msg = loc, msg
        self.checkpoint = checkpoint
        """The problem is the checkpoint itself (reported as a CheckpointError)."""
