"""The repository itself: no merge conflict markers left in source, docs or scenarios."""

from __future__ import annotations

import re

from tests.helpers import ROOT

MARKER = re.compile(r"^(<{7}|>{7}) ", re.MULTILINE)


def test_no_merge_conflict_markers():
    files = [
        p
        for d in ("hybrid_nav", "tests", "bench", "scenarios")
        for p in (ROOT / d).rglob("*")
        if p.suffix in {".py", ".md", ".yaml", ".yml"}
    ] + [ROOT / "README.md"]
    bad = [str(p.relative_to(ROOT)) for p in files if MARKER.search(p.read_text(errors="ignore"))]
    assert not bad, bad
