"""MkDocs hook: the pages generated from the code, built afresh at every ``mkdocs build``.

- ``reference/scenario.md``: every key of a scenario file, from the pydantic schema
  (``hybrid_nav.scenario.Scenario``): key path, type, default and description (the field's
  docstring, or :data:`NOTES` where the schema has none).
- ``behaviours.md``: the output of ``hybrid-nav behaviours --markdown``.
- ``benchmarks.md`` and ``results/*.json``: the repository's ``BENCHMARKS.md`` and the files
  its rows cite, so that the site links to them.
- ``reference/learners.md``: the output of ``hybrid-nav learners --markdown`` (every learner's
  config fields).

``scenario_reference()``, ``behaviour_library()`` and ``learner_configs()`` are plain functions,
usable without MkDocs.
"""

from __future__ import annotations

import ast
import contextlib
import inspect
import io
import json
import re
import textwrap
import types
import typing
from pathlib import Path
from typing import Any

from pydantic import BaseModel
from pydantic_core import PydanticUndefined

ROOT = Path(__file__).resolve().parents[2]

# Types the schema spells as Any or through a validator that accepts several forms.
TYPES = {
    "world.robot.start": "`random` or [x, y, yaw_deg]",
    "world.robot.base": "`diff_drive` \\| `planar`",
    "world.robot.camera": "mapping (or `omni` / `pan_tilt`)",
    "world.landmark.colour": "colour name or [r, g, b] in 0..1",
    "world.distractors[].colour": "colour name or [r, g, b] in 0..1",
    "world.can.offset": "[behind, lateral] or `random`",
    "tree": "tree name or inline tree (see the tree grammar)",
    "controllers.approach": "controller name or {name: NAME, ...}",
    "controllers.dock": "controller name or {name: NAME, ...}",
    "controllers.grasp": "controller name or {name: NAME, ...}",
}

# Descriptions of the fields that carry no docstring in the schema (from the scenario guide).
NOTES = {
    "name": "The scenario's name (in `results.json`).",
    "seed": "Run seed: episode `i` runs with seed `seed + i`.",
    "world": "The world: arena, robot, table, landmark, can and the objects around them.",
    "episodes": "Episodes `hybrid-nav run` runs (`--episodes` overrides).",
    "limits.max_sim_seconds": "An episode that has not ended by then fails with SIM_TIMEOUT.",
    "faults": "Faults the world makes, each fired once (see Scenario files).",
    "world.arena": "The walled arena.",
    "world.robot": "The robot: its start, base, sensor noise and cameras.",
    "world.robot.camera.kind": "`omni`: the omnidirectional and forward cameras only; "
    "`pan_tilt`: a pan/tilt camera as well.",
    "world.robot.camera.platform": "Which robot's camera alignment (Muse & Wermter's two "
    "robots): `peoplebot`, tall, looks down on the landmark; "
    "`aibo`, short, looks up at it.",
    "world.robot.camera.height_m": "Camera height (m): peoplebot 0.8-1.5 (default 1.1), "
    "aibo 0.15-0.4 (default 0.25).",
    "world.table": "The table that carries the landmark and the can.",
    "world.landmark": "The coloured landmark plate on the table.",
    "world.can": "The can (radius 3 cm, height 12 cm) on the table top.",
    "world.obstacles": "Solid boxes on the floor.",
    "world.distractors": "Coloured objects on the floor that are not the landmark.",
    "world.decoys": "False-positive docking stations: table-grey blocks lower than the table.",
    "limits": "Limits of an episode.",
    "world.arena.size": "Width and depth of the walled arena (m), origin at its centre; "
    "each side 2-50 m.",
    "world.arena.wall_height": "Height of the walls (m).",
    "world.table.position": "Centre of the table (m); its front is its local -x side.",
    "world.table.yaw_deg": "Table yaw (degrees).",
    "world.table.size": "[depth, width, height] of the table (m).",
    "world.landmark.colour": "The landmark plate's colour (`red`, `green`, `blue`, `yellow`, "
    "`magenta`, `cyan`; case-insensitive).",
    "world.landmark.size": "Size of the landmark plate and its hood (m).",
    "world.can.offset": "Behind the table's front edge and lateral (m); `random` draws it.",
    "world.robot.start": "Start pose; `random` draws a collision-free one from the seed.",
    "world.robot.base": "`diff_drive`: two wheels with torque-limited motors (slips when "
    "pushed); `planar`: virtual joints, no slip, fast (for training).",
    "world.robot.noise": "Seeded sensor noise.",
    "world.robot.camera": "Cameras beyond the omni and forward ones.",
    "world.obstacles[].position": "Centre of the box (m).",
    "world.obstacles[].size": "[depth, width, height] (m).",
    "world.obstacles[].yaw_deg": "Yaw (degrees).",
    "world.distractors[].position": "Where it stands on the floor (m).",
    "world.distractors[].colour": "Its colour (a distractor is not the landmark).",
    "world.distractors[].size": "[depth, width, height] (m); a cylinder's diameter is the "
    "larger of depth and width, a sphere's the largest size.",
    "world.distractors[].shape": "Its shape.",
    "world.decoys[].position": "Centre of the decoy block (m).",
    "world.decoys[].yaw_deg": "Yaw (degrees); its front is its local -x side, as the table's.",
    "world.decoys[].size": "[depth, width, height] (m), lower than the table.",
    "world.decoys[].landmark": "Carry a look-alike plate of the landmark's colour and outline.",
    "world.clutter[].offset": "Position on the table top, in the table frame like `can.offset`.",
    "world.clutter[].size": "[depth, width, height] (m); a cylinder's diameter is "
    "max(depth, width).",
    "world.clutter[].shape": "Its shape.",
    "faults[].kind": "What the world does.",
    "faults[].phase": "The phase (as `results.json` names it) whose segment the fault fires in.",
    "faults[].after_s": "Sim seconds into a segment of that phase.",
    "faults[].duration_s": "How long it lasts (push 0.2 s, occlude 6 s, camera_dropout 3 s).",
    "faults[].force_n": "Push force (N; default 150).",
    "faults[].direction_deg": "Push direction in the robot frame (default 90: from its left).",
    "tree": "The behaviour tree: a built-in tree or an inline tree.",
    "controllers": "The controller of each phase's leaf (`hybrid-nav learners` lists them).",
    "controllers.approach": "Approach controller.",
    "controllers.dock": "Dock controller.",
    "controllers.grasp": "Grasp controller.",
}

