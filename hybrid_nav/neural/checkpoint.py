"""Checkpoints: weights plus metadata in one ``.npz``, written atomically, loaded without pickle.

A checkpoint is a NumPy ``.npz`` archive: one array per weight tensor (torch learners convert
their ``state_dict`` to NumPy) and a ``__meta__`` entry holding UTF-8 JSON::

    {"format": 1, "learner": "actor_critic", "phase": "approach",
     "obs_layout": [...], "obs_layout_hash": "...", "config": {...}, "seed": 0,
     "metrics": {...}, "package_version": "0.1.0", "extra": {...}}

It is read with ``np.load(allow_pickle=False)``, so loading never executes code. Every way a
checkpoint can be unusable (missing, corrupt, another learner, another phase, an observation
layout that changed) raises :class:`~hybrid_nav.errors.CheckpointError` with a one-line message.
"""

from __future__ import annotations

import hashlib
import io
import json
import zipfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hybrid_nav import __version__
from hybrid_nav.errors import CheckpointError
from hybrid_nav.fileio import atomic_write_bytes

FORMAT = 1
_META = "__meta__"


def layout_hash(layout: list[str] | tuple[str, ...]) -> str:
    """A short stable hash of an observation layout (the ordered names of its entries)."""
    return hashlib.sha256("\n".join(layout).encode("utf-8")).hexdigest()[:16]


@dataclass
class Checkpoint:
    """What a checkpoint holds: named arrays and the metadata that says what they are."""

    learner: str
    phase: str
    weights: dict[str, np.ndarray]
    obs_layout: list[str] = field(default_factory=list)
    config: dict[str, Any] = field(default_factory=dict)
    seed: int | None = None
    metrics: dict[str, Any] = field(default_factory=dict)
    extra: dict[str, Any] = field(default_factory=dict)
    """Anything else a learner or the trainer must restore (e.g. a generator's state, episode)."""
    package_version: str = ""

    @property
    def obs_layout_hash(self) -> str:
        return layout_hash(self.obs_layout)

    def meta(self) -> dict[str, Any]:
        return {
            "format": FORMAT,
            "learner": self.learner,
            "phase": self.phase,
            "obs_layout": list(self.obs_layout),
            "obs_layout_hash": self.obs_layout_hash,
            "config": self.config,
            "seed": self.seed,
            "metrics": self.metrics,
            "package_version": self.package_version,
            "extra": self.extra,
        }


def save_checkpoint(path: str | Path, ckpt: Checkpoint) -> None:
    """Write ``ckpt`` to ``path`` atomically (the old file survives an interrupted write)."""
    if not ckpt.package_version:
        ckpt.package_version = __version__
    for name in ckpt.weights:
        if name == _META:
            raise ValueError(f"weight name '{_META}' is reserved")
    meta = json.dumps(ckpt.meta(), sort_keys=True).encode("utf-8")
    arrays = {k: np.ascontiguousarray(v) for k, v in ckpt.weights.items()}
    arrays[_META] = np.frombuffer(meta, dtype=np.uint8)
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)  # type: ignore[arg-type]  # numpy's stub: allow_pickle
    atomic_write_bytes(path, buf.getvalue())


def load_checkpoint(
    path: str | Path,
    *,
    learner: str | None = None,
    phase: str | None = None,
    obs_layout: list[str] | tuple[str, ...] | None = None,
) -> Checkpoint:
    """Read a checkpoint; check, when given, that it is for ``learner`` and ``phase`` and was
    trained on ``obs_layout``. Any problem is a one-line :class:`CheckpointError`."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"{path}: no such checkpoint file")
    try:
        loaded = np.load(path, allow_pickle=False)
        if not isinstance(loaded, np.lib.npyio.NpzFile):  # a .npy file: one bare array
            raise CheckpointError(
                f"{path}: a single NumPy array (.npy), not a hybrid_nav "
                f"checkpoint (.npz with metadata)"
            )
        with loaded as data:
            if _META not in data.files:
                raise CheckpointError(f"{path}: not a hybrid_nav checkpoint (no metadata)")
            meta = json.loads(bytes(data[_META]).decode("utf-8"))
            weights = {k: np.array(data[k]) for k in data.files if k != _META}
    except CheckpointError:
        raise
    except (
        OSError,
        ValueError,
        zipfile.BadZipFile,
        EOFError,
        UnicodeDecodeError,
        RecursionError,
        TypeError,
    ) as exc:
        raise CheckpointError(f"{path}: corrupt checkpoint ({type(exc).__name__})") from None
    if not isinstance(meta, dict):
        raise CheckpointError(
            f"{path}: checkpoint metadata is {type(meta).__name__}; expected a mapping"
        )
    if meta.get("format") != FORMAT:
        raise CheckpointError(f"{path}: unsupported checkpoint format {meta.get('format')!r}")
    kinds = {"obs_layout": list, "config": dict, "metrics": dict, "extra": dict}
    for key, kind in kinds.items():
        if meta.get(key) is not None and not isinstance(meta[key], kind):
            raise CheckpointError(
                f"{path}: checkpoint metadata '{key}' is "
                f"{type(meta[key]).__name__}; expected a {kind.__name__}"
            )
    ckpt = Checkpoint(
        learner=str(meta.get("learner")),
        phase=str(meta.get("phase")),
        weights=weights,
        obs_layout=[str(n) for n in meta.get("obs_layout") or []],
        config=dict(meta.get("config") or {}),
        seed=meta.get("seed"),
        metrics=dict(meta.get("metrics") or {}),
        extra=dict(meta.get("extra") or {}),
        package_version=str(meta.get("package_version", "")),
    )
    if learner is not None and ckpt.learner != learner:
        raise CheckpointError(
            f"{path}: a checkpoint of learner '{ckpt.learner}', expected '{learner}'"
        )
    if phase is not None and ckpt.phase != phase:
        raise CheckpointError(f"{path}: a checkpoint for phase '{ckpt.phase}', expected '{phase}'")
    if obs_layout is not None:
        check_obs_layout(ckpt, obs_layout, path)
    return ckpt


def check_obs_layout(
    ckpt: Checkpoint, obs_layout: list[str] | tuple[str, ...], path: str | Path
) -> None:
    """A one-line :class:`CheckpointError` unless ``ckpt`` (read from ``path``) was trained on
    ``obs_layout``."""
    if ckpt.obs_layout_hash != layout_hash(obs_layout):
        raise CheckpointError(
            f"{path}: trained on another observation layout "
            f"(hash {ckpt.obs_layout_hash}, this version "
            f"{layout_hash(obs_layout)}); retrain it"
        )


def shipped_checkpoint(learner: str, phase: str) -> Path:
    """The checkpoint shipped in the package for ``learner`` on ``phase``
    (``hybrid_nav/checkpoints/LEARNER_PHASE.npz``, found through importlib.resources)."""
    from importlib.resources import files

    path = Path(str(files("hybrid_nav") / "checkpoints" / f"{learner}_{phase}.npz"))
    if not path.is_file():
        raise CheckpointError(
            f"{path}: no shipped checkpoint for learner '{learner}' on "
            f"'{phase}'; train one with hybrid-nav train {learner} "
            f"--task {phase}"
        )
    return path
