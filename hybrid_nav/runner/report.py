"""The self-contained HTML run report: one page per episode, ``report_I.html``, and an index.

``report_I.html`` is ONE file that needs no network: its JavaScript, its data (the episode's
ticks with the node-status trace, phases, faults) and its images (the arena from above, each
tick's camera frames as base64 JPEGs) are inlined. A tick slider moves, in sync:

* the tree, one row per node (pre-order, indented by depth) coloured by its status then;
* the robot on its path over the arena seen from above (the path coloured by phase);
* the omni panorama and the forward camera's frame of that tick;
* the blackboard then (keys as the trace recorded them);
* the phase timeline with a cursor.

Failures (a phase that ended in FAILURE, the episode's failure) and faults are marked on the
timeline and listed as buttons that move the slider to them.

One page per episode keeps each page's size to the episode (a 3-minute episode's page is a few
MB, :data:`OMNI_JPEG_QUALITY`) however many episodes a run has; ``report.html`` is the run's
index, linking to the episodes' pages with their outcome.
"""

from __future__ import annotations

import base64
import html
import json
import math
from pathlib import Path
from typing import Any

import numpy as np

from hybrid_nav.fileio import atomic_write_text
from hybrid_nav.runner.plots import PHASE_COLOURS, STATUS_COLOURS

OMNI_JPEG_QUALITY = 60
"""JPEG quality of the omni panorama (256 x 64 px as rendered; about 3 kB a frame)."""
FORWARD_JPEG_QUALITY = 60
"""JPEG quality of the forward camera's frame (80 x 60 px as rendered)."""
MAX_FRAME_WIDTH = 256
"""Frames wider than this are downscaled to it before encoding."""
TOP_VIEW_PX = 360
"""The arena image from above is downscaled to this many pixels a side."""


def _jpeg(rgb: np.ndarray, quality: int, max_width: int = MAX_FRAME_WIDTH) -> bytes:
    import cv2

    img = np.ascontiguousarray(rgb[..., :3][..., ::-1])  # RGB -> BGR for OpenCV
    if img.shape[1] > max_width:
        h = max(1, round(img.shape[0] * max_width / img.shape[1]))
        img = cv2.resize(img, (max_width, h), interpolation=cv2.INTER_AREA)
    ok, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:
        raise RuntimeError("JPEG encoding failed")
    return buf.tobytes()


class FrameCapture:
    """The camera frames the robot decided from, one entry per tick.

    After each tick :meth:`capture` looks at the frames the episode's sensors last rendered
    (``ctx.sensors.last_omni_frame`` / ``last_forward_frame``); a frame not rendered again
    since the previous tick is not encoded again (its index repeats). Costs one small JPEG
    encoding per rendered frame (well under a millisecond at these sizes)."""

    def __init__(self, ctx: Any) -> None:
        self.sensors = getattr(ctx, "sensors", None)
        self.images: list[bytes] = []
        """The distinct JPEGs, in order of capture."""
        self.omni: list[int] = []
        """Per tick: index into :attr:`images` of the omni panorama then (-1: none yet)."""
        self.forward: list[int] = []
        """Per tick: index of the forward camera's frame then (-1: none yet)."""
        self._last: dict[str, tuple[Any, int]] = {}

    def _index(self, kind: str, frame: Any, quality: int) -> int:
        if frame is None or getattr(frame, "rgb", None) is None:
            return -1
        last = self._last.get(kind)
        if last is not None and last[0] is frame:
            return last[1]
        self.images.append(_jpeg(np.asarray(frame.rgb), quality))
        self._last[kind] = (frame, len(self.images) - 1)
        return len(self.images) - 1

    def capture(self, tick: int) -> None:
        """Record the frames of tick ``tick`` (ticks are captured in order, each once)."""
        del tick  # the position in the lists is the tick
        s = self.sensors
        self.omni.append(
            self._index("omni", getattr(s, "last_omni_frame", None), OMNI_JPEG_QUALITY)
        )
        self.forward.append(
            self._index("forward", getattr(s, "last_forward_frame", None), FORWARD_JPEG_QUALITY)
        )


