"""The phase timeline of an episode: one row per phase, bars over simulated time by status."""

from __future__ import annotations

import io
from pathlib import Path
from typing import Any

from hybrid_nav.fileio import atomic_write_bytes

STATUS_COLOURS = {"SUCCESS": "#2e7d32", "FAILURE": "#c62828", "INTERRUPTED": "#f9a825",
                  "RUNNING": "#1565c0", "INVALID": "#9e9e9e"}
PHASE_ORDER = ("wander", "staging", "approach", "align", "dock", "check", "grasp", "verify",
               "retreat")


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
        spans = [(p["start_s"], max((p["end_s"] or episode["sim_seconds"]) - p["start_s"], 0.05))
                 for p in phases if p["name"] == name]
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
    ax.legend(handles=[Patch(color=STATUS_COLOURS.get(s, "#616161"), label=s.lower())
                       for s in used], loc="lower right", fontsize=8, ncol=len(used) or 1)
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
