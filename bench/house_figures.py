"""The house figures of issue 23: how the package reads and how its layers hang together.

Prints JSON (and writes it with ``--out``): README lines; docstring lines that carry
measurements (:mod:`count_lab_lines`'s heuristic); import cycles among the package's top-level
imports; imports of the package inside functions (each with its reason comment, when it has
one); mypy errors under the configured strictness; ``Any`` in the parameters and returns of
public functions and methods. ``--root`` measures another checkout (a ``git worktree`` of an
older commit gives the "before").

    python bench/house_figures.py [--root DIR] [--out results/house.json] [--no-mypy]

The import analysis is also what ``tests/test_layers.py`` checks: :func:`module_imports`
parses every module's imports (top level and inside functions, ``if TYPE_CHECKING:`` blocks
apart), :func:`cycles` finds the strongly connected components of the top-level graph and
:data:`LAYERS` ranks every module (lower never imports higher).
"""

from __future__ import annotations

import argparse
import ast
import io
import json
import re
import subprocess
import sys
import tokenize
from dataclasses import dataclass
from pathlib import Path

HERE = Path(__file__).resolve().parent
PACKAGE = "hybrid_nav"

# Layers, lowest first. A module's layer is the first prefix that matches it (the longest
# prefixes are listed before their package). Lower never imports higher, at module top level
# or inside a function. The order differs from the plain "sim < perception < planning < sensing"
# in three places, each because the lower module is pure data or pure numpy that the simulator
# builds on: the robot's geometry and the readings/facade types (the sensing layer's data,
# which sim fills in), perception (arrays in, arrays out: sim's cameras project through its
# camera models) and the scenario schema (sim builds its world from a WorldSpec).
LAYERS: tuple[tuple[str, ...], ...] = (
    ("errors", "registry", "config", "fileio", "outdir", "rollout", "_ports"),
    ("sensing.geometry", "readings", "sealed"),
    ("perception",),
    ("success", "plugins"),
    ("scenario",),
    ("sim",),
    ("planning",),
    ("sensing",),
    ("tasks",),
    ("controllers",),
    ("neural",),
    ("behaviours",),
    ("runner",),
    ("api", "cli", "__init__"),
)


def layer_of(module: str) -> int:
    """The rank in :data:`LAYERS` of ``hybrid_nav.X`` (``X`` given without the package)."""
    name = module.removeprefix(PACKAGE + ".") if module != PACKAGE else "__init__"
    best: tuple[int, int] | None = None  # (prefix length, rank)
    for rank, prefixes in enumerate(LAYERS):
        for p in prefixes:
            if name == p or name.startswith(p + "."):
                if best is None or len(p) > best[0]:
                    best = (len(p), rank)
    if best is None:
        raise KeyError(f"module {module} has no layer in LAYERS")
    return best[1]


@dataclass(frozen=True)
class Import:
    """One import of a package module: where it is and what it imports."""

    module: str
    """The importing module (``hybrid_nav.x.y``)."""
    target: str
    """The imported module (``hybrid_nav.a.b``; for ``from hybrid_nav.a import b`` the
    submodule ``hybrid_nav.a.b`` when it is one, else ``hybrid_nav.a``)."""
    line: int
    top_level: bool
    """At module level (else inside a function or method)."""
    type_only: bool
    """Inside ``if TYPE_CHECKING:`` (never imported at run time)."""
    reason: str
    """The comment on the import's line or the line above it (inside functions: why it stays
    lazy), '' when there is none."""


def modules(root: Path) -> dict[str, Path]:
    """Every module of the package under ``root``: dotted name -> file."""
    out = {}
    for path in sorted((root / PACKAGE).rglob("*.py")):
        parts = path.relative_to(root).with_suffix("").parts
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _comments(text: str) -> dict[int, str]:
    out: dict[int, str] = {}
    try:
        for tok in tokenize.generate_tokens(io.StringIO(text).readline):
            if tok.type == tokenize.COMMENT:
                out[tok.start[0]] = tok.string.lstrip("#").strip()
    except (tokenize.TokenError, IndentationError):
        pass
    return out


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def module_imports(root: Path) -> list[Import]:
    """Every import of a package module by a package module under ``root``."""
    mods = modules(root)
    found: list[Import] = []
    for name, path in mods.items():
        text = path.read_text(encoding="utf-8")
        tree = ast.parse(text, filename=str(path))
        comments = _comments(text)
        is_pkg = path.name == "__init__.py"
        here = name if is_pkg else name.rpartition(".")[0]

        def visit(
            node: ast.AST,
            top: bool,
            typing_only: bool,
            name: str = name,
            here: str = here,
            comments: dict[int, str] = comments,
        ) -> None:
            for child in ast.iter_child_nodes(node):
                if isinstance(child, ast.If) and _is_type_checking(child.test):
                    for stmt in child.body:
                        visit_stmt(stmt, top, True)
                    for stmt in child.orelse:
                        visit_stmt(stmt, top, typing_only)
                    continue
                visit_stmt(child, top, typing_only)

        def visit_stmt(
            child: ast.AST,
            top: bool,
            typing_only: bool,
            name: str = name,
            here: str = here,
            comments: dict[int, str] = comments,
        ) -> None:
            if isinstance(child, ast.Import | ast.ImportFrom):
                for target in _targets(child, here, mods):
                    reason = comments.get(child.lineno) or comments.get(child.lineno - 1, "")
                    found.append(Import(name, target, child.lineno, top, typing_only, reason))
                return
            if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda):
                visit(child, False, typing_only)
            elif isinstance(child, ast.If) and _is_type_checking(child.test):
                for stmt in child.body:
                    visit_stmt(stmt, top, True)
                for stmt in child.orelse:
                    visit_stmt(stmt, top, typing_only)
            else:
                visit(child, top, typing_only)

        visit(tree, True, False)
    return found