SKIP = {"source"}  # internal: where the scenario was read from


def _docstrings(cls: type) -> dict[str, str]:
    """Attribute docstrings (a string literal right after ``name: type = ...``) of a class."""
    out: dict[str, str] = {}
    for klass in reversed(cls.__mro__):
        if klass is object or not issubclass(klass, BaseModel) or klass is BaseModel:
            continue
        try:
            tree = ast.parse(textwrap.dedent(inspect.getsource(klass)))
        except (OSError, TypeError, SyntaxError):
            continue
        body = tree.body[0].body if tree.body and isinstance(tree.body[0], ast.ClassDef) else []
        for node, nxt in zip(body, body[1:], strict=False):
            if (
                isinstance(node, ast.AnnAssign)
                and isinstance(node.target, ast.Name)
                and isinstance(nxt, ast.Expr)
                and isinstance(nxt.value, ast.Constant)
                and isinstance(nxt.value.value, str)
            ):
                out[node.target.id] = " ".join(inspect.cleandoc(nxt.value.value).split())
    return out


def _clean(text: str) -> str:
    """Docstring markup as Markdown: ``x`` -> `x`, :class:`~a.B` -> `B`."""
    text = re.sub(r":\w+:`~?([^`]+)`", lambda m: f"`{m.group(1).split('.')[-1]}`", text)
    return text.replace("``", "`")


def _model_of(annotation: Any) -> type[BaseModel] | None:
    if isinstance(annotation, type) and issubclass(annotation, BaseModel):
        return annotation
    return None


def _type(annotation: Any) -> str:
    """A reader's name for a field's type."""
    origin = typing.get_origin(annotation)
    args = typing.get_args(annotation)
    if origin is typing.Annotated:
        return _type(args[0])
    if origin is typing.Literal:
        return " \\| ".join(f"`{a}`" for a in args)
    if origin in (typing.Union, types.UnionType):
        parts = [_type(a) for a in args if a is not type(None)]
        return " \\| ".join(parts) + (" or null" if type(None) in args else "")
    if origin is tuple:
        return "[" + ", ".join(_type(a) for a in args) + "]"
    if origin is list:
        inner = args[0] if args else Any
        return "list of mappings" if _model_of(inner) else f"list of {_type(inner)}"
    if origin is dict:
        return "mapping"
    if _model_of(annotation):
        return "mapping"
    return {float: "number", int: "integer", str: "string", bool: "boolean"}.get(annotation, "any")


def _bounds(field: Any) -> str:
    marks = []
    for m in field.metadata:
        for attr, sign in (("ge", ">="), ("gt", ">"), ("le", "<="), ("lt", "<")):
            v = getattr(m, attr, None)
            if v is not None:
                marks.append(f"{sign} {v:g}")
    return (", " + ", ".join(marks)) if marks else ""


