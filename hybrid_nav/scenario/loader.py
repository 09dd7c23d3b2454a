"""Reading a scenario file: the line-tracking YAML loader, the file checks (a regular file,
UTF-8, at most :data:`MAX_FILE_BYTES`) and the one-line error format ``FILE: KEY.PATH (line N):
what was expected``."""

from __future__ import annotations

import math
import os
import re
import stat
from pathlib import Path
from typing import Any

import yaml

from hybrid_nav.errors import HybridNavError


class ScenarioError(HybridNavError):
    """A user's mistake in a scenario file: the message is one line naming file, key and line."""


def _kind(value: Any) -> str:
    """How YAML spelled a value, for error messages: ``'6'`` is a string, ``true`` a boolean."""
    if isinstance(value, bool):
        return f"boolean {str(value).lower()}"
    if isinstance(value, str):
        return f"string {value[:60]!r}" + (" (cut)" if len(value) > 60 else "")
    if isinstance(value, int) and abs(value) >= 2**63:
        return f"an integer of about {int(value.bit_length() * 0.30103) + 1} digits"
    if isinstance(value, dict):
        return "a mapping"
    if isinstance(value, list | tuple):
        odd = [v for v in value if not _is_number(v)]
        return f"a list of {len(value)}" + (f" holding {_kind(odd[0])}" if odd else "")
    if value is None:
        return "nothing (null)"
    return repr(value)


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _is_finite(value: Any) -> bool:
    """A number that is neither NaN nor infinite (and fits a float)."""
    try:
        return _is_number(value) and math.isfinite(float(value))
    except OverflowError:
        return False


MAX_FILE_BYTES = 4 * 1024 * 1024
"""The largest scenario file read (bytes)."""
MAX_DEPTH = 40
"""The deepest nesting of mappings and lists a scenario may have."""
MAX_NODES = 200_000
"""The most values a scenario may hold, YAML aliases counted as often as they are used."""
_MERGE_TAG = "tag:yaml.org,2002:merge"


class _LineLoader(yaml.SafeLoader):
    """A YAML loader that records the line of every mapping key (1-based) and, instead of
    failing mid-construction, the problems it meets (a duplicate key, a key that is not a
    string, an integer too large), so the loader can report them with their key path."""


class _TooLarge:
    """An integer that does not fit 64 bits (or Python's int-to-str limit), as YAML spelt it."""

    def __init__(self, text: str, line: int) -> None:
        self.digits = sum(c.isalnum() for c in text)
        self.line = line

    def __repr__(self) -> str:
        return f"an integer of {self.digits} digits"


class _LineDict(dict):
    def __init__(self) -> None:
        super().__init__()
        self.lines: dict[Any, int] = {}
        self.problems: list[tuple[str, int, str]] = []
        """(key as shown, line, what is wrong) for keys left out of the mapping."""


def _construct_mapping(loader: _LineLoader, node: yaml.MappingNode) -> dict[str, Any]:
    mapping = _LineDict()
    explicit = {id(k) for k, _ in node.value if k.tag != _MERGE_TAG}
    if len(explicit) != len(node.value):
        loader.flatten_mapping(node)  # YAML merge keys (<<): merged pairs first, then explicit
    first_line: dict[str, int] = {}
    for key_node, value_node in node.value:
        line = key_node.start_mark.line + 1
        if not isinstance(key_node, yaml.ScalarNode):
            what = "a list" if isinstance(key_node, yaml.SequenceNode) else "a mapping"
            mapping.problems.append(
                (f"<{what} key>", line, f"a key that is {what}; expected a name (string)")
            )
            continue
        key = loader.construct_object(key_node, deep=True)
        if not isinstance(key, str):
            shown = _kind(key) if not isinstance(key, _TooLarge) else repr(key)
            mapping.problems.append(
                (
                    f"<key {key_node.value[:30]!s}>",
                    line,
                    f"a key that is {shown}; expected a name (string): quote it",
                )
            )
            continue
        if id(key_node) in explicit:
            if key in first_line:
                mapping.problems.append(
                    (key, line, f"duplicate key (first at line {first_line[key]})")
                )
                continue
            first_line[key] = line
        mapping[key] = loader.construct_object(value_node, deep=True)
        mapping.lines[key] = line
    return mapping


