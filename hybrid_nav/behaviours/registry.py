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

Both are :class:`~hybrid_nav.registry.Spec` records (kinds ``behaviour`` and ``tree``) in
``registry("behaviour")`` and ``registry("tree")``: the package's come from importing
:data:`LIBRARY_MODULES` (named by string in :data:`hybrid_nav.registry.BUILTINS`, so this module
imports none of them), a user's from a plugin or the entry-point groups ``hybrid_nav.behaviours``
and ``hybrid_nav.trees``. A plain :class:`py_trees.behaviour.Behaviour` subclass registers too::

    @hybrid_nav.behaviour("say")
    class Say(py_trees.behaviour.Behaviour):
        def __init__(self, name: str, text: str = "hello", times: int = 1) -> None: ...

    tree: {sequence: {children: [{say: {text: hi, times: 2}}]}}
"""

from __future__ import annotations

import importlib
import inspect
import typing
from collections.abc import Callable
from typing import Any, cast

import py_trees
from pydantic import BaseModel, ConfigDict, create_model

from hybrid_nav.config import Config
from hybrid_nav.registry import RegistryError, Spec, current_source, registry, summary_of

LIBRARY_MODULES: tuple[str, ...] = (
    "hybrid_nav.behaviours.perception",
    "hybrid_nav.behaviours.wander",
    "hybrid_nav.behaviours.approach",
    "hybrid_nav.behaviours.progress",
    "hybrid_nav.behaviours.dock",
    "hybrid_nav.behaviours.grasp",
    "hybrid_nav.behaviours.leaves",
    "hybrid_nav.behaviours.homing",
    "hybrid_nav.behaviours.trees",
)
"""The package's modules whose decorators register its behaviours and built-in trees."""


Entry = Spec
"""A behaviour's or built-in tree's registry record (a :class:`~hybrid_nav.registry.Spec` of
kind ``behaviour`` or ``tree``; the loaded class or function is its ``entry_point``)."""


class BehaviourParams(Config):
    """Base of every behaviour's parameter model (a :class:`hybrid_nav.config.Config`): unknown
    keys are errors, every field has a description."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


def register_library() -> None:
    """Import :data:`LIBRARY_MODULES` (the ``behaviour`` and ``tree`` registries' builtins)."""
    for module in LIBRARY_MODULES:
        importlib.import_module(module)


def _taken(name: str, kind: str, obj: Any) -> None:
    """A behaviour and a tree share one namespace in a scenario's ``tree:``."""
    other = registry("tree" if kind == "behaviour" else "behaviour").find(name, fill=False)
    if other is not None:
        raise RegistryError(
            f"{kind} '{name}' is registered twice: by {other.source} (as a "
            f"{other.kind}) and by {current_source(obj)}"
        )


def _signature_params(name: str, cls: type[Any]) -> type[BehaviourParams]:
    """The parameter model of a plain py_trees behaviour: its ``__init__``'s typed keyword
    arguments other than ``name`` (defaults kept; ``Annotated[T, Field(...)]`` documents one)."""
    where = f"behaviour '{name}' ({cls.__module__}.{cls.__qualname__})"
    try:
        sig = inspect.signature(cls.__init__)
        hints = typing.get_type_hints(cls.__init__, include_extras=True)
    except (TypeError, ValueError, NameError) as exc:
        raise RegistryError(f"{where}: cannot read the __init__ signature ({exc})") from None
    fields: dict[str, Any] = {}
    for i, p in enumerate(sig.parameters.values()):
        if i == 0 or p.name == "name":  # self, the node's label
            continue
        if p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD):
            continue
        if p.kind == p.POSITIONAL_ONLY:
            raise RegistryError(
                f"{where}: __init__ parameter '{p.name}' is positional-only; "
                f"expected keyword arguments (its YAML parameters)"
            )
        if p.name not in hints:
            raise RegistryError(
                f"{where}: __init__ parameter '{p.name}' has no type "
                f"annotation; expected typed keyword arguments (its YAML "
                f"parameters)"
            )
        fields[p.name] = (hints[p.name], ... if p.default is p.empty else p.default)
    return create_model(f"{cls.__name__}Params", __base__=BehaviourParams, **fields)


def behaviour_spec(name: str, cls: type, source: str | None = None) -> Spec:
    """The ``behaviour`` spec of ``cls``: a library behaviour (a nested ``Params``, built as
    ``cls(label, params)``) or a plain :class:`py_trees.behaviour.Behaviour` subclass (its typed
    ``__init__`` keywords are its parameters, built as ``cls(name=label, **params)``)."""
    if not (isinstance(cls, type) and issubclass(cls, py_trees.behaviour.Behaviour)):
        raise RegistryError(
            f"behaviour '{name}': {cls!r} is not a subclass of py_trees.behaviour.Behaviour"
        )
    params = cls.__dict__.get("Params") or getattr(cls, "Params", None)
    if isinstance(params, type) and issubclass(params, BehaviourParams):
        style = "params"
    else:
        params, style = _signature_params(name, cls), "kwargs"
    return Spec(
        "behaviour",
        name,
        cls,
        summary=summary_of(cls),
        params=params,
        source=source or current_source(cls),
        metadata={"doc": (cls.__doc__ or "").strip(), "style": style},
    )


