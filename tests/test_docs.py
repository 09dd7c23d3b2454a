"""The documentation: the generated pages cover the code, the site builds, the README is a guide,
and the shipped scenarios have one copy."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys

import pytest
import yaml

from tests.helpers import ROOT


def _hook():
    spec = importlib.util.spec_from_file_location(
        "docs_generate", ROOT / "docs" / "hooks" / "generate.py"
    )
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def _leaf_paths(model, prefix=""):
    """Every key path of a pydantic model, as the reference spells it."""
    import typing

    from pydantic import BaseModel

    out = []
    for name, field in model.model_fields.items():
        if field.exclude:
            continue
        path = prefix + name
        out.append(path)
        ann = field.annotation
        if typing.get_origin(ann) is list:
            inner = typing.get_args(ann)[0]
            if isinstance(inner, type) and issubclass(inner, BaseModel):
                out += _leaf_paths(inner, path + "[].")
        elif (
            isinstance(ann, type)
            and issubclass(ann, BaseModel)
            and ann.model_config.get("extra") != "allow"
        ):
            out += _leaf_paths(ann, path + ".")
    return out


def test_scenario_reference_lists_every_key_of_the_schema():
    from hybrid_nav.scenario import Scenario

    page = _hook().scenario_reference()
    paths = _leaf_paths(Scenario)
    assert len(paths) > 50
    for path in paths:
        assert f"| `{path}` |" in page, path
    # every row has a type and a default; the hand-written notes name keys that exist
    rows = [line for line in page.splitlines() if line.startswith("| `")]
    assert len(rows) == len(paths)
    assert all(line.split(" | ")[1] and line.split(" | ")[2] for line in rows)
    hook = _hook()
    for key in [*hook.NOTES, *hook.TYPES]:
        assert key in paths, f"docs/hooks/generate.py names {key!r}, which the schema lacks"


def test_behaviour_library_page_lists_every_behaviour():
    from hybrid_nav.behaviours import registry

    page = _hook().behaviour_library()
    names = [e.name for e in registry.all_entries()]
    assert "wander" in names and "lecture" in names
    for name in names:
        assert f"## `{name}` (" in page, name


def test_every_page_of_the_nav_exists():
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text())
    generated = {"reference/scenario.md", "reference/learners.md", "behaviours.md", "benchmarks.md"}

    def pages(nav):
        for entry in nav:
            value = next(iter(entry.values())) if isinstance(entry, dict) else entry
            if isinstance(value, list):
                yield from pages(value)
            else:
                yield value

    for page in pages(config["nav"]):
        assert page in generated or (ROOT / "docs" / page).is_file(), page


@pytest.mark.slow
def test_site_builds_strictly(tmp_path):
    pytest.importorskip("mkdocs")
    pytest.importorskip("material")
    pytest.importorskip("mkdocstrings")
    env = {**os.environ, "PYTHONPATH": str(ROOT), "NO_MKDOCS_2_WARNING": "1"}
    proc = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-q", "-d", str(tmp_path / "site")],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert (tmp_path / "site" / "reference" / "scenario" / "index.html").is_file()
    assert (tmp_path / "site" / "results" / "mac_bench.json").is_file()


def test_readme_is_a_guide():
    lines = (ROOT / "README.md").read_text(encoding="utf-8").splitlines()
    assert len(lines) <= 200
    assert max(len(line) for line in lines) <= 120
    assert any("make test" in line for line in lines)  # .ci/run calls it


def test_shipped_scenarios_have_one_copy():
    link = ROOT / "hybrid_nav" / "scenarios"
    assert link.is_symlink() and os.readlink(link) == "../scenarios"
    assert sorted(p.name for p in link.glob("*.yaml")) == sorted(
        p.name for p in (ROOT / "scenarios").glob("*.yaml")
    )