def _construct_int(loader: _LineLoader, node: yaml.ScalarNode) -> Any:
    """An integer; one beyond 64 bits (or too long for ``int()``) becomes a :class:`_TooLarge`
    that the loader reports with its key path."""
    line = node.start_mark.line + 1
    if len(node.value) > 100:
        return _TooLarge(node.value, line)
    value = yaml.constructor.SafeConstructor.construct_yaml_int(loader, node)
    if abs(value) >= 2**63:
        return _TooLarge(node.value, line)
    return value


_LineLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)
_LineLoader.add_constructor("tag:yaml.org,2002:int", _construct_int)


def _check_loaded(data: Any, source: str) -> None:
    """The problems the loader recorded, with their key path and line; nesting deeper than
    :data:`MAX_DEPTH`, a YAML alias that contains itself, more than :data:`MAX_NODES` values."""
    verified: dict[int, tuple[int, int]] = {}  # id -> (depth verified at, values below)
    on_path: set[int] = set()

    def fail(loc: tuple[Any, ...], msg: str, line: int | None = None) -> None:
        line = line or _line_of(data, loc)
        where = f" (line {line})" if line else ""
        raise ScenarioError(f"{source}: {format_loc(loc)}{where}: {msg}")

    def walk(node: Any, loc: tuple[Any, ...], depth: int) -> int:
        if isinstance(node, _TooLarge):
            fail(loc, f"{node!r}; expected a number between -2**63 and 2**63", node.line)
        if not isinstance(node, dict | list):
            return 1
        key = id(node)
        if key in on_path:
            fail(loc, "a YAML alias that contains itself; expected a finite value")
        if depth > MAX_DEPTH:
            fail(loc, f"nested deeper than {MAX_DEPTH} levels")
        seen = verified.get(key)
        if seen is not None and depth <= seen[0]:  # fine that deep: fine here too
            return seen[1]
        on_path.add(key)
        count = 1
        if isinstance(node, _LineDict) and node.problems:
            shown, line, msg = node.problems[0]
            fail((*loc, shown), msg, line)
        items = node.items() if isinstance(node, dict) else enumerate(node)
        for k, v in items:
            count += walk(v, (*loc, k), depth + 1)
            if count > MAX_NODES:
                fail(
                    loc,
                    f"more than {MAX_NODES} values (YAML aliases counted each time they are used)",
                )
        on_path.discard(key)
        verified[key] = (depth, count)
        return count

    walk(data, (), 0)


def _line_of(data: Any, loc: tuple[Any, ...]) -> int | None:
    line = None
    node = data
    for part in loc:
        if isinstance(node, _LineDict) and part in node:
            line = node.lines.get(part, line)
            node = node[part]
        elif isinstance(node, list) and isinstance(part, int) and part < len(node):
            node = node[part]
            if isinstance(node, _LineDict) and node.lines:
                line = min(node.lines.values())
        else:
            break
    return line


def format_loc(loc: tuple[Any, ...]) -> str:
    """``a.b[2].c``; a key holding characters that are not printable is shown escaped (an
    error stays on one line)."""
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            text = str(part)
            if not text.isprintable():
                text = repr(text)[1:-1]
            out += ("." if out else "") + text[:80]
    return out or "<top>"


def error_line(source: str, loc: tuple[Any, ...], msg: str, data: Any = None) -> str:
    """Format ``FILE: KEY.PATH (line N): msg``."""
    line = _line_of(data, loc) if data is not None else None
    where = f" (line {line})" if line else ""
    return f"{source}: {format_loc(loc)}{where}: {msg}"


def packaged_scenario(name: str) -> Path | None:
    """The scenario ``NAME`` (or ``NAME.yaml``) shipped in the package (``hybrid_nav/scenarios``,
    found through importlib.resources, so an installed wheel has them), or None."""
    from importlib.resources import files

    stem = name[:-5] if name.endswith(".yaml") else name
    path = Path(str(files("hybrid_nav") / "scenarios" / f"{stem}.yaml"))
    return path if path.is_file() else None


