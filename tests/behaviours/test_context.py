"""The episode context's interface: the EpisodeView protocol is what the sealed ``/episode``
handle offers, and the base EpisodeContext implements all of it."""

from __future__ import annotations

from hybrid_nav import sealed
from hybrid_nav.behaviours.context import EpisodeContext, EpisodeView


def _members(cls: type) -> set[str]:
    return {
        n
        for n, v in vars(cls).items()
        if not n.startswith("_") and (callable(v) or isinstance(v, property))
    }


def test_the_view_is_what_the_sealed_handle_offers() -> None:
    offered = set(sealed._EPISODE_METHODS) | set(sealed._EPISODE_READINGS)
    assert _members(EpisodeView) == offered
    # and neither the world nor the scorer's ground truth is part of it
    assert not _members(EpisodeView) & {"world", "can_held", "can_lift_height", "sensors"}


def test_every_member_of_the_view_has_a_base_implementation() -> None:
    ctx = EpisodeContext()
    missing = [n for n in _members(EpisodeView) if not hasattr(type(ctx), n) and n not in vars(ctx)]
    assert missing == []
    assert ctx.facade is None and ctx.count("x", 2.0) == 2.0 and ctx.rejections == 0