def _targets(node: ast.Import | ast.ImportFrom, here: str, mods: dict[str, Path]) -> list[str]:
    if isinstance(node, ast.Import):
        return [a.name for a in node.names if a.name.split(".")[0] == PACKAGE]
    base = node.module or ""
    if node.level:
        parts = here.split(".")
        parts = parts[: len(parts) - (node.level - 1)]
        base = ".".join(parts + ([base] if base else []))
    if base.split(".")[0] != PACKAGE:
        return []
    out = []
    for alias in node.names:
        sub = f"{base}.{alias.name}"
        out.append(sub if sub in mods else base)
    return out


def import_graph(imports: list[Import], top_level_only: bool = True) -> dict[str, set[str]]:
    """Module -> the package modules it imports at run time (top level only by default)."""
    graph: dict[str, set[str]] = {}
    for imp in imports:
        if imp.type_only or (top_level_only and not imp.top_level) or imp.target == imp.module:
            continue
        graph.setdefault(imp.module, set()).add(imp.target)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan), each sorted."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    out: list[list[str]] = []
    counter = [0]
    sys.setrecursionlimit(max(10_000, sys.getrecursionlimit()))

    def strong(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in sorted(graph.get(v, ())):
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    nodes = set(graph) | {w for ws in graph.values() for w in ws}
    for v in sorted(nodes):
        if v not in index:
            strong(v)
    return sorted(out)


def layer_violations(imports: list[Import]) -> list[Import]:
    """Run-time imports (top level or in a function) of a higher layer by a lower one."""
    return [
        imp for imp in imports if not imp.type_only and layer_of(imp.target) > layer_of(imp.module)
    ]


# ------------------------------------------------------------------------------- the figures
def readme_lines(root: Path) -> int:
    return len((root / "README.md").read_text(encoding="utf-8").splitlines())


def lab_lines(root: Path) -> dict[str, int]:
    """Docstring (+ ``description=``) and comment lines that read as lab entries
    (``bench/count_lab_lines.py``'s heuristic, reused as it is)."""
    import count_lab_lines  # a sibling script (the script's folder is on sys.path)

    totals = {"docstrings": 0, "comments": 0}
    for path in sorted((root / PACKAGE).rglob("*.py")):
        for kind, rows in count_lab_lines.lab_lines(path).items():
            totals[kind] += len(rows)
    return totals


def any_at_public_interfaces(root: Path) -> dict[str, int]:
    """``Any`` in annotations of public functions' and methods' parameters and returns (names
    without a leading underscore, in classes without one; ``self``/``cls`` aside)."""
    params = returns = 0
    for path in modules(root).values():
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for fn, public in _public_functions(tree):
            if not public:
                continue
            args = [*fn.args.posonlyargs, *fn.args.args, *fn.args.kwonlyargs]
            if fn.args.vararg:
                args.append(fn.args.vararg)
            if fn.args.kwarg:
                args.append(fn.args.kwarg)
            params += sum(_mentions_any(a.annotation) for a in args if a.arg not in ("self", "cls"))
            returns += _mentions_any(fn.returns)
    return {"parameters": params, "returns": returns}


def _public_functions(
    tree: ast.Module,
) -> list[tuple[ast.FunctionDef | ast.AsyncFunctionDef, bool]]:
    out: list[tuple[ast.FunctionDef | ast.AsyncFunctionDef, bool]] = []

    def walk(body: list[ast.stmt], public: bool) -> None:
        for node in body:
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                out.append(
                    (
                        node,
                        public
                        and (
                            not node.name.startswith("_")
                            or (node.name.startswith("__") and node.name.endswith("__"))
                        ),
                    )
                )
            elif isinstance(node, ast.ClassDef):
                walk(node.body, public and not node.name.startswith("_"))
            elif isinstance(node, ast.If):
                walk(node.body, public)
                walk(node.orelse, public)

    walk(tree.body, True)
    return out


def _mentions_any(node: ast.expr | None) -> int:
    if node is None:
        return 0
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return int(bool(re.search(r"\bAny\b", node.value)))
    return int(
        any(
            (isinstance(n, ast.Name) and n.id == "Any")
            or (isinstance(n, ast.Attribute) and n.attr == "Any")
            for n in ast.walk(node)
        )
    )


def mypy_errors(root: Path) -> int | None:
    """Errors of ``mypy hybrid_nav`` with the checkout's own configuration (None: no mypy)."""
    mypy = Path(sys.executable).with_name("mypy")
    if not mypy.exists():
        return None
    out = subprocess.run(
        [str(mypy), PACKAGE],
        cwd=root,
        capture_output=True,
        text=True,
        env={"PATH": "/usr/bin:/bin", "PYTHONPATH": str(root)},
    )
    found = re.search(r"Found (\d+) errors?", out.stdout)
    if found:
        return int(found.group(1))
    return 0 if "Success" in out.stdout else None


def figures(root: Path, run_mypy: bool = True) -> dict[str, object]:
    """Every figure of the checkout at ``root``. An import inside a function counts once per
    statement and imported module; imports of the package root itself (``from hybrid_nav
    import __version__``) are no layer violation (``tests/test_layers.py`` says why)."""
    imports = module_imports(root)
    runtime = [i for i in imports if not i.type_only]
    inside = sorted({(i.module, i.line, i.target, i.reason) for i in runtime if not i.top_level})
    cyc = cycles(import_graph(imports))
    cyc_all = cycles(import_graph(imports, top_level_only=False))
    try:
        violations = sorted(
            {
                f"{i.module} -> {i.target} (line {i.line})"
                for i in layer_violations(imports)
                if i.target != PACKAGE
            }
        )
    except KeyError as exc:
        violations = [str(exc)]
    reasons: dict[str, int] = {}
    for _, _, _, reason in inside:
        key = reason or "(no comment)"
        reasons[key] = reasons.get(key, 0) + 1
    return {
        "commit": _commit(root),
        "readme_lines": readme_lines(root),
        "lab_lines": lab_lines(root),
        "import_cycles": len(cyc),
        "cycles": cyc,
        "import_cycles_all": len(cyc_all),
        "cycles_all": cyc_all,
        "layer_violations": len(violations),
        "violations": violations,
        "imports_inside_functions": len(inside),
        "inside_functions_by_package": _by_package(inside),
        "inside_functions": [
            {"module": m, "line": line, "imports": t, "reason": r} for m, line, t, r in inside
        ],
        "inside_function_reasons": dict(sorted(reasons.items(), key=lambda kv: -kv[1])),
        "mypy_errors": mypy_errors(root) if run_mypy else None,
        "any_at_public_interfaces": any_at_public_interfaces(root),
    }


def _commit(root: Path) -> str:
    """The checkout's commit (short sha, ``+dirty`` with uncommitted changes to the package)."""
    sha = (
        subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=root, capture_output=True, text=True
        ).stdout.strip()
        or "unknown"
    )
    dirty = subprocess.run(
        ["git", "status", "--porcelain", "--", PACKAGE], cwd=root, capture_output=True, text=True
    ).stdout.strip()
    return sha + ("+dirty" if dirty else "")


def _by_package(inside: list[tuple[str, int, str, str]]) -> dict[str, int]:
    out: dict[str, int] = {}
    for module, *_ in inside:
        parts = module.split(".")
        key = parts[1] if len(parts) > 1 else parts[0]
        out[key] = out.get(key, 0) + 1
    return dict(sorted(out.items(), key=lambda kv: -kv[1]))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--root", type=Path, default=HERE.parent, help="the checkout to measure")
    ap.add_argument(
        "--before",
        type=Path,
        default=None,
        help="also measure this checkout and print both (before, after)",
    )
    ap.add_argument("--out", type=Path, default=None, help="write the JSON here too")
    ap.add_argument("--no-mypy", action="store_true", help="skip the mypy run")
    args = ap.parse_args(argv)
    after = figures(args.root.resolve(), not args.no_mypy)
    doc: dict[str, object] = after
    if args.before is not None:
        doc = {"before": figures(args.before.resolve(), not args.no_mypy), "after": after}
    text = json.dumps(doc, indent=2)
    print(text)
    if args.out is not None:
        from hybrid_nav.fileio import atomic_write_text

        atomic_write_text(args.out, text + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
