"""One error hierarchy (as ``gymnasium/error.py``): a user's mistake is a :class:`HybridNavError`.

The CLI prints any :class:`HybridNavError` as one line (``hybrid-nav: error: ...``) and exits
with status 2; anything else is a bug and keeps its traceback.
"""

from __future__ import annotations


class HybridNavError(Exception):
    """A user's mistake (bad file, bad option, incompatible checkpoint): one line, exit 2."""


class UsageError(HybridNavError):
    """A mistake on the command line."""


class CheckpointError(HybridNavError):
    """A checkpoint that cannot be used: corrupt, another learner or phase, or an observation
    layout that changed since it was trained."""


class ConfigError(HybridNavError):
    """A learner option that does not exist or has the wrong type (``--set KEY=VALUE``)."""
