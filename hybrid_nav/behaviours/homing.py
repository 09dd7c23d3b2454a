"""Library behaviours for visual homing (seed 002): remember a place, come back to it later.

``remember_home`` takes the home snapshot (the forward camera's picture, 160 x 120) where it
runs; ``home`` drives back to it with the homing learner (:mod:`hybrid_nav.neural.homing`, its
shipped checkpoint ``homing_homing.npz`` or ``checkpoint``): every motion it renders the forward
camera, compares the picture's colour histogram with the snapshot's, and takes the learner's
greedy forward / left / right motion until the learner's goal test (NRB >= psi_upper, or a
forward step just past a local NRB maximum >= psi_peak) says it is home. Nothing but the
robot's own forward camera, range rays and wheel odometry is read.

Blackboard: ``/home_snapshot`` (written by ``remember_home``, read by ``home``): a dict
``{"hist": np.ndarray (768,), "ranges": np.ndarray, "time_s": float}`` (the left and right
halves' histograms, as ``hybrid_nav.tasks.homing`` observes them, and the range rays there:
the learner's range snapshot; a snapshot without ``ranges`` leaves the past-home back-off off).
Both behaviours read the range rays at every motion (the rays' noise shares the robot's sensor
generator with the pictures', as in the task).

The shipped checkpoint's PCA layer was fitted in the homing world (posters, rugs) around
``HomingConfig.home`` (the ``homing`` scenario's start pose): it is a place-specific memory, as
in the seed, and generalises to other homes only as far as the differential features do.
"""

from __future__ import annotations

import math
from typing import cast

import numpy as np
from py_trees.common import Status
from pydantic import Field

from hybrid_nav.behaviours.base import FAILURE_KEYS, LibraryBehaviour
from hybrid_nav.behaviours.context import EpisodeView
from hybrid_nav.behaviours.registry import BehaviourParams, behaviour
from hybrid_nav.perception.histogram import histogram_size
from hybrid_nav.sealed import RobotSensors
from hybrid_nav.sensing.geometry import MAX_SPEED, MAX_TURN

HOME_KEY = "/home_snapshot"


def _facade(ctx: EpisodeView) -> RobotSensors:
    """The robot's sensor facade (``ctx.facade``).

    Raises:
        RuntimeError: the episode has no robot (a context without a facade).
    """
    facade = ctx.facade
    if facade is None:
        raise RuntimeError("visual homing needs the robot's sensor facade (ctx.facade)")
    return facade


def _picture(ctx: EpisodeView) -> np.ndarray:
    """The forward camera's picture at the seed's 160 x 120, through the robot's sensor facade
    (``ctx.facade``, pixel noise included, as every behaviour's camera)."""
    from hybrid_nav.tasks.homing import CAMERA_PX  # the tasks layer imports PyBullet

    return cast(np.ndarray, _facade(ctx).forward_picture(*CAMERA_PX).rgb)


def _histogram(ctx: EpisodeView, strips: int | None = None) -> np.ndarray:
    """The picture's histograms as Homing-v0 observes them (one per vertical strip)."""
    from hybrid_nav.tasks.homing import STRIPS, homing_histograms  # (PyBullet, as above)

    return homing_histograms(_picture(ctx), STRIPS if strips is None else strips)


@behaviour("remember_home")
class RememberHome(LibraryBehaviour):
    """Take the home snapshot here: the forward camera's picture (its colour histogram).

    Reads /episode. Writes /home_snapshot ``{hist, ranges, time_s}`` (``ranges``: the range
    rays here, the learner's range snapshot). Always SUCCESS.
    """

    writes = (HOME_KEY,)

    class Params(BehaviourParams):
        pass

    params: Params

    def step(self) -> Status:
        rays = self.ctx.sense(omni=False).ranges
        self.bb.set(
            HOME_KEY,
            {
                "hist": _histogram(self.ctx),
                "time_s": float(self.ctx.time),
                "ranges": np.array(rays.distances, dtype=float),
            },
        )
        return Status.SUCCESS