def _default(field: Any) -> str:
    if field.default is PydanticUndefined and field.default_factory is None:
        return "required"
    value = field.default if field.default_factory is None else field.default_factory()
    if isinstance(value, BaseModel):
        return "(its keys' defaults)" if not getattr(value, "name", None) else f"`{value.name}`"
    if isinstance(value, tuple):
        value = list(value)
    text = json.dumps(value, default=str)
    return f"`{text}`" if len(text) <= 40 else "(see the schema)"


def _rows(model: type[BaseModel], prefix: str) -> list[tuple[str, str, str, str]]:
    docs = _docstrings(model)
    rows = []
    for name, field in model.model_fields.items():
        if name in SKIP or field.exclude:
            continue
        path = f"{prefix}{name}"
        kind = TYPES.get(path) or (_type(field.annotation) + _bounds(field))
        text = _clean(field.description or docs.get(name) or NOTES.get(path, ""))
        rows.append((path, kind, _default(field), text))
        annotation = field.annotation
        if typing.get_origin(annotation) is list:
            inner = _model_of(typing.get_args(annotation)[0])
            if inner:
                rows += _rows(inner, f"{path}[].")
        elif (inner := _model_of(annotation)) and not inner.model_config.get("extra") == "allow":
            rows += _rows(inner, f"{path}.")
    return rows


def scenario_reference() -> str:
    """The scenario reference page (Markdown), from ``hybrid_nav.scenario.Scenario``."""
    from hybrid_nav.scenario import Scenario

    lines = [
        "# Scenario reference",
        "",
        "Every key a scenario file may hold, generated from the schema "
        "(`hybrid_nav.scenario.Scenario`) when the site is built. `[]` marks the entries of a "
        "list. Keys not listed are errors, as are values of another type: one line naming the "
        "file, the key path and the line, exit status 2. What the keys mean together: "
        "[Scenario files](../scenarios.md); the `tree:` value: [Tree grammar](../tree-grammar.md);"
        " a controller's own parameters (`checkpoint`, `learning`, ...): "
        "[Learned controllers](../controllers.md).",
        "",
        "| key | type | default | description |",
        "| --- | --- | --- | --- |",
    ]
    for path, kind, default, text in _rows(Scenario, ""):
        lines.append(f"| `{path}` | {kind} | {default} | {text.replace('|', chr(92) + '|')} |")
    return "\n".join(lines) + "\n"


def behaviour_library() -> str:
    """The behaviour library page: ``hybrid-nav behaviours --markdown``, headings one level up."""
    from hybrid_nav.cli import main

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        status = main(["behaviours", "--markdown"])
    if status:
        raise RuntimeError(f"hybrid-nav behaviours --markdown exited {status}")
    body = "\n".join(
        line[1:] if line.startswith("### ") else line for line in buf.getvalue().splitlines()
    )
    return (
        "# Behaviour library\n\n"
        "Generated from the registry with `hybrid-nav behaviours --markdown` when the site is "
        "built. Compose them in a scenario's `tree:` ([Tree grammar](tree-grammar.md)); write "
        "your own with [Your own behaviour](tutorials/behaviour.md).\n\n" + body + "\n"
    )


def _cli_markdown(argv: list[str]) -> str:
    from hybrid_nav.cli import main

    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        status = main(argv)
    if status:
        raise RuntimeError(f"hybrid-nav {' '.join(argv)} exited {status}")
    return buf.getvalue()


def learner_configs() -> str:
    """The learner configs page: ``hybrid-nav learners --markdown``, headings one level up."""
    body = "\n".join(
        line[1:] if line.startswith("### ") else line
        for line in _cli_markdown(["learners", "--markdown"]).splitlines()
    )
    return (
        "# Learner configs\n\n"
        "Generated from the registry with `hybrid-nav learners --markdown` when the site is "
        "built: every learner's config fields, which `hybrid-nav train LEARNER --set "
        "FIELD=VALUE` overrides. The method, the choices and the results of each learner are "
        "on its page under [Learners](../learners/index.md); write your own with "
        "[Your own learner](../tutorials/learner.md).\n\n" + body + "\n"
    )


# ------------------------------------------------------------------------------- mkdocs hooks
def on_files(files: Any, config: Any) -> Any:
    """Add the generated pages and the result files to the site."""
    from mkdocs.structure.files import File

    pages = {
        "reference/scenario.md": scenario_reference(),
        "behaviours.md": behaviour_library(),
        "reference/learners.md": learner_configs(),
        "benchmarks.md": (ROOT / "BENCHMARKS.md").read_text(encoding="utf-8"),
    }
    for uri, text in pages.items():
        files.append(File.generated(config, uri, content=text))
    for path in sorted((ROOT / "results").glob("*.json")):
        files.append(File.generated(config, f"results/{path.name}", abs_src_path=str(path)))
    return files
