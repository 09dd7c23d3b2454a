"""Rerun recordings of episodes: ``run --record rerun`` writes ``episode_I.rrd`` per episode.

``rerun episode_0.rrd`` opens one in the Rerun viewer. Timeline ``sim_time`` (simulated
seconds); entities:

* ``camera/omni``, ``camera/forward``: the frames the robot decided from (JPEG), each with its
  ``outline`` (the detected landmark's contour, ``LineStrips2D``) when the landmark is in sight;
* ``top/arena`` (static): the arena from above at the start; ``top/robot`` (position and
  heading) and ``top/rays`` (the range rays from the base) each tick; ``top/path`` the path
  coloured by phase and ``top/faults`` where the faults hit, at the episode's end; all in the
  top image's pixels;
* ``tree``: the behaviour tree as ``GraphNodes`` coloured by status (each tick a status
  changes) and ``GraphEdges`` (static);
* ``events``: ``TextLog`` of phase changes (INFO), faults (WARN) and failures (ERROR);
* ``controller/v``, ``controller/omega`` (``Scalars``): the normalised base command of each
  tick's leaf; ``controller/grasp``: the grasp action when a grasp runs;
* ``blackboard``: a ``TextDocument``, one line per key, each tick the blackboard changed.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from hybrid_nav.runner.plots import PHASE_COLOURS, STATUS_COLOURS
from hybrid_nav.runner.report import FORWARD_JPEG_QUALITY, OMNI_JPEG_QUALITY, _jpeg

TOP_PX = 480
"""Pixels a side of the top view image (``render_top_view``'s default)."""


def _rgb(hex_colour: str) -> tuple[int, int, int]:
    h = hex_colour.lstrip("#")
    return int(h[0:2], 16), int(h[2:4], 16), int(h[4:6], 16)


class RerunRecorder:
    """Logs one episode to ``path`` (written under a temporary name, moved there by
    :meth:`close`).

    Args:
        path: the ``.rrd`` file.
        ctx: the episode context (its sensors' last frames; its ``drive`` and ``apply_grasp``
            calls are recorded as the controller actions).
        structure: the tree (:func:`hybrid_nav.runner.recording.tree_structure`).
        top_view: the arena from above (RGB) or None; ``arena_size`` its extent (m).
        faults: the fault injector's log (read as it grows).
        name: the recording's name (scenario and episode).
    """

    def __init__(self, path: str | Path, ctx: Any, structure: list[dict[str, Any]],
                 top_view: np.ndarray | None, arena_size: tuple[float, float],
                 faults: list[dict[str, Any]], name: str = "episode") -> None:
        import rerun as rr

        self.rr = rr
        self.path = Path(path)
        self.tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp")
        self.rec = rr.RecordingStream("hybrid_nav", recording_id=name)
        self.rec.set_log_time_enabled(False)  # sim_time and tick only: no wall clock
        self.rec.save(str(self.tmp))
        self.ctx = ctx
        self.structure = structure
        self.faults = faults
        self.half = 0.5 * max(arena_size) + 0.3
        self.px = TOP_PX if top_view is None else int(np.asarray(top_view).shape[1])
        self._status = ["INVALID"] * len(structure)
        self._board: dict[str, Any] = {}
        self._frames: dict[str, Any] = {}
        self._phase: str | None = None
        self._failure: str | None = None
        self._n_faults = 0
        self._action: tuple[float, float] | None = None
        self._grasp: np.ndarray | None = None
        self._wrap_actions(ctx)
        rec = self.rec
        if top_view is not None:
            rec.log("top/arena", rr.EncodedImage(contents=_jpeg(np.asarray(top_view), 80, 4096),
                                                 media_type="image/jpeg"), static=True)
        edges = [(str(n["id"]), str(c)) for n in structure for c in n["children"]]
        rec.log("tree", rr.GraphEdges(edges=edges, graph_type="directed"), static=True)

    # ------------------------------------------------------------------ controller actions
    def _wrap_actions(self, ctx: Any) -> None:
        """Record the commands the leaves send (the instance's own methods, wrapped)."""
        drive = getattr(ctx, "drive", None)
        grasp = getattr(ctx, "apply_grasp", None)
        if drive is not None:
            def recorded_drive(v: float, omega: float) -> None:
                self._action = (float(v), float(omega))
                drive(v, omega)

            ctx.drive = recorded_drive
        if grasp is not None:
            def recorded_grasp(action: np.ndarray) -> None:
                self._grasp = np.asarray(action, dtype=float).copy()
                grasp(action)

            ctx.apply_grasp = recorded_grasp

    # ------------------------------------------------------------------ per tick
    def _top(self, x: float, y: float) -> tuple[float, float]:
        s = self.px / (2 * self.half)
        return (x + self.half) * s, (self.half - y) * s

    def tick(self, k: int, record: dict[str, Any]) -> None:
        """Log tick ``k`` from its ``ticks.jsonl`` record (with the node-status trace)."""
        rr, rec = self.rr, self.rec
        t = float(record["t"])
        rec.set_time("sim_time", duration=t)
        rec.set_time("tick", sequence=k)
        self._cameras()
        x, y, yaw_deg = record["pose"]
        u, v = self._top(x, y)
        yaw = math.radians(yaw_deg)
        s = self.px / (2 * self.half)
        rec.log("top/robot", rr.Arrows2D(origins=[[u, v]], vectors=[[12 * math.cos(yaw),
                                                                      -12 * math.sin(yaw)]],
                                         colors=[[0, 0, 0]]))
        percept = self._percept()
        ranges = getattr(percept, "ranges", None)
        if ranges is not None:
            strips = []
            for b, d in zip(np.asarray(ranges.bearings_deg), np.asarray(ranges.distances),
                            strict=False):
                a = yaw + math.radians(float(b))
                r = (float(d) + 0.3) * s
                strips.append([[u, v], [u + r * math.cos(a), v - r * math.sin(a)]])
            rec.log("top/rays", rr.LineStrips2D(strips, colors=[[255, 120, 0]], radii=0.5))
        if self._action is not None:
            rec.log("controller/v", rr.Scalars(self._action[0]))
            rec.log("controller/omega", rr.Scalars(self._action[1]))
        if self._grasp is not None:
            rec.log("controller/grasp", rr.Scalars(self._grasp))
            self._grasp = None
        changed = record.get("nodes")
        if changed or k == 0:
            for c in changed or []:
                self._status[c["id"]] = c["status"]
            rec.log("tree", rr.GraphNodes(
                node_ids=[str(n["id"]) for n in self.structure],
                labels=[n["name"] for n in self.structure],
                colors=[_rgb(STATUS_COLOURS.get(st, "#616161")) for st in self._status]))
        self._events(record)
        board = dict(record.get("bb") or {})
        for key in ("phase", "landmark", "forward_landmark", "failure"):
            board["/" + key] = record.get(key)
        if board and any(self._board.get(key, object()) != val for key, val in board.items()):
            self._board.update(board)
            import json

            text = "\n".join(f"{key}: {json.dumps(val)}" for key, val in sorted(
                self._board.items()))
            rec.log("blackboard", rr.TextDocument(text))

    def _percept(self) -> Any:
        import py_trees

        return py_trees.blackboard.Blackboard.storage.get("/percept")

    def _cameras(self) -> None:
        rr, rec = self.rr, self.rec
        sensors = getattr(self.ctx, "sensors", None)
        percept = self._percept()
        for kind, attr, quality in (("omni", "last_omni_frame", OMNI_JPEG_QUALITY),
                                    ("forward", "last_forward_frame", FORWARD_JPEG_QUALITY)):
            frame = getattr(sensors, attr, None)
            if frame is None or getattr(frame, "rgb", None) is None or \
                    self._frames.get(kind) is frame:
                continue
            self._frames[kind] = frame
            rec.log(f"camera/{kind}", rr.EncodedImage(contents=_jpeg(np.asarray(frame.rgb),
                                                                     quality, 4096),
                                                      media_type="image/jpeg"))
            obs = getattr(percept, "landmark" if kind == "omni" else "forward", None)
            outline = getattr(obs, "outline", None)
            if obs is not None and obs.in_sight and outline is not None and len(outline):
                pts = np.asarray(outline, dtype=float).reshape(-1, 2)
                rec.log(f"camera/{kind}/outline",
                        rr.LineStrips2D([np.vstack([pts, pts[:1]])], colors=[[0, 255, 0]]))
            else:
                rec.log(f"camera/{kind}/outline", rr.Clear(recursive=False))

    def _events(self, record: dict[str, Any]) -> None:
        rr, rec = self.rr, self.rec
        phase = record.get("phase")
        if phase != self._phase:
            rec.log("events", rr.TextLog(f"phase {phase}", level="INFO"))
            self._phase = phase
        failure = record.get("failure")
        if failure and failure != self._failure:
            rec.log("events", rr.TextLog(f"failure {failure}", level="ERROR"))
        self._failure = failure
        while self._n_faults < len(self.faults):
            f = self.faults[self._n_faults]
            rec.log("events", rr.TextLog(f"fault {f.get('kind')} in {f.get('phase')}",
                                         level="WARN"))
            self._n_faults += 1

    # ------------------------------------------------------------------ end
    def close(self, episode: dict[str, Any] | None,
              path: list[tuple[float, float, float, str | None]]) -> Path:
        """Log the path by phase, the faults and the outcome; write the file; returns it."""
        rr, rec = self.rr, self.rec
        if path:
            strips, colours = [], []
            start = 0
            for k in range(1, len(path) + 1):
                if k == len(path) or path[k][3] != path[start][3]:
                    strips.append([self._top(x, y) for _, x, y, _ in path[max(start - 1, 0):k]])
                    colours.append(_rgb(PHASE_COLOURS.get(path[start][3], "#212121")))
                    start = k
            rec.log("top/path", rr.LineStrips2D(strips, colors=colours), static=True)
            times = np.array([p[0] for p in path])
            hits = []
            for f in self.faults:
                j = int(np.clip(np.searchsorted(times, float(f.get("t_s", 0.0))), 0,
                                len(path) - 1))
                hits.append(self._top(path[j][1], path[j][2]))
            if hits:
                rec.log("top/faults", rr.Points2D(hits, colors=[[255, 235, 59]], radii=6),
                        static=True)
        if episode is not None:
            rec.set_time("sim_time", duration=float(episode["sim_seconds"]))
            verdict = "success" if episode["success"] else (
                f"failure {episode['failure']}: {episode.get('failure_detail') or ''}")
            rec.log("events", rr.TextLog(f"episode {verdict}",
                                         level="INFO" if episode["success"] else "ERROR"))
        rec.flush()
        rec.disconnect()  # closes the file sink (writes the footer)
        self.rec = None
        os.replace(self.tmp, self.path)
        return self.path

    def discard(self) -> None:
        """Stop without writing the file (an episode that raised)."""
        if self.rec is not None:
            self.rec.disconnect()
            self.rec = None
        self.tmp.unlink(missing_ok=True)
