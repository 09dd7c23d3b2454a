"""Plugins: a user's module or file imported so that its decorators register their entries.

A plugin is named as a module (``my_package.nav``, imported from ``sys.path``) or as a Python
file (``path/to/my_plugin.py``; relative to the scenario file for a scenario's ``plugins:``, to
the working directory for ``--plugin``). Importing it runs its ``hybrid_nav.behaviour``,
``hybrid_nav.controller``, ``hybrid_nav.learner`` and ``hybrid_nav.success_condition``
decorators, which record the plugin as their entries' source. A plugin is imported once per
process however often it is named.

A plugin that does not import, or that registers a key another source holds, is a one-line
:class:`PluginError` naming the plugin (and, for a clash, the key and both sources).
"""

from __future__ import annotations

import argparse
import functools
import hashlib
import importlib
import importlib.util
import sys
from collections.abc import Iterable
from pathlib import Path
from types import ModuleType
from typing import Any

from hybrid_nav.registry import RegistryError, registering_from

__all__ = ["PluginError", "add_plugin_argument", "load_plugin", "load_plugins"]


class PluginError(RegistryError):
    """A plugin that does not import, or whose registrations clash (one line)."""


_LOADED: dict[str, ModuleType] = {}
"""Resolved plugin (absolute file path or module name) -> its module."""


def _is_file(ref: str) -> bool:
    return ref.endswith(".py") or "/" in ref or "\\" in ref


def resolve_plugin_ref(ref: str, base: str | Path | None = None) -> str:
    """``ref`` as it loads from anywhere: a plugin file as an absolute path (relative to
    ``base``, default the working directory), a module name as it is."""
    if not _is_file(ref):
        return ref
    path = Path(ref.strip()).expanduser()
    if not path.is_absolute():
        path = Path(base or ".") / path
    return str(path.resolve())


def load_plugin(ref: str, base: str | Path | None = None, where: str = "--plugin") -> ModuleType:
    """Import the plugin ``ref`` (a module name or a ``.py`` file) once.

    Args:
        ref: ``package.module`` or ``path/to/file.py``.
        base: the folder a relative file path is relative to (default: the working directory).
        where: how the message names the setting (``--plugin``, ``FILE: plugins[0] (line 3)``).

    Returns:
        The imported module.

    Raises:
        PluginError: the file does not exist, the import raised, or a registration clashed.
    """
    if not isinstance(ref, str) or not ref.strip():
        raise PluginError(f"{where}: expected a module name or a path to a .py file")
    ref = ref.strip()
    if _is_file(ref):
        path = Path(resolve_plugin_ref(ref, base))
        key = str(path)
        if key in _LOADED:
            return _LOADED[key]
        if not path.is_file():
            raise PluginError(f"{where}: plugin file '{ref}' not found ({path})")
        digest = hashlib.sha1(key.encode()).hexdigest()[:8]
        name = f"hybrid_nav_plugin_{path.stem}_{digest}"
        source = f"plugin {ref}"

        def run() -> ModuleType:
            spec = importlib.util.spec_from_file_location(name, path)
            if spec is None or spec.loader is None:
                raise ImportError(f"cannot load {path}")
            module = importlib.util.module_from_spec(spec)
            sys.modules[name] = module  # dataclasses, pydantic and pickling look it up
            try:
                spec.loader.exec_module(module)
            except BaseException:
                sys.modules.pop(name, None)
                raise
            return module
    else:
        key = ref
        if key in _LOADED:
            return _LOADED[key]
        source = f"plugin {ref}"

        def run() -> ModuleType:
            return importlib.import_module(ref)

    with registering_from(source):
        try:
            module = run()
        except RegistryError as exc:  # a clash, an untyped parameter: the registry's message
            raise PluginError(f"{where}: plugin '{ref}': {exc}") from None
        except SystemExit as exc:
            raise PluginError(
                f"{where}: plugin '{ref}' does not import: it called exit({exc.code})"
            ) from None
        except Exception as exc:  # noqa: BLE001 - any failure of a user's module is theirs
            detail = f"{type(exc).__name__}: {exc}".splitlines()[0]
            raise PluginError(f"{where}: plugin '{ref}' does not import: {detail}") from None
    _LOADED[key] = module
    return module


def load_plugins(
    refs: Iterable[str], base: str | Path | None = None, where: str = "--plugin"
) -> list[ModuleType]:
    """Import every plugin of ``refs`` in order (see :func:`load_plugin`)."""
    return [load_plugin(ref, base, where) for ref in refs]


def add_plugin_argument(parser: argparse.ArgumentParser) -> None:
    """Add ``--plugin MODULE_OR_FILE`` (repeatable) to a sub-command whose ``func`` is set: the
    command then imports the plugins first (a bad one: a one-line :class:`PluginError`, which
    ``hybrid_nav.cli.main`` reports with exit 2)."""
    command = parser.get_default("func")
    if command is None:
        raise ValueError("add_plugin_argument: set the sub-command's func first")
    parser.add_argument(
        "--plugin",
        action="append",
        default=[],
        metavar="MODULE_OR_FILE",
        help="import a plugin module or .py file first, so the behaviours, "
        "controllers, learners and success conditions it registers can be "
        "named (repeatable)",
    )

    @functools.wraps(command)
    def with_plugins(args: argparse.Namespace) -> Any:
        load_plugins(getattr(args, "plugin", None) or [], where="--plugin")
        return command(args)

    parser.set_defaults(func=with_plugins)