def behaviour(name: str) -> Callable[[type], type]:
    """Class decorator (``hybrid_nav.behaviour``): register a behaviour class under ``name``.

    The class is either a library behaviour taking ``(name, params)`` with a nested ``Params``
    (a :class:`BehaviourParams`), or any :class:`py_trees.behaviour.Behaviour` subclass whose
    ``__init__`` takes ``name`` and typed keyword arguments (its YAML parameters).

    Raises:
        RegistryError: not a py_trees behaviour, an untyped ``__init__`` parameter, or the name
            taken (by a behaviour or a tree) by another source.
    """

    def deco(cls: type[Any]) -> type[Any]:
        spec = behaviour_spec(name, cls)
        _taken(name, "behaviour", cls)
        registry("behaviour").register(spec)
        cls.registry_name = name
        return cls

    return deco


TreeFunction = Callable[[str, Any], py_trees.behaviour.Behaviour]
"""A built-in tree: ``fn(label, params) -> root``."""


def builtin_tree(
    name: str, params: type[BehaviourParams]
) -> Callable[[TreeFunction], TreeFunction]:
    """Function decorator: register ``fn(label, params) -> root`` as the built-in tree ``name``."""

    def deco(fn: TreeFunction) -> TreeFunction:
        _taken(name, "tree", fn)
        registry("tree").register(
            Spec(
                "tree",
                name,
                fn,
                summary=summary_of(fn),
                params=params,
                source=current_source(fn),
                metadata={"doc": (fn.__doc__ or "").strip(), "style": "params"},
            )
        )
        fn.Params = params  # type: ignore[attr-defined]
        return fn

    return deco


def _resolved(spec: Spec) -> Spec:
    """``spec`` with its object loaded (an entry point's class is imported now; one its import
    registered by decorator replaces it, else the spec is completed from the object)."""
    if spec.loaded:
        return spec
    obj = spec.load()
    reg = registry(spec.kind)
    now = reg.find(spec.key)
    if now is not None and now.loaded:
        return now
    if spec.kind == "behaviour":
        full = behaviour_spec(spec.name, obj, spec.source)
    else:
        params = getattr(obj, "Params", None) or BehaviourParams
        full = Spec(
            "tree",
            spec.name,
            obj,
            summary=summary_of(obj),
            params=params,
            source=spec.source,
            metadata={"doc": (obj.__doc__ or "").strip(), "style": "params"},
        )
    return reg.register(full, replace=True)


def lookup(name: str) -> Spec | None:
    """The behaviour or built-in tree ``name`` (its object loaded), or None."""
    spec = registry("behaviour").find(name) or registry("tree").find(name)
    return _resolved(spec) if spec is not None else None


def all_entries() -> list[Spec]:
    """Every behaviour, then every built-in tree, by name (objects loaded)."""
    return [_resolved(s) for s in (*registry("behaviour"), *registry("tree"))]


def build(
    spec: Spec, params: BaseModel | None = None, label: str | None = None
) -> py_trees.behaviour.Behaviour:
    """A node of behaviour or tree ``spec`` with validated ``params`` (default: the defaults)
    labelled ``label`` (default: the name)."""
    spec = _resolved(spec)
    model = spec.params_model()
    params = params if params is not None else model()
    label = label or spec.name
    obj: Any = spec.entry_point  # resolved: the class or function itself
    if spec.metadata.get("style") == "kwargs":
        values = {k: getattr(params, k) for k in type(params).model_fields}
        if "name" in inspect.signature(obj.__init__).parameters:
            return cast(py_trees.behaviour.Behaviour, obj(name=label, **values))
        node = cast(py_trees.behaviour.Behaviour, obj(**values))
        node.name = label
        return node
    return cast(py_trees.behaviour.Behaviour, obj(label, params))


def make(name: str, label: str | None = None, **params: Any) -> py_trees.behaviour.Behaviour:
    """Build a registered behaviour or built-in tree with keyword parameters (validated)."""
    spec = lookup(name)
    if spec is None:
        raise KeyError(f"unknown behaviour '{name}'")
    return build(spec, spec.params_model()(**params), label)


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
        out.append(
            {
                "name": key,
                "type": _type_name(field.annotation),
                "default": default,
                "description": field.description or "",
            }
        )
    return out


def describe() -> list[dict[str, Any]]:
    """The library as data: name, kind, first docstring line, parameters with defaults, the
    source (``hybrid_nav``, an entry point's distribution, a plugin)."""
    return [
        {
            "name": e.name,
            "kind": e.kind,
            "summary": e.summary,
            "doc": e.metadata.get("doc", ""),
            "params": describe_params(e.params_model()),
            "source": e.source,
        }
        for e in all_entries()
    ]
