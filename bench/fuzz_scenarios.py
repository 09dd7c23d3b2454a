"""Fuzz ``hybrid-nav validate`` with mutated copies of the shipped scenarios. Prints JSON.

Case ``i`` of ``--seed S`` draws from ``numpy.random.default_rng([S, i])`` one shipped scenario
and one or two mutations:

* ``wrong_type``: a value replaced by one of another type (string, list, mapping, boolean,
  null, number);
* ``nan_inf``: a number replaced by ``.nan``, ``.inf`` or ``-.inf``;
* ``negative``: a number replaced by a negative number or zero;
* ``huge_int``: a value replaced by an integer of 20 to 6,000 digits (decimal or hex);
* ``delete_key``: a key (and its value) removed;
* ``duplicate_key``: a ``key: value`` line repeated below itself;
* ``deep_nesting``: a value replaced by lists or mappings nested 30 to 5,000 deep;
* ``random_bytes``: bytes of the file overwritten with random bytes (sometimes all of it);
* ``unknown_key``: a key the schema does not have added to a mapping;
* ``out_of_arena``: a position moved outside the arena;
* ``non_string_key``: a list, number, boolean or null as a key;
* ``path_kind``: the scenario path a folder, a FIFO, a missing file or a non-UTF-8 file.

Each case runs ``hybrid_nav.cli.main(["validate", PATH])`` in this process, stdout and stderr
captured, under a per-case timeout (``signal.setitimer``). A case passes when it ends in exit
0 with one line on stdout, or exit 2 with one line ``hybrid-nav: error: ...`` on stderr; an
exception out of ``main`` is a traceback, a case past the timeout a hang. Writes the counts
(and the first failures, with the mutated file's text) to ``--json`` (default
``results/fuzz.json``)::

    python bench/fuzz_scenarios.py --n 1000 --seed 0
"""

from __future__ import annotations

import argparse
import contextlib
import io
import os
import signal
import tempfile
import time
import traceback
from collections import Counter
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from hybrid_nav.runner.results import Clock, emit, script_argv, write_result

ROOT = Path(__file__).resolve().parents[1]

MUTATIONS = (
    "wrong_type",
    "nan_inf",
    "negative",
    "huge_int",
    "delete_key",
    "duplicate_key",
    "deep_nesting",
    "random_bytes",
    "unknown_key",
    "out_of_arena",
    "non_string_key",
    "path_kind",
)
_HOLE = "__FUZZ_HOLE__"


def shipped_scenarios() -> dict[str, str]:
    """name -> text of every scenario shipped in the package."""
    folder = ROOT / "hybrid_nav" / "scenarios"
    return {p.name: p.read_text(encoding="utf-8") for p in sorted(folder.glob("*.yaml"))}


