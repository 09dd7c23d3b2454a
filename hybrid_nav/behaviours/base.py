"""Base classes of the library's behaviours: blackboard access, phase bookkeeping, failures.

Blackboard keys (all absolute):

``/episode``          the sealed handle (:class:`~hybrid_nav.sealed.Episode`) of the episode's
                      :class:`~hybrid_nav.behaviours.context.EpisodeContext`, seen as an
                      :class:`~hybrid_nav.behaviours.context.EpisodeView` (read by all)
``/percept``          the latest :class:`~hybrid_nav.readings.NavPercept`
``/landmark``         summary of the omni landmark observation ``{in_sight, bearing_deg, range_m}``
``/forward_landmark`` summary of the forward-camera landmark observation (docking)
``/phase``            name of the phase whose behaviour ran last
``/failure``          the last semantic failure code (``None`` until something fails)
``/failure_detail``   why: the failing behaviour's reason string (e.g. ``not docked after 40 s``)
``/sensor_check``     the last Phase IV verdict ``{ok, reasons, distance_m, face_deg, bearing_deg}``
``/grasp_check``      the last gripper reading of ``verify_lift`` ``{width_m, forces_n}``
"""

from __future__ import annotations

from typing import TYPE_CHECKING, ClassVar, cast

import numpy as np
import py_trees
from py_trees.common import Access, Status
from pydantic import Field

from hybrid_nav.behaviours.context import EpisodeContext, EpisodeView
from hybrid_nav.behaviours.registry import BehaviourParams
from hybrid_nav.readings import NavPercept
from hybrid_nav.sealed import Episode

if TYPE_CHECKING:
    from hybrid_nav.controllers.base import Controller

KEYS = (
    "episode",
    "percept",
    "landmark",
    "forward_landmark",
    "phase",
    "failure",
    "failure_detail",
    "sensor_check",
    "grasp_check",
)
FAILURE_KEYS = ("/failure", "/failure_detail")
"""What :meth:`LibraryBehaviour.fail` writes: a behaviour that can fail lists them in ``writes``."""


def reset_blackboard(context: EpisodeContext | None = None) -> None:
    """Clear the (process-global) blackboard and set the keys every behaviour may read:
    ``/episode`` is ``context``'s sealed handle (:class:`~hybrid_nav.sealed.Episode`; the
    caller keeps ``context`` alive for as long as the tree runs)."""
    py_trees.blackboard.Blackboard.clear()
    storage = py_trees.blackboard.Blackboard
    for key in KEYS:
        storage.set("/" + key, None)
    storage.set("/episode", None if context is None else Episode.of(context))