def _finite(value: Any) -> Any:
    """``value`` with every non-finite float as None (JSON has no NaN; browsers reject it)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    return value


def _b64(data: bytes) -> str:
    return base64.b64encode(data).decode("ascii")


def _marks(episode: dict[str, Any], ticks: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Failures and faults as ``{t, kind, label}``, in time order."""
    marks: list[dict[str, Any]] = []
    for p in episode.get("phases") or []:
        if p.get("status") == "FAILURE":
            t = p.get("end_s") if p.get("end_s") is not None else p.get("start_s", 0.0)
            marks.append({"t": float(t), "kind": "failure", "label": f"{p['name']} failed"})
    for f in episode.get("faults") or []:
        t = float(f.get("t_s", f.get("t", 0.0)))
        marks.append({"t": t, "kind": "fault", "label": f"fault: {f.get('kind', '?')}"})
    last = None
    for tk in ticks:
        code = tk.get("failure")
        if code and code != last:
            marks.append({"t": float(tk["t"]), "kind": "failure", "label": f"/failure = {code}"})
        last = code
    if not episode.get("success") and ticks:
        marks.append(
            {
                "t": float(ticks[-1]["t"]),
                "kind": "failure",
                "label": f"episode failed: {episode.get('failure')}",
            }
        )
    marks.sort(key=lambda m: m["t"])
    return marks


def report_html(
    title: str,
    episode: dict[str, Any],
    structure: list[dict[str, Any]],
    ticks: list[dict[str, Any]],
    frames: FrameCapture | None = None,
    top_view: np.ndarray | None = None,
    arena_size: tuple[float, float] = (6.0, 6.0),
) -> str:
    """The page of one episode as a string (see the module's docstring).

    Args:
        title: the scenario's name and the episode's index, as the page's heading.
        episode: the episode's results entry (``EpisodeResult.as_dict()``).
        structure: the tree (:func:`hybrid_nav.runner.recording.tree_structure`).
        ticks: the episode's tick records (with the node-status trace), in order.
        frames: the episode's camera frames (None: no camera panel).
        top_view: the arena from above at the start (RGB), or None.
        arena_size: the arena's (width, depth) in metres; the top view spans
            ``max(arena_size) / 2 + 0.3`` m either side of the centre.
    """
    import cv2

    slim = [
        {
            k: tk[k]
            for k in (
                "t",
                "status",
                "running",
                "phase",
                "pose",
                "failure",
                "landmark",
                "forward_landmark",
                "nodes",
                "bb",
            )
            if k in tk
        }
        for tk in ticks
    ]
    top = None
    if top_view is not None:
        img = np.ascontiguousarray(np.asarray(top_view)[..., :3][..., ::-1])
        if img.shape[0] > TOP_VIEW_PX:
            img = cv2.resize(img, (TOP_VIEW_PX, TOP_VIEW_PX), interpolation=cv2.INTER_AREA)
        ok, buf = cv2.imencode(".jpg", img, [cv2.IMWRITE_JPEG_QUALITY, 80])
        top = _b64(buf.tobytes()) if ok else None
    data = {
        "title": title,
        "episode": episode,
        "tree": structure,
        "ticks": slim,
        "omni": frames.omni if frames is not None else [],
        "forward": frames.forward if frames is not None else [],
        "images": [_b64(b) for b in frames.images] if frames is not None else [],
        "top": top,
        "half": 0.5 * max(arena_size) + 0.3,
        "arena": list(arena_size),
        "marks": _marks(episode, ticks),
        "status_colours": STATUS_COLOURS,
        "phase_colours": {str(k): v for k, v in PHASE_COLOURS.items() if k is not None},
    }
    # inside <script>, "</" would end the element: JSON allows "\/" for "/"
    blob = json.dumps(_finite(data), separators=(",", ":"), allow_nan=False)
    blob = blob.replace("</", "<\\/")
    # the data last: nothing in it is taken for a placeholder
    return (
        _PAGE.replace("__TITLE__", html.escape(title))
        .replace("__SCRIPT__", _SCRIPT)
        .replace("__DATA__", blob)
    )


def write_report(
    path: str | Path,
    title: str,
    episode: dict[str, Any],
    structure: list[dict[str, Any]],
    ticks: list[dict[str, Any]],
    frames: FrameCapture | None = None,
    top_view: np.ndarray | None = None,
    arena_size: tuple[float, float] = (6.0, 6.0),
) -> Path:
    """Write :func:`report_html` to ``path`` atomically; returns the path."""
    path = Path(path)
    atomic_write_text(
        path, report_html(title, episode, structure, ticks, frames, top_view, arena_size)
    )
    return path


