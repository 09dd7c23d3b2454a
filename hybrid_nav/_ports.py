"""The runner side of the sealed decision path: ports, numbered, to what a sealed object reads.

A sealed object (:mod:`hybrid_nav.sealed`) holds only its port number; its methods look the
port up here when they are called. Nothing a sealed object holds leads to this module (the
sealed module imports it inside its functions), so nothing reachable from a behaviour's or a
non-privileged controller's handle leads to what a port opens onto (the simulator's objects).
Ports are weak: a port closes when its target (an episode, a sensor provider) is gone; a
target may be kept alive by an owner (:func:`keep`: a robot keeps its sensor providers). Live
objects are held here, not in a module global of the simulator's, so no function's globals lead
to them either.
"""

from __future__ import annotations

import itertools
import weakref
from typing import Any

_TARGETS: weakref.WeakValueDictionary[int, Any] = weakref.WeakValueDictionary()
_NUMBERS = itertools.count(1)
_KEPT: weakref.WeakKeyDictionary[Any, list[Any]] = weakref.WeakKeyDictionary()


def open_port(target: Any) -> int:
    """A new port onto ``target`` (held weakly); returns its number."""
    number = next(_NUMBERS)
    _TARGETS[number] = target
    return number


def target(number: int) -> Any:
    """What port ``number`` opens onto; RuntimeError once it has gone."""
    found = _TARGETS.get(number)
    if found is None:
        raise RuntimeError("this sealed handle's episode or robot is gone")
    return found


def keep(owner: Any, target: Any) -> None:
    """Keep ``target`` (a port's target) alive as long as ``owner`` lives (``target`` must not
    hold ``owner`` strongly, or neither is ever freed)."""
    _KEPT.setdefault(owner, []).append(target)