class LibraryBehaviour(py_trees.behaviour.Behaviour):
    """A library behaviour: typed params, the episode context, its own blackboard keys.

    Its blackboard client registers only the keys it uses (py_trees' per-key access control):
    ``/episode`` for reading, ``/phase`` for writing when it has a ``phase``, and the keys
    :attr:`reads` and :attr:`writes` name. Reading or writing another key raises py_trees'
    access-denied ``AttributeError`` (``client '...' does not have write access to '...'``).
    """

    Params: ClassVar[type[BehaviourParams]] = BehaviourParams
    phase: ClassVar[str | None] = None
    """Name of the phase this behaviour represents in the episode's timeline (None: none)."""
    registry_name: ClassVar[str] = ""
    reads: ClassVar[tuple[str, ...]] = ()
    """Blackboard keys it reads (besides ``/episode``, which every behaviour reads)."""
    writes: ClassVar[tuple[str, ...]] = ()
    """Blackboard keys it writes (and may read back): :data:`FAILURE_KEYS` when it can fail;
    ``/phase`` is added for a behaviour with a ``phase``."""

    def __init__(self, name: str, params: BehaviourParams | None = None) -> None:
        super().__init__(name=name)
        self.params: BehaviourParams = params if params is not None else self.Params()
        self.bb = self.attach_blackboard_client(name=name)
        for key, access in self.blackboard_access().items():
            self.bb.register_key(key=key, access=access)

    @classmethod
    def blackboard_access(cls) -> dict[str, Access]:
        """The keys its client registers: key -> ``Access.READ`` or ``Access.WRITE``."""
        access = {"/episode": Access.READ}
        access.update({key: Access.READ for key in cls.reads})
        if cls.phase is not None:
            access["/phase"] = Access.WRITE
        access.update({key: Access.WRITE for key in cls.writes})
        return access

    # --------------------------------------------------------------------- helpers
    @property
    def ctx(self) -> EpisodeView:
        """The episode (``/episode``: its sealed handle)."""
        return cast(EpisodeView, self.bb.get("/episode"))

    def fail(self, code: str, message: str = "") -> Status:
        """Record the semantic failure ``code`` and its reason (``/failure_detail``: the message,
        else the code) and return FAILURE."""
        self.bb.set("/failure", code)
        self.bb.set("/failure_detail", message or code)
        self.feedback_message = f"{code}: {message}" if message else code
        return Status.FAILURE

    def percept(self) -> NavPercept | None:
        """The latest percept (``/percept``; None before the tree's first picture)."""
        return cast("NavPercept | None", self.bb.get("/percept"))

    def sensed(self) -> NavPercept:
        """The latest percept, for a behaviour that runs after a picture was taken.

        Raises:
            RuntimeError: nothing has written ``/percept`` yet this episode.
        """
        p = self.percept()
        if p is None:
            raise RuntimeError(
                f"behaviour '{self.name}' reads /percept, but no picture has "
                f"been taken yet (a take_omni_picture must tick before it)"
            )
        return p

    # --------------------------------------------------------------------- phase bookkeeping
    def initialise(self) -> None:
        if self.phase is not None:
            self.ctx.phase_start(self.phase)
        self.on_start()

    def terminate(self, new_status: Status) -> None:
        if self.phase is not None and self.ctx is not None:
            status = "INTERRUPTED" if new_status == Status.INVALID else new_status.name
            self.ctx.phase_end(self.phase, status)
        self.on_stop(new_status)

    def update(self) -> Status:
        if self.phase is not None:
            self.bb.set("/phase", self.phase)
        return self.step()

    def on_start(self) -> None:
        """Called when the behaviour starts (the sim time is ``self.ctx.time``)."""

    def on_stop(self, new_status: Status) -> None:
        """Called when the behaviour finishes or is interrupted (``Status.INVALID``)."""

    def step(self) -> Status:
        raise NotImplementedError


class Condition(LibraryBehaviour):
    """A condition: SUCCESS or FAILURE in one tick, never RUNNING, no side effects."""

    def step(self) -> Status:
        return Status.SUCCESS if self.check() else Status.FAILURE

    def check(self) -> bool:
        raise NotImplementedError


class LeafParams(BehaviourParams):
    """Base of a :class:`ControllerLeaf`'s parameters: the phase it delegates to."""

    controller: str = Field(description="controller phase to delegate to")


class ControllerLeaf(LibraryBehaviour):
    """A leaf that hands control to a phase's controller (the lecture's neural leaves).

    On start: the episode's controller of ``params.controller`` (the phase it delegates to),
    reset with the control context unless :meth:`keeps_memory` says otherwise. Each step the
    subclass encodes an observation and calls :meth:`act`: controller -> action ->
    :meth:`command` (normalised ``[v, omega]`` to the base by default).
    """

    def on_start(self) -> None:
        self._ctrl = self.ctx.controller(self.params.controller)
        if not self.keeps_memory(self._ctrl):
            self._ctrl.reset(self.ctx.control_context(self._ctrl))

    params: LeafParams
    _ctrl: Controller

    def keeps_memory(self, controller: Controller) -> bool:
        """Whether the controller carries on without a reset (default: never)."""
        return False

    @property
    def controller(self) -> Controller:
        """The phase's controller (set on start)."""
        return self._ctrl

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Controller action on ``obs``, sent to the robot through :meth:`command`."""
        action = np.asarray(self._ctrl.act(obs), dtype=float)
        self.command(action)
        return action

    def command(self, action: np.ndarray) -> None:
        self.ctx.drive(float(action[0]), float(action[1]))
        if len(action) == 4:  # [v, omega, pan_rate, tilt_rate]: a pan/tilt camera's head too
            self.ctx.point_head(float(action[2]), float(action[3]))
