"""One registry pattern for every extension point, modelled on Gymnasium's ``EnvSpec``.

Behaviours, built-in trees, controllers, learners, tasks and success conditions are each a
:class:`Registry` of frozen :class:`Spec` records: a name, a kind, an entry point
``"module:attr"`` (imported only when the entry is used, so listing and validating names costs
no torch, OMPL or PyBullet import), the phases or tasks it serves, a one-line summary and its
parameter model. Entries come from three places, in this order:

1. the package itself (its modules register their specs when first listed);
2. Python entry points of the groups in :data:`ENTRY_POINT_GROUPS` (another installed
   distribution's ``[project.entry-points."hybrid_nav.controllers"]``, names ``PHASE.NAME``
   for controllers);
3. plugins a scenario (``plugins:``) or the command line (``--plugin``) names, whose imports run
   the public decorators (``hybrid_nav.behaviour``, ``hybrid_nav.controller``, ...).

A name registered twice from different places is a :class:`RegistryError` naming both.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass, field
from dataclasses import replace as replace_fields
from types import MappingProxyType
from typing import Any

from hybrid_nav.errors import HybridNavError

KINDS: tuple[str, ...] = ("behaviour", "tree", "controller", "learner", "task", "success")
"""The kinds of registry entry."""

ENTRY_POINT_GROUPS: dict[str, str] = {
    "behaviour": "hybrid_nav.behaviours",
    "tree": "hybrid_nav.trees",
    "controller": "hybrid_nav.controllers",
    "learner": "hybrid_nav.learners",
    "task": "hybrid_nav.tasks",
    "success": "hybrid_nav.success",
}
"""Kind -> the Python entry-point group other distributions register entries under."""


class RegistryError(HybridNavError):
    """A registry mistake: an unknown name, a clash, an entry point that does not import."""


def load_entry_point(entry_point: str, what: str = "entry point") -> Any:
    """Import ``"module:attr"`` (``attr`` may be dotted) and return the attribute.

    Args:
        entry_point: ``"package.module:Name"``.
        what: how the error message names the entry (e.g. ``"controller 'dock.mine'"``).

    Returns:
        The imported object.

    Raises:
        RegistryError: the module does not import or has no such attribute (one line).
    """
    module_name, sep, attr = entry_point.partition(":")
    if not sep or not module_name or not attr:
        raise RegistryError(f"{what}: entry point {entry_point!r}: expected 'module:attr'")
    try:
        obj: Any = importlib.import_module(module_name)
    except Exception as exc:  # noqa: BLE001 - any import failure of a user's module is theirs
        raise RegistryError(
            f"{what}: cannot import module '{module_name}': "
            f"{type(exc).__name__}: {exc}".splitlines()[0]
        ) from None
    for part in attr.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            raise RegistryError(
                f"{what}: module '{module_name}' has no attribute '{attr}'"
            ) from None
    return obj


@dataclass(frozen=True)
class Spec:
    """One registry record (as Gymnasium's ``EnvSpec``): what an entry is and where it lives.

    Attributes:
        kind: one of :data:`KINDS`.
        name: the name a scenario or the command line uses.
        entry_point: ``"module:attr"`` (imported by :meth:`load`) or the object itself (an
            entry registered by a decorator at import).
        summary: one line for listings.
        phases: the phases a controller serves, the tasks a learner trains on (else empty).
        params: the entry's parameter model (a pydantic model class), ``"module:attr"`` of it,
            or None where the loaded object carries it (``Params`` or ``Config``).
        source: where the entry came from: ``"hybrid_nav"``, ``"entry point DIST"``, or the
            plugin module or file that registered it.
        kwargs: extra keyword arguments the entry is built with.
        metadata: anything else a kind needs (e.g. a task's ``max_episode_steps``).
    """

    kind: str
    name: str
    entry_point: str | Any
    summary: str = ""
    phases: tuple[str, ...] = ()
    params: Any = None
    source: str = "hybrid_nav"
    kwargs: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))
    metadata: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"unknown registry kind {self.kind!r}; expected one of {KINDS}")
        object.__setattr__(self, "phases", tuple(self.phases))
        object.__setattr__(self, "kwargs", MappingProxyType(dict(self.kwargs)))
        object.__setattr__(self, "metadata", MappingProxyType(dict(self.metadata)))

    @property
    def key(self) -> str:
        """The registry key: ``PHASE.NAME`` for a controller, else the name."""
        if self.kind == "controller" and self.phases:
            return f"{self.phases[0]}.{self.name}"
        return self.name

    @property
    def loaded(self) -> bool:
        """Whether :meth:`load` needs no import."""
        return not isinstance(self.entry_point, str)

    def load(self) -> Any:
        """The entry's object (class or function), importing its module if needed."""
        if not isinstance(self.entry_point, str):
            return self.entry_point
        return load_entry_point(self.entry_point, f"{self.kind} '{self.key}'")

    def params_model(self) -> Any:
        """The entry's parameter model (imports the entry when the spec does not name it)."""
        if isinstance(self.params, str):
            return load_entry_point(self.params, f"{self.kind} '{self.key}' parameters")
        if self.params is not None:
            return self.params
        obj = self.load()
        return getattr(obj, "Params", None) or getattr(obj, "Config", None)


class Registry:
    """The specs of one kind, by key, filled lazily from the package and its entry points.

    Args:
        kind: one of :data:`KINDS`.
        builtins: ``"module:function"`` entry points called once, before the first look-up,
            to register the package's own specs (they must import nothing heavy).
    """

    def __init__(self, kind: str, builtins: tuple[str, ...] = ()) -> None:
        if kind not in KINDS:
            raise ValueError(f"unknown registry kind {kind!r}")
        self.kind = kind
        self.group = ENTRY_POINT_GROUPS[kind]
        self._builtins = builtins
        self._specs: dict[str, Spec] = {}
        self._filled = False
        self._filling = False
        self._derived_at = -1

    # -------------------------------------------------------------------------- filling
    def _fill(self) -> None:
        if self._filling:
            return
        if self._filled and self._derived_at == _GENERATION[0]:
            return
        self._filling = True
        try:
            if not self._filled:
                for entry in self._builtins:
                    load_entry_point(entry, f"{self.kind} registry")()
                self._load_entry_points()
                self._filled = True
            self._derive()
        finally:
            self._filling = False

    def _derive(self) -> None:
        """Register the specs :data:`DERIVED` providers make from other registries (the learned
        controllers from the learners), again whenever any registry changed."""
        if self._derived_at == _GENERATION[0]:
            return
        for entry in DERIVED.get(self.kind, ()):
            for spec in load_entry_point(entry, f"{self.kind} registry")():
                self.register(spec)
        self._derived_at = _GENERATION[0]

    def _load_entry_points(self) -> None:
        """The entries of this kind's entry-point group: names ``PHASE.NAME`` for controllers;
        a learner's tasks may follow its object as extras (``"pkg.mod:Tiny [pointmass]"``),
        so listing it imports nothing (else its class is imported when its tasks are needed)."""
        from importlib.metadata import entry_points

        for ep in entry_points(group=self.group):
            dist = getattr(ep.dist, "name", None) or "?"
            name = ep.name
            phases: tuple[str, ...] = ()
            if self.kind == "controller":
                phase, sep, name = ep.name.partition(".")
                if not sep or not name:
                    raise RegistryError(
                        f"entry point '{ep.name}' of group {self.group} "
                        f"(distribution {dist}): expected PHASE.NAME"
                    )
                phases = (phase,)
            elif self.kind == "learner":
                phases = tuple(ep.extras)
            target = f"{ep.module}:{ep.attr}" if ep.attr else ep.value
            key = f"{phases[0]}.{name}" if self.kind == "controller" else name
            if key in self._specs and self._specs[key].entry_point == target:
                continue
            self.register(
                Spec(self.kind, name, target, phases=phases, source=f"entry point {dist}")
            )

    # -------------------------------------------------------------------------- access
    def register(self, spec: Spec, replace: bool = False) -> Spec:
        """Add ``spec``; a key already taken (by another source) is a :class:`RegistryError`.

        Args:
            spec: the record, of this registry's kind.
            replace: overwrite an existing entry (e.g. a lazy spec by the loaded class).

        Returns:
            The registered spec.
        """
        if spec.kind != self.kind:
            raise ValueError(f"a {spec.kind} spec in the {self.kind} registry")
        old = self._specs.get(spec.key)
        if old is not None and not replace and not _same(old, spec):
            raise RegistryError(
                f"{self.kind} '{spec.key}' is registered twice: by "
                f"{old.source} and by {spec.source}"
            )
        if old is not None and not replace and old.source != spec.source:
            spec = replace_fields(spec, source=old.source)  # where it was first registered from
        if old != spec:
            self._specs[spec.key] = spec
            _GENERATION[0] += 1
        return spec

    def unregister(self, key: str) -> None:
        """Remove ``key`` (tests and plugins that replace an entry)."""
        if self._specs.pop(key, None) is not None:
            _GENERATION[0] += 1

    def __contains__(self, key: object) -> bool:
        self._fill()
        return key in self._specs

    def __iter__(self) -> Iterator[Spec]:
        self._fill()
        return iter(sorted(self._specs.values(), key=lambda s: s.key))

    def __len__(self) -> int:
        self._fill()
        return len(self._specs)

    def keys(self) -> list[str]:
        """Every key, sorted."""
        self._fill()
        return sorted(self._specs)

    def specs(self, phase: str | None = None) -> list[Spec]:
        """Every spec (serving ``phase``), sorted by key."""
        return [s for s in self if phase is None or phase in s.phases]

    def find(self, key: str, fill: bool = True) -> Spec | None:
        """The spec of ``key``, or None (``fill=False``: among those registered so far, for a
        decorator that runs while the package's own modules are being imported)."""
        if fill:
            self._fill()
        return self._specs.get(key)

    def get(self, key: str, what: str | None = None) -> Spec:
        """The spec of ``key``; an unknown key is a :class:`RegistryError` listing the choices.

        Args:
            key: the name (``PHASE.NAME`` for controllers).
            what: how the message names the kind (default: the kind).
        """
        spec = self.find(key)
        if spec is None:
            choices = ", ".join(self.keys()) or "none"
            raise RegistryError(f"unknown {what or self.kind} '{key}'; expected one of {choices}")
        return spec


def _same(a: Spec, b: Spec) -> bool:
    """Two registrations of one entry (a module imported twice, an entry point and the
    decorator it runs) rather than a clash."""
    if a.entry_point is b.entry_point or a.entry_point == b.entry_point:
        return True
    loaded = [s.entry_point for s in (a, b) if not isinstance(s.entry_point, str)]
    named = [s.entry_point for s in (a, b) if isinstance(s.entry_point, str)]
    if len(loaded) == 1 and len(named) == 1:
        obj = loaded[0]
        return f"{getattr(obj, '__module__', '')}:{getattr(obj, '__qualname__', '')}" == named[0]
    if len(loaded) == 2:
        x, y = loaded
        return (getattr(x, "__module__", None), getattr(x, "__qualname__", None)) == (
            getattr(y, "__module__", None),
            getattr(y, "__qualname__", None),
        )
    return False


_GENERATION = [0]
"""Bumped by every change of any registry (derived specs are made again after one)."""

BUILTINS: dict[str, tuple[str, ...]] = {
    "behaviour": ("hybrid_nav.behaviours.registry:register_library",),
    "tree": ("hybrid_nav.behaviours.registry:register_library",),
    "controller": ("hybrid_nav.controllers.base:register_builtins",),
    "learner": ("hybrid_nav.neural.base:register_builtins",),
}
"""Kind -> ``"module:function"`` entry points that register the package's own specs of that kind
when the registry is first used (each imports nothing heavy)."""
BUILTINS["success"] = ("hybrid_nav.success:register_builtins",)

DERIVED: dict[str, tuple[str, ...]] = {
    "controller": ("hybrid_nav.neural.controller:learned_controller_specs",),
}
"""Kind -> ``"module:function"`` entry points returning specs of that kind made from other
registries (a learner of a phase with a PhaseSpec is that phase's controller), called after the
builtins and again whenever any registry changed (a plugin registered a learner)."""

REGISTRIES: dict[str, Registry] = {}
"""Kind -> its registry (made on first use)."""


def registry(kind: str) -> Registry:
    """The registry of ``kind`` (one of :data:`KINDS`)."""
    if kind not in REGISTRIES:
        REGISTRIES[kind] = Registry(kind, BUILTINS.get(kind, ()))
    return REGISTRIES[kind]


def configure(kind: str, builtins: tuple[str, ...]) -> Registry:
    """Set the ``"module:function"`` entry points that register the package's own ``kind``
    specs (called once by the owning subpackage; keeps what was registered already)."""
    reg = registry(kind)
    reg._builtins = tuple(dict.fromkeys((*reg._builtins, *builtins)))
    return reg


@contextmanager
def scratch() -> Iterator[None]:
    """Undo, on exit, every registration made inside (tests; a notebook trying a plugin).
    Every registry is filled first (the package's modules register when imported, once)."""
    for kind in KINDS:
        registry(kind)._fill()
    saved = {kind: dict(reg._specs) for kind, reg in REGISTRIES.items()}
    try:
        yield
    finally:
        for kind, reg in REGISTRIES.items():
            reg._specs = saved[kind]
        _GENERATION[0] += 1


def register(spec: Spec, replace: bool = False) -> Spec:
    """Register ``spec`` in the registry of its kind."""
    return registry(spec.kind).register(spec, replace=replace)


_SOURCES: list[str] = []


@contextmanager
def registering_from(source: str) -> Iterator[None]:
    """While the body runs (a plugin's import), decorators record ``source`` as their specs'
    source (``"plugin path/to/file.py"``, ``"plugin my_module"``)."""
    _SOURCES.append(source)
    try:
        yield
    finally:
        _SOURCES.pop()


def current_source(obj: Any = None) -> str:
    """The source a decorator records for ``obj``: the plugin being loaded, else
    ``"hybrid_nav"`` for the package's own modules, else ``"module NAME"``."""
    if _SOURCES:
        return _SOURCES[-1]
    module = str(getattr(obj, "__module__", "") or "")
    if module == "hybrid_nav" or module.startswith("hybrid_nav."):
        return "hybrid_nav"
    return f"module {module}" if module else "hybrid_nav"


def summary_of(obj: Any) -> str:
    """The first line of ``obj``'s docstring (a spec's one-line summary)."""
    doc = (getattr(obj, "__doc__", None) or "").strip()
    return doc.splitlines()[0].strip() if doc else ""


Factory = Callable[..., Any]
