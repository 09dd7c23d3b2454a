"""The behaviour registry: library behaviours and built-in trees by name, with typed parameters.

A behaviour is a :class:`py_trees.behaviour.Behaviour` subclass with a nested pydantic
``Params`` model (strict: unknown parameters are errors) and a registry name::

    @behaviour("spin")
    class Spin(PhaseBehaviour):
        '''Turn on the spot. Reads /episode; writes /phase.'''

        phase = "spin"

        class Params(BehaviourParams):
            turn: float = Field(0.5, ge=-1, le=1, description="normalised turn rate")

        def update(self):
            self.ctx.drive(0.0, self.params.turn)
            return Status.RUNNING

Built-in trees (:func:`builtin_tree`) are functions ``(params) -> py_trees root`` with their own
``Params``, usable as ``tree: NAME`` or as a node of an inline tree.
"""

from __future__ import annotations

import typing
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import py_trees
from pydantic import BaseModel, ConfigDict

from hybrid_nav.config import Config


class BehaviourParams(Config):
    """Base of every behaviour's parameter model (a :class:`hybrid_nav.config.Config`): unknown
    keys are errors, every field has a description."""

    model_config = ConfigDict(extra="forbid", frozen=True)


@dataclass(frozen=True)
class Entry:
    name: str
    factory: Callable[..., py_trees.behaviour.Behaviour]
    params: type[BehaviourParams]
    doc: str
    kind: str  # "behaviour" | "tree"

    def build(self, params: BehaviourParams | None = None,
              label: str | None = None) -> py_trees.behaviour.Behaviour:
        params = params if params is not None else self.params()
        return self.factory(label or self.name, params)


BEHAVIOURS: dict[str, Entry] = {}
TREES: dict[str, Entry] = {}


def _doc(obj: Any) -> str:
    return (obj.__doc__ or "").strip()


def behaviour(name: str) -> Callable[[type], type]:
    """Class decorator: register a behaviour class under ``name``.

    The class takes ``(name, params)`` and has a nested ``Params`` (a :class:`BehaviourParams`).
    """

    def deco(cls: type) -> type:
        params = getattr(cls, "Params", None)
        if params is None or not issubclass(params, BehaviourParams):
            raise TypeError(f"behaviour '{name}' needs a nested Params(BehaviourParams) model")
        if name in BEHAVIOURS or name in TREES:
            raise ValueError(f"behaviour name '{name}' is already registered")
        cls.registry_name = name
        BEHAVIOURS[name] = Entry(name, cls, params, _doc(cls), "behaviour")
        return cls

    return deco


def builtin_tree(name: str, params: type[BehaviourParams]) -> Callable[[Callable], Callable]:
    """Function decorator: register ``fn(label, params) -> root`` as the built-in tree ``name``."""

    def deco(fn: Callable) -> Callable:
        if name in BEHAVIOURS or name in TREES:
            raise ValueError(f"tree name '{name}' is already registered")
        TREES[name] = Entry(name, fn, params, _doc(fn), "tree")
        return fn

    return deco


def lookup(name: str) -> Entry | None:
    _ensure_library()
    return BEHAVIOURS.get(name) or TREES.get(name)


def all_entries() -> list[Entry]:
    _ensure_library()
    return [*sorted(BEHAVIOURS.values(), key=lambda e: e.name),
            *sorted(TREES.values(), key=lambda e: e.name)]


def make(name: str, label: str | None = None, **params: Any) -> py_trees.behaviour.Behaviour:
    """Build a registered behaviour or built-in tree with keyword parameters (validated)."""
    entry = lookup(name)
    if entry is None:
        raise KeyError(f"unknown behaviour '{name}'")
    return entry.build(entry.params(**params), label)


# ------------------------------------------------------------------------------ description
def _type_name(annotation: Any) -> str:
    origin = typing.get_origin(annotation)
    if origin is typing.Literal:
        return "|".join(repr(a) for a in typing.get_args(annotation))
    if origin in (typing.Union, getattr(__import__("types"), "UnionType", None)):
        return " | ".join(_type_name(a) for a in typing.get_args(annotation))
    if annotation is type(None):
        return "null"
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation.__qualname__.replace(".Params", " params").lower()
    return getattr(annotation, "__name__", str(annotation))


def describe_params(params: type[BehaviourParams]) -> list[dict[str, Any]]:
    out = []
    for key, field in params.model_fields.items():
        default = field.get_default(call_default_factory=True)
        if isinstance(default, BaseModel):
            default = default.model_dump()
        out.append({
            "name": key,
            "type": _type_name(field.annotation),
            "default": default,
            "description": field.description or "",
        })
    return out


def describe() -> list[dict[str, Any]]:
    """The library as data: name, kind, first docstring line, parameters with defaults."""
    return [
        {"name": e.name, "kind": e.kind, "summary": e.doc.splitlines()[0] if e.doc else "",
         "doc": e.doc, "params": describe_params(e.params)}
        for e in all_entries()
    ]


def _ensure_library() -> None:
    import hybrid_nav.behaviours.homing  # noqa: F401
    import hybrid_nav.behaviours.library  # noqa: F401
    import hybrid_nav.behaviours.trees  # noqa: F401