@behaviour("home")
class Home(LibraryBehaviour):
    """Drive back to the remembered home with the homing learner (seed 002).

    Reads /episode and /home_snapshot (FAILURE ``NO_HOME`` without one). Writes /phase
    (``home``). Each motion (forward ``forward_m``, or a ``turn_deg`` turn, in ``step_s`` sim
    seconds, as the task trains them) comes from the learner's greedy policy on the forward
    camera's histogram against the snapshot's; a forward step with an obstacle within
    ``reflex_m`` ahead (range rays) backs off instead. SUCCESS when the learner's goal test
    fires (the robot believes it is home); FAILURE ``HOME_NOT_REACHED`` after ``max_steps``.
    """

    phase = "home"

    reads = (HOME_KEY,)
    writes = FAILURE_KEYS

    class Params(BehaviourParams):
        checkpoint: str | None = Field(None, description="homing checkpoint (default: shipped)")
        max_steps: int = Field(500, ge=1, description="motions before giving up (seed: 500)")
        forward_m: float = Field(0.15, gt=0, description="forward step (as trained)")
        turn_deg: float = Field(7.5, gt=0, description="turn step (as trained)")
        step_s: float = Field(0.5, gt=0, description="sim seconds per motion (as trained)")
        reflex_m: float = Field(0.25, ge=0, description="obstacle reflex distance ahead")

    params: Params

    def on_start(self) -> None:
        from hybrid_nav.neural.homing import load_homing_learner  # a learner: only a run loads it

        self._learner = load_homing_learner(self.params.checkpoint)
        # the back-off counts its motions in this behaviour's own turn and forward steps
        # the face test puts the rays' hits in the frame of this robot's own base
        geom = _facade(self.ctx).geometry
        self._learner.config = self._learner.config.replace(
            step_m=self.params.forward_m,
            turn_round=max(1, round(180.0 / self.params.turn_deg)),
            base_half_length=geom.base_length / 2.0,
            base_half_width=geom.base_width / 2.0,
        )
        self._learner.reset()  # the goal tests' memory: a new homing run
        from hybrid_nav.tasks.homing import BIN_SIZE  # the tasks layer imports PyBullet

        self._strips = self._learner.n_hist // histogram_size(BIN_SIZE)
        self._until = -1.0
        self._steps = 0

    def step(self) -> Status:
        try:
            home = self.bb.get(HOME_KEY)
        except KeyError:
            home = None
        if home is None:
            return self.fail("NO_HOME", "no home snapshot: run remember_home first")
        if np.shape(home["hist"]) != (self._learner.n_hist,):
            return self.fail(
                "SNAPSHOT_MISMATCH",
                f"home snapshot of {np.size(home['hist'])} "
                f"histogram bins, the checkpoint expects {self._learner.n_hist}",
            )
        ctx, prm = self.ctx, self.params
        if ctx.time < self._until - 1e-9:
            return Status.RUNNING  # the current motion is still being driven
        if self._steps >= prm.max_steps:
            ctx.stop()
            return self.fail("HOME_NOT_REACHED", f"not home after {prm.max_steps} motions")
        obs = np.concatenate([_histogram(ctx, self._strips), home["hist"]])
        rays = ctx.sense(omni=False).ranges
        if self._learner.config.ray_max_m != rays.max_range:
            self._learner.config = self._learner.config.replace(ray_max_m=float(rays.max_range))
        self._learner.sense_ranges(rays.distances, home.get("ranges"), rays.bearings_deg)
        self._learner.sense_odometry(_facade(ctx).odometry())  # the return to the best place
        action = int(np.asarray(self._learner.act(obs, explore=False)).reshape(-1)[0])
        self._steps += 1
        if action == 3:  # the learner's goal test: home
            ctx.stop()
            return Status.SUCCESS
        v = w = 0.0
        seconds = prm.step_s
        if action == 0:
            ahead = np.abs(rays.bearings_deg) <= 30.0
            if float(np.min(rays.distances[ahead])) < prm.reflex_m:
                v, seconds = -0.3, 0.1 / 0.3  # the reflex backs off 10 cm
            else:
                v = prm.forward_m / prm.step_s
        else:
            w = (1.0 if action == 1 else -1.0) * math.radians(prm.turn_deg) / prm.step_s
        ctx.drive(v / MAX_SPEED, w / MAX_TURN)
        self._until = ctx.time + seconds
        return Status.RUNNING

    def on_stop(self, new_status: Status) -> None:
        if self.ctx is not None:
            self.ctx.stop()
