"""Shared fixtures for the test suite, and an opt-in CPU-time log.

The tests mirror the package (``tests/sim/`` for ``hybrid_nav/sim/``, ...); cross-cutting ones
(repository hygiene, docs, benchmarks, the top-level modules) sit in ``tests/`` itself. Test
modules are imported by file name (pytest's default ``prepend`` mode, no ``__init__.py``), so a
file name is used once in the whole tree; helpers to import live in ``tests/helpers.py``.

Set ``HYBRID_NAV_CPU_LOG=FILE`` to append one JSON line per test (node id, CPU seconds of this
process and of its waited-for children, wall seconds) to FILE: the measure behind the ``slow``
marks, since wall time on a shared machine says little.
"""

from __future__ import annotations

import json
import os
import resource
import time

import pytest


def _cpu() -> float:
    children = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.process_time() + children.ru_utime + children.ru_stime


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    log = os.environ.get("HYBRID_NAV_CPU_LOG")
    if not log:
        yield
        return
    cpu0, wall0 = _cpu(), time.perf_counter()
    yield
    record = {
        "nodeid": item.nodeid,
        "cpu": round(_cpu() - cpu0, 3),
        "wall": round(time.perf_counter() - wall0, 3),
    }
    with open(log, "a", encoding="utf-8") as fh:
        fh.write(json.dumps(record) + "\n")
