"""``render_mode="rgb_array"`` for every task: the scene from a third-person camera, or the
robot's own camera.

Each env takes ``render_mode`` (None or ``"rgb_array"``), ``render_camera`` (``"scene"``, the
default: :func:`hybrid_nav.sim.scene_view.render_scene` following the robot; ``"robot"``: what the
robot's camera sees, without drawing sensor noise) and ``render_size`` (width, height pixels).
Rendering reads poses only and draws no random number, so it never changes an episode.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hybrid_nav.sim.camera import ForwardCamera
from hybrid_nav.sim.scene_view import ARM_VIEW, CHASE, SCENE_PX, render_scene

RENDER_CAMERAS = ("scene", "robot")
"""The views ``render()`` can show."""


class RenderMixin:
    """``render()`` of a task that owns a :class:`~hybrid_nav.sim.world.World` (``self.world``).

    Subclasses call :meth:`_init_render` in ``__init__``; they may override
    :meth:`_scene_camera` (where the third-person camera sits) and :meth:`_robot_view`.
    """

    metadata: dict[str, Any]
    render_mode: str | None
    render_camera: str
    render_size: tuple[int, int]

    def _init_render(
        self,
        render_mode: str | None,
        render_camera: str = "scene",
        render_size: tuple[int, int] | None = None,
    ) -> None:
        """Check and keep the render options.

        Raises:
            ValueError: a render mode the env does not declare, or an unknown camera.
        """
        modes = self.metadata.get("render_modes", [])
        if render_mode is not None and render_mode not in modes:
            raise ValueError(f"render_mode {render_mode!r}: expected None or one of {modes}")
        if render_camera not in RENDER_CAMERAS:
            raise ValueError(
                f"render_camera {render_camera!r}: expected one of {', '.join(RENDER_CAMERAS)}"
            )
        self.render_mode = render_mode
        self.render_camera = render_camera
        self.render_size = (int(render_size[0]), int(render_size[1])) if render_size else SCENE_PX
        self._view_camera: Any = None

    def _render_world(self) -> Any:
        return self.world  # type: ignore[attr-defined]

    def _scene_camera(self) -> Any:
        return CHASE

    def _robot_view(self) -> np.ndarray:
        """The robot's forward camera, without its pixel noise."""
        if self._view_camera is None:
            self._view_camera = ForwardCamera(self._render_world().robot, *self.render_size)
        return self._view_camera.render(noise=False).rgb

    def render(self) -> np.ndarray | None:
        """The ``rgb_array`` frame (``height x width x 3`` uint8), or None without a render
        mode."""
        if self.render_mode != "rgb_array":
            return None
        if self.render_camera == "robot":
            return self._robot_view()
        world = self._render_world()
        return render_scene(
            world.client, world.robot.pose(), *self.render_size, camera=self._scene_camera()
        )


class ArmRenderMixin(RenderMixin):
    """:class:`RenderMixin` for the docked-arm tasks: the scene camera beside the arm."""

    def _scene_camera(self) -> Any:
        return ARM_VIEW