# ------------------------------------------------------------------------------ data mutations
def _paths(node: Any, prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every path to a value (mapping keys, list indices) below ``node``."""
    out = []
    items = (
        node.items()
        if isinstance(node, dict)
        else enumerate(node)
        if isinstance(node, list)
        else ()
    )
    for k, v in items:
        out.append((*prefix, k))
        out.extend(_paths(v, (*prefix, k)))
    return out


def _get(node: Any, path: tuple[Any, ...]) -> Any:
    for k in path:
        node = node[k]
    return node


def _set(node: Any, path: tuple[Any, ...], value: Any) -> None:
    _get(node, path[:-1])[path[-1]] = value


def _pick(rng: np.random.Generator, items: list[Any]) -> Any:
    return items[int(rng.integers(len(items)))]


def _other_type(rng: np.random.Generator) -> Any:
    return _pick(
        rng,
        [
            "6",
            "random",
            [],
            [1, 2, 3, 4],
            {"a": 1},
            {},
            True,
            False,
            None,
            3,
            -2.5,
            "",
            "x" * 300,
            [[1, 2], [3]],
            {"kind": "bogus"},
            "line\nbreak",
        ],
    )


def _big_int_text(rng: np.random.Generator) -> str:
    digits = int(rng.choice([20, 30, 400, 4301, 5000, 6000]))
    if rng.random() < 0.3:
        return "0x" + "f" * digits
    return ("-" if rng.random() < 0.3 else "") + "9" * digits


def _nested_text(rng: np.random.Generator) -> str:
    depth = int(rng.choice([30, 41, 100, 300, 1000, 3000, 5000]))
    if rng.random() < 0.5:
        return "[" * depth + "1" + "]" * depth
    return "{a: " * depth + "1" + "}" * depth


def _dump(data: Any) -> str:
    return yaml.safe_dump(data, sort_keys=False, default_flow_style=None, width=10**6)


def mutate_data(rng: np.random.Generator, data: Any, kind: str) -> str | None:
    """The YAML text of ``data`` with one mutation of ``kind``; None if it does not apply."""
    paths = _paths(data)
    numbers = [
        p
        for p in paths
        if isinstance(_get(data, p), int | float) and not isinstance(_get(data, p), bool)
    ]
    mappings = [()] + [p for p in paths if isinstance(_get(data, p), dict)]
    hole: str | None = None
    if kind == "wrong_type" and paths:
        _set(data, _pick(rng, paths), _other_type(rng))
    elif kind == "nan_inf" and numbers:
        _set(data, _pick(rng, numbers), _pick(rng, [float("nan"), float("inf"), -float("inf")]))
    elif kind == "negative" and numbers:
        _set(data, _pick(rng, numbers), _pick(rng, [0, 0.0, -1, -0.001, -1e9]))
    elif kind == "huge_int" and paths:
        _set(data, _pick(rng, paths), _HOLE)
        hole = _big_int_text(rng)
    elif kind == "delete_key":
        keyed = [p for p in paths if isinstance(p[-1], str)]
        if not keyed:
            return None
        path = _pick(rng, keyed)
        del _get(data, path[:-1])[path[-1]]
    elif kind == "deep_nesting" and paths:
        _set(data, _pick(rng, paths), _HOLE)
        hole = _nested_text(rng)
    elif kind == "unknown_key":
        target = _get(data, _pick(rng, mappings))
        target[_pick(rng, ["colour_", "sizes", "extra", "Seed", "world ", "x"])] = 1
    elif kind == "out_of_arena":
        positions = [
            p
            for p in paths
            if p[-1] in ("position", "start", "offset") and isinstance(_get(data, p), list)
        ]
        if not positions:
            return None
        path = _pick(rng, positions)
        far = float(rng.choice([-1, 1])) * float(rng.choice([3.5, 10.0, 1e6, 1e300]))
        value = list(_get(data, path))
        value[int(rng.integers(min(2, len(value))))] = far
        _set(data, path, value)
    elif kind == "non_string_key":
        target = _get(data, _pick(rng, mappings))
        target[_HOLE] = 1
        hole = _pick(rng, ["[1, 2]", "{a: 1}", "1", "2.5", "true", "null", "on", "~"])
    else:
        return None
    text = _dump(data)
    if hole is not None:
        if kind == "non_string_key":
            text = text.replace(
                f"{_HOLE}:", f"? {hole}\n:" if hole.startswith(("[", "{")) else f"{hole}:", 1
            )
            text = text.replace(f"'{_HOLE}':", f"{hole}:", 1)
        else:
            text = text.replace(_HOLE, hole, 1)
    return text


# ------------------------------------------------------------------------------ text mutations
def duplicate_line(rng: np.random.Generator, text: str) -> str | None:
    lines = text.splitlines()
    keyed = [
        i
        for i, line in enumerate(lines)
        if ":" in line and not line.lstrip().startswith(("#", "-"))
    ]
    if not keyed:
        return None
    i = _pick(rng, keyed)
    lines.insert(i + 1, lines[i])
    return "\n".join(lines) + "\n"


def random_bytes(rng: np.random.Generator, raw: bytes) -> bytes:
    if rng.random() < 0.2 or not raw:
        return rng.integers(0, 256, int(rng.integers(1, 2000)), dtype=np.uint8).tobytes()
    buf = bytearray(raw)
    for _ in range(int(rng.integers(1, 8))):
        at = int(rng.integers(len(buf)))
        span = int(rng.integers(1, 16))
        buf[at : at + span] = rng.integers(0, 256, span, dtype=np.uint8).tobytes()
    return bytes(buf)


# ------------------------------------------------------------------------------------- a case
def make_case(
    rng: np.random.Generator, sources: dict[str, str], folder: Path, index: int
) -> dict[str, Any]:
    """Write case ``index`` into ``folder``: returns its name, mutations and path."""
    name = _pick(rng, sorted(sources))
    text = sources[name]
    kinds = [str(rng.choice(MUTATIONS))]
    if rng.random() < 0.25:
        kinds.append(str(rng.choice(MUTATIONS[:-1])))
    path = folder / f"case_{index}.yaml"
    raw: bytes | None = text.encode("utf-8")
    for kind in kinds:
        if kind == "path_kind":
            how = _pick(rng, ["folder", "fifo", "missing", "latin1", "utf16"])
            if how == "folder":
                path.mkdir()
            elif how == "fifo":
                os.mkfifo(path)
            elif how == "latin1":
                path.write_bytes(text.replace("name:", "name: caf\u00e9 #", 1).encode("latin-1"))
            elif how == "utf16":
                path.write_bytes(text.encode("utf-16"))
            kinds[kinds.index(kind)] = f"path_kind:{how}"
            raw = None
            break
        if kind == "random_bytes":
            raw = random_bytes(rng, raw or b"")
            continue
        try:
            current = (raw or b"").decode("utf-8")
        except UnicodeDecodeError:
            continue
        if kind == "duplicate_key":
            out = duplicate_line(rng, current)
        else:
            try:
                data = yaml.safe_load(current)
            except (yaml.YAMLError, ValueError, RecursionError):
                continue
            if not isinstance(data, dict):
                continue
            try:
                out = mutate_data(rng, data, kind)
            except (ValueError, RecursionError):
                out = None
        if out is not None:
            raw = out.encode("utf-8")
    if raw is not None:
        path.write_bytes(raw)
    return {"index": index, "scenario": name, "mutations": kinds, "path": str(path)}


class _Timeout(BaseException):
    pass


def _alarm(signum: int, frame: Any) -> None:
    raise _Timeout


def run_case(path: str, timeout_s: float) -> dict[str, Any]:
    """``hybrid-nav validate PATH`` in process: exit status, captured output, and whether it
    raised (a traceback) or ran past ``timeout_s`` (a hang)."""
    from hybrid_nav.cli import main

    out, err = io.StringIO(), io.StringIO()
    rc: int | None = None
    trace = None
    hung = False
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.setitimer(signal.ITIMER_REAL, timeout_s)
    t0 = time.perf_counter()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            rc = main(["validate", path])
    except _Timeout:
        hung = True
    except SystemExit as exc:
        rc = exc.code if isinstance(exc.code, int) else 1
    except BaseException:  # noqa: BLE001 - any exception out of main is the failure we count
        trace = traceback.format_exc(limit=-6)
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    return {
        "rc": rc,
        "stdout": out.getvalue(),
        "stderr": err.getvalue(),
        "traceback": trace,
        "hang": hung,
        "seconds": time.perf_counter() - t0,
    }


def verdict(res: dict[str, Any]) -> str:
    """``exit_0``, ``exit_2``, ``traceback``, ``hang`` or ``bad_output`` (another exit status,
    or not exactly one line where one was due)."""
    if res["hang"]:
        return "hang"
    if res["traceback"] is not None or "Traceback" in res["stderr"]:
        return "traceback"
    out = res["stdout"].strip().splitlines()
    err = res["stderr"].strip().splitlines()
    if res["rc"] == 0 and len(out) == 1 and not err:
        return "exit_0"
    if res["rc"] == 2 and not out and len(err) == 1 and err[0].startswith("hybrid-nav: error: "):
        return "exit_2"
    return "bad_output"


def fuzz(n: int, seed: int, timeout_s: float = 10.0, keep: int = 20) -> dict[str, Any]:
    """Run ``n`` cases; returns the counts (per verdict, per mutation) and the first ``keep``
    failures."""
    from hybrid_nav.cli import main

    sources = shipped_scenarios()
    with contextlib.redirect_stdout(io.StringIO()):  # import the tree library once
        main(["validate", str(ROOT / "hybrid_nav" / "scenarios" / "lecture.yaml")])
    counts: Counter[str] = Counter()
    by_mutation: dict[str, Counter[str]] = {}
    failures: list[dict[str, Any]] = []
    slowest = 0.0
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="hybrid-nav-fuzz-") as tmp:
        for i in range(n):
            rng = np.random.default_rng([seed, i])
            case = make_case(rng, sources, Path(tmp), i)
            res = run_case(case["path"], timeout_s)
            v = verdict(res)
            counts[v] += 1
            slowest = max(slowest, res["seconds"])
            for m in case["mutations"]:
                by_mutation.setdefault(m.split(":")[0], Counter())[v] += 1
            if v not in ("exit_0", "exit_2") and len(failures) < keep:
                p = Path(case["path"])
                text = p.read_bytes()[:1500].decode("utf-8", "replace") if p.is_file() else None
                failures.append(
                    {
                        **case,
                        "verdict": v,
                        "rc": res["rc"],
                        "stderr": res["stderr"][-800:],
                        "traceback": (res["traceback"] or "")[-1500:],
                        "text": text,
                    }
                )
    return {
        "cases": n,
        "seed": seed,
        "timeout_s": timeout_s,
        "exit_0": counts["exit_0"],
        "exit_2": counts["exit_2"],
        "tracebacks": counts["traceback"],
        "hangs": counts["hang"],
        "bad_output": counts["bad_output"],
        "by_mutation": {k: dict(v) for k, v in sorted(by_mutation.items())},
        "slowest_case_s": round(slowest, 3),
        "wall_s": round(time.perf_counter() - t0, 1),
        "failures": failures,
    }


def main(argv: list[str] | None = None) -> int:
    clock = Clock()
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=1000, help="number of mutated scenarios")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--timeout", type=float, default=10.0, help="seconds per case")
    ap.add_argument("--json", default=str(ROOT / "results" / "fuzz.json"))
    args = ap.parse_args(argv)
    doc = fuzz(args.n, args.seed, args.timeout)
    write_result(args.json, doc, [args.seed], clock, argv=script_argv(__file__, argv))
    emit(
        {k: v for k, v in doc.items() if k != "failures"},
        [args.seed],
        clock,
        argv=script_argv(__file__, argv),
    )
    return 0 if doc["exit_0"] + doc["exit_2"] == doc["cases"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
