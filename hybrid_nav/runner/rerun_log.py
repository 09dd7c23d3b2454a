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

The rows are buffered during the episode (the JPEGs are a few kB each) and sent at its end, one
``send_columns`` per entity: a ``log`` call per entity and tick would cost a fifth of a run.
"""

from __future__ import annotations

import json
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

    def __init__(
        self,
        path: str | Path,
        ctx: Any,
        structure: list[dict[str, Any]],
        top_view: np.ndarray | None,
        arena_size: tuple[float, float],
        faults: list[dict[str, Any]],
        name: str = "episode",
        live: bool = False,
    ) -> None:
        import rerun as rr

        self.rr = rr
        self.path = Path(path)
        self.tmp = self.path.with_name(f".{self.path.name}.{os.getpid()}.tmp")
        self.rec: rr.RecordingStream | None = rr.RecordingStream("hybrid_nav", recording_id=name)
        self.rec.set_log_time_enabled(False)  # sim_time and tick only: no wall clock
        self.live = live
        if live:  # a viewer of its own, fed as the episode runs, and the file as without
            self.rec.spawn(connect=False)
            self.rec.set_sinks(rr.FileSink(str(self.tmp)), rr.GrpcSink())
        else:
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
        self._rows: dict[str, list[tuple[float, int, tuple[Any, ...]]]] = {}
        self._t, self._k = 0.0, 0
        self._wrap_actions(ctx)
        rec = self.rec
        if top_view is not None:
            rec.log(
                "top/arena",
                rr.EncodedImage(
                    contents=_jpeg(np.asarray(top_view), 80, 4096), media_type="image/jpeg"
                ),
                static=True,
            )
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

    def _row(self, entity: str, *values: Any) -> None:
        """Buffer one row of ``entity`` at the current tick (sent as columns by :meth:`close`:
        one ``send_columns`` per entity instead of a ``log`` call per tick)."""
        self._rows.setdefault(entity, []).append((self._t, self._k, values))

    def tick(self, k: int, record: dict[str, Any]) -> None:
        """Record tick ``k`` from its ``ticks.jsonl`` record (with the node-status trace); a
        ``live`` recorder sends it at once (to its viewer and the file), else at :meth:`close`."""
        self._tick(k, record)
        if self.live:
            self._send()

    def _tick(self, k: int, record: dict[str, Any]) -> None:
        self._t, self._k = float(record["t"]), k
        self._cameras()
        x, y, yaw_deg = record["pose"]
        u, v = self._top(x, y)
        yaw = math.radians(yaw_deg)
        s = self.px / (2 * self.half)
        self._row("top/robot", (u, v), (12 * math.cos(yaw), -12 * math.sin(yaw)))
        ranges = getattr(self._percept(), "ranges", None)
        if ranges is not None:
            strips = []
            for b, d in zip(
                np.asarray(ranges.bearings_deg), np.asarray(ranges.distances), strict=False
            ):
                a = yaw + math.radians(float(b))
                r = (float(d) + 0.3) * s
                strips.append(((u, v), (u + r * math.cos(a), v - r * math.sin(a))))
            self._row("top/rays", strips)
        if self._action is not None:
            self._row("controller/v", self._action[0])
            self._row("controller/omega", self._action[1])
        if self._grasp is not None:
            self._row("controller/grasp", self._grasp.tolist())
            self._grasp = None
        changed = record.get("nodes")
        if changed or k == 0:
            for c in changed or []:
                self._status[c["id"]] = c["status"]
            self._row("tree", list(self._status))
        self._events(record)
        board = dict(record.get("bb") or {})
        for key in ("phase", "landmark", "forward_landmark", "failure"):
            board["/" + key] = record.get(key)
        if any(self._board.get(key, object()) != val for key, val in board.items()):
            self._board.update(board)
            self._row(
                "blackboard",
                "\n".join(f"{key}: {json.dumps(val)}" for key, val in sorted(self._board.items())),
            )

    def _percept(self) -> Any:
        import py_trees

        return py_trees.blackboard.Blackboard.storage.get("/percept")

    def _cameras(self) -> None:
        sensors = getattr(self.ctx, "sensors", None)
        percept = self._percept()
        for kind, attr, quality in (
            ("omni", "last_omni_frame", OMNI_JPEG_QUALITY),
            ("forward", "last_forward_frame", FORWARD_JPEG_QUALITY),
        ):
            frame = getattr(sensors, attr, None)
            if (
                frame is None
                or getattr(frame, "rgb", None) is None
                or self._frames.get(kind) is frame
            ):
                continue
            self._frames[kind] = frame
            self._row(f"camera/{kind}", _jpeg(np.asarray(frame.rgb), quality, 4096))
            obs = getattr(percept, "landmark" if kind == "omni" else "forward", None)
            outline = getattr(obs, "outline", None)
            strips = []
            if obs is not None and obs.in_sight and outline is not None and len(outline):
                pts = np.asarray(outline, dtype=float).reshape(-1, 2)
                strips.append(np.vstack([pts, pts[:1]]))
            self._row(f"camera/{kind}/outline", strips)

    def _events(self, record: dict[str, Any]) -> None:
        phase = record.get("phase")
        if phase != self._phase:
            self._row("events", f"phase {phase}", "INFO")
            self._phase = phase
        failure = record.get("failure")
        if failure and failure != self._failure:
            self._row("events", f"failure {failure}", "ERROR")
        self._failure = failure
        while self._n_faults < len(self.faults):
            f = self.faults[self._n_faults]
            self._row("events", f"fault {f.get('kind')} in {f.get('phase')}", "WARN")
            self._n_faults += 1

    def _send(self) -> None:
        """Send the buffered rows, one ``send_columns`` per entity."""
        rr, rec = self.rr, self.rec
        if rec is None:
            raise RuntimeError("the recording is closed")
        colours = {s: _rgb(c) for s, c in STATUS_COLOURS.items()}
        ids = [str(n["id"]) for n in self.structure]
        labels = [n["name"] for n in self.structure]
        for entity, rows in self._rows.items():
            times = np.array([r[0] for r in rows])
            indexes = [
                rr.TimeColumn("sim_time", duration=times),
                rr.TimeColumn("tick", sequence=np.array([r[1] for r in rows])),
            ]
            vals = [r[2] for r in rows]
            n = len(rows)
            if entity.startswith("camera/") and not entity.endswith("/outline"):
                cols = rr.EncodedImage.columns(
                    blob=[v[0] for v in vals], media_type=["image/jpeg"] * n
                )
            elif entity.endswith("/outline") or entity == "top/rays":
                cols = rr.LineStrips2D.columns(
                    strips=[strip for v in vals for strip in v[0]]
                ).partition([len(v[0]) for v in vals])
            elif entity == "top/robot":
                cols = rr.Arrows2D.columns(
                    origins=[v[0] for v in vals],
                    vectors=[v[1] for v in vals],
                    colors=[(0, 0, 0)] * n,
                )
            elif entity == "controller/grasp":
                cols = rr.Scalars.columns(scalars=[x for v in vals for x in v[0]]).partition(
                    [len(v[0]) for v in vals]
                )
            elif entity.startswith("controller/"):
                cols = rr.Scalars.columns(scalars=[v[0] for v in vals])
            elif entity == "tree":
                cols = rr.GraphNodes.columns(
                    node_ids=ids * n,
                    labels=labels * n,
                    colors=[colours.get(st, (97, 97, 97)) for v in vals for st in v[0]],
                ).partition([len(ids)] * n)
            elif entity == "blackboard":
                cols = rr.TextDocument.columns(text=[v[0] for v in vals])
            elif entity == "events":
                cols = rr.TextLog.columns(text=[v[0] for v in vals], level=[v[1] for v in vals])
            else:  # pragma: no cover - every entity above is handled
                raise ValueError(f"no columns for {entity}")
            rec.send_columns(entity, indexes=indexes, columns=cols)
        self._rows.clear()

    # ------------------------------------------------------------------ end
    def close(
        self, episode: dict[str, Any] | None, path: list[tuple[float, float, float, str | None]]
    ) -> Path:
        """Log the path by phase, the faults and the outcome; write the file; returns it."""
        rr, rec = self.rr, self.rec
        if rec is None:
            raise RuntimeError("the recording is closed")
        if path:
            strips, colours = [], []
            start = 0
            for k in range(1, len(path) + 1):
                if k == len(path) or path[k][3] != path[start][3]:
                    strips.append([self._top(x, y) for _, x, y, _ in path[max(start - 1, 0) : k]])
                    colours.append(_rgb(PHASE_COLOURS.get(path[start][3], "#212121")))
                    start = k
            rec.log("top/path", rr.LineStrips2D(strips, colors=colours), static=True)
            times = np.array([p[0] for p in path])
            hits = []
            for f in self.faults:
                j = int(np.clip(np.searchsorted(times, float(f.get("t_s", 0.0))), 0, len(path) - 1))
                hits.append(self._top(path[j][1], path[j][2]))
            if hits:
                rec.log(
                    "top/faults", rr.Points2D(hits, colors=[[255, 235, 59]], radii=6), static=True
                )
        if episode is not None:
            self._t = float(episode["sim_seconds"])
            self._k += 1
            verdict = (
                "success"
                if episode["success"]
                else (f"failure {episode['failure']}: {episode.get('failure_detail') or ''}")
            )
            self._row("events", f"episode {verdict}", "INFO" if episode["success"] else "ERROR")
        self._send()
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