_FILE_KINDS = (
    (stat.S_ISDIR, "a folder"),
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISSOCK, "a socket"),
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
)


def read_scenario_text(path: str | Path) -> str:
    """The UTF-8 text of a scenario file. A path that is not a regular file (a folder, a FIFO:
    opened without blocking, then refused), a file over :data:`MAX_FILE_BYTES` or one that is
    not UTF-8 is a one-line :class:`ScenarioError`."""
    source = str(path)
    try:
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except OSError as exc:
        raise ScenarioError(f"{source}: cannot read file ({exc.strerror})") from None
    try:
        mode = os.fstat(fd).st_mode
        if not stat.S_ISREG(mode):
            kind = next((what for test, what in _FILE_KINDS if test(mode)), "not a file")
            raise ScenarioError(f"{source}: expected a scenario file (YAML), got {kind}")
        chunks, size = [], 0
        while chunk := os.read(fd, 1 << 20):
            chunks.append(chunk)
            size += len(chunk)
            if size > MAX_FILE_BYTES:
                raise ScenarioError(
                    f"{source}: expected a scenario file of at most "
                    f"{MAX_FILE_BYTES // (1024 * 1024)} MB"
                )
    except OSError as exc:
        raise ScenarioError(f"{source}: cannot read file ({exc.strerror})") from None
    finally:
        os.close(fd)
    raw = b"".join(chunks)
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise ScenarioError(
            f"{source}: <file> (line {line}): not UTF-8 text (byte "
            f"0x{raw[exc.start]:02x} at offset {exc.start}); expected a UTF-8 "
            f"YAML file"
        ) from None


def _code(character: Any) -> int:
    """A reader error's character as a code point (PyYAML gives an int or a str)."""
    return character if isinstance(character, int) else ord(str(character)[:1] or "\0")


def _flow_too_deep(text: str, limit: int) -> int | None:
    """The line where ``[`` / ``{`` brackets first nest deeper than ``limit``, or None. A cheap
    scan before PyYAML, whose scanner takes seconds (quadratic) on thousands of open brackets;
    brackets inside quoted strings count too, so ``limit`` is kept well above
    :data:`MAX_DEPTH` (the loaded data's own check is exact)."""
    if text.count("[") + text.count("{") <= limit:
        return None
    depth = 0
    for match in re.finditer(r"[\[\]{}]", text):
        depth += 1 if match.group() in "[{" else -1
        if depth > limit:
            return text.count("\n", 0, match.start()) + 1
        depth = max(depth, 0)
    return None


def load_yaml_text(text: str, source: str) -> Any:
    """Parse scenario YAML (safe: no tags that build objects); every problem, the loader's
    recorded ones included, is a one-line :class:`ScenarioError` with the line."""
    line = _flow_too_deep(text, 3 * MAX_DEPTH)
    if line is not None:
        raise ScenarioError(
            f"{source}: <yaml> (line {line}): brackets nested deeper than "
            f"{3 * MAX_DEPTH} levels; expected at most {MAX_DEPTH}"
        )
    try:
        data = yaml.load(text, Loader=_LineLoader)  # noqa: S506 - a SafeLoader subclass
    except yaml.reader.ReaderError as exc:
        line = text[: exc.position].count("\n") + 1
        raise ScenarioError(
            f"{source}: <yaml> (line {line}): malformed YAML: character "
            f"#x{_code(exc.character):04x} is not allowed"
        ) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" (line {mark.line + 1})" if mark is not None else ""
        problem = getattr(exc, "problem", None) or "malformed YAML"
        raise ScenarioError(f"{source}: <yaml>{where}: malformed YAML: {problem}") from None
    except RecursionError:
        raise ScenarioError(
            f"{source}: <yaml>: nested too deeply to read; expected at most {MAX_DEPTH} levels"
        ) from None
    _check_loaded(data, source)
    return data
