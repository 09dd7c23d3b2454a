"""Count the lines of the package's docstrings, ``description=`` strings and comments that read
as lab entries (measurements, runs, history) rather than contracts.

A line counts when it matches one of :data:`PATTERNS`: a percentage, a run/tuning/spawn seed,
"tried" or "not kept", "measured: ..." / "measured on ...", a held-out result with a number,
"N of M (episodes)", a CPU time, or history ("branch x", "the old checkpoint"). The heuristic
over-counts a little (a percentage can be a contract: "20 % of the space's extent") and the
same heuristic is applied before and after, so the difference is what matters.

Prints JSON: totals (docstrings + descriptions, comments), per file, per pattern.

    python bench/count_lab_lines.py [--package hybrid_nav] [--lines]
"""

from __future__ import annotations

import argparse
import ast
import io
import json
import re
import tokenize
from pathlib import Path

PATTERNS: dict[str, str] = {
    "percentage": r"\d(\.\d+)?\s?%",
    "run seed": r"\brun[- ]seeds?\b|\b(abduction|spawn|sampler|tuning|training|eval) seeds? \d",
    "tried": r"\btried\b(?! (first|in order))|\bnot kept\b",
    "measured": r"\bwe measured\b|\b[Mm]easured(\s*:|\s+(on|with|while|in|before|after|over)\b)",
    "held-out result": r"\bheld[- ]out\b.*\d",
    "n of m": r"\b\d+ (of|out of) \d+\b|\bof \d+ (held-out |greedy |tuning )?"
    r"(episodes|worlds|seeds|runs|trials|placements|goals|starts)\b",
    "cpu time": r"\b\d+(\.\d+)? ?(s|min|minutes|ms) (of )?CPU\b",
    "history": r"\bbranch \w+|\bthe old checkpoint\b|\bbefore (these|this) change",
}
COMPILED = {name: re.compile(p, re.IGNORECASE) for name, p in PATTERNS.items()}


def _strings(tree: ast.AST) -> list[tuple[int, str]]:
    """(first line, text) of every docstring and every ``description=`` string."""
    out: list[tuple[int, str]] = []
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            doc = ast.get_docstring(node, clean=False)
            if doc and node.body and isinstance(node.body[0], ast.Expr):
                out.append((node.body[0].lineno, doc))
        if isinstance(node, ast.keyword) and node.arg == "description":
            parts = [
                n.value
                for n in ast.walk(node.value)
                if isinstance(n, ast.Constant) and isinstance(n.value, str)
            ]
            if parts:
                out.append((node.value.lineno, "".join(parts)))
        # attribute docstrings: a string statement right after an assignment
        body = getattr(node, "body", None)
        if isinstance(body, list):
            for prev, stmt in zip(body, body[1:], strict=False):
                if (
                    isinstance(prev, (ast.Assign, ast.AnnAssign))
                    and isinstance(stmt, ast.Expr)
                    and isinstance(stmt.value, ast.Constant)
                    and isinstance(stmt.value.value, str)
                ):
                    out.append((stmt.lineno, stmt.value.value))
    return out


def _comments(source: str) -> list[tuple[int, str]]:
    """(line, text) of every ``#`` comment (``noqa`` and ``type:`` pragmas aside)."""
    out = []
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type == tokenize.COMMENT:
            text = tok.string.lstrip("#").strip()
            if not text.startswith(("noqa", "type:")):
                out.append((tok.start[0], text))
    return out


def _match(line: str) -> list[str]:
    return [name for name, rx in COMPILED.items() if rx.search(line)]


def lab_lines(path: Path) -> dict[str, list[tuple[int, str, list[str]]]]:
    """The lab-entry lines of one file, ``{"docstrings": [...], "comments": [...]}``, each a
    (line number, text, the patterns it matched)."""
    source = path.read_text(encoding="utf-8")
    docs = []
    for lineno, text in _strings(ast.parse(source)):
        for i, line in enumerate(text.splitlines()):
            if matched := _match(line):
                docs.append((lineno + i, line.strip(), tuple(matched)))
    comments = [(n, t, m) for n, t in _comments(source) if (m := _match(t))]
    return {"docstrings": sorted(set(docs)), "comments": comments}


def main() -> None:
    ap = argparse.ArgumentParser(description="count lab-entry lines in docstrings and comments")
    ap.add_argument("--package", default="hybrid_nav")
    ap.add_argument("--lines", action="store_true", help="also list every counted line")
    args = ap.parse_args()
    totals = {"docstrings": 0, "comments": 0}
    per_file: dict[str, dict[str, int]] = {}
    per_pattern: dict[str, int] = dict.fromkeys(PATTERNS, 0)
    listed: list[str] = []
    for path in sorted(Path(args.package).rglob("*.py")):
        hits = lab_lines(path)
        for kind, rows in hits.items():
            totals[kind] += len(rows)
            for lineno, text, matched in rows:
                for name in matched:
                    per_pattern[name] += 1
                listed.append(f"{path}:{lineno}: [{kind[:-1]}] {text}")
        counts = {kind: len(rows) for kind, rows in hits.items()}
        if any(counts.values()):
            per_file[str(path)] = counts
    out: dict[str, object] = {
        "docstring_lines": totals["docstrings"],
        "comment_lines": totals["comments"],
        "total": totals["docstrings"] + totals["comments"],
        "per_pattern": per_pattern,
        "per_file": dict(sorted(per_file.items(), key=lambda kv: -sum(kv[1].values()))),
    }
    if args.lines:
        out["lines"] = listed
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
