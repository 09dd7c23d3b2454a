"""The ``wander`` behaviour and its strategies: search hand-over, explore, patrol, random walk."""

from hybrid_nav.behaviours.wander.behaviour import Wander

__all__ = ["Wander"]
