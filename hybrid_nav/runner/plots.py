"""The phase timeline of an episode: one row per phase, bars over simulated time by status."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

from hybrid_nav.fileio import atomic_write_bytes

STATUS_COLOURS = {
    "SUCCESS": "#2e7d32",
    "FAILURE": "#c62828",
    "INTERRUPTED": "#f9a825",
    "RUNNING": "#1565c0",
    "INVALID": "#9e9e9e",
}
PHASE_ORDER = (
    "wander",
    "staging",
    "approach",
    "align",
    "dock",
    "check",
    "grasp",
    "verify",
    "retreat",
)


def timeline_png(episode: dict[str, Any], title: str = "") -> bytes:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Patch

    phases = episode["phases"]
    names = [n for n in PHASE_ORDER if any(p["name"] == n for p in phases)]
    names += sorted({p["name"] for p in phases} - set(names))
    fig, ax = plt.subplots(figsize=(8.0, 0.45 * max(len(names), 1) + 1.4), dpi=100)
    for row, name in enumerate(names):
        spans = [
            (p["start_s"], max((p["end_s"] or episode["sim_seconds"]) - p["start_s"], 0.05))
            for p in phases
            if p["name"] == name
        ]
        colours = [STATUS_COLOURS.get(p["status"], "#616161") for p in phases if p["name"] == name]
        ax.broken_barh(spans, (row - 0.35, 0.7), facecolors=colours)
    ax.set_yticks(range(len(names)))
    ax.set_yticklabels(names)
    ax.invert_yaxis()
    ax.set_xlim(0, max(episode["sim_seconds"], 1.0))
    ax.set_xlabel("simulated time (s)")
    verdict = "success" if episode["success"] else f"failure: {episode['failure']}"
    ax.set_title(f"{title} seed {episode['seed']}: {verdict}".strip(), fontsize=10)
    used = sorted({p["status"] for p in phases})
    ax.legend(
        handles=[Patch(color=STATUS_COLOURS.get(s, "#616161"), label=s.lower()) for s in used],
        loc="lower right",
        fontsize=8,
        ncol=len(used) or 1,
    )
    ax.grid(axis="x", alpha=0.3)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return buf.getvalue()


def write_timeline(path: str | Path, episode: dict[str, Any], title: str = "") -> Path:
    path = Path(path)
    atomic_write_bytes(path, timeline_png(episode, title))
    return path


PHASE_COLOURS = {
    "wander": "#8e24aa",
    "staging": "#00897b",
    "approach": "#1e88e5",
    "align": "#fb8c00",
    "dock": "#e53935",
    "check": "#6d4c41",
    "grasp": "#43a047",
    "verify": "#2e7d32",
    "retreat": "#757575",
    None: "#212121",
}


def top_path_png(
    episode: dict[str, Any],
    path: list[tuple[float, float, float, str | None]],
    image: Any,
    arena_size: tuple[float, float],
    title: str = "",
) -> bytes:
    """The arena from above (``sim.camera.render_top_view`` at the start) with the robot's path
    coloured by phase, its start and end, and a cross at each fault in ``episode['faults']``
    (``{kind, t_s, ...}`` entries, where the robot was at that sim time)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    half = 0.5 * max(arena_size) + 0.3  # the extent render_top_view shows
    fig, ax = plt.subplots(figsize=(6.0, 6.0), dpi=100)
    if image is not None:
        ax.imshow(image, extent=(-half, half, -half, half), origin="upper")
    pts = np.array([(x, y) for _, x, y, _ in path]) if path else np.zeros((0, 2))
    phases = [ph for *_, ph in path]
    seen: list[str | None] = []
    start = 0
    for k in range(1, len(path) + 1):
        if k == len(path) or phases[k] != phases[start]:
            seg = pts[max(start - 1, 0) : k]
            colour = PHASE_COLOURS.get(phases[start], "#212121")
            label = None
            if phases[start] not in seen:
                seen.append(phases[start])
                label = phases[start] or "start"
            ax.plot(seg[:, 0], seg[:, 1], "-", color=colour, lw=1.8, label=label)
            start = k
    if len(pts):
        ax.plot(*pts[0], "o", color="white", mec="black", ms=7, label="start")
        ax.plot(*pts[-1], "s", color="black", ms=6, label="end")
    times = np.array([t for t, *_ in path]) if path else np.zeros(0)
    for i, fault in enumerate(episode.get("faults") or []):
        t = float(fault.get("t_s", fault.get("t", 0.0)))
        if len(times):
            j = int(np.clip(np.searchsorted(times, t), 0, len(times) - 1))
            ax.plot(
                *pts[j], "X", color="yellow", mec="black", ms=12, label="fault" if i == 0 else None
            )
            ax.annotate(
                str(fault.get("kind", "fault")),
                pts[j],
                xytext=(6, 6),
                textcoords="offset points",
                fontsize=8,
                bbox={"fc": "yellow", "alpha": 0.7, "lw": 0},
            )
    w, d = arena_size
    ax.set_xlim(-w / 2 - 0.2, w / 2 + 0.2)
    ax.set_ylim(-d / 2 - 0.2, d / 2 + 0.2)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    verdict = (
        "success"
        if episode["success"]
        else (f"{episode['failure']}: {episode.get('failure_detail') or ''}".rstrip(": "))
    )
    ax.set_title(f"{title} seed {episode['seed']}: {verdict}".strip(), fontsize=9)
    ax.legend(loc="upper right", fontsize=7, framealpha=0.8)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return buf.getvalue()


def write_top_path(
    path: str | Path,
    episode: dict[str, Any],
    robot_path: list[tuple[float, float, float, str | None]],
    image: Any,
    arena_size: tuple[float, float],
    title: str = "",
) -> Path:
    path = Path(path)
    atomic_write_bytes(path, top_path_png(episode, robot_path, image, arena_size, title))
    return path