def write_index(path: str | Path, scenario_name: str, episodes: list[dict[str, Any]]) -> Path:
    """``report.html``: the run's episodes, each a link to its ``report_I.html`` with its
    outcome, sim seconds and failure."""
    rows = []
    for i, e in enumerate(episodes):
        verdict = (
            "success"
            if e["success"]
            else html.escape(f"{e.get('failure')}: {e.get('failure_detail') or ''}".rstrip(": "))
        )
        colour = STATUS_COLOURS["SUCCESS" if e["success"] else "FAILURE"]
        rows.append(
            f'<tr><td><a href="report_{i}.html">episode {i}</a></td>'
            f'<td>{e["seed"]}</td><td style="color:{colour}">{verdict}</td>'
            f"<td>{e['sim_seconds']:.1f}</td></tr>"
        )
    n = len(episodes)
    ok = sum(1 for e in episodes if e["success"])
    name = html.escape(scenario_name)
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><link rel="icon" href="data:,">
<title>{name}: run report</title>
<style>body{{font:14px system-ui,sans-serif;margin:1.5em}}td,th{{padding:2px 12px;
text-align:left}}</style></head><body>
<h1>{name}</h1><p>{ok}/{n} episodes succeeded.</p>
<table><tr><th>episode</th><th>seed</th><th>outcome</th><th>sim s</th></tr>
{"".join(rows)}</table></body></html>
"""
    path = Path(path)
    atomic_write_text(path, page)
    return path


_PAGE = """<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><link rel="icon" href="data:,">
<title>__TITLE__</title>
<style>
body{font:13px system-ui,sans-serif;margin:10px;background:#fafafa;color:#212121}
h1{font-size:17px;margin:0 0 6px}
#bar{display:flex;gap:8px;align-items:center;flex-wrap:wrap;margin-bottom:8px}
#slider{flex:1;min-width:300px}
#grid{display:grid;grid-template-columns:minmax(260px,340px) 380px 1fr;gap:10px}
.panel{background:#fff;border:1px solid #ddd;border-radius:4px;padding:6px}
.panel h2{font-size:13px;margin:0 0 4px;color:#555}
#clock{font:12px monospace;margin-bottom:6px}
#bb{font:11px monospace;white-space:pre-wrap;margin:0;max-height:330px;overflow:auto}
#marks button{margin:2px;font-size:11px}
button.failure{border:1px solid #c62828;color:#c62828}
button.fault{border:1px solid #f9a825;color:#8d6e00}
img.cam{image-rendering:pixelated;border:1px solid #ccc;display:block;margin-bottom:4px}
#legend span{display:inline-block;margin-right:8px}
#legend i{display:inline-block;width:10px;height:10px;margin-right:3px;vertical-align:middle}
</style></head><body>
<h1 id="heading">__TITLE__</h1>
<div id="outcome"></div>
<div id="bar">
<button id="prev" title="previous tick">&#9664;</button>
<button id="play">play</button>
<button id="next" title="next tick">&#9654;</button>
<input type="range" id="slider" min="0" max="0" value="0">
</div>
<div id="clock"></div>
<div id="marks"></div>
<div id="grid">
<div class="panel"><h2>tree</h2><div id="legend"></div><svg id="tree"></svg></div>
<div class="panel"><h2>top view</h2><svg id="top" width="360" height="360"></svg>
<h2>cameras</h2><img id="omni" class="cam" width="356" alt="omni panorama">
<img id="forward" class="cam" width="160" alt="forward camera"></div>
<div class="panel"><h2>blackboard</h2><pre id="bb"></pre></div>
</div>
<div class="panel" style="margin-top:10px"><h2>phases</h2><svg id="timeline"></svg></div>
<script id="data" type="application/json">__DATA__</script>
<script>__SCRIPT__</script>
</body></html>
"""

_SCRIPT = r"""
(() => {
"use strict";
const D = JSON.parse(document.getElementById("data").textContent);
const NS = "http://www.w3.org/2000/svg";
const T = D.ticks.length;
const N = D.tree.length;
const SC = D.status_colours;
function el(tag, attrs, parent) {
  const e = document.createElementNS(NS, tag);
  for (const k in attrs) e.setAttribute(k, attrs[k]);
  if (parent) parent.appendChild(e);
  return e;
}
// node statuses and the blackboard at every tick, from the trace's changes
const status = [], msgs = [], boards = [];
{
  let s = new Array(N).fill("INVALID"), m = new Array(N).fill(""), b = {};
  for (let k = 0; k < T; k++) {
    const tk = D.ticks[k];
    if (tk.nodes) {
      s = s.slice(); m = m.slice();
      for (const c of tk.nodes) { s[c.id] = c.status; m[c.id] = c.msg || ""; }
    }
    if (tk.bb) b = Object.assign({}, b, tk.bb);
    status.push(s); msgs.push(m); boards.push(b);
  }
}
// the tree: one row per node in pre-order, indented by depth
const depth = new Array(N).fill(0);
for (const n of D.tree) for (const c of n.children) depth[c] = depth[n.id] + 1;
const tree = document.getElementById("tree");
const ROW = 22, IND = 16;
tree.setAttribute("width", 330);
tree.setAttribute("height", N * ROW + 6);
const rects = [], labels = [];
for (const n of D.tree) {
  const y = 3 + n.id * ROW, x = 4 + depth[n.id] * IND;
  for (const c of n.children) {
    const yc = 3 + c * ROW + ROW / 2 - 2;
    el("path", {d: `M${x + 6},${y + ROW - 5} V${yc} H${x + IND}`, stroke: "#999",
                fill: "none"}, tree);
  }
  const r = el("rect", {id: "node-" + n.id, x: x, y: y, rx: 4, width: 320 - x, height: ROW - 5,
                        fill: SC.INVALID, "data-status": "INVALID"}, tree);
  const title = el("title", {}, r);
  title.textContent = n.type;
  const t = el("text", {x: x + 5, y: y + 12, fill: "#fff", "font-size": 11}, tree);
  t.textContent = n.name;
  rects.push(r); labels.push([t, title, n]);
}
{
  const lg = document.getElementById("legend");
  for (const s of ["RUNNING", "SUCCESS", "FAILURE", "INVALID"]) {
    const span = document.createElement("span");
    const i = document.createElement("i");
    i.style.background = SC[s];
    span.appendChild(i);
    span.appendChild(document.createTextNode(s.toLowerCase()));
    lg.appendChild(span);
  }
}
// the top view: the arena image, the path by phase, the robot
const topSvg = document.getElementById("top");
const W = 360, H = D.half;
const px = (x) => (x + H) / (2 * H) * W, py = (y) => (H - y) / (2 * H) * W;
if (D.top) el("image", {href: "data:image/jpeg;base64," + D.top, x: 0, y: 0, width: W,
                        height: W}, topSvg);
{
  let start = 0;
  for (let k = 1; k <= T; k++) {
    if (k === T || D.ticks[k].phase !== D.ticks[start].phase) {
      const pts = [];
      for (let j = Math.max(start - 1, 0); j < k; j++)
        pts.push(px(D.ticks[j].pose[0]).toFixed(1) + "," + py(D.ticks[j].pose[1]).toFixed(1));
      el("polyline", {points: pts.join(" "), fill: "none", "stroke-width": 2,
                      stroke: D.phase_colours[D.ticks[start].phase] || "#212121"}, topSvg);
      start = k;
    }
  }
}
const tickAt = (t) => {
  let lo = 0, hi = T - 1;
  while (lo < hi) { const mid = (lo + hi) >> 1; if (D.ticks[mid].t < t - 1e-6) lo = mid + 1;
                    else hi = mid; }
  return lo;
};
for (const m of D.marks) {
  if (!T) break;
  const p = D.ticks[tickAt(m.t)].pose;
  const c = m.kind === "fault" ? "#fdd835" : "#c62828";
  el("path", {d: `M${px(p[0]) - 5},${py(p[1]) - 5} l10,10 m0,-10 l-10,10`, stroke: c,
              "stroke-width": 3}, topSvg);
}
const robot = el("g", {id: "robot"}, topSvg);
el("circle", {r: 6, fill: "#fff", stroke: "#000", "stroke-width": 2}, robot);
el("line", {x1: 0, y1: 0, x2: 12, y2: 0, stroke: "#000", "stroke-width": 2}, robot);
// the phase timeline
const tl = document.getElementById("timeline");
const phases = D.episode.phases || [];
const order = [];
for (const p of phases) if (!order.includes(p.name)) order.push(p.name);
const TW = 1000, LW = 70, RH = 16, dur = Math.max(D.episode.sim_seconds || 1, 1e-3);
const tx = (t) => LW + t / dur * (TW - LW - 10);
tl.setAttribute("width", TW);
tl.setAttribute("height", order.length * RH + 24);
order.forEach((name, row) => {
  const lab = el("text", {x: 2, y: row * RH + 12, "font-size": 11}, tl);
  lab.textContent = name;
});
for (const p of phases) {
  const row = order.indexOf(p.name);
  const end = p.end_s == null ? dur : p.end_s;
  const r = el("rect", {x: tx(p.start_s), y: row * RH + 2, height: RH - 4,
                        width: Math.max(tx(end) - tx(p.start_s), 1.5),
                        fill: SC[p.status] || "#616161"}, tl);
  el("title", {}, r).textContent = `${p.name} ${p.status} ${p.start_s}-${end} s`;
}
for (const m of D.marks) {
  const c = m.kind === "fault" ? "#f9a825" : "#c62828";
  el("path", {d: `M${tx(m.t)},${order.length * RH + 2} l-5,9 h10 z`, fill: c}, tl);
}
const cursor = el("line", {y1: 0, y2: order.length * RH + 4, stroke: "#000",
                           "stroke-width": 1.5}, tl);
tl.addEventListener("click", (ev) => {
  const box = tl.getBoundingClientRect();
  const t = (ev.clientX - box.left - LW) / (TW - LW - 10) * dur;
  go(tickAt(Math.max(0, t)));
});
// outcome and the buttons that jump to failures and faults
{
  const e = D.episode;
  const o = document.getElementById("outcome");
  o.textContent = (e.success ? "success" : `failure: ${e.failure} (${e.failure_detail || ""})`) +
    ` | seed ${e.seed} | ${(e.sim_seconds || 0).toFixed(1)} sim s | ${T} ticks`;
  o.style.color = e.success ? SC.SUCCESS : SC.FAILURE;
  const box = document.getElementById("marks");
  D.marks.forEach((m, i) => {
    const b = document.createElement("button");
    b.className = m.kind;
    b.id = "mark-" + i;
    b.textContent = `${m.label} @ ${m.t.toFixed(1)} s`;
    b.addEventListener("click", () => go(tickAt(m.t)));
    box.appendChild(b);
  });
}
const slider = document.getElementById("slider");
slider.max = Math.max(T - 1, 0);
const omni = document.getElementById("omni"), fwd = document.getElementById("forward");
function img(imgEl, idx) {
  if (idx == null || idx < 0) { imgEl.style.visibility = "hidden"; return; }
  imgEl.style.visibility = "visible";
  const src = "data:image/jpeg;base64," + D.images[idx];
  if (imgEl.getAttribute("src") !== src) imgEl.setAttribute("src", src);
}
let current = -1;
function show(k) {
  if (!T) return;
  current = k;
  const tk = D.ticks[k], s = status[k], m = msgs[k];
  for (let i = 0; i < N; i++) {
    rects[i].setAttribute("fill", SC[s[i]] || "#616161");
    rects[i].setAttribute("data-status", s[i]);
    const [, title, n] = labels[i];
    title.textContent = `${n.type}: ${s[i]}` + (m[i] ? ` (${m[i]})` : "");
  }
  const p = tk.pose;
  robot.setAttribute("transform",
                     `translate(${px(p[0])},${py(p[1])}) rotate(${-p[2]})`);
  cursor.setAttribute("x1", tx(tk.t));
  cursor.setAttribute("x2", tx(tk.t));
  document.getElementById("clock").textContent =
    `tick ${k} | t = ${tk.t.toFixed(1)} s | phase ${tk.phase || "-"} | ${tk.running || ""}`;
  // the keys every tick record carries, and the others as the trace changed them
  const board = Object.assign({"/phase": tk.phase, "/landmark": tk.landmark,
                               "/forward_landmark": tk.forward_landmark,
                               "/failure": tk.failure}, boards[k]);
  document.getElementById("bb").textContent = Object.keys(board).sort()
    .map((key) => key + ": " + JSON.stringify(board[key])).join("\n");
  img(omni, D.omni[k]);
  img(fwd, D.forward[k]);
}
function go(k) {
  k = Math.max(0, Math.min(T - 1, k));
  slider.value = k;
  show(k);
}
slider.addEventListener("input", () => show(parseInt(slider.value, 10)));
document.getElementById("prev").addEventListener("click", () => go(current - 1));
document.getElementById("next").addEventListener("click", () => go(current + 1));
let timer = null;
document.getElementById("play").addEventListener("click", (ev) => {
  if (timer) { clearInterval(timer); timer = null; ev.target.textContent = "play"; return; }
  ev.target.textContent = "pause";
  timer = setInterval(() => {
    if (current >= T - 1) { clearInterval(timer); timer = null; ev.target.textContent = "play";
                            return; }
    go(current + 1);
  }, 100);
});
window.report = {go: go, ticks: T};
go(0);
})();
"""
